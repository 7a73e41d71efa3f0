//! One module per subcommand; each owns its arguments and its printing.

pub mod ask;
pub mod bench;
pub mod demo;
pub mod lang;
pub mod ltl;
pub mod plan;
pub mod scene;
pub mod serve;
pub mod stl;
pub mod task;
pub mod vae;
