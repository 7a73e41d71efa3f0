//! Signal Temporal Logic: syntax, parsing, printing and semantics (DESIGN §3).
//!
//! ```text
//!   ast         the formula tree (shared by every crate)
//!   lexer       tokens, in the spellings of RTAMT, argus, mstlo and banquo
//!   parser      precedence parser: `parse(&str) -> Result<Formula, ParseError>`
//!   printer     the canonical fully parenthesised form (`Display for Formula`)
//!   trace       sampled signals: `Trace::new`, `Trace::from_csv_str`
//!   options     until / end-of-trace / next conventions, evaluation errors
//!   atoms       predicate and proposition values
//!   window      time windows, monotone wedge (sliding min/max)
//!   until       linear-time robustness of bounded and unbounded until
//!   robustness  exact quantitative semantics
//!   boolean     Boolean semantics
//!   smooth      smooth robustness and its exact gradient, for planners
//! ```
//!
//! ```
//! use clarify_logic::stl::{EvalOptions, Trace, parse, robustness};
//! let f = parse("G[0,2] (x > 0)").unwrap();
//! let tr = Trace::new(vec![0.0, 1.0, 2.0], vec![("x".into(), vec![1.0, 2.0, 0.5])]).unwrap();
//! assert_eq!(robustness(&f, &tr, &EvalOptions::default()).unwrap(), 0.5);
//! ```

pub mod ast;
mod atoms;
mod boolean;
mod lexer;
mod options;
mod parser;
mod printer;
mod robustness;
pub mod smooth;
mod trace;
mod until;
mod window;

#[cfg(test)]
mod arbitrary;
#[cfg(test)]
mod naive;

pub use ast::{CmpOp, Expr, Formula, Interval, Predicate, Prop};
pub use boolean::{satisfaction_trace, satisfied, satisfied_at};
pub use options::{EndOfTrace, EvalError, EvalOptions, NextAtEnd, UntilSemantics};
pub use parser::{ParseError, parse, parse_expr};
pub use robustness::{robustness, robustness_at, robustness_trace};
pub use trace::{Trace, TraceError};
pub use window::TIME_TOL;
