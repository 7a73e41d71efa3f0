//! The LLM language module: the four roles through a chat model with structured output, every
//! reply parsed and grounded by our own code and re-prompted with the exact error on failure
//! (at most [`MAX_REPAIRS`] times, AutoTAMP-style).

use clarify_bal::{BoxError, Candidate, LanguageModule, Question, Turn};
use clarify_logic::Spec;
use clarify_scene::task::spec_text;
use serde_json::Value;

use crate::error::LangError;
use crate::llm::client::{LlmClient, Message};
use crate::llm::prompt;
use crate::offline::{ground_spec, grounding_error};
use crate::vocab::{Logic, Vocabulary};

/// Re-prompts after a reply that does not parse or ground.
pub const MAX_REPAIRS: usize = 2;

/// A language module backed by a chat model.
pub struct LlmLanguage {
    vocab: Vocabulary,
    client: Box<dyn LlmClient>,
    system: String,
}

impl LlmLanguage {
    /// A module for a scene's vocabulary, talking through `client`.
    pub fn new(vocab: Vocabulary, client: Box<dyn LlmClient>) -> Self {
        let system = prompt::system(&vocab);
        LlmLanguage {
            vocab,
            client,
            system,
        }
    }

    /// Parses a formula in the scene's logic and grounds it, or says exactly what is wrong.
    pub fn parse_spec(&self, text: &str) -> Result<Spec, String> {
        let spec = match self.vocab.logic {
            Logic::Ltl => Spec::Ltl(
                clarify_logic::ltl::parse(text)
                    .map_err(|e| format!("`{text}` does not parse: {e}"))?,
            ),
            _ => Spec::Stl(
                clarify_logic::stl::parse(text)
                    .map_err(|e| format!("`{text}` does not parse: {e}"))?,
            ),
        };
        if let Some(e) = grounding_error(&self.vocab, &spec) {
            return Err(format!("`{text}`: {e}"));
        }
        ground_spec(&self.vocab, &spec).ok_or_else(|| format!("`{text}` does not fit this scene"))
    }

    /// Asks until `read` accepts the reply, feeding back the exact error.
    fn ask_json<T>(
        &self,
        prompt: String,
        schema_name: &str,
        schema: &Value,
        read: impl Fn(&Value) -> Result<T, String>,
    ) -> Result<T, LangError> {
        let mut messages = vec![Message::user(prompt)];
        let mut last_error = String::new();
        for _ in 0..=MAX_REPAIRS {
            let reply = self
                .client
                .complete(&self.system, &messages, schema_name, schema)?;
            let outcome = serde_json::from_str::<Value>(&reply)
                .map_err(|e| format!("the reply is not valid JSON ({e})"))
                .and_then(|v| read(&v));
            match outcome {
                Ok(t) => return Ok(t),
                Err(e) => {
                    last_error = e;
                    messages.push(Message::assistant(reply));
                    messages.push(Message::user(format!("That reply cannot be used: {last_error}. Answer again with JSON that follows the schema, using only the scene's ids.")));
                }
            }
        }
        Err(LangError::Unusable {
            attempts: MAX_REPAIRS + 1,
            last_error,
        })
    }

    fn read_candidates(&self, v: &Value) -> Result<Vec<Candidate>, String> {
        let list = v
            .get("candidates")
            .and_then(Value::as_array)
            .ok_or("the reply has no `candidates` array")?;
        let mut out = Vec::new();
        let mut errors = Vec::new();
        for (i, c) in list.iter().enumerate() {
            let Some(text) = c.get("spec").and_then(Value::as_str) else {
                errors.push(format!("candidate {} has no `spec` string", i + 1));
                continue;
            };
            let prior = c
                .get("prior")
                .and_then(Value::as_f64)
                .unwrap_or(0.5)
                .clamp(0.0, 1.0);
            match self.parse_spec(text) {
                Ok(spec) => out.push(Candidate { spec, prior }),
                Err(e) => errors.push(format!("candidate {}: {e}", i + 1)),
            }
        }
        if !errors.is_empty() {
            return Err(errors.join("; "));
        }
        if out.is_empty() {
            return Err("the reply lists no candidates".into());
        }
        out.sort_by(|a, b| b.prior.total_cmp(&a.prior));
        Ok(out)
    }

