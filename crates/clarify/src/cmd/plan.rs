//! `clarify plan` (placeholder: being built by its issue).

use crate::failure::{CmdResult, internal};

/// Arguments of `clarify plan`.
#[derive(clap::Args)]
pub struct PlanArgs {}

/// Runs `clarify plan`.
pub fn run(_args: PlanArgs) -> CmdResult {
    Err(internal(anyhow::anyhow!("`clarify plan` is not built yet")))
}
