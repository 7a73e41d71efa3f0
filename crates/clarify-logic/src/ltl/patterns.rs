//! The Lang2LTL specification-pattern families (after Menghi et al., "Specification Patterns
//! for Robotic Missions"), built over given propositions, for benchmarks and size tables.
//!
//! Restricted avoidance counts *visits*: maximal blocks of consecutive letters holding `a`.
//! "At least k visits" is L₁ = F a, Lₖ₊₁ = F (a ∧ (a U (¬a ∧ (¬a U Lₖ)))), Lang2LTL's shape.

use super::ast::Ltl;

/// A pattern family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pattern {
    /// `F p1 ∧ … ∧ F pn`.
    Visit,
    /// `F (p1 ∧ F (p2 ∧ … F pn))`.
    SequencedVisit,
    /// `(¬p2 U p1) ∧ … ∧ (¬pn U pn-1) ∧ F pn`.
    OrderedVisit,
    /// Ordered visit where each pᵢ is visited once before pᵢ₊₁ (no revisits in between).
    StrictlyOrderedVisit,
    /// `G F p1 ∧ … ∧ G F pn`.
    Patrolling,
    /// Visit `p1` at least n times.
    LowerRestrictedAvoidance,
    /// Visit `p1` at most n times.
    UpperRestrictedAvoidance,
    /// Visit `p1` exactly n times.
    ExactRestrictedAvoidance,
}

impl Pattern {
    /// Every family, in table order.
    pub const ALL: [Pattern; 8] = [
        Pattern::Visit,
        Pattern::SequencedVisit,
        Pattern::OrderedVisit,
        Pattern::StrictlyOrderedVisit,
        Pattern::Patrolling,
        Pattern::LowerRestrictedAvoidance,
        Pattern::UpperRestrictedAvoidance,
        Pattern::ExactRestrictedAvoidance,
    ];

    /// The family's name in Lang2LTL's spelling.
    pub fn name(self) -> &'static str {
        match self {
            Pattern::Visit => "visit",
            Pattern::SequencedVisit => "sequenced_visit",
            Pattern::OrderedVisit => "ordered_visit",
            Pattern::StrictlyOrderedVisit => "strictly_ordered_visit",
            Pattern::Patrolling => "patrolling",
            Pattern::LowerRestrictedAvoidance => "lower_restricted_avoidance",
            Pattern::UpperRestrictedAvoidance => "upper_restricted_avoidance",
            Pattern::ExactRestrictedAvoidance => "exact_restricted_avoidance",
        }
    }

    /// True when the family's tasks are finished after a finite prefix (co-safe).
    pub fn is_co_safe(self) -> bool {
        !matches!(
            self,
            Pattern::Patrolling
                | Pattern::UpperRestrictedAvoidance
                | Pattern::ExactRestrictedAvoidance
        )
    }

    /// The formula with `n ≥ 1`: over `n` propositions `p1…pn`, or for the restricted
    /// avoidance families over `p1` alone with count `n`.
    pub fn formula(self, n: usize) -> Ltl {
        let n = n.max(1);
        let props: Vec<String> = (1..=n).map(|i| format!("p{i}")).collect();
        self.over(&props)
    }

    /// The formula over the given propositions (restricted avoidance: the count is
    /// `props.len()` and only the first proposition is used).
    pub fn over(self, props: &[String]) -> Ltl {
        let p = |i: usize| Ltl::prop(props[i].clone());
        let n = props.len();
        if n == 0 {
            return Ltl::True;
        }
        match self {
            Pattern::Visit => all_right((0..n).map(|i| Ltl::finally(p(i))).collect()),
            Pattern::SequencedVisit => (0..n - 1).rev().fold(Ltl::finally(p(n - 1)), |acc, i| {
                Ltl::finally(Ltl::and(p(i), acc))
            }),
            Pattern::OrderedVisit => ordered(props),
            Pattern::StrictlyOrderedVisit => {
                // ordered visit, plus: between visiting pᵢ and pᵢ₊₁, pᵢ is not revisited.
                let once = (0..n - 1).map(|i| {
                    Ltl::until(
                        Ltl::not(p(i)),
                        Ltl::until(p(i), Ltl::until(Ltl::not(p(i)), p(i + 1))),
                    )
                });
                all_right(std::iter::once(ordered(props)).chain(once).collect())
            }
            Pattern::Patrolling => {
                all_right((0..n).map(|i| Ltl::globally(Ltl::finally(p(i)))).collect())
            }
            Pattern::LowerRestrictedAvoidance => at_least(&props[0], n),
            Pattern::UpperRestrictedAvoidance => Ltl::not(at_least(&props[0], n + 1)),
            Pattern::ExactRestrictedAvoidance => {
                Ltl::and(at_least(&props[0], n), Ltl::not(at_least(&props[0], n + 1)))
            }
        }
    }
}

