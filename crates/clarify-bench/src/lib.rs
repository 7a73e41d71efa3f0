//! The benchmark harness for Clarify (DESIGN §9, paper §V): episodes over domains × methods ×
//! template families × seeds, run in parallel, journaled and resumable, summarised into the
//! paper's tables and figures.
//!
//! ```text
//!   record    one finished episode (EpisodeRecord), Method, StopMode
//!   metrics   mean ± standard error
//!   shard     deterministic slices (`--shard i/n`) for job arrays
//!   report    Table I, the auto-stop ablation, the cost breakdown, plots
//!   runner    the episode list, parallel resumable execution, merging shards
//! ```

pub mod baseline;
pub mod bench;
pub mod demo;
pub mod episode;
pub mod interactive;
pub mod metrics;
pub mod pipeline;
pub mod record;
pub mod report;
pub mod runner;
pub mod shard;

pub use record::{EpisodeRecord, Method, StopMode};
pub use shard::Shard;

/// Why a benchmark could not run or report.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// `--shard` was not `i/n` with 0 ≤ i < n.
    #[error("bad shard '{0}': write it as i/n with 0 <= i < n, e.g. --shard 0/4")]
    BadShard(String),
    /// An unknown method name.
    #[error("unknown method '{0}': use bal, lm or lmp (comma-separated)")]
    BadMethod(String),
    /// An unknown stopping mode.
    #[error("unknown stopping mode '{0}': use approval or auto")]
    BadStopMode(String),
    /// A file or folder could not be read or written.
    #[error("{0}: {1}")]
    Io(String, #[source] std::io::Error),
    /// A results folder holds something that is not a record.
    #[error("{0}: not a Clarify episode record: {1}")]
    BadRecord(String, String),
    /// An episode could not start or go on (bad instruction, bad answer, backend failure).
    #[error("{0}")]
    Episode(String),
    /// A bug or an unexpected state inside the harness.
    #[error("internal error: {0}")]
    Internal(String),
}
