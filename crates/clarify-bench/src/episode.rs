//! One benchmark episode: a generated task, a method (BAL, LM, LM+P), the rule-based user, and
//! the paper's success test (the final trajectory satisfies φ*).

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use clarify_bal::{EpisodeConfig, Journal, StopReason, read_journal, resume_episode, run_episode};
use clarify_lang::users::{RuleUser, UserConfig};
use clarify_lang::{OfflineConfig, OfflineLanguage};
use clarify_scene::task::{Task, spec_text};

use crate::BenchError;
use crate::pipeline::{Codec, ScenePlan, ScenePlanner, plan_options, satisfies, scene_codec};
use crate::record::{EpisodeRecord, Exchange, Method, StageTimes, StopMode};

/// Settings shared by every episode of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeSettings {
    /// Question budget B.
    pub budget: usize,
    /// Stopping mode.
    pub stop: StopMode,
    /// Probability that the simulated user answers an aspect wrongly.
    pub user_noise: f64,
}

impl Default for EpisodeSettings {
    fn default() -> Self {
        EpisodeSettings {
            budget: 10,
            stop: StopMode::Approval,
            user_noise: 0.0,
        }
    }
}

/// What a method produced on a task, before it becomes a record.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Whether the final trajectory satisfies φ*.
    pub success: bool,
    /// Questions asked.
    pub rounds: usize,
    /// Final specification (empty for LM).
    pub spec: String,
    /// The dialogue.
    pub dialogue: Vec<Exchange>,
    /// Stage times.
    pub times: StageTimes,
    /// Median Bayesian-core overhead per round (ms).
    pub overhead_ms_per_round: f64,
    /// The final plan, when there is one.
    pub plan: Option<ScenePlan>,
    /// Why the episode ended, in words.
    pub reason: String,
}

/// The simulated user of a task: answers from φ*, approves iff a plan satisfies φ*.
pub fn simulated_user(task: &Task, seed: u64, noise: f64) -> RuleUser<ScenePlan> {
    let scene = task.scene.clone();
    let truth = task.spec.clone();
    RuleUser::new(
        &task.scene,
        &task.spec,
        task.instruction.clone(),
        UserConfig { seed, noise },
        Box::new(move |plan: &ScenePlan| Ok(satisfies(&scene, &truth, &plan.0))),
    )
}

/// Runs BAL (Algorithm 1) on `task`; with a journal path, a journal left by an interrupted run
/// is resumed without asking its answered questions again.
pub fn run_bal(
    task: &Task,
    settings: &EpisodeSettings,
    journal: Option<&Path>,
) -> Result<Outcome, BenchError> {
    run_bal_with(task, settings, journal, scene_codec(&task.scene)?)
}

/// [`run_bal`] with a given latent codec (a freshly trained or test model).
pub fn run_bal_with(
    task: &Task,
    settings: &EpisodeSettings,
    journal: Option<&Path>,
    codec: Codec,
) -> Result<Outcome, BenchError> {
    let start = Instant::now();
    let scene = Arc::new(task.scene.clone());
    let mut language = OfflineLanguage::new(&scene, OfflineConfig::default());
    let mut planner = ScenePlanner::new(scene.clone(), plan_options(task.seed));
    let mut user = simulated_user(task, task.seed, settings.user_noise);
    let config = EpisodeConfig {
        budget: settings.budget,
        stop: match settings.stop {
            StopMode::Approval => clarify_bal::StopMode::Approval,
            StopMode::Auto => clarify_bal::StopMode::Auto,
        },
        seed: task.seed,
        ..EpisodeConfig::default()
    };
    let bal_err = |e: clarify_bal::BalError| BenchError::Internal(format!("BAL episode: {e}"));
    let previous = match journal {
        Some(p) if p.exists() => read_journal(p).ok().filter(|c| c.end.is_none()),
        _ => None,
    };
    let writer = match journal {
        Some(p) => Some(Journal::create(p).map_err(bal_err)?),
        None => None,
    };
    let result = match previous {
        Some(prev) => resume_episode(&mut language, &mut user, &codec, &mut planner, prev, writer),
        None => run_episode(
            &mut language,
            &mut user,
            &codec,
            &mut planner,
            &task.instruction,
            &config,
            writer,
        ),
    }
    .map_err(bal_err)?;
    let success = result
        .plan
        .as_ref()
        .is_some_and(|p| satisfies(&task.scene, &task.spec, &p.0));
    let t = &result.timings;
    let rounds = result.rounds.max(1);
    Ok(Outcome {
        success,
        rounds: result.rounds,
        spec: result.formula.clone(),
        dialogue: result
            .dialogue
            .iter()
            .map(|turn| Exchange {
                question: turn.question.text.clone(),
                answer: turn.answer.clone(),
            })
            .collect(),
        times: StageTimes {
            language_s: t.language_ms / 1e3,
            vae_s: t.vae_ms / 1e3,
            gp_s: t.gp_ms / 1e3,
            plan_s: t.planning_ms / 1e3,
            total_s: start.elapsed().as_secs_f64(),
        },
        overhead_ms_per_round: (t.vae_ms + t.gp_ms) / rounds as f64,
        plan: result.plan,
        reason: match result.reason {
            StopReason::Approved => "approved".into(),
            StopReason::BudgetExhausted => "budget exhausted".into(),
            StopReason::EntropyPlateau => "posterior entropy plateau".into(),
            StopReason::NoChallenger => "no challenger left".into(),
        },
    })
}

/// Runs `method` on `task` and turns the outcome (or the failure) into a record.
pub fn run_method(
    task: &Task,
    method: Method,
    settings: &EpisodeSettings,
    journal: Option<&Path>,
) -> EpisodeRecord {
    let outcome = match method {
        Method::Bal => run_bal(task, settings, journal),
        Method::Lm | Method::Lmp => crate::baseline::run_baseline(task, method, settings),
    };
    let base = EpisodeRecord::unfinished(
        task.domain.name(),
        task.family.name(),
        task.seed,
        method,
        settings.stop,
        spec_text(&task.spec),
    );
    match outcome {
        Ok(o) => EpisodeRecord {
            success: o.success,
            rounds: o.rounds,
            spec: o.spec,
            times: o.times,
            overhead_ms_per_round: o.overhead_ms_per_round,
            dialogue: o.dialogue,
            ..base
        },
        Err(e) => EpisodeRecord {
            error: Some(e.to_string()),
            ..base
        },
    }
}
