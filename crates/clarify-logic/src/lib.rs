//! Temporal logics for Clarify: the formal language in which user intent is written.
//!
//! ```text
//!   stl/       Signal Temporal Logic: AST, parser, printer, exact/Boolean/smooth robustness
//!   ltl/       Linear Temporal Logic over landmark propositions: parser, lasso and LTLf
//!              semantics, LTL→Büchi translation, DFA by progression, HOA/DOT/JSON export
//!   templates  the four task-template families (single, multi, sequential, partial) over
//!              abstract proposition slots, and random formula sampling from them
//!   grammar    context-free grammars over formulas, for the grammar VAE
//!   spec       one type for "a task specification", STL or LTL
//! ```
//!
//! Everything above the logic (scenes, planners, the Bayesian loop) speaks in these types.

pub mod grammar;
pub mod ltl;
pub mod spec;
pub mod stl;
pub mod templates;

pub use spec::Spec;
