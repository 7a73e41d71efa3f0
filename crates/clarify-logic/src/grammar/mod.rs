//! Context-free grammars over formulas (leftmost derivations), the alphabet of the grammar VAE.
//!
//! A formula is written as the sequence of productions of its leftmost derivation (pre-order
//! walk of its syntax tree), as in Kusner et al. 2017. One grammar per domain fragment:
//!
//! ```text
//!   STL (panda, school, factory)        LTL (city)
//!   Phi  -> ( Phi & More )              Phi -> ( Phi & Phi ) | ( Phi | Phi )
//!         | ( Phi | More )                   | ! Phi | ( Phi -> Phi ) | X Phi
//!         | ! Phi | ( Phi -> Phi )           | F Phi | G Phi | ( Phi U Phi )
//!         | F Iv Phi | G Iv Phi              | ( Phi R Phi ) | ( Phi W Phi )
//!         | ( Phi U Iv Phi ) | p_k           | p_k
//!   More -> Phi | Phi More              (n-ary conjunctions and disjunctions)
//!   Iv   -> [ Lo , Lo + Len ] | [ Lo , inf )
//!   Lo   -> 0 | 1 | ... | N             (steps of dt)
//!   Len  -> 0 | 1 | ... | N
//!   Nothing -> (padding)
//! ```
//!
//! `p_k` is a proposition *slot*: index k into a scene's ordered proposition list
//! ([`Vocabulary`]), so one grammar serves every scene of a domain. Interval bounds are
//! discretised on the domain's time grid; an interval is a start and a length so every decoded
//! interval satisfies lo ≤ hi by construction.

mod convert;
mod vocab;

use std::collections::HashMap;
use std::ops::Range;

use serde::{Deserialize, Serialize};

pub use vocab::Vocabulary;

/// Which logic a grammar writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Logic {
    /// Signal Temporal Logic with discretised interval bounds.
    Stl,
    /// Linear Temporal Logic over landmark propositions.
    Ltl,
}

/// A non-terminal of the formula grammars.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum NonTerminal {
    /// A formula.
    Phi,
    /// The remaining operands of an n-ary STL conjunction or disjunction (at least one).
    More,
    /// An STL time interval.
    Interval,
    /// An interval's lower bound, in steps of dt.
    Lo,
    /// An interval's length (hi − lo), in steps of dt.
    Len,
    /// Padding after the derivation has ended.
    Nothing,
}

impl NonTerminal {
    /// Every non-terminal, in production-table order.
    pub const ALL: [NonTerminal; 6] = [
        NonTerminal::Phi,
        NonTerminal::More,
        NonTerminal::Interval,
        NonTerminal::Lo,
        NonTerminal::Len,
        NonTerminal::Nothing,
    ];

    /// The non-terminal's position in [`NonTerminal::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Its name as printed in productions.
    pub fn name(self) -> &'static str {
        match self {
            NonTerminal::Phi => "Phi",
            NonTerminal::More => "More",
            NonTerminal::Interval => "Iv",
            NonTerminal::Lo => "Lo",
            NonTerminal::Len => "Len",
            NonTerminal::Nothing => "Nothing",
        }
    }
}

/// What a production builds; the formula converters dispatch on this.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Rule {
    /// Conjunction (STL: n-ary via `More`; LTL: binary).
    And,
    /// Disjunction (STL: n-ary via `More`; LTL: binary).
    Or,
    /// Negation.
    Not,
    /// Implication.
    Implies,
    /// LTL next.
    Next,
    /// Eventually (STL with an interval).
    Eventually,
    /// Always (STL with an interval).
    Always,
    /// Until (STL with an interval).
    Until,
    /// LTL release.
    Release,
    /// LTL weak until.
    WeakUntil,
    /// Proposition slot k.
    Slot(usize),
    /// `More -> Phi`: the last operand.
    MoreEnd,
    /// `More -> Phi More`: another operand follows.
    MoreCont,
    /// `Iv -> [Lo, Lo + Len]`.
    Bounded,
    /// `Iv -> [Lo, inf)`.
    From,
    /// A lower bound of k steps.
    Lo(usize),
    /// An interval length of k steps.
    Len(usize),
    /// `Nothing ->`: padding.
    Pad,
}

/// One production `lhs -> rhs`.
#[derive(Debug, Clone, PartialEq)]
pub struct Production {
    /// The non-terminal it rewrites.
    pub lhs: NonTerminal,
    /// The non-terminals of its right-hand side, left to right (terminals are implied by `rule`).
    pub rhs: Vec<NonTerminal>,
    /// What it builds.
    pub rule: Rule,
    /// Its printed form, e.g. `Phi -> F Iv Phi`; the grammar hash is computed from these.
    pub text: String,
}

