//! The direct, by-definition semantics: the oracle the automata are tested against.
//!
//! A word is a finite set of positions with a successor function: on a lasso every position
//! has one (the last wraps to the cycle start), on a finite word the last has none. Each
//! subformula gets one truth value per position; `U`/`F` are least and `R`/`G`/`W` greatest
//! fixpoints of their one-step unfoldings, reached by repeated backward sweeps (at most three
//! on a lasso, one on a finite word), so the result is exact.

use super::ast::Ltl;
use super::word::{FiniteWord, Lasso, Letter};

/// True when the lasso word prefix·cycle^ω satisfies `f` at position 0 (LTL semantics).
pub fn holds_on_lasso(f: &Ltl, word: &Lasso) -> bool {
    let positions = Positions {
        letters: (0..word.len()).map(|i| word.letter(i)).collect(),
        successor: (0..word.len()).map(|i| Some(word.successor(i))).collect(),
    };
    positions.eval(f)[0]
}

/// True when the finite word satisfies `f` under LTLf semantics: `X` is strong next (false at
/// the last position), `F`/`U` must be fulfilled within the word, `G`/`R`/`W` only constrain it.
pub fn holds_on_finite(f: &Ltl, word: &FiniteWord) -> bool {
    let n = word.len();
    let positions = Positions {
        letters: word.letters().iter().collect(),
        successor: (0..n).map(|i| (i + 1 < n).then_some(i + 1)).collect(),
    };
    positions.eval(f)[0]
}

struct Positions<'w> {
    letters: Vec<&'w Letter>,
    successor: Vec<Option<usize>>,
}

impl Positions<'_> {
    fn eval(&self, f: &Ltl) -> Vec<bool> {
        let n = self.letters.len();
        match f {
            Ltl::True => vec![true; n],
            Ltl::False => vec![false; n],
            Ltl::Prop(p) => self.letters.iter().map(|l| l.contains(p)).collect(),
            Ltl::Not(a) => negate(self.eval(a)),
            Ltl::And(a, b) => zip(self.eval(a), self.eval(b), |x, y| x && y),
            Ltl::Or(a, b) => zip(self.eval(a), self.eval(b), |x, y| x || y),
            Ltl::Implies(a, b) => zip(self.eval(a), self.eval(b), |x, y| !x || y),
            Ltl::Iff(a, b) => zip(self.eval(a), self.eval(b), |x, y| x == y),
            Ltl::Next(a) => {
                let va = self.eval(a);
                (0..n)
                    .map(|i| self.successor[i].is_some_and(|j| va[j]))
                    .collect()
            }
            // φ U ψ = μZ. ψ ∨ (φ ∧ X Z)
            Ltl::Until(a, b) => self.fixpoint(&self.eval(a), &self.eval(b), false, false),
            Ltl::Finally(a) => self.fixpoint(&vec![true; n], &self.eval(a), false, false),
            // φ R ψ = ¬(¬φ U ¬ψ) and G φ = ¬F ¬φ; the duality also holds on finite words,
            // where R and G read a weak next at the end.
            Ltl::Release(a, b) => {
                let (na, nb) = (negate(self.eval(a)), negate(self.eval(b)));
                negate(self.fixpoint(&na, &nb, false, false))
            }
            Ltl::Globally(a) => {
                let na = negate(self.eval(a));
                negate(self.fixpoint(&vec![true; n], &na, false, false))
            }
            // φ W ψ = νZ. ψ ∨ (φ ∧ X Z)
            Ltl::WeakUntil(a, b) => self.fixpoint(&self.eval(a), &self.eval(b), true, true),
        }
    }

    /// Solves Z = done ∨ (go ∧ X Z) from below (`greatest = false`) or above (`true`);
    /// `weak_end` is the value of `X Z` at the last position of a finite word.
    fn fixpoint(&self, go: &[bool], done: &[bool], greatest: bool, weak_end: bool) -> Vec<bool> {
        let n = go.len();
        let mut z = vec![greatest; n];
        loop {
            let mut changed = false;
            for i in (0..n).rev() {
                let next = self.successor[i].map_or(weak_end, |j| z[j]);
                let v = done[i] || (go[i] && next);
                if v != z[i] {
                    z[i] = v;
                    changed = true;
                }
            }
            if !changed {
                return z;
            }
        }
    }
}

