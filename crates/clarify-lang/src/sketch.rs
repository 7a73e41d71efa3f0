//! Task sketches: the offline module's own picture of a task (goals with windows and stays, how
//! the goals combine, precedences, avoidances, repetition), compiled to a formula in the scene's
//! logic with the same shapes the template families use (`clarify_logic::templates`), so a
//! candidate and a generated ground truth that mean the same task are the same formula.

use clarify_logic::Spec;
use clarify_logic::ltl::Ltl;
use clarify_logic::stl::{Formula, Interval};

use crate::vocab::{Logic, Vocabulary};

/// One goal of a sketch.
#[derive(Debug, Clone, PartialEq)]
pub struct Goal {
    /// Referent id.
    pub id: String,
    /// Time window in seconds; `None` means the whole horizon.
    pub window: Option<Interval>,
    /// How long to stay once there, in seconds (`F[a,b] G[0,d] reach`).
    pub stay: Option<f64>,
}

impl Goal {
    /// A goal with no timing.
    pub fn new(id: impl Into<String>) -> Self {
        Goal {
            id: id.into(),
            window: None,
            stay: None,
        }
    }
}

/// How the goals of a sketch combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Combine {
    /// Every goal, in any order.
    All,
    /// Any one of the goals.
    Any,
    /// Every goal, in the listed order (nested eventualities).
    Sequence,
}

/// A task sketch.
#[derive(Debug, Clone, PartialEq)]
pub struct Sketch {
    /// Goals, in the order they were mentioned (or must be visited, for [`Combine::Sequence`]).
    pub goals: Vec<Goal>,
    /// How the goals combine.
    pub combine: Combine,
    /// Precedences `(earlier, later)`: do not reach `later` before `earlier` (`¬later U earlier`).
    pub precedences: Vec<(String, String)>,
    /// Referents to keep clear of for the whole horizon.
    pub avoid: Vec<String>,
    /// Visit the goals again and again (LTL `G F`); ignored in STL.
    pub repeat: bool,
}

impl Sketch {
    /// A sketch with these goals combined in this way and nothing else.
    pub fn new(goals: Vec<Goal>, combine: Combine) -> Self {
        Sketch {
            goals,
            combine,
            precedences: Vec::new(),
            avoid: Vec::new(),
            repeat: false,
        }
    }

    /// Compiles the sketch to a specification in the scene's logic.
    pub fn compile(&self, vocab: &Vocabulary) -> Spec {
        match vocab.logic {
            Logic::Ltl => Spec::Ltl(self.compile_ltl()),
            Logic::StlReach | Logic::StlAt => Spec::Stl(self.compile_stl(vocab)),
        }
    }

    fn compile_stl(&self, vocab: &Vocabulary) -> Formula {
        let whole = Interval::new(0.0, vocab.horizon);
        let leaf = |g: &Goal| -> Formula {
            let reach = vocab.goal_prop(&g.id);
            let body = match g.stay {
                Some(d) if d > 0.0 => Formula::always(0.0, d, reach),
                _ => reach,
            };
            let w = g.window.unwrap_or(whole);
            Formula::eventually(w.lo, w.hi, body)
        };
        let mut parts: Vec<Formula> = self
            .precedences
            .iter()
            .map(|(earlier, later)| {
                Formula::until(
                    whole.lo,
                    whole.hi,
                    Formula::not(vocab.goal_prop(later)),
                    vocab.goal_prop(earlier),
                )
            })
            .collect();
        // a goal that is the earlier side of a precedence is already required by its until
        let earlier: Vec<&str> = self.precedences.iter().map(|(e, _)| e.as_str()).collect();
        let core = match self.combine {
            Combine::Sequence => {
                let mut inner: Option<Formula> = None;
                for g in self.goals.iter().rev() {
                    let here = match g.stay {
                        Some(d) if d > 0.0 => Formula::always(0.0, d, vocab.goal_prop(&g.id)),
                        _ => vocab.goal_prop(&g.id),
                    };
                    let body = match inner.take() {
                        None => here,
                        Some(i) => Formula::And(vec![here, i]),
                    };
                    let w = g.window.unwrap_or(whole);
                    inner = Some(Formula::eventually(w.lo, w.hi, body));
                }
                inner.into_iter().collect()
            }
            Combine::All => self
                .goals
                .iter()
                .filter(|g| !earlier.contains(&g.id.as_str()))
                .map(leaf)
                .collect(),
            Combine::Any => vec![Formula::or(self.goals.iter().map(leaf).collect())],
        };
        parts.extend(core);
        parts.extend(
            self.avoid
                .iter()
                .map(|z| Formula::always(whole.lo, whole.hi, vocab.avoid_prop(z))),
        );
        Formula::and(parts)
    }