/// The shape of one domain fragment's grammar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GrammarSpec {
    /// Fragment name, e.g. `stl-panda`, `stl-sites`, `ltl-city`.
    pub name: String,
    /// Which logic.
    pub logic: Logic,
    /// Number of proposition slots (the largest scene vocabulary this grammar can express).
    pub slots: usize,
    /// Time step of the interval grid in seconds (STL only; ignored for LTL).
    pub dt: f64,
    /// Largest lower bound and largest length, in steps (STL only).
    pub steps: usize,
}

/// A formula grammar: productions grouped by left-hand side, masks and a stable hash.
#[derive(Debug, Clone)]
pub struct Grammar {
    spec: GrammarSpec,
    productions: Vec<Production>,
    ranges: Vec<Range<usize>>,
    index: HashMap<Rule, usize>,
    min_len: Vec<usize>,
}

/// Why a formula or a production sequence does not fit a grammar.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GrammarError {
    /// The formula uses a construct the fragment's grammar does not have.
    #[error("{construct} is not part of the {grammar} grammar; rewrite the formula without it")]
    Unsupported {
        /// The grammar's name.
        grammar: String,
        /// The construct, e.g. `linear predicate`, `true`.
        construct: String,
    },
    /// An STL formula was given to an LTL grammar or vice versa.
    #[error("the {grammar} grammar writes {expected:?} formulas, got a {got:?} formula")]
    WrongLogic {
        /// The grammar's name.
        grammar: String,
        /// The grammar's logic.
        expected: Logic,
        /// The formula's logic.
        got: Logic,
    },
    /// A proposition is not in the scene's proposition list.
    #[error(
        "proposition `{0}` is not in the scene's proposition list; ground it in this scene first"
    )]
    UnknownProposition(String),
    /// The scene has more propositions than the grammar has slots.
    #[error(
        "proposition `{prop}` is slot {slot}, but the {grammar} grammar has only {slots} slots; use a scene with fewer propositions"
    )]
    SlotOutOfRange {
        /// The grammar's name.
        grammar: String,
        /// The proposition.
        prop: String,
        /// Its slot index.
        slot: usize,
        /// The number of slots.
        slots: usize,
    },
    /// A decoded slot names no proposition of this scene.
    #[error("slot {slot} names no proposition: the scene has only {len}")]
    UnboundSlot {
        /// The slot index.
        slot: usize,
        /// The scene's vocabulary size.
        len: usize,
    },
    /// An interval bound is off the grammar's time grid or beyond it.
    #[error(
        "interval bound {value} s is not a multiple of dt = {dt} s in 0..={max} steps; snap it to the grid"
    )]
    OffGrid {
        /// The offending bound in seconds.
        value: f64,
        /// The grid step.
        dt: f64,
        /// The largest representable number of steps.
        max: usize,
    },
    /// A production sequence is not a leftmost derivation of this grammar.
    #[error("production sequence is not a derivation at position {at}: {reason}")]
    BadSequence {
        /// Position in the sequence.
        at: usize,
        /// What went wrong.
        reason: String,
    },
}

impl Grammar {
    /// Builds the grammar described by `spec` (panics never; `slots` is clamped to ≥ 1).
    pub fn new(spec: GrammarSpec) -> Self {
        let mut spec = spec;
        spec.slots = spec.slots.max(1);
        let productions = build_productions(&spec);
        let mut ranges = vec![0..0; NonTerminal::ALL.len()];
        for nt in NonTerminal::ALL {
            let start = productions.iter().position(|p| p.lhs == nt).unwrap_or(0);
            let count = productions.iter().filter(|p| p.lhs == nt).count();
            ranges[nt.index()] = start..start + count;
        }
        let index = productions
            .iter()
            .enumerate()
            .map(|(i, p)| (p.rule, i))
            .collect();
        let min_len = compute_min_len(&productions);
        Grammar {
            spec,
            productions,
            ranges,
            index,
            min_len,
        }
    }

    /// The STL grammar for the Panda tabletop: dt 0.05 s over 64 steps, 32 slots.
    pub fn stl_panda() -> Self {
        Grammar::new(GrammarSpec {
            name: "stl-panda".into(),
            logic: Logic::Stl,
            slots: 32,
            dt: 0.05,
            steps: 64,
        })
    }

