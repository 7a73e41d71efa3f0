//! The STL abstract syntax tree.
//!
//! `And`/`Or` are n-ary (at least two children) because planners and the grammar VAE work on
//! flat conjunctions; the parser flattens an unparenthesised chain `a & b & c` into one node and
//! keeps an explicitly parenthesised `(a & b) & c` nested, so printing round-trips exactly.

use serde::{Deserialize, Serialize};

/// A time interval `[lo, hi]` in time units; `hi` may be `f64::INFINITY` (unbounded).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// Lower bound, ≥ 0.
    pub lo: f64,
    /// Upper bound, ≥ `lo`; `f64::INFINITY` for an unbounded operator.
    pub hi: f64,
}

impl Interval {
    /// The unbounded interval `[0, ∞)` that a bare `F`, `G` or `U` means.
    pub const UNBOUNDED: Interval = Interval {
        lo: 0.0,
        hi: f64::INFINITY,
    };

    /// Builds `[lo, hi]`; callers validate `0 ≤ lo ≤ hi` (the parser does).
    pub fn new(lo: f64, hi: f64) -> Self {
        Interval { lo, hi }
    }

    /// Whether this is `[0, ∞)`.
    pub fn is_unbounded(&self) -> bool {
        self.lo == 0.0 && self.hi == f64::INFINITY
    }
}

/// A comparison operator in a linear predicate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum CmpOp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
    /// `==`
    Eq,
    /// `!=`
    Ne,
}

/// Linear arithmetic over signal names and numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Expr {
    /// A numeric literal.
    Num(f64),
    /// A signal, read from the trace column of this name.
    Var(String),
    /// Unary minus.
    Neg(Box<Expr>),
    /// `a + b`
    Add(Box<Expr>, Box<Expr>),
    /// `a - b`
    Sub(Box<Expr>, Box<Expr>),
    /// `a * b`
    Mul(Box<Expr>, Box<Expr>),
    /// `a / b`
    Div(Box<Expr>, Box<Expr>),
}

/// An atomic comparison `lhs op rhs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Predicate {
    /// Left-hand side.
    pub lhs: Expr,
    /// Comparison.
    pub op: CmpOp,
    /// Right-hand side.
    pub rhs: Expr,
}

/// A grounded proposition such as `reach(orange_cube)`; its robustness comes from the scene.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Prop {
    /// The predicate name, e.g. `reach`, `avoid`, `at`, `in`.
    pub name: String,
    /// Its arguments (object, region or landmark ids), at least one.
    pub args: Vec<String>,
}

impl Prop {
    /// Builds `name(arg)` with a single argument, the common case.
    pub fn unary(name: impl Into<String>, arg: impl Into<String>) -> Self {
        Prop {
            name: name.into(),
            args: vec![arg.into()],
        }
    }

    /// The signal/column name this proposition is read from in a CSV trace: `name(a,b)`.
    pub fn key(&self) -> String {
        format!("{}({})", self.name, self.args.join(","))
    }
}

/// An STL formula.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Formula {
    /// Always satisfied (robustness +∞).
    True,
    /// Never satisfied (robustness −∞).
    False,
    /// A linear predicate over signals.
    Pred(Predicate),
    /// A grounded scene proposition.
    Prop(Prop),
    /// Negation.
    Not(Box<Formula>),
    /// Conjunction of two or more formulas.
    And(Vec<Formula>),
    /// Disjunction of two or more formulas.
    Or(Vec<Formula>),
    /// Implication.
    Implies(Box<Formula>, Box<Formula>),
    /// Equivalence.
    Iff(Box<Formula>, Box<Formula>),
    /// Next sample.
    Next(Box<Formula>),
    /// `F[a,b] φ`: at some time in the window.
    Eventually(Interval, Box<Formula>),
    /// `G[a,b] φ`: at every time in the window.
    Always(Interval, Box<Formula>),
    /// `φ U[a,b] ψ`: ψ at some time in the window, φ until then.
    Until(Interval, Box<Formula>, Box<Formula>),
}

