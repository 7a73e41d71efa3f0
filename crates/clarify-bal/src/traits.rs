//! The seams between the Bayesian loop and everything it drives. Implementations live in
//! clarify-lang (language modules, simulated users), clarify-vae (the latent codec) and
//! clarify-plan (planners); tests use fakes.

use clarify_logic::Spec;
use serde::{Deserialize, Serialize};

/// An error from a backend, kept opaque so this crate depends on no backend.
pub type BoxError = Box<dyn std::error::Error + Send + Sync>;

/// A candidate specification with the language module's prior utility in [0, 1].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// The grounded specification.
    pub spec: Spec,
    /// Prior utility estimate in [0, 1] (paper §III-C: the LLM initialises the model).
    pub prior: f64,
}

/// A clarification question and the attribute of the contrast it targets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Question {
    /// The question as the user reads it.
    pub text: String,
    /// What it asks about, e.g. `"object"`, `"time_window"`, `"order"`, `"avoid"`.
    pub attribute: String,
}

/// One exchange of the dialogue.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Turn {
    /// The robot's question.
    pub question: Question,
    /// The user's free-text answer.
    pub answer: String,
}

/// The four language roles of the paper (propose, verbalise, score, regenerate), bound to one
/// scene and instruction by whoever constructs it.
pub trait LanguageModule {
    /// Proposes the initial candidate set C_0 with prior utilities, best first.
    fn propose(&mut self, instruction: &str) -> Result<Vec<Candidate>, BoxError>;

    /// Turns the contrast φ_best vs φ_query into a question (paper §III-D).
    fn ask(
        &mut self,
        best: &Spec,
        challenger: &Spec,
        dialogue: &[Turn],
    ) -> Result<Question, BoxError>;

    /// Scores the user's answer into utilities in [0, 1] for (best, challenger).
    fn score(
        &mut self,
        best: &Spec,
        challenger: &Spec,
        question: &Question,
        answer: &str,
    ) -> Result<(f64, f64), BoxError>;

    /// Regenerates the candidate set C_{t+1} with new priors, keeping every constraint learned
    /// so far and the queried challenger.
    fn regenerate(
        &mut self,
        instruction: &str,
        dialogue: &[Turn],
        current: &[Candidate],
        challenger: &Spec,
    ) -> Result<Vec<Candidate>, BoxError>;

    /// Grounds a decoded specification in the scene: `None` if it names nothing real or is not
    /// a task this scene admits.
    fn ground(&self, spec: &Spec) -> Option<Spec>;

    /// Whether two different formulas describe the same task as far as a user could tell (a
    /// question contrasting them could not be answered), so the loop does not query one
    /// against the other. The default only treats identical formulas as the same.
    fn same_task(&self, a: &Spec, b: &Spec) -> bool {
        a == b
    }

    /// Whether [`LanguageModule::score`] conditions on everything the dialogue has taught (not
    /// only the last answer): then a new utility for a formula supersedes its older ones.
    fn cumulative_scores(&self) -> bool {
        false
    }
}

/// The user, real or simulated.
pub trait User<P> {
    /// Answers a clarification question in free text.
    fn answer(&mut self, question: &Question, dialogue: &[Turn]) -> Result<String, BoxError>;

    /// Whether the user approves the planned trajectory (the paper's stopping test).
    fn approves(&mut self, plan: &P) -> Result<bool, BoxError>;
}

/// The grammar VAE's encoder/decoder, bound to one scene's proposition vocabulary.
pub trait LatentCodec {
    /// Latent dimension d.
    fn dim(&self) -> usize;

    /// Encodes specifications to latent means, one vector of length `dim()` each.
    fn encode(&self, specs: &[Spec]) -> Result<Vec<Vec<f64>>, BoxError>;

    /// Decodes latent points (argmax decoding); `None` where the formula cannot be grounded.
    fn decode(&self, points: &[Vec<f64>]) -> Result<Vec<Option<Spec>>, BoxError>;
}

/// What the loop needs to know about a plan, for the journal and the stopping test.
pub trait PlanSummary {
    /// Whether the planner found a trajectory that satisfies the specification.
    fn feasible(&self) -> bool;

    /// A small JSON summary for the journal (robustness, planner, time, length).
    fn summary(&self) -> serde_json::Value;
}

/// A planner bound to one scene.
pub trait SpecPlanner {
    /// The plan type the user inspects.
    type Plan: PlanSummary;

    /// Plans a trajectory for `spec` (paper eq. 4).
    fn plan(&mut self, spec: &Spec) -> Result<Self::Plan, BoxError>;
}

// Forwarding impls, so the episode loop can own its backends (a server keeps them in boxes)
// or borrow them (`run_episode` takes `&mut` references).

