//! What one finished benchmark episode leaves behind, and the method/stopping vocabulary.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::BenchError;

/// A clarification method compared in the benchmark (paper §V-C).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Bayesian active learning over specifications (ours, Algorithm 1).
    Bal,
    /// Free-form clarification, then a plan directly without a specification.
    Lm,
    /// Free-form clarification, then a specification handed to the same planner.
    Lmp,
}

impl Method {
    /// All methods in report order.
    pub const ALL: [Method; 3] = [Method::Bal, Method::Lm, Method::Lmp];

    /// The column title the paper uses.
    pub fn title(&self) -> &'static str {
        match self {
            Method::Bal => "BAL",
            Method::Lm => "LM",
            Method::Lmp => "LM+P",
        }
    }
}

impl FromStr for Method {
    type Err = BenchError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "bal" => Ok(Method::Bal),
            "lm" => Ok(Method::Lm),
            "lmp" | "lm+p" => Ok(Method::Lmp),
            _ => Err(BenchError::BadMethod(s.to_string())),
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Method::Bal => "bal",
            Method::Lm => "lm",
            Method::Lmp => "lmp",
        })
    }
}

/// How an episode decides it is done (paper §V-E and §VI).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StopMode {
    /// The user approves the planned trajectory when it satisfies φ*.
    Approval,
    /// The method decides itself (BAL: entropy plateau; baselines: their own confidence);
    /// the user only judges the final plan.
    Auto,
}

impl FromStr for StopMode {
    type Err = BenchError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "approval" => Ok(StopMode::Approval),
            "auto" => Ok(StopMode::Auto),
            _ => Err(BenchError::BadStopMode(s.to_string())),
        }
    }
}

impl fmt::Display for StopMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            StopMode::Approval => "approval",
            StopMode::Auto => "auto",
        })
    }
}

/// Wall time of one episode split by stage, in seconds (paper Fig. 3c).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimes {
    /// Language module calls (propose, ask, score, regenerate, ground).
    pub language_s: f64,
    /// VAE encode/decode.
    pub vae_s: f64,
    /// GP fit, acquisition and entropy.
    pub gp_s: f64,
    /// Planning.
    pub plan_s: f64,
    /// Everything, end to end.
    pub total_s: f64,
}

/// One question and answer as the report shows them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Exchange {
    /// The robot's question.
    pub question: String,
    /// The user's answer.
    pub answer: String,
}

/// The outcome of one benchmark episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Stable id: `domain-family-seed-method-stop`.
    pub id: String,
    /// Domain name.
    pub domain: String,
    /// Template family of φ*.
    pub family: String,
    /// Task seed.
    pub seed: u64,
    /// Method.
    pub method: Method,
    /// Stopping mode.
    pub stop: StopMode,
    /// Whether the final trajectory satisfies φ* (the paper's success).
    pub success: bool,
    /// Clarification rounds asked before the episode ended (first approval in approval mode).
    pub rounds: usize,
    /// The final specification (empty for LM, which plans without one).
    pub spec: String,
    /// The hidden ground truth φ*.
    pub truth: String,
    /// Per-stage wall time.
    pub times: StageTimes,
    /// Median non-language, non-planning overhead per round in milliseconds (BAL only).
    pub overhead_ms_per_round: f64,
    /// The dialogue.
    pub dialogue: Vec<Exchange>,
    /// Why the episode failed, when it failed for a reason other than a wrong answer.
    pub error: Option<String>,
}

impl EpisodeRecord {
    /// Whether the episode had a task at all: a seed whose generation found no feasible task
    /// leaves a record with no ground truth, which is no episode of any method and counts in
    /// no success rate.
    pub fn had_task(&self) -> bool {
        !self.truth.is_empty()
    }

    /// A record of an episode that has produced nothing yet (no success, no rounds), to be
    /// filled in with its outcome or its error.
    pub fn unfinished(
        domain: &str,
        family: &str,
        seed: u64,
        method: Method,
        stop: StopMode,
        truth: String,
    ) -> Self {
        EpisodeRecord {
            id: Self::make_id(domain, family, seed, method, stop),
            domain: domain.to_string(),
            family: family.to_string(),
            seed,
            method,
            stop,
            success: false,
            rounds: 0,
            spec: String::new(),
            truth,
            times: StageTimes::default(),
            overhead_ms_per_round: 0.0,
            dialogue: Vec::new(),
            error: None,
        }
    }

    /// The canonical id of an episode.
    pub fn make_id(
        domain: &str,
        family: &str,
        seed: u64,
        method: Method,
        stop: StopMode,
    ) -> String {
        format!("{domain}-{family}-{seed}-{method}-{stop}")
    }
}
