//! Algorithm 1 of the paper as a reusable loop: fit the utility model, take φ_best, plan it,
//! test for stopping, pick the challenger over the pool, ask, score the answer, regenerate the
//! candidates, repeat.
//!
//! Two ways to drive it: [`run_episode`] with a [`User`] (benchmarks, the simulated users), or
//! [`EpisodeState`] step by step (`next_prompt` → `approve` / `give_answer` → …) for front ends
//! where a person answers. Both journal every round; [`resume_episode`] and
//! [`EpisodeState::resume`] continue a crashed episode by replaying its recorded answers.

mod state;

use serde::{Deserialize, Serialize};

pub use state::{EpisodeState, Prompt};

use crate::error::BalError;
use crate::gp::{GpConfig, InputScaling};
use crate::journal::{Journal, JournalContents};
use crate::pool::PoolConfig;
use crate::stopping::{EntropyScope, StopMode, StopReason};
use crate::traits::{LanguageModule, LatentCodec, SpecPlanner, Turn, User};
use clarify_logic::Spec;

/// Settings of one episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeConfig {
    /// Question budget B.
    pub budget: usize,
    /// Weight λ of the utility bonus in eq. 3.
    pub lambda: f64,
    /// Stopping test besides the budget.
    pub stop: StopMode,
    /// Rounds without entropy decrease that trigger auto-stop.
    pub patience: usize,
    /// Smallest entropy decrease (nats) that counts as a decrease.
    pub min_entropy_decrease: f64,
    /// What the entropy test compares.
    pub entropy_scope: EntropyScope,
    /// How S_t is sampled.
    pub pool: PoolConfig,
    /// The utility model.
    pub gp: GpConfig,
    /// Noise variance of a language-model prior utility (utility units²).
    pub prior_noise_var: f64,
    /// Noise variance of an answer-derived utility (utility units²).
    pub answer_noise_var: f64,
    /// Seed of every random choice in the episode.
    pub seed: u64,
}

impl Default for EpisodeConfig {
    fn default() -> Self {
        EpisodeConfig {
            budget: 10,
            lambda: 1.0,
            stop: StopMode::Approval,
            patience: 2,
            min_entropy_decrease: 1e-3,
            entropy_scope: EntropyScope::Total,
            pool: PoolConfig::default(),
            gp: GpConfig {
                // The VAE latent prior is N(0, I): ±3 covers it, and a fixed box keeps the
                // lengthscales comparable from round to round as the data move.
                input_scaling: InputScaling::Box {
                    lower: -3.0,
                    upper: 3.0,
                },
                // Outputs are standardised, so a signal variance far below 1 says "it is all
                // noise": with a handful of noisy priors the likelihood likes that flat
                // reading, which erases the ranking the language module gave.
                outputscale_bounds: (0.25, 20.0),
                ..GpConfig::default()
            },
            prior_noise_var: 0.01,
            answer_noise_var: 0.0025,
            seed: 0,
        }
    }
}

impl EpisodeConfig {
    /// Checks the settings that would make the loop meaningless.
    pub fn validate(&self) -> Result<(), BalError> {
        let bad = |m: &str| Err(BalError::Config(m.to_string()));
        if !self.lambda.is_finite() {
            return bad("lambda must be finite");
        }
        if !(self.prior_noise_var >= 0.0 && self.answer_noise_var >= 0.0) {
            return bad("prior_noise_var and answer_noise_var must be ≥ 0");
        }
        if !(self.pool.local_radius >= 0.0 && self.pool.local_radius.is_finite()) {
            return bad("pool.local_radius must be finite and ≥ 0");
        }
        if self.stop == StopMode::Auto && self.patience == 0 {
            return bad("auto-stop needs patience ≥ 1");
        }
        Ok(())
    }
}

/// Wall-clock milliseconds per stage of the loop.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StageTimings {
    /// Language module: propose, ask, score, regenerate, ground.
    pub language_ms: f64,
    /// Latent codec: encode and decode.
    pub vae_ms: f64,
    /// Utility model: fit, predictions, acquisition, entropy.
    pub gp_ms: f64,
    /// Planner.
    pub planning_ms: f64,
}