impl Formula {
    /// `F[lo,hi] φ`.
    pub fn eventually(lo: f64, hi: f64, arg: Formula) -> Self {
        Formula::Eventually(Interval::new(lo, hi), Box::new(arg))
    }

    /// `G[lo,hi] φ`.
    pub fn always(lo: f64, hi: f64, arg: Formula) -> Self {
        Formula::Always(Interval::new(lo, hi), Box::new(arg))
    }

    /// `φ U[lo,hi] ψ`.
    pub fn until(lo: f64, hi: f64, lhs: Formula, rhs: Formula) -> Self {
        Formula::Until(Interval::new(lo, hi), Box::new(lhs), Box::new(rhs))
    }

    /// `¬φ`.
    // A constructor beside `always`/`until`, not an operator overload: `!` on a formula would
    // hide an allocation.
    #[allow(clippy::should_implement_trait)]
    pub fn not(arg: Formula) -> Self {
        Formula::Not(Box::new(arg))
    }

    /// A grounded unary proposition `name(arg)`.
    pub fn prop(name: &str, arg: &str) -> Self {
        Formula::Prop(Prop::unary(name, arg))
    }

    /// Conjunction that collapses to its only child, or `true` when empty.
    pub fn and(mut parts: Vec<Formula>) -> Self {
        match parts.len() {
            0 => Formula::True,
            1 => parts.remove(0),
            _ => Formula::And(parts),
        }
    }

    /// Disjunction that collapses to its only child, or `false` when empty.
    pub fn or(mut parts: Vec<Formula>) -> Self {
        match parts.len() {
            0 => Formula::False,
            1 => parts.remove(0),
            _ => Formula::Or(parts),
        }
    }

    /// Direct subformulas, left to right.
    pub fn children(&self) -> Vec<&Formula> {
        match self {
            Formula::True | Formula::False | Formula::Pred(_) | Formula::Prop(_) => vec![],
            Formula::Not(a)
            | Formula::Next(a)
            | Formula::Eventually(_, a)
            | Formula::Always(_, a) => {
                vec![a]
            }
            Formula::And(v) | Formula::Or(v) => v.iter().collect(),
            Formula::Implies(a, b) | Formula::Iff(a, b) | Formula::Until(_, a, b) => vec![a, b],
        }
    }

    /// Every grounded proposition in the formula, in first-occurrence order, without repeats.
    pub fn props(&self) -> Vec<Prop> {
        let mut out: Vec<Prop> = Vec::new();
        self.visit(&mut |f| {
            if let Formula::Prop(p) = f
                && !out.contains(p)
            {
                out.push(p.clone());
            }
        });
        out
    }

    /// Pre-order traversal.
    pub fn visit(&self, f: &mut impl FnMut(&Formula)) {
        f(self);
        for c in self.children() {
            c.visit(f);
        }
    }

    /// Number of nodes in the formula tree.
    pub fn size(&self) -> usize {
        1 + self.children().iter().map(|c| c.size()).sum::<usize>()
    }

    /// Time horizon: how far past the evaluation time the formula looks (DESIGN §3).
    pub fn horizon(&self) -> f64 {
        match self {
            Formula::True | Formula::False | Formula::Pred(_) | Formula::Prop(_) => 0.0,
            Formula::Not(a) => a.horizon(),
            Formula::Next(a) => a.horizon(),
            Formula::And(v) | Formula::Or(v) => v.iter().map(|c| c.horizon()).fold(0.0, f64::max),
            Formula::Implies(a, b) | Formula::Iff(a, b) => a.horizon().max(b.horizon()),
            Formula::Eventually(i, a) | Formula::Always(i, a) => i.hi + a.horizon(),
            Formula::Until(i, a, b) => i.hi + a.horizon().max(b.horizon()),
        }
    }
}
