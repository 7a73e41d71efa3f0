//! The episode journal: one JSON object per line (a header, one record per completed round, an
//! end record), flushed line by line so a crashed episode leaves every answered round on disk.
//! A journal is enough to inspect an episode, to replay it (same backends and seed give the
//! same records, timings aside) and to resume it without asking answered questions again.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use clarify_logic::Spec;
use serde::{Deserialize, Serialize};

use crate::episode::{EpisodeConfig, StageTimings};
use crate::error::BalError;
use crate::gp::{FitReport, Hyperparameters};
use crate::pool::{Origin, PoolStats};
use crate::stopping::StopReason;
use crate::traits::{Candidate, Question};

/// Journal format version.
pub const JOURNAL_VERSION: u32 = 1;

/// A specification with its canonical text, as the journal shows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpecRecord {
    /// Canonical formula.
    pub formula: String,
    /// The structured specification (exact, for replay).
    pub spec: Spec,
}

/// A candidate with its prior.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateRecord {
    /// Canonical formula.
    pub formula: String,
    /// The language module's prior utility.
    pub prior: f64,
    /// The structured specification.
    pub spec: Spec,
}

impl CandidateRecord {
    /// The record of a candidate.
    pub fn of(c: &Candidate) -> Self {
        CandidateRecord {
            formula: crate::pool::canonical_formula(&c.spec),
            prior: c.prior,
            spec: c.spec.clone(),
        }
    }

    /// Back to a candidate.
    pub fn to_candidate(&self) -> Candidate {
        Candidate {
            spec: self.spec.clone(),
            prior: self.prior,
        }
    }
}

/// What kind of utility observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObservationKind {
    /// A language-model prior for a current candidate (replaced every round).
    Prior,
    /// A utility derived from the user's answer (accumulated).
    Answer,
}

/// One utility observation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObservationRecord {
    /// Canonical formula of the observed specification.
    pub formula: String,
    /// Observed utility.
    pub value: f64,
    /// Known extra noise variance.
    pub noise_var: f64,
    /// Prior or answer.
    pub kind: ObservationKind,
    /// Latent point.
    pub point: Vec<f64>,
}

/// The utility model of one round.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GpRecord {
    /// Fitted hyperparameters.
    pub hyperparameters: Hyperparameters,
    /// What the fit did.
    pub fit: FitReport,
    /// Observations it was fitted on.
    pub n_observations: usize,
    /// σ_n² of an answer observation (utility units²), the noise in eq. 3.
    pub answer_noise: f64,
}

/// The query chosen in a round.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QueryRecord {
    /// φ_query.
    pub challenger: SpecRecord,
    /// Where it came from in the pool.
    pub origin: Origin,
    /// α(z_query).
    pub alpha: f64,
    /// Its information gain.
    pub information_gain: f64,
    /// μ(z_query).
    pub mean: f64,
    /// σ²(z_query).
    pub variance: f64,
    /// Pool size |Z_t|.
    pub pool_size: usize,
    /// How the samples fared.
    pub pool: PoolStats,
}

/// One completed round.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoundRecord {
    /// Round index t (questions answered before it).
    pub round: usize,
    /// C_t with priors.
    pub candidates: Vec<CandidateRecord>,
    /// The fitted model.
    pub gp: GpRecord,
    /// φ_best and μ there.
    pub best: SpecRecord,
    /// μ(z_best).
    pub best_mean: f64,
    /// Posterior differential entropy over the candidates (in the configured scope).
    pub entropy: f64,
    /// The plan summary of φ_best, when it was planned this round.
    pub plan: Option<serde_json::Value>,
    /// The planner's error, when planning failed.
    pub plan_error: Option<String>,
    /// Readings that led this round (by posterior mean) but that the planner could not
    /// realise, so φ_best fell back past them; best first.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unplannable: Vec<SpecRecord>,
    /// The user's verdict on the plan, when asked.
    pub approved: Option<bool>,
    /// The query, when one was asked.
    pub query: Option<QueryRecord>,
    /// The question.
    pub question: Option<Question>,
    /// The answer.
    pub answer: Option<String>,
    /// Observations added by the answer.
    pub observations: Vec<ObservationRecord>,
    /// C_{t+1} as regenerated.
    pub next_candidates: Vec<CandidateRecord>,
    /// Milliseconds per stage in this round.
    pub timings: StageTimings,
}

/// The start of an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeaderRecord {
    /// Format version.
    pub version: u32,
    /// The user's instruction I_0.
    pub instruction: String,
    /// The configuration.
    pub config: EpisodeConfig,
    /// C_0 with priors.
    pub candidates: Vec<CandidateRecord>,
}