    /// The STL grammar for the Go2 sites (school and factory): dt 1 s over 64 steps, 64 slots.
    pub fn stl_sites() -> Self {
        Grammar::new(GrammarSpec {
            name: "stl-sites".into(),
            logic: Logic::Stl,
            slots: 64,
            dt: 1.0,
            steps: 64,
        })
    }

    /// The LTL grammar for City: 48 landmark slots.
    pub fn ltl_city() -> Self {
        Grammar::new(GrammarSpec {
            name: "ltl-city".into(),
            logic: Logic::Ltl,
            slots: 48,
            dt: 1.0,
            steps: 0,
        })
    }

    /// The grammar's shape.
    pub fn spec(&self) -> &GrammarSpec {
        &self.spec
    }

    /// The grammar's name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// Which logic it writes.
    pub fn logic(&self) -> Logic {
        self.spec.logic
    }

    /// All productions; the index of a production is its token.
    pub fn productions(&self) -> &[Production] {
        &self.productions
    }

    /// Number of productions (the decoder's output width).
    pub fn len(&self) -> usize {
        self.productions.len()
    }

    /// Whether the grammar has no productions (never: every grammar has at least padding).
    pub fn is_empty(&self) -> bool {
        self.productions.is_empty()
    }

    /// The start symbol.
    pub fn start(&self) -> NonTerminal {
        NonTerminal::Phi
    }

    /// The padding production's token.
    pub fn pad(&self) -> usize {
        self.token(Rule::Pad)
    }

    /// The productions of `nt`: a contiguous token range (the mask of Kusner et al.).
    pub fn allowed(&self, nt: NonTerminal) -> Range<usize> {
        self.ranges[nt.index()].clone()
    }

    /// The 0/1 mask of every non-terminal, `masks()[nt][token]`.
    pub fn masks(&self) -> Vec<Vec<bool>> {
        NonTerminal::ALL
            .iter()
            .map(|&nt| {
                let r = self.allowed(nt);
                (0..self.len()).map(|t| r.contains(&t)).collect()
            })
            .collect()
    }

    /// The fewest productions that complete a derivation from `nt`.
    pub fn min_len(&self, nt: NonTerminal) -> usize {
        self.min_len[nt.index()]
    }

    /// The fewest productions a derivation needs once `token` is applied (itself included).
    pub fn min_completion(&self, token: usize) -> usize {
        1 + self.productions[token]
            .rhs
            .iter()
            .map(|&nt| self.min_len(nt))
            .sum::<usize>()
    }

    /// The token of a rule (every rule built by this grammar has one).
    pub(crate) fn token(&self, rule: Rule) -> usize {
        self.index.get(&rule).copied().unwrap_or(usize::MAX)
    }

    /// The token of a rule, if this grammar has it.
    pub fn token_of(&self, rule: Rule) -> Option<usize> {
        self.index.get(&rule).copied()
    }

