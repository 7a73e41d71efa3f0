//! `clarify task` (placeholder: being built by its issue).

use crate::failure::{CmdResult, internal};

/// Arguments of `clarify task`.
#[derive(clap::Subcommand)]
pub enum TaskCommand {
    /// Placeholder until the issue that builds this command lands.
    Unbuilt,
}

/// Runs `clarify task`.
pub fn run(_args: TaskCommand) -> CmdResult {
    Err(internal(anyhow::anyhow!("`clarify task` is not built yet")))
}
