//! `clarify ltl` (placeholder: being built by its issue).

use crate::failure::{CmdResult, internal};

/// Arguments of `clarify ltl`.
#[derive(clap::Subcommand)]
pub enum LtlCommand {
    /// Placeholder until the issue that builds this command lands.
    Unbuilt,
}

/// Runs `clarify ltl`.
pub fn run(_args: LtlCommand) -> CmdResult {
    Err(internal(anyhow::anyhow!("`clarify ltl` is not built yet")))
}
