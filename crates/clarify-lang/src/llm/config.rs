//! LLM backend configuration: a TOML file of named backends and the `CLARIFY_LLM` environment
//! variable. API keys are never in the file: a backend names the environment variable that
//! holds its key, and the key is read only when a request is sent.
//!
//! ```toml
//! [backends.gpt]
//! provider = "openai"              # openai | anthropic | gemini (openai = any compatible server)
//! model = "gpt-4.1-mini"
//! api_key_env = "OPENAI_API_KEY"   # default per provider
//! base_url = "http://127.0.0.1:8000/v1"   # optional: vLLM, llama.cpp, Ollama, a mock server
//! timeout_s = 60
//! max_retries = 3
//! ```
//!
//! `CLARIFY_LLM` is a backend name from the file, or an inline `provider:model` (for example
//! `openai:gpt-4.1-mini`, `anthropic:claude-sonnet-4-6`, `gemini:gemini-3.1-flash-lite`).
//! The file is `CLARIFY_LLM_CONFIG`, else `clarify-llm.toml` in the working directory.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::error::LangError;

/// Which wire protocol a backend speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Provider {
    /// OpenAI chat completions (and every compatible server: vLLM, llama.cpp, Ollama).
    OpenAi,
    /// Anthropic's native messages API.
    Anthropic,
    /// Google's native Gemini `generateContent` API.
    Gemini,
}

impl Provider {
    fn parse(s: &str) -> Result<Self, LangError> {
        match s {
            "openai" => Ok(Provider::OpenAi),
            "anthropic" => Ok(Provider::Anthropic),
            "gemini" => Ok(Provider::Gemini),
            other => Err(LangError::Config(format!(
                "unknown provider `{other}`; use openai, anthropic or gemini"
            ))),
        }
    }

    /// The provider's public endpoint.
    pub fn default_base_url(self) -> &'static str {
        match self {
            Provider::OpenAi => "https://api.openai.com/v1",
            Provider::Anthropic => "https://api.anthropic.com/v1",
            Provider::Gemini => "https://generativelanguage.googleapis.com/v1beta",
        }
    }

    /// The environment variable that holds the key by default.
    pub fn default_key_env(self) -> &'static str {
        match self {
            Provider::OpenAi => "OPENAI_API_KEY",
            Provider::Anthropic => "ANTHROPIC_API_KEY",
            Provider::Gemini => "GEMINI_API_KEY",
        }
    }
}

/// One configured backend (no key: see [`BackendConfig::api_key_env`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BackendConfig {
    /// Wire protocol.
    pub provider: Provider,
    /// Model name as the provider spells it.
    pub model: String,
    /// Endpoint base URL; the provider's public one when absent.
    pub base_url: Option<String>,
    /// Name of the environment variable holding the API key (the provider's usual one when
    /// absent). A local server may need none: a missing variable sends no key.
    pub api_key_env: Option<String>,
    /// Per-request timeout in seconds.
    #[serde(default = "default_timeout")]
    pub timeout_s: f64,
    /// Retries after a timeout, 429 or 5xx.
    #[serde(default = "default_retries")]
    pub max_retries: usize,
    /// First backoff in milliseconds (doubled each retry).
    #[serde(default = "default_backoff")]
    pub backoff_ms: u64,
    /// Sampling temperature.
    #[serde(default)]
    pub temperature: f64,
    /// Most tokens in a reply.
    #[serde(default = "default_max_tokens")]
    pub max_tokens: u32,
    /// Directory for the response cache (keyed by request hash); memory only when absent.
    pub cache_dir: Option<String>,
}

fn default_timeout() -> f64 {
    60.0
}
fn default_retries() -> usize {
    3
}
fn default_backoff() -> u64 {
    500
}
fn default_max_tokens() -> u32 {
    2048
}

impl BackendConfig {
    /// A backend with defaults for everything but provider and model.
    pub fn new(provider: Provider, model: impl Into<String>) -> Self {
        BackendConfig {
            provider,
            model: model.into(),
            base_url: None,
            api_key_env: None,
            timeout_s: default_timeout(),
            max_retries: default_retries(),
            backoff_ms: default_backoff(),
            temperature: 0.0,
            max_tokens: default_max_tokens(),
            cache_dir: None,
        }
    }

