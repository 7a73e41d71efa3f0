//! One client for the three wire protocols (OpenAI-compatible chat completions, Anthropic
//! messages, Gemini generateContent) with JSON-schema structured output, per-request timeouts,
//! retry with exponential backoff on timeouts, 429 and 5xx, a response cache keyed by a hash
//! of the request, and a transcript for the journal. Keys travel only in request headers and
//! never enter the transcript, the cache or an error message.

use std::cell::RefCell;
use std::collections::HashMap;
use std::time::Duration;

use serde::Serialize;
use serde_json::{Value, json};

use crate::error::LangError;
use crate::llm::config::{BackendConfig, Provider};

/// Who said a chat message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// The user (our prompts).
    User,
    /// The model (its earlier replies, in a repair loop).
    Assistant,
}

/// One chat message.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Message {
    /// Speaker.
    pub role: Role,
    /// Text.
    pub content: String,
}

impl Message {
    /// A user message.
    pub fn user(text: impl Into<String>) -> Self {
        Message {
            role: Role::User,
            content: text.into(),
        }
    }

    /// An assistant message.
    pub fn assistant(text: impl Into<String>) -> Self {
        Message {
            role: Role::Assistant,
            content: text.into(),
        }
    }
}

/// A chat model that answers with JSON text following a schema.
pub trait LlmClient {
    /// Sends one request and returns the model's reply text (expected to be JSON).
    fn complete(
        &self,
        system: &str,
        messages: &[Message],
        schema_name: &str,
        schema: &Value,
    ) -> Result<String, LangError>;
}

/// One request and its outcome, as journaled (no headers, so no key).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Exchange {
    /// Endpoint URL.
    pub endpoint: String,
    /// Request body.
    pub request: Value,
    /// Reply text, if one came.
    pub reply: Option<String>,
    /// Whether it came from the cache.
    pub cached: bool,
    /// The last error, if the request failed.
    pub error: Option<String>,
}

/// The HTTP client for one configured backend.
pub struct HttpLlm {
    config: BackendConfig,
    http: reqwest::blocking::Client,
    cache: RefCell<HashMap<u64, String>>,
    transcript: RefCell<Vec<Exchange>>,
}

/// FNV-1a, 64 bit: a stable request hash for the cache (std's hasher may change between runs).
fn fnv64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

impl HttpLlm {
    /// A client for a backend.
    pub fn new(config: BackendConfig) -> Result<Self, LangError> {
        let http = reqwest::blocking::Client::builder()
            .timeout(Duration::from_secs_f64(config.timeout_s.max(0.001)))
            .build()
            .map_err(|e| LangError::Config(format!("cannot build the HTTP client: {e}")))?;
        Ok(HttpLlm {
            config,
            http,
            cache: RefCell::new(HashMap::new()),
            transcript: RefCell::new(Vec::new()),
        })
    }

    /// Every exchange so far, for the episode journal.
    pub fn transcript(&self) -> Vec<Exchange> {
        self.transcript.borrow().clone()
    }

    /// The backend's configuration.
    pub fn config(&self) -> &BackendConfig {
        &self.config
    }

    fn endpoint(&self) -> String {
        let base = self.config.base_url();
        match self.config.provider {
            Provider::OpenAi => format!("{base}/chat/completions"),
            Provider::Anthropic => format!("{base}/messages"),
            Provider::Gemini => format!("{base}/models/{}:generateContent", self.config.model),
        }
    }

    fn body(&self, system: &str, messages: &[Message], schema_name: &str, schema: &Value) -> Value {
        let c = &self.config;
        match c.provider {
            Provider::OpenAi => {
                let mut msgs = vec![json!({"role": "system", "content": system})];
                msgs.extend(
                    messages
                        .iter()
                        .map(|m| json!({"role": m.role, "content": m.content})),
                );
                json!({
                    "model": c.model,
                    "messages": msgs,
                    "temperature": c.temperature,
                    "max_tokens": c.max_tokens,
                    "response_format": {"type": "json_schema", "json_schema": {"name": schema_name, "strict": true, "schema": schema}},
                })
            }
            Provider::Anthropic => json!({
                "model": c.model,
                "system": system,
                "messages": messages.iter().map(|m| json!({"role": m.role, "content": m.content})).collect::<Vec<_>>(),
                "max_tokens": c.max_tokens,
                "temperature": c.temperature,
                "output_config": {"format": {"type": "json_schema", "schema": schema}},
            }),
            Provider::Gemini => json!({
                "systemInstruction": {"parts": [{"text": system}]},
                "contents": messages.iter().map(|m| json!({
                    "role": if m.role == Role::User { "user" } else { "model" },
                    "parts": [{"text": m.content}],
                })).collect::<Vec<_>>(),
                "generationConfig": {
                    "temperature": c.temperature,
                    "maxOutputTokens": c.max_tokens,
                    "responseMimeType": "application/json",
                    "responseJsonSchema": schema,
                },
            }),
        }
    }