impl StageTimings {
    /// Adds another set of timings to this one.
    pub fn add(&mut self, other: &StageTimings) {
        self.language_ms += other.language_ms;
        self.vae_ms += other.vae_ms;
        self.gp_ms += other.gp_ms;
        self.planning_ms += other.planning_ms;
    }

    /// All stages together.
    pub fn total_ms(&self) -> f64 {
        self.language_ms + self.vae_ms + self.gp_ms + self.planning_ms
    }
}

/// What an episode produced.
#[derive(Debug)]
pub struct EpisodeResult<P> {
    /// φ̂, the final best specification.
    pub spec: Spec,
    /// Its canonical formula.
    pub formula: String,
    /// ξ*, the plan of φ̂ (absent when the planner failed on it).
    pub plan: Option<P>,
    /// The planner's error on φ̂, if any.
    pub plan_error: Option<String>,
    /// Questions answered.
    pub rounds: usize,
    /// The dialogue.
    pub dialogue: Vec<Turn>,
    /// Why it stopped.
    pub reason: StopReason,
    /// The user's verdict on the final plan, where asked.
    pub approved: Option<bool>,
    /// Milliseconds per stage over the episode.
    pub timings: StageTimings,
    /// Posterior entropy over the candidates (in the configured scope), one per round.
    pub entropy: Vec<f64>,
    /// Rounds taken from a journal instead of asking (resume).
    pub replayed_rounds: usize,
}

/// Drives an episode to its end with `user` answering every prompt; in the auto and budget
/// modes the user is asked to approve the final plan once afterwards.
pub fn drive<L, C, P, U>(
    mut state: EpisodeState<L, C, P>,
    user: &mut U,
) -> Result<EpisodeResult<P::Plan>, BalError>
where
    L: LanguageModule,
    C: LatentCodec,
    P: SpecPlanner,
    U: User<P::Plan> + ?Sized,
{
    let mut prompt = state.next_prompt()?;
    loop {
        prompt = match prompt {
            Prompt::Approval { .. } => {
                let verdict = match state.current_plan() {
                    Some(plan) => user.approves(plan).map_err(|source| BalError::User {
                        stage: "approve",
                        source,
                    })?,
                    None => false,
                };
                state.approve(verdict)?
            }
            Prompt::Question { question, .. } => {
                let answer =
                    user.answer(&question, state.dialogue())
                        .map_err(|source| BalError::User {
                            stage: "answer",
                            source,
                        })?;
                state.give_answer(&answer)?
            }
            Prompt::Finished { .. } => break,
        };
    }
    if state.needs_final_approval()
        && let Some(plan) = state.current_plan()
    {
        let verdict = user.approves(plan).map_err(|source| BalError::User {
            stage: "approve",
            source,
        })?;
        state.record_final_approval(verdict)?;
    }
    state.into_result()
}

/// Runs Algorithm 1 for `instruction` from scratch.
pub fn run_episode<L, U, C, P>(
    language: &mut L,
    user: &mut U,
    codec: &C,
    planner: &mut P,
    instruction: &str,
    config: &EpisodeConfig,
    journal: Option<Journal>,
) -> Result<EpisodeResult<P::Plan>, BalError>
where
    L: LanguageModule + ?Sized,
    C: LatentCodec + ?Sized,
    P: SpecPlanner + ?Sized,
    U: User<P::Plan> + ?Sized,
{
    let state = EpisodeState::new(
        language,
        codec,
        planner,
        instruction,
        config.clone(),
        journal,
    )?;
    drive(state, user)
}

/// Continues the episode recorded in `previous`: its answered rounds are replayed (their
/// recorded answers and verdicts go in instead of asking), then the loop goes on live. With
/// deterministic backends the replayed rounds are identical to the recorded ones; where a
/// backend now answers differently, replay stops at that round and the user is asked.
pub fn resume_episode<L, U, C, P>(
    language: &mut L,
    user: &mut U,
    codec: &C,
    planner: &mut P,
    previous: JournalContents,
    journal: Option<Journal>,
) -> Result<EpisodeResult<P::Plan>, BalError>
where
    L: LanguageModule + ?Sized,
    C: LatentCodec + ?Sized,
    P: SpecPlanner + ?Sized,
    U: User<P::Plan> + ?Sized,
{
    let state = EpisodeState::resume(language, codec, planner, previous, journal)?;
    drive(state, user)
}