    /// The base URL requests go to, without a trailing slash.
    pub fn base_url(&self) -> String {
        self.base_url
            .clone()
            .unwrap_or_else(|| self.provider.default_base_url().to_string())
            .trim_end_matches('/')
            .to_string()
    }

    /// The environment variable read for the key.
    pub fn key_env(&self) -> String {
        self.api_key_env
            .clone()
            .unwrap_or_else(|| self.provider.default_key_env().to_string())
    }
}

/// The configuration file: named backends.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LlmConfig {
    /// Backends by name.
    #[serde(default)]
    pub backends: BTreeMap<String, BackendConfig>,
}

impl LlmConfig {
    /// Parses a configuration file's text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, LangError> {
        toml::from_str(text).map_err(|e| LangError::Config(format!("{origin}: {e}")))
    }

    /// Reads `CLARIFY_LLM_CONFIG`, else `clarify-llm.toml` if it exists, else an empty set.
    pub fn load() -> Result<Self, LangError> {
        let path =
            std::env::var("CLARIFY_LLM_CONFIG").unwrap_or_else(|_| "clarify-llm.toml".into());
        if !Path::new(&path).exists() {
            if std::env::var("CLARIFY_LLM_CONFIG").is_ok() {
                return Err(LangError::Config(format!(
                    "CLARIFY_LLM_CONFIG names `{path}`, which does not exist"
                )));
            }
            return Ok(LlmConfig::default());
        }
        let text = std::fs::read_to_string(&path)
            .map_err(|e| LangError::Config(format!("cannot read {path}: {e}")))?;
        Self::from_toml(&text, &path)
    }

    /// Resolves a backend name: a configured name, or an inline `provider:model`.
    pub fn resolve(&self, name: &str) -> Result<BackendConfig, LangError> {
        if let Some(b) = self.backends.get(name) {
            return Ok(b.clone());
        }
        if let Some((provider, model)) = name.split_once(':')
            && !model.is_empty()
        {
            return Ok(BackendConfig::new(Provider::parse(provider)?, model));
        }
        let known: Vec<&str> = self.backends.keys().map(String::as_str).collect();
        Err(LangError::Config(format!(
            "unknown --language `{name}`; use `offline`, a backend from the LLM configuration ({}), or provider:model",
            if known.is_empty() {
                "none configured".to_string()
            } else {
                known.join(", ")
            }
        )))
    }

    /// The backend `CLARIFY_LLM` selects, if it is set.
    pub fn from_env(&self) -> Result<Option<BackendConfig>, LangError> {
        match std::env::var("CLARIFY_LLM") {
            Ok(name) if !name.is_empty() && name != "offline" => self.resolve(&name).map(Some),
            _ => Ok(None),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_config_file_names_backends_with_defaults_filled_in() {
        let c = LlmConfig::from_toml(
            "[backends.local]\nprovider = \"openai\"\nmodel = \"qwen\"\nbase_url = \"http://127.0.0.1:8000/v1/\"\n",
            "test",
        )
        .expect("valid");
        let b = c.resolve("local").expect("configured");
        assert_eq!(b.base_url(), "http://127.0.0.1:8000/v1");
        assert_eq!(b.key_env(), "OPENAI_API_KEY");
        assert_eq!(b.max_retries, 3);
    }

    #[test]
    fn inline_provider_model_names_resolve_and_unknown_ones_fail() {
        let c = LlmConfig::default();
        assert_eq!(
            c.resolve("anthropic:claude-sonnet-4-6")
                .expect("inline")
                .provider,
            Provider::Anthropic
        );
        assert!(c.resolve("nope").is_err());
        assert!(c.resolve("mistral:x").is_err());
    }

    #[test]
    fn a_key_in_the_file_is_rejected() {
        let e = LlmConfig::from_toml(
            "[backends.x]\nprovider = \"openai\"\nmodel = \"m\"\napi_key = \"sk\"\n",
            "test",
        );
        assert!(e.is_err());
    }
}
