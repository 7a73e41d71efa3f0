//! `clarify stl` (placeholder: being built by its issue).

use crate::failure::{CmdResult, internal};

/// Arguments of `clarify stl`.
#[derive(clap::Subcommand)]
pub enum StlCommand {
    /// Placeholder until the issue that builds this command lands.
    Unbuilt,
}

/// Runs `clarify stl`.
pub fn run(_args: StlCommand) -> CmdResult {
    Err(internal(anyhow::anyhow!("`clarify stl` is not built yet")))
}
