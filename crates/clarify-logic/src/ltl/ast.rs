//! The LTL abstract syntax tree. Propositions are plain identifiers (landmark ids such as
//! `cafe_2`); `And`/`Or` are binary here because the automaton construction is simplest on
//! binary nodes, and the printer parenthesises every binary node so printing round-trips.

use serde::{Deserialize, Serialize};

/// An LTL formula.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Ltl {
    /// Always true.
    True,
    /// Always false.
    False,
    /// An atomic proposition (a landmark id).
    Prop(String),
    /// Negation.
    Not(Box<Ltl>),
    /// Conjunction.
    And(Box<Ltl>, Box<Ltl>),
    /// Disjunction.
    Or(Box<Ltl>, Box<Ltl>),
    /// Implication.
    Implies(Box<Ltl>, Box<Ltl>),
    /// Equivalence.
    Iff(Box<Ltl>, Box<Ltl>),
    /// Next.
    Next(Box<Ltl>),
    /// Eventually.
    Finally(Box<Ltl>),
    /// Always.
    Globally(Box<Ltl>),
    /// Strong until.
    Until(Box<Ltl>, Box<Ltl>),
    /// Release (dual of until).
    Release(Box<Ltl>, Box<Ltl>),
    /// Weak until: `φ W ψ ≡ (φ U ψ) | G φ`.
    WeakUntil(Box<Ltl>, Box<Ltl>),
}

impl Ltl {
    /// An atomic proposition.
    pub fn prop(name: impl Into<String>) -> Self {
        Ltl::Prop(name.into())
    }

    /// `¬φ`.
    #[allow(clippy::should_implement_trait)] // a constructor, like `and`/`or`; not `ops::Not`
    pub fn not(a: Ltl) -> Self {
        Ltl::Not(Box::new(a))
    }

    /// `φ ∧ ψ`.
    pub fn and(a: Ltl, b: Ltl) -> Self {
        Ltl::And(Box::new(a), Box::new(b))
    }

    /// `φ ∨ ψ`.
    pub fn or(a: Ltl, b: Ltl) -> Self {
        Ltl::Or(Box::new(a), Box::new(b))
    }

    /// `F φ`.
    pub fn finally(a: Ltl) -> Self {
        Ltl::Finally(Box::new(a))
    }

    /// `G φ`.
    pub fn globally(a: Ltl) -> Self {
        Ltl::Globally(Box::new(a))
    }

    /// `φ U ψ`.
    pub fn until(a: Ltl, b: Ltl) -> Self {
        Ltl::Until(Box::new(a), Box::new(b))
    }

    /// `X φ`.
    pub fn next(a: Ltl) -> Self {
        Ltl::Next(Box::new(a))
    }

    /// `φ R ψ`.
    pub fn release(a: Ltl, b: Ltl) -> Self {
        Ltl::Release(Box::new(a), Box::new(b))
    }

    /// `φ W ψ`.
    pub fn weak_until(a: Ltl, b: Ltl) -> Self {
        Ltl::WeakUntil(Box::new(a), Box::new(b))
    }

    /// `φ → ψ`.
    pub fn implies(a: Ltl, b: Ltl) -> Self {
        Ltl::Implies(Box::new(a), Box::new(b))
    }

    /// `φ ↔ ψ`.
    pub fn iff(a: Ltl, b: Ltl) -> Self {
        Ltl::Iff(Box::new(a), Box::new(b))
    }

    /// The same operator with every direct subformula replaced by `f(subformula)`.
    pub fn map_children(&self, mut f: impl FnMut(&Ltl) -> Ltl) -> Ltl {
        let b = |x: Ltl| Box::new(x);
        match self {
            Ltl::True | Ltl::False | Ltl::Prop(_) => self.clone(),
            Ltl::Not(a) => Ltl::Not(b(f(a))),
            Ltl::Next(a) => Ltl::Next(b(f(a))),
            Ltl::Finally(a) => Ltl::Finally(b(f(a))),
            Ltl::Globally(a) => Ltl::Globally(b(f(a))),
            Ltl::And(x, y) => Ltl::And(b(f(x)), b(f(y))),
            Ltl::Or(x, y) => Ltl::Or(b(f(x)), b(f(y))),
            Ltl::Implies(x, y) => Ltl::Implies(b(f(x)), b(f(y))),
            Ltl::Iff(x, y) => Ltl::Iff(b(f(x)), b(f(y))),
            Ltl::Until(x, y) => Ltl::Until(b(f(x)), b(f(y))),
            Ltl::Release(x, y) => Ltl::Release(b(f(x)), b(f(y))),
            Ltl::WeakUntil(x, y) => Ltl::WeakUntil(b(f(x)), b(f(y))),
        }
    }

    /// Left-folded conjunction; `true` when empty.
    pub fn all(parts: impl IntoIterator<Item = Ltl>) -> Self {
        parts.into_iter().reduce(Ltl::and).unwrap_or(Ltl::True)
    }

    /// Left-folded disjunction; `false` when empty.
    pub fn any(parts: impl IntoIterator<Item = Ltl>) -> Self {
        parts.into_iter().reduce(Ltl::or).unwrap_or(Ltl::False)
    }

    /// Direct subformulas, left to right.
    pub fn children(&self) -> Vec<&Ltl> {
        match self {
            Ltl::True | Ltl::False | Ltl::Prop(_) => vec![],
            Ltl::Not(a) | Ltl::Next(a) | Ltl::Finally(a) | Ltl::Globally(a) => vec![a],
            Ltl::And(a, b)
            | Ltl::Or(a, b)
            | Ltl::Implies(a, b)
            | Ltl::Iff(a, b)
            | Ltl::Until(a, b)
            | Ltl::Release(a, b)
            | Ltl::WeakUntil(a, b) => vec![a, b],
        }
    }

    /// Every proposition, in first-occurrence order, without repeats.
    pub fn props(&self) -> Vec<String> {
        fn walk(f: &Ltl, out: &mut Vec<String>) {
            if let Ltl::Prop(p) = f
                && !out.contains(p)
            {
                out.push(p.clone());
            }
            for c in f.children() {
                walk(c, out);
            }
        }
        let mut out = Vec::new();
        walk(self, &mut out);
        out
    }

    /// Number of nodes in the formula tree.
    pub fn size(&self) -> usize {
        1 + self.children().iter().map(|c| c.size()).sum::<usize>()
    }
}
