//! Negation normal form with n-ary `∧`/`∨`, and the cheap rewrites that keep automata small.
//!
//! Negation only sits on propositions (indexed by an [`Alphabet`]); `→`, `↔` and `W` are
//! expanded (`φ W ψ ≡ ψ R (φ ∨ ψ)`). Finite-word (LTLf) formulas keep a weak next, the dual of
//! the strong `X`; on infinite words the two coincide.

use super::ast::Ltl;
use super::guard::Alphabet;

/// A formula in negation normal form.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Nnf {
    /// Always true.
    True,
    /// Always false.
    False,
    /// Proposition `i` of the alphabet (`true`) or its negation (`false`).
    Lit(usize, bool),
    /// Conjunction of at least two operands, sorted and without repeats.
    And(Vec<Nnf>),
    /// Disjunction of at least two operands, sorted and without repeats.
    Or(Vec<Nnf>),
    /// Strong next.
    Next(Box<Nnf>),
    /// Weak next (true at the last position of a finite word).
    WeakNext(Box<Nnf>),
    /// Eventually.
    Finally(Box<Nnf>),
    /// Always.
    Globally(Box<Nnf>),
    /// Strong until.
    Until(Box<Nnf>, Box<Nnf>),
    /// Release.
    Release(Box<Nnf>, Box<Nnf>),
}

/// Which semantics the rewrites must preserve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Semantics {
    /// Infinite words: `X true ≡ true`, weak and strong next coincide.
    Infinite,
    /// Non-empty finite words (LTLf): `X true` means "not the last position".
    Finite,
}

/// The negation normal form of `f` over `alphabet`, simplified for `semantics`.
/// Propositions missing from the alphabet are read as always false.
pub fn to_nnf(f: &Ltl, alphabet: &Alphabet, semantics: Semantics) -> Nnf {
    Converter {
        alphabet,
        semantics,
    }
    .convert(f, true)
}

struct Converter<'a> {
    alphabet: &'a Alphabet,
    semantics: Semantics,
}

impl Converter<'_> {
    fn convert(&self, f: &Ltl, positive: bool) -> Nnf {
        let s = self.semantics;
        let c = |g: &Ltl, p: bool| Box::new(self.convert(g, p));
        match (f, positive) {
            (Ltl::True, true) | (Ltl::False, false) => Nnf::True,
            (Ltl::True, false) | (Ltl::False, true) => Nnf::False,
            (Ltl::Prop(p), pol) => match self.alphabet.index(p) {
                Some(i) => Nnf::Lit(i, pol),
                None if pol => Nnf::False,
                None => Nnf::True,
            },
            (Ltl::Not(a), pol) => self.convert(a, !pol),
            (Ltl::And(a, b), true) | (Ltl::Or(a, b), false) => {
                and(vec![self.convert(a, positive), self.convert(b, positive)])
            }
            (Ltl::Or(a, b), true) | (Ltl::And(a, b), false) => {
                or(vec![self.convert(a, positive), self.convert(b, positive)])
            }
            (Ltl::Implies(a, b), true) => or(vec![self.convert(a, false), self.convert(b, true)]),
            (Ltl::Implies(a, b), false) => and(vec![self.convert(a, true), self.convert(b, false)]),
            (Ltl::Iff(a, b), pol) => or(vec![
                and(vec![self.convert(a, true), self.convert(b, pol)]),
                and(vec![self.convert(a, false), self.convert(b, !pol)]),
            ]),
            (Ltl::Next(a), true) => next(self.convert(a, true), s),
            (Ltl::Next(a), false) => weak_next(self.convert(a, false), s),
            (Ltl::Finally(a), true) | (Ltl::Globally(a), false) => finally(*c(a, positive)),
            (Ltl::Globally(a), true) | (Ltl::Finally(a), false) => globally(*c(a, positive)),
            (Ltl::Until(a, b), true) => until(*c(a, true), *c(b, true)),
            (Ltl::Until(a, b), false) => release(*c(a, false), *c(b, false)),
            (Ltl::Release(a, b), true) => release(*c(a, true), *c(b, true)),
            (Ltl::Release(a, b), false) => until(*c(a, false), *c(b, false)),
            // φ W ψ ≡ ψ R (φ ∨ ψ);  ¬(φ W ψ) ≡ ¬ψ U (¬φ ∧ ¬ψ)
            (Ltl::WeakUntil(a, b), true) => {
                let (a, b) = (self.convert(a, true), self.convert(b, true));
                release(b.clone(), or(vec![a, b]))
            }
            (Ltl::WeakUntil(a, b), false) => {
                let (a, b) = (self.convert(a, false), self.convert(b, false));
                until(b.clone(), and(vec![a, b]))
            }
        }
    }
}