impl<T: LanguageModule + ?Sized> LanguageModule for &mut T {
    fn propose(&mut self, instruction: &str) -> Result<Vec<Candidate>, BoxError> {
        (**self).propose(instruction)
    }
    fn ask(
        &mut self,
        best: &Spec,
        challenger: &Spec,
        dialogue: &[Turn],
    ) -> Result<Question, BoxError> {
        (**self).ask(best, challenger, dialogue)
    }
    fn score(
        &mut self,
        best: &Spec,
        challenger: &Spec,
        question: &Question,
        answer: &str,
    ) -> Result<(f64, f64), BoxError> {
        (**self).score(best, challenger, question, answer)
    }
    fn regenerate(
        &mut self,
        instruction: &str,
        dialogue: &[Turn],
        current: &[Candidate],
        challenger: &Spec,
    ) -> Result<Vec<Candidate>, BoxError> {
        (**self).regenerate(instruction, dialogue, current, challenger)
    }
    fn ground(&self, spec: &Spec) -> Option<Spec> {
        (**self).ground(spec)
    }
    fn same_task(&self, a: &Spec, b: &Spec) -> bool {
        (**self).same_task(a, b)
    }
    fn cumulative_scores(&self) -> bool {
        (**self).cumulative_scores()
    }
}

impl<T: LanguageModule + ?Sized> LanguageModule for Box<T> {
    fn propose(&mut self, instruction: &str) -> Result<Vec<Candidate>, BoxError> {
        (**self).propose(instruction)
    }
    fn ask(
        &mut self,
        best: &Spec,
        challenger: &Spec,
        dialogue: &[Turn],
    ) -> Result<Question, BoxError> {
        (**self).ask(best, challenger, dialogue)
    }
    fn score(
        &mut self,
        best: &Spec,
        challenger: &Spec,
        question: &Question,
        answer: &str,
    ) -> Result<(f64, f64), BoxError> {
        (**self).score(best, challenger, question, answer)
    }
    fn regenerate(
        &mut self,
        instruction: &str,
        dialogue: &[Turn],
        current: &[Candidate],
        challenger: &Spec,
    ) -> Result<Vec<Candidate>, BoxError> {
        (**self).regenerate(instruction, dialogue, current, challenger)
    }
    fn ground(&self, spec: &Spec) -> Option<Spec> {
        (**self).ground(spec)
    }
    fn same_task(&self, a: &Spec, b: &Spec) -> bool {
        (**self).same_task(a, b)
    }
    fn cumulative_scores(&self) -> bool {
        (**self).cumulative_scores()
    }
}

impl<P, T: User<P> + ?Sized> User<P> for &mut T {
    fn answer(&mut self, question: &Question, dialogue: &[Turn]) -> Result<String, BoxError> {
        (**self).answer(question, dialogue)
    }
    fn approves(&mut self, plan: &P) -> Result<bool, BoxError> {
        (**self).approves(plan)
    }
}

impl<T: LatentCodec + ?Sized> LatentCodec for &T {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn encode(&self, specs: &[Spec]) -> Result<Vec<Vec<f64>>, BoxError> {
        (**self).encode(specs)
    }
    fn decode(&self, points: &[Vec<f64>]) -> Result<Vec<Option<Spec>>, BoxError> {
        (**self).decode(points)
    }
}

impl<T: LatentCodec + ?Sized> LatentCodec for Box<T> {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn encode(&self, specs: &[Spec]) -> Result<Vec<Vec<f64>>, BoxError> {
        (**self).encode(specs)
    }
    fn decode(&self, points: &[Vec<f64>]) -> Result<Vec<Option<Spec>>, BoxError> {
        (**self).decode(points)
    }
}

impl<T: LatentCodec + ?Sized> LatentCodec for std::sync::Arc<T> {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn encode(&self, specs: &[Spec]) -> Result<Vec<Vec<f64>>, BoxError> {
        (**self).encode(specs)
    }
    fn decode(&self, points: &[Vec<f64>]) -> Result<Vec<Option<Spec>>, BoxError> {
        (**self).decode(points)
    }
}

impl<T: SpecPlanner + ?Sized> SpecPlanner for &mut T {
    type Plan = T::Plan;
    fn plan(&mut self, spec: &Spec) -> Result<Self::Plan, BoxError> {
        (**self).plan(spec)
    }
}

impl<T: SpecPlanner + ?Sized> SpecPlanner for Box<T> {
    type Plan = T::Plan;
    fn plan(&mut self, spec: &Spec) -> Result<Self::Plan, BoxError> {
        (**self).plan(spec)
    }
}