    fn compile_ltl(&self) -> Ltl {
        let mut parts: Vec<Ltl> = self
            .precedences
            .iter()
            .map(|(earlier, later)| {
                Ltl::until(
                    Ltl::not(Ltl::prop(later.clone())),
                    Ltl::prop(earlier.clone()),
                )
            })
            .collect();
        let earlier: Vec<&str> = self.precedences.iter().map(|(e, _)| e.as_str()).collect();
        let visit = |g: &Goal| -> Ltl {
            let f = Ltl::finally(Ltl::prop(g.id.clone()));
            if self.repeat { Ltl::globally(f) } else { f }
        };
        match self.combine {
            Combine::Sequence if self.repeat => {
                parts.push(Ltl::globally(sequenced(&self.goals)));
            }
            Combine::Sequence => parts.push(sequenced(&self.goals)),
            Combine::All => parts.extend(
                self.goals
                    .iter()
                    .filter(|g| self.repeat || !earlier.contains(&g.id.as_str()))
                    .map(visit),
            ),
            Combine::Any => parts.push(Ltl::any(self.goals.iter().map(visit))),
        }
        parts.extend(
            self.avoid
                .iter()
                .map(|z| Ltl::globally(Ltl::not(Ltl::prop(z.clone())))),
        );
        Ltl::all(parts)
    }
}

/// `F(g0 ∧ F(g1 ∧ … F gn))`, the sequenced visit.
fn sequenced(goals: &[Goal]) -> Ltl {
    let mut inner: Option<Ltl> = None;
    for g in goals.iter().rev() {
        let here = Ltl::prop(g.id.clone());
        inner = Some(Ltl::finally(match inner.take() {
            None => here,
            Some(i) => Ltl::and(here, i),
        }));
    }
    inner.unwrap_or(Ltl::True)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vocab::fixtures;

    #[test]
    fn a_sequence_nests_eventualities_with_the_first_goal_outermost() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        let s = Sketch::new(
            vec![Goal::new("blue_cube"), Goal::new("green_cylinder")],
            Combine::Sequence,
        );
        let Spec::Stl(f) = s.compile(&v) else {
            panic!("panda compiles to STL");
        };
        let expected = Formula::eventually(
            0.0,
            3.15,
            Formula::And(vec![
                Formula::prop("reach", "blue_cube"),
                Formula::eventually(0.0, 3.15, Formula::prop("reach", "green_cylinder")),
            ]),
        );
        assert_eq!(f, expected);
    }

    #[test]
    fn avoidances_join_the_root_conjunction() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        let mut s = Sketch::new(
            vec![Goal::new("blue_cube"), Goal::new("green_cylinder")],
            Combine::All,
        );
        s.avoid.push("red_ball_1".into());
        let Spec::Stl(Formula::And(parts)) = s.compile(&v) else {
            panic!("a conjunction");
        };
        assert_eq!(parts.len(), 3);
    }

    #[test]
    fn ltl_precedence_becomes_an_until_and_the_later_goal_a_visit() {
        let v = Vocabulary::from_scene(&fixtures::city());
        let mut s = Sketch::new(
            vec![Goal::new("cvs"), Goal::new("post_office")],
            Combine::All,
        );
        s.precedences.push(("post_office".into(), "cvs".into()));
        let expected = Ltl::and(
            Ltl::until(Ltl::not(Ltl::prop("cvs")), Ltl::prop("post_office")),
            Ltl::finally(Ltl::prop("cvs")),
        );
        assert_eq!(s.compile(&v), Spec::Ltl(expected));
    }
}