    /// A stable 64-bit FNV-1a hash of the logic, grid and ordered production list, in hex.
    /// Checkpoints store it so a model is never run against a grammar it was not trained on.
    pub fn hash(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut feed = |s: &str| {
            for b in s.bytes().chain(std::iter::once(b'\n')) {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        };
        feed(&format!(
            "{:?} dt={} steps={} slots={}",
            self.spec.logic, self.spec.dt, self.spec.steps, self.spec.slots
        ));
        for p in &self.productions {
            feed(&p.text);
        }
        format!("{h:016x}")
    }
}

fn production(lhs: NonTerminal, rhs: &[NonTerminal], rule: Rule, body: &str) -> Production {
    Production {
        lhs,
        rhs: rhs.to_vec(),
        rule,
        text: format!("{} -> {}", lhs.name(), body),
    }
}

fn build_productions(spec: &GrammarSpec) -> Vec<Production> {
    use NonTerminal::{Interval as Iv, Len, Lo, More, Phi};
    let mut ps = Vec::new();
    match spec.logic {
        Logic::Stl => {
            ps.push(production(Phi, &[Phi, More], Rule::And, "( Phi & More )"));
            ps.push(production(Phi, &[Phi, More], Rule::Or, "( Phi | More )"));
            ps.push(production(Phi, &[Phi], Rule::Not, "! Phi"));
            ps.push(production(
                Phi,
                &[Phi, Phi],
                Rule::Implies,
                "( Phi -> Phi )",
            ));
            ps.push(production(Phi, &[Iv, Phi], Rule::Eventually, "F Iv Phi"));
            ps.push(production(Phi, &[Iv, Phi], Rule::Always, "G Iv Phi"));
            ps.push(production(
                Phi,
                &[Iv, Phi, Phi],
                Rule::Until,
                "( Phi U Iv Phi )",
            ));
        }
        Logic::Ltl => {
            ps.push(production(Phi, &[Phi, Phi], Rule::And, "( Phi & Phi )"));
            ps.push(production(Phi, &[Phi, Phi], Rule::Or, "( Phi | Phi )"));
            ps.push(production(Phi, &[Phi], Rule::Not, "! Phi"));
            ps.push(production(
                Phi,
                &[Phi, Phi],
                Rule::Implies,
                "( Phi -> Phi )",
            ));
            ps.push(production(Phi, &[Phi], Rule::Next, "X Phi"));
            ps.push(production(Phi, &[Phi], Rule::Eventually, "F Phi"));
            ps.push(production(Phi, &[Phi], Rule::Always, "G Phi"));
            ps.push(production(Phi, &[Phi, Phi], Rule::Until, "( Phi U Phi )"));
            ps.push(production(Phi, &[Phi, Phi], Rule::Release, "( Phi R Phi )"));
            ps.push(production(
                Phi,
                &[Phi, Phi],
                Rule::WeakUntil,
                "( Phi W Phi )",
            ));
        }
    }
    for k in 0..spec.slots {
        ps.push(production(Phi, &[], Rule::Slot(k), &format!("p{k}")));
    }
    if spec.logic == Logic::Stl {
        ps.push(production(More, &[Phi], Rule::MoreEnd, "Phi"));
        ps.push(production(More, &[Phi, More], Rule::MoreCont, "Phi More"));
        ps.push(production(
            Iv,
            &[Lo, Len],
            Rule::Bounded,
            "[ Lo , Lo + Len ]",
        ));
        ps.push(production(Iv, &[Lo], Rule::From, "[ Lo , inf )"));
        for k in 0..=spec.steps {
            ps.push(production(Lo, &[], Rule::Lo(k), &k.to_string()));
        }
        for k in 0..=spec.steps {
            ps.push(production(Len, &[], Rule::Len(k), &k.to_string()));
        }
    }
    ps.push(production(NonTerminal::Nothing, &[], Rule::Pad, ""));
    ps
}

/// Fixpoint of min_len(A) = min over A's productions of 1 + Σ min_len(rhs); non-terminals without
/// productions (e.g. `More` in LTL) keep a large value so no decoder ever chooses them.
fn compute_min_len(productions: &[Production]) -> Vec<usize> {
    const UNREACHABLE: usize = 1 << 20;
    let mut min = vec![UNREACHABLE; NonTerminal::ALL.len()];
    loop {
        let mut changed = false;
        for p in productions {
            let cost = 1 + p.rhs.iter().map(|nt| min[nt.index()]).sum::<usize>();
            if cost < min[p.lhs.index()] {
                min[p.lhs.index()] = cost;
                changed = true;
            }
        }
        if !changed {
            return min;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn productions_of_each_nonterminal_are_contiguous_and_cover_the_table() {
        for g in [Grammar::stl_panda(), Grammar::ltl_city()] {
            let total: usize = NonTerminal::ALL.iter().map(|&nt| g.allowed(nt).len()).sum();
            assert_eq!(total, g.len());
            for nt in NonTerminal::ALL {
                for t in g.allowed(nt) {
                    assert_eq!(g.productions()[t].lhs, nt);
                }
            }
        }
    }

    #[test]
    fn minimum_lengths_follow_the_shortest_derivations() {
        let g = Grammar::stl_panda();
        assert_eq!(g.min_len(NonTerminal::Phi), 1);
        assert_eq!(g.min_len(NonTerminal::More), 2);
        assert_eq!(g.min_len(NonTerminal::Interval), 2);
        assert_eq!(g.min_completion(g.token(Rule::Eventually)), 4);
    }

    #[test]
    fn hash_is_stable_and_separates_grammars() {
        assert_eq!(Grammar::stl_panda().hash(), Grammar::stl_panda().hash());
        assert_ne!(Grammar::stl_panda().hash(), Grammar::stl_sites().hash());
        assert_ne!(Grammar::stl_panda().hash(), Grammar::ltl_city().hash());
        let renamed = Grammar::new(GrammarSpec {
            name: "other".into(),
            ..Grammar::stl_panda().spec().clone()
        });
        assert_eq!(renamed.hash(), Grammar::stl_panda().hash());
    }

    #[test]
    fn padding_is_the_last_production() {
        let g = Grammar::stl_sites();
        assert_eq!(g.pad(), g.len() - 1);
        assert_eq!(g.allowed(NonTerminal::Nothing), g.len() - 1..g.len());
    }
}