fn ordered(props: &[String]) -> Ltl {
    let n = props.len();
    let p = |i: usize| Ltl::prop(props[i].clone());
    all_right(
        (0..n - 1)
            .map(|i| Ltl::until(Ltl::not(p(i + 1)), p(i)))
            .chain(std::iter::once(Ltl::finally(p(n - 1))))
            .collect(),
    )
}

/// Right-nested conjunction `a ∧ (b ∧ c)`, the shape Lang2LTL's prefix formulas have.
fn all_right(parts: Vec<Ltl>) -> Ltl {
    parts
        .into_iter()
        .rev()
        .reduce(|acc, x| Ltl::and(x, acc))
        .unwrap_or(Ltl::True)
}

/// "At least k visits to a".
fn at_least(a: &str, k: usize) -> Ltl {
    let p = || Ltl::prop(a);
    (1..k).fold(Ltl::finally(p()), |acc, _| {
        Ltl::finally(Ltl::and(
            p(),
            Ltl::until(p(), Ltl::and(Ltl::not(p()), Ltl::until(Ltl::not(p()), acc))),
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::super::buchi::Buchi;
    use super::super::dfa::{Dfa, DfaMode};
    use super::super::parser::parse;
    use super::*;

    #[test]
    fn patterns_match_the_lang2ltl_prefix_formulas() {
        assert_eq!(
            Pattern::OrderedVisit.formula(3),
            parse("& U ! p2 p1 & U ! p3 p2 F p3").expect("prefix")
        );
        assert_eq!(
            Pattern::UpperRestrictedAvoidance.formula(1),
            parse("! F & p1 U p1 & ! p1 U ! p1 F p1").expect("prefix")
        );
        assert_eq!(Pattern::UpperRestrictedAvoidance.formula(1).size(), 14);
        assert_eq!(Pattern::StrictlyOrderedVisit.formula(2).size(), 17);
    }

    /// The minimal complete LTLf DFA sizes computed with MONA (reference notes).
    fn minimal_dfa(p: Pattern, n: usize) -> Option<usize> {
        Some(match p {
            Pattern::Visit => 1 << n,
            Pattern::SequencedVisit => n + 1,
            Pattern::OrderedVisit => n + 2,
            Pattern::StrictlyOrderedVisit => 2 * n + 1,
            Pattern::LowerRestrictedAvoidance => 2 * n,
            Pattern::UpperRestrictedAvoidance | Pattern::ExactRestrictedAvoidance => 2 * n + 2,
            Pattern::Patrolling => return None,
        })
    }

    #[test]
    fn progression_dfas_have_the_minimal_sizes_for_n_up_to_4() {
        for p in Pattern::ALL {
            // Ordered families start at n = 2: with one proposition they are plain visits.
            let from = if matches!(p, Pattern::OrderedVisit | Pattern::StrictlyOrderedVisit) {
                2
            } else {
                1
            };
            for n in from..=4 {
                if let Some(min) = minimal_dfa(p, n) {
                    let d = Dfa::new(&p.formula(n), DfaMode::Ltlf).expect("small");
                    assert_eq!(d.num_states(), min, "{} n={n}", p.name());
                }
            }
        }
    }

    #[test]
    fn buchi_sizes_stay_within_twice_the_minimum_for_visit_and_patrolling() {
        for n in 1..=4 {
            let visit = Buchi::from_ltl(&Pattern::Visit.formula(n)).expect("small");
            assert!(
                visit.num_states() <= 2 << n,
                "visit n={n}: {}",
                visit.num_states()
            );
            let patrol = Buchi::from_ltl(&Pattern::Patrolling.formula(n)).expect("small");
            assert!(
                patrol.num_states() <= 2 * (n + 1),
                "patrolling n={n}: {}",
                patrol.num_states()
            );
        }
    }
}
