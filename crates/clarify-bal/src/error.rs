//! The errors of the Bayesian loop, each naming the stage that failed and what to do about it.

use crate::gp::GpError;
use crate::traits::BoxError;

/// Why an episode could not go on.
#[derive(Debug, thiserror::Error)]
pub enum BalError {
    /// The language module failed in one of its roles.
    #[error("language module failed to {stage}: {source}")]
    Language {
        /// The role: "propose candidates", "ask a question", "score an answer", "regenerate candidates".
        stage: &'static str,
        /// The backend's error.
        source: BoxError,
    },
    /// The language module returned something unusable (e.g. a NaN utility).
    #[error("language module returned an invalid {what}: {detail}")]
    LanguageOutput {
        /// Which output.
        what: &'static str,
        /// What was wrong with it.
        detail: String,
    },
    /// The latent codec failed.
    #[error("latent codec failed to {stage}: {source}")]
    Codec {
        /// "encode" or "decode".
        stage: &'static str,
        /// The backend's error.
        source: BoxError,
    },
    /// The latent codec returned the wrong number or size of vectors.
    #[error(
        "latent codec returned {found} for {requested} specifications (expected vectors of length {dim}); the codec and the episode disagree on the latent dimension"
    )]
    CodecShape {
        /// How many were asked for.
        requested: usize,
        /// What came back, described.
        found: String,
        /// The codec's declared dimension.
        dim: usize,
    },
    /// The user (or the front end standing for them) failed.
    #[error("user failed to {stage}: {source}")]
    User {
        /// "answer" or "approve".
        stage: &'static str,
        /// The backend's error.
        source: BoxError,
    },
    /// The language module proposed no candidate.
    #[error(
        "the language module proposed no candidate specification for {instruction:?}; rephrase the instruction or check that the scene has what it names"
    )]
    NoCandidates {
        /// The instruction.
        instruction: String,
    },
    /// The utility model failed.
    #[error(transparent)]
    Gp(#[from] GpError),
    /// The configuration is inconsistent.
    #[error("invalid episode configuration: {0}")]
    Config(String),
    /// A step-by-step call came at the wrong time.
    #[error("cannot {operation} now: the episode is {phase}")]
    WrongPhase {
        /// What was attempted.
        operation: &'static str,
        /// What the episode is waiting for.
        phase: &'static str,
    },
    /// The journal could not be written or read.
    #[error("journal {path}: {message}")]
    Journal {
        /// File (or `<writer>` for a journal onto a writer).
        path: String,
        /// What went wrong, with the line where known.
        message: String,
    },
}
