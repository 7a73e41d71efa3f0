//! Signal Temporal Logic: syntax, parsing, printing and semantics (DESIGN §3).

pub mod ast;

pub use ast::{CmpOp, Expr, Formula, Interval, Predicate, Prop};
