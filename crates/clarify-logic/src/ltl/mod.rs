//! Linear Temporal Logic over landmark propositions (DESIGN §3, City domain).
//!
//! ```text
//!   ast       the formula type
//!   lexer     tokens (the STL spellings plus X U R W)
//!   parser    infix and Spot-prefix parsers, errors with line and column
//!   printer   canonical infix text (Display) and prefix text
//! ```

pub mod ast;
pub mod lexer;
pub mod parser;
pub mod printer;

pub use ast::Ltl;
pub use parser::{LtlParseError, parse, parse_infix, parse_prefix};