    fn dialogue_text(dialogue: &[Turn]) -> String {
        dialogue
            .iter()
            .map(|t| format!("Q: {}\nA: {}", t.question.text, t.answer))
            .collect::<Vec<_>>()
            .join("\n")
    }
}

impl LanguageModule for LlmLanguage {
    fn propose(&mut self, instruction: &str) -> Result<Vec<Candidate>, BoxError> {
        let prompt = format!(
            "Instruction: \"{instruction}\"\nList up to 8 candidate specifications the user may mean, each with a prior utility in [0, 1] (most plausible highest). Include readings that differ in which object, order, timing and what to avoid.\n{}",
            prompt::examples(&self.vocab)
        );
        Ok(
            self.ask_json(prompt, "candidates", &prompt::candidates_schema(), |v| {
                self.read_candidates(v)
            })?,
        )
    }

    fn ask(
        &mut self,
        best: &Spec,
        challenger: &Spec,
        dialogue: &[Turn],
    ) -> Result<Question, BoxError> {
        let prompt = format!(
            "Dialogue so far:\n{}\nCandidate A: {}\nCandidate B: {}\nWrite one short natural question for the user that tells A from B by the attribute that differs most (which object, time window, order, what to avoid). Do not show formulas.",
            Self::dialogue_text(dialogue),
            spec_text(best),
            spec_text(challenger)
        );
        let q = self.ask_json(prompt, "question", &prompt::question_schema(), |v| {
            let text = v
                .get("question")
                .and_then(Value::as_str)
                .filter(|t| !t.trim().is_empty())
                .ok_or("no `question` text")?;
            let attribute = v
                .get("attribute")
                .and_then(Value::as_str)
                .ok_or("no `attribute`")?;
            Ok(Question {
                text: text.to_string(),
                attribute: attribute.to_string(),
            })
        })?;
        Ok(q)
    }

    fn score(
        &mut self,
        best: &Spec,
        challenger: &Spec,
        question: &Question,
        answer: &str,
    ) -> Result<(f64, f64), BoxError> {
        let prompt = format!(
            "Candidate A: {}\nCandidate B: {}\nQuestion: {}\nUser's answer: {answer}\nHow well does each candidate match what the user wants, in [0, 1]?",
            spec_text(best),
            spec_text(challenger),
            question.text
        );
        let read = |v: &Value| -> Result<(f64, f64), String> {
            let get = |k: &str| {
                v.get(k)
                    .and_then(Value::as_f64)
                    .filter(|x| (0.0..=1.0).contains(x))
                    .ok_or(format!("`{k}` must be a number in [0, 1]"))
            };
            Ok((get("best")?, get("challenger")?))
        };
        Ok(self.ask_json(prompt, "scores", &prompt::scores_schema(), read)?)
    }

    fn regenerate(
        &mut self,
        instruction: &str,
        dialogue: &[Turn],
        current: &[Candidate],
        challenger: &Spec,
    ) -> Result<Vec<Candidate>, BoxError> {
        let current_text: Vec<String> = current
            .iter()
            .map(|c| format!("{} ({:.2})", spec_text(&c.spec), c.prior))
            .collect();
        let prompt = format!(
            "Instruction: \"{instruction}\"\nDialogue so far:\n{}\nCurrent candidates: {}\nList up to 8 candidates consistent with everything the user said, with new priors in [0, 1].",
            Self::dialogue_text(dialogue),
            current_text.join("; ")
        );
        let mut out = self.ask_json(prompt, "candidates", &prompt::candidates_schema(), |v| {
            self.read_candidates(v)
        })?;
        // the queried challenger is always kept (paper §III-D)
        if !out.iter().any(|c| c.spec == *challenger) {
            out.push(Candidate {
                spec: challenger.clone(),
                prior: 0.3,
            });
        }
        Ok(out)
    }

    fn ground(&self, spec: &Spec) -> Option<Spec> {
        ground_spec(&self.vocab, spec)
    }
}
