//! `clarify vae` (placeholder: being built by its issue).

use crate::failure::{CmdResult, internal};

/// Arguments of `clarify vae`.
#[derive(clap::Subcommand)]
pub enum VaeCommand {
    /// Placeholder until the issue that builds this command lands.
    Unbuilt,
}

/// Runs `clarify vae`.
pub fn run(_args: VaeCommand) -> CmdResult {
    Err(internal(anyhow::anyhow!("`clarify vae` is not built yet")))
}
