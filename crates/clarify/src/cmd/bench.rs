//! `clarify bench` (placeholder: being built by its issue).

use crate::failure::{CmdResult, internal};

/// Arguments of `clarify bench`.
#[derive(clap::Args)]
pub struct BenchArgs {}

/// Runs `clarify bench`.
pub fn run(_args: BenchArgs) -> CmdResult {
    Err(internal(anyhow::anyhow!("`clarify bench` is not built yet")))
}