/// Conjunction with flattening, constants, repeats and complementary literals removed, and
/// `G a ∧ G b ≡ G (a ∧ b)`, `X a ∧ X b ≡ X (a ∧ b)` merged.
pub fn and(parts: Vec<Nnf>) -> Nnf {
    let mut flat = Vec::new();
    for p in parts {
        match p {
            Nnf::True => {}
            Nnf::False => return Nnf::False,
            Nnf::And(xs) => flat.extend(xs),
            other => flat.push(other),
        }
    }
    let (globals, mut rest) = split(flat, |p| matches!(p, Nnf::Globally(_)));
    if globals.len() > 1 {
        rest.push(globally(and(globals
            .into_iter()
            .map(unwrap_unary)
            .collect())));
    } else {
        rest.extend(globals);
    }
    let (nexts, mut rest) = split(rest, |p| matches!(p, Nnf::Next(_)));
    if nexts.len() > 1 {
        rest.push(Nnf::Next(Box::new(and(nexts
            .into_iter()
            .map(unwrap_unary)
            .collect()))));
    } else {
        rest.extend(nexts);
    }
    rest.sort();
    rest.dedup();
    if rest
        .iter()
        .any(|p| matches!(p, Nnf::Lit(i, true) if rest.contains(&Nnf::Lit(*i, false))))
    {
        return Nnf::False;
    }
    match rest.len() {
        0 => Nnf::True,
        1 => rest.pop().unwrap_or(Nnf::True),
        _ => Nnf::And(rest),
    }
}

/// Disjunction, dual of [`and`], merging `F a ∨ F b ≡ F (a ∨ b)` and `X a ∨ X b ≡ X (a ∨ b)`.
pub fn or(parts: Vec<Nnf>) -> Nnf {
    let mut flat = Vec::new();
    for p in parts {
        match p {
            Nnf::False => {}
            Nnf::True => return Nnf::True,
            Nnf::Or(xs) => flat.extend(xs),
            other => flat.push(other),
        }
    }
    let (eventuals, mut rest) = split(flat, |p| matches!(p, Nnf::Finally(_)));
    if eventuals.len() > 1 {
        rest.push(finally(or(eventuals
            .into_iter()
            .map(unwrap_unary)
            .collect())));
    } else {
        rest.extend(eventuals);
    }
    let (nexts, mut rest) = split(rest, |p| matches!(p, Nnf::Next(_)));
    if nexts.len() > 1 {
        rest.push(Nnf::Next(Box::new(or(nexts
            .into_iter()
            .map(unwrap_unary)
            .collect()))));
    } else {
        rest.extend(nexts);
    }
    rest.sort();
    rest.dedup();
    if rest
        .iter()
        .any(|p| matches!(p, Nnf::Lit(i, true) if rest.contains(&Nnf::Lit(*i, false))))
    {
        return Nnf::True;
    }
    match rest.len() {
        0 => Nnf::False,
        1 => rest.pop().unwrap_or(Nnf::False),
        _ => Nnf::Or(rest),
    }
}

fn split(parts: Vec<Nnf>, pred: impl Fn(&Nnf) -> bool) -> (Vec<Nnf>, Vec<Nnf>) {
    parts.into_iter().partition(|p| pred(p))
}

fn unwrap_unary(p: Nnf) -> Nnf {
    match p {
        Nnf::Next(a) | Nnf::WeakNext(a) | Nnf::Finally(a) | Nnf::Globally(a) => *a,
        other => other,
    }
}

/// Strong next; `X true ≡ true` and `X false ≡ false` on infinite words only.
pub fn next(a: Nnf, s: Semantics) -> Nnf {
    match (a, s) {
        (Nnf::True, Semantics::Infinite) => Nnf::True,
        (Nnf::False, _) => Nnf::False,
        (a, _) => Nnf::Next(Box::new(a)),
    }
}

/// Weak next: the strong one on infinite words.
pub fn weak_next(a: Nnf, s: Semantics) -> Nnf {
    match (a, s) {
        (a, Semantics::Infinite) => next(a, s),
        (Nnf::True, Semantics::Finite) => Nnf::True,
        (a, Semantics::Finite) => Nnf::WeakNext(Box::new(a)),
    }
}

/// `F a`, with `F F a ≡ F a`, `F (b U a) ≡ F a`, `F G F a ≡ G F a`.
pub fn finally(a: Nnf) -> Nnf {
    match a {
        Nnf::True | Nnf::False => a,
        Nnf::Finally(_) => a,
        Nnf::Until(_, b) => finally(*b),
        Nnf::Globally(inner) if matches!(*inner, Nnf::Finally(_)) => Nnf::Globally(inner),
        a => Nnf::Finally(Box::new(a)),
    }
}

