//! `clarify demo` (placeholder: being built by its issue).

use crate::failure::{CmdResult, internal};

/// Arguments of `clarify demo`.
#[derive(clap::Args)]
pub struct DemoArgs {}

/// Runs `clarify demo`.
pub fn run(_args: DemoArgs) -> CmdResult {
    Err(internal(anyhow::anyhow!("`clarify demo` is not built yet")))
}
