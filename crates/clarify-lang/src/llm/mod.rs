//! LLM backends (DESIGN §8): configuration, one HTTP client for OpenAI-compatible, Anthropic
//! and Gemini chat APIs with structured output, the prompts, the LLM language module and the
//! LLM user proxy. Tests replay recorded replies from a local mock server; none needs a network.

pub mod client;
pub mod config;
pub mod language;
pub mod prompt;
pub mod user;

pub use client::{Exchange, HttpLlm, LlmClient, Message};
pub use config::{BackendConfig, LlmConfig, Provider};
pub use language::LlmLanguage;
pub use user::LlmUser;
