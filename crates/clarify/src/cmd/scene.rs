//! `clarify scene` (placeholder: being built by its issue).

use crate::failure::{CmdResult, internal};

/// Arguments of `clarify scene`.
#[derive(clap::Subcommand)]
pub enum SceneCommand {
    /// Placeholder until the issue that builds this command lands.
    Unbuilt,
}

/// Runs `clarify scene`.
pub fn run(_args: SceneCommand) -> CmdResult {
    Err(internal(anyhow::anyhow!("`clarify scene` is not built yet")))
}
