//! Linear Temporal Logic over landmark propositions (DESIGN §3, City domain).

pub mod ast;

pub use ast::Ltl;