/// `G a`, with `G G a ≡ G a`, `G (b R a) ≡ G a`, `G F G a ≡ F G a`.
pub fn globally(a: Nnf) -> Nnf {
    match a {
        Nnf::True | Nnf::False => a,
        Nnf::Globally(_) => a,
        Nnf::Release(_, b) => globally(*b),
        Nnf::Finally(inner) if matches!(*inner, Nnf::Globally(_)) => Nnf::Finally(inner),
        a => Nnf::Globally(Box::new(a)),
    }
}

/// `a U b`, with the constant cases folded.
pub fn until(a: Nnf, b: Nnf) -> Nnf {
    match (a, b) {
        (_, Nnf::True) => Nnf::True,
        (_, Nnf::False) => Nnf::False,
        (Nnf::False, b) => b,
        (Nnf::True, b) => finally(b),
        (a, b) if a == b => a,
        (a, b) => Nnf::Until(Box::new(a), Box::new(b)),
    }
}

/// `a R b`, with the constant cases folded.
pub fn release(a: Nnf, b: Nnf) -> Nnf {
    match (a, b) {
        (_, Nnf::True) => Nnf::True,
        (_, Nnf::False) => Nnf::False,
        (Nnf::True, b) => b,
        (Nnf::False, b) => globally(b),
        (a, b) if a == b => a,
        (a, b) => Nnf::Release(Box::new(a), Box::new(b)),
    }
}

impl Ltl {
    /// True when the formula is syntactically co-safe: its LTLf negation normal form uses
    /// only `F`, `U`, strong `X`, `∧`, `∨` and literals. Then a finite word satisfying it
    /// under LTLf is a good prefix (every infinite continuation satisfies it), so a finite
    /// plan found with the LTLf DFA is also a plan under LTL.
    pub fn is_syntactically_co_safe(&self) -> bool {
        fn walk(f: &Nnf) -> bool {
            match f {
                Nnf::True | Nnf::False | Nnf::Lit(..) => true,
                Nnf::And(xs) | Nnf::Or(xs) => xs.iter().all(walk),
                Nnf::Next(a) | Nnf::Finally(a) => walk(a),
                Nnf::Until(a, b) => walk(a) && walk(b),
                Nnf::WeakNext(_) | Nnf::Globally(_) | Nnf::Release(..) => false,
            }
        }
        match Alphabet::new(self.props()) {
            Ok(alphabet) => walk(&to_nnf(self, &alphabet, Semantics::Finite)),
            Err(_) => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::parser::parse;
    use super::*;

    fn nnf(text: &str, s: Semantics) -> Nnf {
        let f = parse(text).expect("formula");
        let a = Alphabet::new(f.props()).expect("alphabet");
        to_nnf(&f, &a, s)
    }

    #[test]
    fn co_safety_is_read_off_the_negation_normal_form() {
        for yes in ["F a & F b", "(!b U a) & F b", "!G !a", "X a"] {
            assert!(
                parse(yes).expect("formula").is_syntactically_co_safe(),
                "{yes}"
            );
        }
        for no in ["G F a", "F a & G !b", "!X a", "a W b"] {
            assert!(
                !parse(no).expect("formula").is_syntactically_co_safe(),
                "{no}"
            );
        }
    }

    #[test]
    fn negation_is_pushed_to_the_propositions() {
        assert_eq!(
            nnf("!(a U b)", Semantics::Infinite),
            Nnf::Release(Box::new(Nnf::Lit(0, false)), Box::new(Nnf::Lit(1, false)))
        );
        assert_eq!(
            nnf("!G F a", Semantics::Infinite),
            Nnf::Finally(Box::new(Nnf::Globally(Box::new(Nnf::Lit(0, false)))))
        );
    }

    #[test]
    fn negated_next_is_weak_on_finite_words_only() {
        assert_eq!(
            nnf("!X a", Semantics::Finite),
            Nnf::WeakNext(Box::new(Nnf::Lit(0, false)))
        );
        assert_eq!(
            nnf("!X a", Semantics::Infinite),
            Nnf::Next(Box::new(Nnf::Lit(0, false)))
        );
        assert_eq!(nnf("X true", Semantics::Infinite), Nnf::True);
        assert_eq!(
            nnf("X true", Semantics::Finite),
            Nnf::Next(Box::new(Nnf::True))
        );
    }

    #[test]
    fn eventualities_merge_and_contradictions_vanish() {
        assert_eq!(
            nnf("F a | F b", Semantics::Infinite),
            nnf("F (a | b)", Semantics::Infinite)
        );
        assert_eq!(nnf("a & !a & F b", Semantics::Infinite), Nnf::False);
        assert_eq!(
            nnf("F F (c U a)", Semantics::Infinite),
            Nnf::Finally(Box::new(Nnf::Lit(1, true)))
        );
    }
}