/// The end of an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EndRecord {
    /// Why it ended.
    pub reason: StopReason,
    /// φ̂.
    pub spec: SpecRecord,
    /// Questions answered.
    pub rounds: usize,
    /// Summary of the final plan.
    pub plan: Option<serde_json::Value>,
    /// The user's final verdict, when asked.
    pub approved: Option<bool>,
    /// Milliseconds per stage over the episode.
    pub timings: StageTimings,
}

/// One line of the journal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Record {
    /// The first line.
    Header(HeaderRecord),
    /// A completed round (boxed: it is much larger than the other records).
    Round(Box<RoundRecord>),
    /// The last line of a finished episode.
    End(EndRecord),
}

/// Writes records as JSON lines, flushing after each.
pub struct Journal {
    out: Box<dyn Write + Send>,
    name: String,
}

impl std::fmt::Debug for Journal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Journal({})", self.name)
    }
}

impl Journal {
    /// Creates (truncates) a journal file.
    pub fn create(path: &Path) -> Result<Self, BalError> {
        let file = File::create(path).map_err(|e| BalError::Journal {
            path: path.display().to_string(),
            message: format!("cannot create: {e}"),
        })?;
        Ok(Journal {
            out: Box::new(BufWriter::new(file)),
            name: path.display().to_string(),
        })
    }

    /// A journal onto any writer (a buffer in tests, a socket in a server).
    pub fn to_writer(out: impl Write + Send + 'static) -> Self {
        Journal {
            out: Box::new(out),
            name: "<writer>".to_string(),
        }
    }

    /// Appends one record and flushes it.
    pub fn write(&mut self, record: &Record) -> Result<(), BalError> {
        let line = serde_json::to_string(record).map_err(|e| BalError::Journal {
            path: self.name.clone(),
            message: format!("cannot serialise a record: {e}"),
        })?;
        writeln!(self.out, "{line}")
            .and_then(|_| self.out.flush())
            .map_err(|e| BalError::Journal {
                path: self.name.clone(),
                message: format!("cannot write: {e}"),
            })
    }
}

/// A journal read back: the header, the completed rounds and, if it finished, the end.
#[derive(Debug, Clone, PartialEq)]
pub struct JournalContents {
    /// The header.
    pub header: HeaderRecord,
    /// Completed rounds, in order.
    pub rounds: Vec<RoundRecord>,
    /// The end record of a finished episode.
    pub end: Option<EndRecord>,
}

/// Parses journal text. A final line without its newline that does not parse is taken as a
/// write cut short by a crash and dropped; any other bad line is an error naming its number.
pub fn parse_journal(text: &str, name: &str) -> Result<JournalContents, BalError> {
    let err = |line: usize, message: String| BalError::Journal {
        path: name.to_string(),
        message: format!("line {line}: {message}"),
    };
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let mut records = Vec::new();
    for (i, raw) in lines.iter().enumerate() {
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        match serde_json::from_str::<Record>(line) {
            Ok(r) => records.push(r),
            Err(_) if i + 1 == lines.len() && !raw.ends_with('\n') => break,
            Err(e) => return Err(err(i + 1, format!("not a journal record: {e}"))),
        }
    }
    let mut it = records.into_iter();
    let header = match it.next() {
        Some(Record::Header(h)) => h,
        Some(_) => return Err(err(1, "the first record must be the header".into())),
        None => return Err(err(1, "empty journal".into())),
    };
    if header.version != JOURNAL_VERSION {
        return Err(err(
            1,
            format!(
                "version {} is not the supported {JOURNAL_VERSION}",
                header.version
            ),
        ));
    }
    let mut rounds = Vec::new();
    let mut end = None;
    for (k, r) in it.enumerate() {
        match r {
            Record::Round(r) if end.is_none() => {
                if r.round != rounds.len() {
                    return Err(err(k + 2, format!("round {} out of order", r.round)));
                }
                rounds.push(*r)
            }
            Record::End(e) if end.is_none() => end = Some(e),
            _ => {
                return Err(err(
                    k + 2,
                    "record after the end, or a second header".into(),
                ));
            }
        }
    }
    Ok(JournalContents {
        header,
        rounds,
        end,
    })
}

/// Reads a journal file (see [`parse_journal`]).
pub fn read_journal(path: &Path) -> Result<JournalContents, BalError> {
    let text = std::fs::read_to_string(path).map_err(|e| BalError::Journal {
        path: path.display().to_string(),
        message: format!("cannot read: {e}"),
    })?;
    parse_journal(&text, &path.display().to_string())
}
