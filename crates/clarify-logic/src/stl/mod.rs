//! Signal Temporal Logic: syntax, parsing, printing and semantics (DESIGN §3).
//!
//! ```text
//!   ast       the formula tree (shared by every crate)
//!   lexer     tokens, in the spellings of RTAMT, argus, mstlo and banquo
//!   parser    precedence parser: `parse(&str) -> Result<Formula, ParseError>`
//!   printer   the canonical fully parenthesised form (`Display for Formula`)
//! ```

pub mod ast;
mod lexer;
mod parser;
mod printer;

#[cfg(test)]
mod arbitrary;

pub use ast::{CmpOp, Expr, Formula, Interval, Predicate, Prop};
pub use parser::{ParseError, parse, parse_expr};
