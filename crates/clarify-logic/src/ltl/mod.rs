//! Linear Temporal Logic over landmark propositions (DESIGN §3, City domain).
//!
//! ```text
//!   ast        the formula type
//!   lexer      tokens (the STL spellings plus X U R W)
//!   parser     infix and Spot-prefix parsers, errors with line and column
//!   printer    canonical infix text (Display) and prefix text
//!   word       letters, lasso words prefix·cycle^ω, finite words
//!   semantics  the direct evaluator on lassos (LTL) and finite words (LTLf): the oracle
//!   nnf        negation normal form and cheap rewrites
//!   guard      propositional cubes over an indexed alphabet
//!   vwaa       very weak alternating automaton (Gastin–Oddoux)
//!   tgba       transition-based generalised Büchi automaton, simplified
//!   buchi      degeneralised Büchi automaton, emptiness, lasso acceptance, graph product
//!   dfa        DFA by progression (LTLf or good prefixes), minimised
//!   export     HOA v1, DOT, JSON
//!   graph      SCCs, reachability, partition refinement
//!   patterns   the Lang2LTL pattern families (visit, ordered visit, patrolling, …)
//! ```

pub mod ast;
pub mod buchi;
pub mod dfa;
pub mod export;
pub mod graph;
pub mod guard;
pub mod lexer;
pub mod nnf;
pub mod parser;
pub mod patterns;
pub mod printer;
pub mod semantics;
pub mod tgba;
pub mod vwaa;
pub mod word;

#[cfg(test)]
mod crosscheck;

pub use ast::Ltl;
pub use buchi::{Buchi, BuchiEdge, LabelledGraph, Product};
pub use dfa::{Dfa, DfaMode};
pub use guard::{Alphabet, AutomatonError, Cube};
pub use parser::{LtlParseError, parse, parse_infix, parse_prefix};
pub use semantics::{holds_on_finite, holds_on_lasso};
pub use word::{FiniteWord, Lasso, Letter, WordError, format_letters, letter, parse_letters};