fn negate(a: Vec<bool>) -> Vec<bool> {
    a.into_iter().map(|v| !v).collect()
}

fn zip(a: Vec<bool>, b: Vec<bool>, op: impl Fn(bool, bool) -> bool) -> Vec<bool> {
    a.into_iter().zip(b).map(|(x, y)| op(x, y)).collect()
}

#[cfg(test)]
mod tests {
    use super::super::parser::parse;
    use super::super::word::parse_letters;
    use super::*;

    fn lasso(prefix: &str, cycle: &str) -> Lasso {
        Lasso::new(
            parse_letters(prefix).expect("prefix"),
            parse_letters(cycle).expect("cycle"),
        )
        .expect("lasso")
    }

    fn finite(w: &str) -> FiniteWord {
        FiniteWord::new(parse_letters(w).expect("word")).expect("non-empty")
    }

    fn on_lasso(f: &str, prefix: &str, cycle: &str) -> bool {
        holds_on_lasso(&parse(f).expect("formula"), &lasso(prefix, cycle))
    }

    fn on_finite(f: &str, w: &str) -> bool {
        holds_on_finite(&parse(f).expect("formula"), &finite(w))
    }

    #[test]
    fn eventually_sees_letters_inside_the_cycle() {
        assert!(on_lasso("F b", "{a}{a}", "{}{b}"));
        assert!(!on_lasso("F b", "{a}", "{}"));
        assert!(on_lasso("F a", "{b}{a}", "{}"));
    }

    #[test]
    fn infinitely_often_depends_only_on_the_cycle() {
        assert!(!on_lasso("G F a", "{a}{a}", "{}"));
        assert!(on_lasso("G F a & G F b", "", "{a}{}{b}"));
        assert!(on_lasso("F G !a", "{a}", "{}"));
    }

    #[test]
    fn until_requires_its_goal_and_release_does_not() {
        assert!(!on_lasso("a U b", "", "{a}"));
        assert!(on_lasso("b R a", "", "{a}"));
        assert!(on_lasso("a W b", "", "{a}"));
        assert!(on_lasso("a U b", "{a}{a}", "{b}"));
        assert!(!on_lasso("a U b", "{a}{}", "{b}"));
        assert!(on_lasso("a R b", "{b}{a,b}", "{}"));
        assert!(!on_lasso("a R b", "{b}{a}", "{b}"));
    }

    #[test]
    fn next_wraps_around_the_cycle() {
        assert!(on_lasso("X X a", "{}", "{}{a}"));
        assert!(!on_lasso("X X a", "{}", "{a}{}"));
        assert!(on_lasso("G (a -> X !a)", "", "{a}{}"));
        assert!(!on_lasso("G (a -> X !a)", "", "{a}"));
    }

    #[test]
    fn finite_next_is_strong_at_the_last_position() {
        assert!(!on_finite("X true", "{a}"));
        assert!(on_finite("X true", "{a}{}"));
        assert!(on_finite("!X !a", "{}"));
    }

    #[test]
    fn finite_always_and_eventually_stop_at_the_end() {
        assert!(on_finite("G a", "{a}{a}"));
        assert!(!on_finite("F b", "{a}{a}"));
        assert!(on_finite("F b & G !c", "{a}{b}"));
        assert!(on_finite("a W b", "{a}{a}"));
        assert!(!on_finite("a U b", "{a}{a}"));
        assert!(on_finite("b R a", "{a}{a}"));
    }

    #[test]
    fn ordered_visit_rejects_the_wrong_order() {
        let ordered = "(!b U a) & F b";
        assert!(on_finite(ordered, "{}{a}{}{b}"));
        assert!(!on_finite(ordered, "{}{b}{a}"));
        assert!(on_lasso(ordered, "{a}{b}", "{}"));
    }
}
