//! The LLM user proxy (paper §VII-A): a chat model conditioned on φ* that answers each question
//! about one aspect only; plans are judged by the integrator's exact check, as for the
//! rule-based user.

use clarify_bal::{BoxError, Question, Turn, User};
use clarify_logic::Spec;
use clarify_scene::task::spec_text;
use serde_json::Value;

use crate::llm::client::{LlmClient, Message};
use crate::llm::prompt;
use crate::users::Judge;
use crate::vocab::Vocabulary;

/// A simulated user played by a chat model.
pub struct LlmUser<P> {
    client: Box<dyn LlmClient>,
    system: String,
    judge: Judge<P>,
}

impl<P> LlmUser<P> {
    /// A proxy who means `truth` in the scene of `vocab`.
    pub fn new(
        vocab: &Vocabulary,
        truth: &Spec,
        client: Box<dyn LlmClient>,
        judge: Judge<P>,
    ) -> Self {
        let system = format!(
            "{}\nYou play a user who wants exactly this task: {}. Answer the robot's question truthfully, \
             about one aspect only, in one short sentence of everyday language; never write formulas or ids. \
             Answer with JSON {{\"answer\": \"...\"}}.",
            prompt::system(vocab),
            spec_text(truth)
        );
        LlmUser {
            client,
            system,
            judge,
        }
    }
}

impl<P> User<P> for LlmUser<P> {
    fn answer(&mut self, question: &Question, dialogue: &[Turn]) -> Result<String, BoxError> {
        let mut messages = Vec::new();
        for t in dialogue {
            messages.push(Message::user(t.question.text.clone()));
            messages.push(Message::assistant(format!(
                "{{\"answer\": {}}}",
                Value::String(t.answer.clone())
            )));
        }
        messages.push(Message::user(question.text.clone()));
        let reply =
            self.client
                .complete(&self.system, &messages, "answer", &prompt::answer_schema())?;
        let v: Value = serde_json::from_str(&reply)
            .map_err(|e| format!("the user proxy's reply is not JSON: {e}"))?;
        let answer = v
            .get("answer")
            .and_then(Value::as_str)
            .ok_or("the user proxy's reply has no `answer`")?;
        Ok(answer.to_string())
    }

    fn approves(&mut self, plan: &P) -> Result<bool, BoxError> {
        (self.judge)(plan)
    }
}
