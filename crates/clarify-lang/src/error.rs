//! Errors of the language modules.

use thiserror::Error;

/// What can go wrong in a language module.
#[derive(Debug, Error)]
pub enum LangError {
    /// The instruction names nothing in the scene and the scene has no fallback goals.
    #[error(
        "nothing in the instruction `{instruction}` names an object of this scene; mention an object, region or landmark by name, colour, category or address"
    )]
    NothingGrounded {
        /// The instruction.
        instruction: String,
    },
    /// The LLM backend configuration is wrong.
    #[error("LLM configuration: {0}")]
    Config(String),
    /// The LLM request failed for good (after retries).
    #[error("LLM request to {endpoint} failed: {reason}")]
    Request {
        /// The endpoint URL (never with a key).
        endpoint: String,
        /// What happened.
        reason: String,
    },
    /// The LLM kept answering with something we could not use.
    #[error("LLM reply unusable after {attempts} attempts: {last_error}")]
    Unusable {
        /// Attempts made.
        attempts: usize,
        /// The last parse or grounding error.
        last_error: String,
    },
}
