//! The LM and LM+P baselines on a benchmark task (paper §V-C), driven by clarify-lang.

use clarify_scene::task::Task;

use crate::BenchError;
use crate::episode::{EpisodeSettings, Outcome};
use crate::record::Method;

/// Runs a baseline method on `task`.
pub fn run_baseline(
    _task: &Task,
    method: Method,
    _settings: &EpisodeSettings,
) -> Result<Outcome, BenchError> {
    Err(BenchError::Internal(format!(
        "the {} baseline is not wired yet",
        method.title()
    )))
}
