//! `clarify lang` (placeholder: being built by its issue).

use crate::failure::{CmdResult, internal};

/// Arguments of `clarify lang`.
#[derive(clap::Subcommand)]
pub enum LangCommand {
    /// Placeholder until the issue that builds this command lands.
    Unbuilt,
}

/// Runs `clarify lang`.
pub fn run(_args: LangCommand) -> CmdResult {
    Err(internal(anyhow::anyhow!("`clarify lang` is not built yet")))
}