    fn reply_text(&self, v: &Value) -> Option<String> {
        let text = match self.config.provider {
            Provider::OpenAi => v
                .pointer("/choices/0/message/content")?
                .as_str()?
                .to_string(),
            Provider::Anthropic => v
                .get("content")?
                .as_array()?
                .iter()
                .find(|p| p.get("type").and_then(Value::as_str) == Some("text"))?
                .get("text")?
                .as_str()?
                .to_string(),
            Provider::Gemini => v
                .pointer("/candidates/0/content/parts/0/text")?
                .as_str()?
                .to_string(),
        };
        Some(text)
    }

    fn with_key(
        &self,
        req: reqwest::blocking::RequestBuilder,
    ) -> (reqwest::blocking::RequestBuilder, Option<String>) {
        let key = std::env::var(self.config.key_env())
            .ok()
            .filter(|k| !k.is_empty());
        let Some(k) = key.clone() else {
            return (req, None);
        };
        let req = match self.config.provider {
            Provider::OpenAi => req.bearer_auth(k),
            Provider::Anthropic => req
                .header("x-api-key", k)
                .header("anthropic-version", "2023-06-01"),
            Provider::Gemini => req.header("x-goog-api-key", k),
        };
        (req, key)
    }

    fn cache_path(&self, hash: u64) -> Option<std::path::PathBuf> {
        self.config
            .cache_dir
            .as_ref()
            .map(|d| std::path::Path::new(d).join(format!("{hash:016x}.txt")))
    }

    fn send(&self, endpoint: &str, body: &Value) -> Result<String, String> {
        let mut attempt = 0;
        loop {
            let req = self.http.post(endpoint).json(body);
            let (req, key) = self.with_key(req);
            let scrub = |s: String| match &key {
                Some(k) => s.replace(k.as_str(), "***"),
                None => s,
            };
            let retryable: Result<String, (bool, String, Option<u64>)> = match req.send() {
                Err(e) => {
                    let what = if e.is_timeout() {
                        format!("timed out after {} s", self.config.timeout_s)
                    } else {
                        format!("{e}")
                    };
                    Err((e.is_timeout() || e.is_connect(), scrub(what), None))
                }
                Ok(resp) => {
                    let status = resp.status();
                    let retry_after = resp
                        .headers()
                        .get("retry-after")
                        .and_then(|v| v.to_str().ok())
                        .and_then(|v| v.parse::<u64>().ok());
                    let text = resp.text().unwrap_or_default();
                    if status.is_success() {
                        let v: Value = serde_json::from_str(&text)
                            .map_err(|e| format!("the provider's envelope is not JSON: {e}"))?;
                        return self
                            .reply_text(&v)
                            .ok_or_else(|| "the reply carries no text content".to_string());
                    }
                    let snippet: String = text.chars().take(300).collect();
                    let retry = status.as_u16() == 429 || status.is_server_error();
                    Err((
                        retry,
                        scrub(format!("HTTP {}: {snippet}", status.as_u16())),
                        retry_after,
                    ))
                }
            };
            match retryable {
                Ok(text) => return Ok(text),
                Err((true, _, retry_after)) if attempt < self.config.max_retries => {
                    let backoff = self.config.backoff_ms.saturating_mul(1 << attempt.min(10));
                    let wait = retry_after.map_or(backoff, |s| (s * 1000).min(30_000));
                    std::thread::sleep(Duration::from_millis(wait));
                    attempt += 1;
                }
                Err((_, why, _)) => {
                    return Err(if attempt > 0 {
                        format!("{why} (after {attempt} retries)")
                    } else {
                        why
                    });
                }
            }
        }
    }
}

impl LlmClient for HttpLlm {
    fn complete(
        &self,
        system: &str,
        messages: &[Message],
        schema_name: &str,
        schema: &Value,
    ) -> Result<String, LangError> {
        let endpoint = self.endpoint();
        let body = self.body(system, messages, schema_name, schema);
        let hash = fnv64(format!("{endpoint}\n{body}").as_bytes());
        let cached = self.cache.borrow().get(&hash).cloned().or_else(|| {
            let path = self.cache_path(hash)?;
            std::fs::read_to_string(path).ok()
        });
        if let Some(text) = cached {
            self.transcript.borrow_mut().push(Exchange {
                endpoint,
                request: body,
                reply: Some(text.clone()),
                cached: true,
                error: None,
            });
            return Ok(text);
        }
        match self.send(&endpoint, &body) {
            Ok(text) => {
                self.cache.borrow_mut().insert(hash, text.clone());
                if let Some(path) = self.cache_path(hash) {
                    // a cache that cannot be written only costs a repeated request later
                    let _ =
                        std::fs::create_dir_all(path.parent().unwrap_or(std::path::Path::new(".")));
                    let _ = std::fs::write(path, &text);
                }
                self.transcript.borrow_mut().push(Exchange {
                    endpoint,
                    request: body,
                    reply: Some(text.clone()),
                    cached: false,
                    error: None,
                });
                Ok(text)
            }
            Err(reason) => {
                self.transcript.borrow_mut().push(Exchange {
                    endpoint: endpoint.clone(),
                    request: body,
                    reply: None,
                    cached: false,
                    error: Some(reason.clone()),
                });
                Err(LangError::Request { endpoint, reason })
            }
        }
    }
}
