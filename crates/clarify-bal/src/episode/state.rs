//! The episode as a state machine, one round of Algorithm 1 at a time, so a terminal or web
//! front end can stand in for the user: `next_prompt` says what the loop waits for (approval of
//! a plan, an answer to a question, or nothing: finished), `approve` and `give_answer` supply it.

use std::collections::{BTreeMap, VecDeque};
use std::time::Instant;

use clarify_logic::Spec;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{EpisodeConfig, EpisodeResult, StageTimings};
use crate::acquisition::{best_by_mean, choose_challenger, posterior_entropy};
use crate::error::BalError;
use crate::gp::{GaussianProcess, GpConfig, Hyperparameters, Observation, Prediction};
use crate::journal::{
    CandidateRecord, EndRecord, GpRecord, HeaderRecord, JOURNAL_VERSION, Journal, JournalContents,
    ObservationKind, ObservationRecord, QueryRecord, Record, RoundRecord, SpecRecord,
};
use crate::pool::{Origin, PoolEntry, build_pool, canonical_formula, checked_points};
use crate::stopping::{EntropyPlateau, EntropyScope, StopMode, StopReason};
use crate::traits::{
    Candidate, LanguageModule, LatentCodec, PlanSummary, Question, SpecPlanner, Turn,
};

/// What the episode waits for.
#[derive(Debug, Clone, PartialEq)]
pub enum Prompt {
    /// The user's verdict on the plan of φ_best ([`EpisodeState::current_plan`]).
    Approval {
        /// Round t.
        round: usize,
        /// φ_best.
        spec: Spec,
        /// Its canonical formula.
        formula: String,
    },
    /// An answer to a clarification question.
    Question {
        /// Round t.
        round: usize,
        /// The question Q_t.
        question: Question,
        /// φ_best.
        best: Spec,
        /// φ_query.
        challenger: Spec,
    },
    /// Nothing: the episode is over.
    Finished {
        /// Why.
        reason: StopReason,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    NeedRound,
    AwaitApproval,
    AwaitAnswer,
    Finished,
}

impl Phase {
    fn describe(self) -> &'static str {
        match self {
            Phase::NeedRound => "between rounds",
            Phase::AwaitApproval => "waiting for approval of a plan",
            Phase::AwaitAnswer => "waiting for an answer",
            Phase::Finished => "finished",
        }
    }
}

struct Query {
    spec: Spec,
    point: Vec<f64>,
    question: Question,
    record: QueryRecord,
}

/// What an answer changes, before it is committed.
struct AnswerOutcome {
    added: Vec<ObservationRecord>,
    turn: Turn,
    next: Vec<Candidate>,
    points: Vec<Vec<f64>>,
    /// The φ_best a read-back confirmed, if this answer was a confirmation.
    verified: Option<Spec>,
}

/// The round in progress.
struct RoundWork {
    gp: GaussianProcess,
    gp_record: GpRecord,
    best: SpecRecord,
    best_point: Vec<f64>,
    best_mean: f64,
    entropy: f64,
    pending_stop: Option<StopReason>,
    plan: Option<serde_json::Value>,
    plan_error: Option<String>,
    unplannable: Vec<SpecRecord>,
    approved: Option<bool>,
    query: Option<Query>,
    candidates: Vec<CandidateRecord>,
    timings: StageTimings,
}

/// One episode of Algorithm 1, driven step by step.
pub struct EpisodeState<L, C, P: SpecPlanner> {
    language: L,
    codec: C,
    planner: P,
    instruction: String,
    config: EpisodeConfig,
    candidates: Vec<Candidate>,
    candidate_points: Vec<Vec<f64>>,
    answers: Vec<ObservationRecord>,
    dialogue: Vec<Turn>,
    plateau: EntropyPlateau,
    round: usize,
    phase: Phase,
    work: Option<RoundWork>,
    /// The last plan, keyed by the formula it was made for (φ_best often stays put).
    plan: Option<(String, Result<P::Plan, String>)>,
    warm: Option<Hyperparameters>,
    timings: StageTimings,
    journal: Option<Journal>,
    replay: VecDeque<RoundRecord>,
    replay_final_approval: Option<bool>,
    replayed: usize,
    reason: Option<StopReason>,
    final_approval: Option<bool>,
    last_best: Option<SpecRecord>,
    last_round: Option<RoundRecord>,
    /// Whether the end record has been written.
    closed: bool,
    /// The next question reads φ_best back (an auto-stop is pending its confirmation).
    verify_next: bool,
    /// The φ_best the last read-back confirmed.
    verified: Option<Spec>,
    /// Formulas the planner failed on, with its error: the robot cannot act on them, so they
    /// are passed over for φ_best (and never planned twice).
    unplannable: BTreeMap<String, String>,
}

/// Readings φ_best may fall back past in one round when the planner fails on them; each try
/// costs a planner call, which can take the planner's whole time limit.
const MAX_PLAN_FALLBACKS: usize = 3;

/// Utility of φ_best after a read-back at or above which the answer counts as a confirmation.
const CONFIRMED_UTILITY: f64 = 0.75;

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Drops candidates with a non-finite prior, clamps priors to [0, 1] and removes repeats of a
/// formula (keeping the first, i.e. the better-ranked).
fn sanitise(candidates: Vec<Candidate>) -> Vec<Candidate> {
    let mut seen = std::collections::HashSet::new();
    candidates
        .into_iter()
        .filter(|c| c.prior.is_finite())
        .filter(|c| seen.insert(canonical_formula(&c.spec)))
        .map(|c| Candidate {
            prior: c.prior.clamp(0.0, 1.0),
            spec: c.spec,
        })
        .collect()
}

fn spec_record(spec: &Spec) -> SpecRecord {
    SpecRecord {
        formula: canonical_formula(spec),
        spec: spec.clone(),
    }
}

impl<L: LanguageModule, C: LatentCodec, P: SpecPlanner> EpisodeState<L, C, P> {
    /// Starts an episode: the language module proposes C_0 (Algorithm 1, line 1), which is
    /// encoded and journaled.
    pub fn new(
        mut language: L,
        codec: C,
        planner: P,
        instruction: &str,
        config: EpisodeConfig,
        journal: Option<Journal>,
    ) -> Result<Self, BalError> {
        config.validate()?;
        let t = Instant::now();
        let proposed = language
            .propose(instruction)
            .map_err(|source| BalError::Language {
                stage: "propose candidates",
                source,
            })?;
        let language_ms = ms(t);
        let candidates = sanitise(proposed);
        let mut state = Self::with_candidates(
            language,
            codec,
            planner,
            instruction,
            config,
            candidates,
            journal,
        )?;
        state.timings.language_ms += language_ms;
        Ok(state)
    }

    /// Continues the episode recorded in `previous` (see [`super::resume_episode`]): C_0 comes
    /// from the journal, and the recorded rounds are replayed as the loop reaches them.
    pub fn resume(
        mut language: L,
        codec: C,
        planner: P,
        previous: JournalContents,
        journal: Option<Journal>,
    ) -> Result<Self, BalError> {
        let header = previous.header;
        // C_0 comes from the journal, but the module must hear the instruction as it did the
        // first time (its grounding of decoded formulas reads the instruction), or the
        // replayed rounds would ask other questions. A failure here only loses that priming.
        let _ = language.propose(&header.instruction);
        let candidates = header
            .candidates
            .iter()
            .map(CandidateRecord::to_candidate)
            .collect();
        let mut state = Self::with_candidates(
            language,
            codec,
            planner,
            &header.instruction,
            header.config,
            candidates,
            journal,
        )?;
        state.replay = previous.rounds.into();
        state.replay_final_approval = previous.end.and_then(|e| e.approved);
        Ok(state)
    }

    fn with_candidates(
        language: L,
        codec: C,
        planner: P,
        instruction: &str,
        config: EpisodeConfig,
        candidates: Vec<Candidate>,
        journal: Option<Journal>,
    ) -> Result<Self, BalError> {
        config.validate()?;
        if candidates.is_empty() {
            return Err(BalError::NoCandidates {
                instruction: instruction.to_string(),
            });
        }
        let plateau = EntropyPlateau::new(config.patience, config.min_entropy_decrease);
        let mut state = EpisodeState {
            language,
            codec,
            planner,
            instruction: instruction.to_string(),
            config,
            candidates: Vec::new(),
            candidate_points: Vec::new(),
            answers: Vec::new(),
            dialogue: Vec::new(),
            plateau,
            round: 0,
            phase: Phase::NeedRound,
            work: None,
            plan: None,
            warm: None,
            timings: StageTimings::default(),
            journal,
            replay: VecDeque::new(),
            replay_final_approval: None,
            replayed: 0,
            reason: None,
            final_approval: None,
            last_best: None,
            last_round: None,
            closed: false,
            verify_next: false,
            verified: None,
            unplannable: BTreeMap::new(),
        };
        let mut t = StageTimings::default();
        state.candidate_points = state.encode(&candidates, &mut t)?;
        state.candidates = candidates;
        state.timings.add(&t);
        let header = Record::Header(HeaderRecord {
            version: JOURNAL_VERSION,
            instruction: state.instruction.clone(),
            config: state.config.clone(),
            candidates: state.candidates.iter().map(CandidateRecord::of).collect(),
        });
        state.journal_write(&header)?;
        Ok(state)
    }

    fn journal_write(&mut self, record: &Record) -> Result<(), BalError> {
        match self.journal.as_mut() {
            Some(j) => j.write(record),
            None => Ok(()),
        }
    }

    fn encode(
        &self,
        candidates: &[Candidate],
        t: &mut StageTimings,
    ) -> Result<Vec<Vec<f64>>, BalError> {
        let specs: Vec<Spec> = candidates.iter().map(|c| c.spec.clone()).collect();
        let start = Instant::now();
        let points = self
            .codec
            .encode(&specs)
            .map_err(|source| BalError::Codec {
                stage: "encode",
                source,
            })?;
        t.vae_ms += ms(start);
        checked_points(points, specs.len(), self.codec.dim())
    }

    /// What the episode waits for now, doing the next round's computation when needed.
    pub fn next_prompt(&mut self) -> Result<Prompt, BalError> {
        loop {
            match self.phase {
                Phase::NeedRound => self.begin_round()?,
                Phase::AwaitApproval => match self.replayed_approval() {
                    Some(v) => self.apply_approval(v)?,
                    None => return Ok(self.prompt()),
                },
                Phase::AwaitAnswer => match self.replayed_answer() {
                    Some(a) => self.apply_answer(&a)?,
                    None => return Ok(self.prompt()),
                },
                Phase::Finished => return Ok(self.prompt()),
            }
        }
    }

    fn prompt(&self) -> Prompt {
        match (self.phase, self.work.as_ref()) {
            (Phase::AwaitApproval, Some(w)) => Prompt::Approval {
                round: self.round,
                spec: w.best.spec.clone(),
                formula: w.best.formula.clone(),
            },
            (
                Phase::AwaitAnswer,
                Some(RoundWork {
                    query: Some(q),
                    best,
                    ..
                }),
            ) => Prompt::Question {
                round: self.round,
                question: q.question.clone(),
                best: best.spec.clone(),
                challenger: q.spec.clone(),
            },
            _ => Prompt::Finished {
                reason: self.reason.unwrap_or(StopReason::BudgetExhausted),
            },
        }
    }

    /// The user's verdict on the current plan; returns what the episode waits for next.
    pub fn approve(&mut self, approved: bool) -> Result<Prompt, BalError> {
        if self.phase != Phase::AwaitApproval {
            return Err(BalError::WrongPhase {
                operation: "approve a plan",
                phase: self.phase.describe(),
            });
        }
        // A live verdict ends any replay: the journal no longer describes this episode.
        self.diverge();
        self.apply_approval(approved)?;
        self.next_prompt()
    }

    /// The user's answer to the current question; returns what the episode waits for next.
    pub fn give_answer(&mut self, answer: &str) -> Result<Prompt, BalError> {
        if self.phase != Phase::AwaitAnswer {
            return Err(BalError::WrongPhase {
                operation: "answer a question",
                phase: self.phase.describe(),
            });
        }
        self.diverge();
        self.apply_answer(answer)?;
        self.next_prompt()
    }

    /// Whether the user should still be asked to approve the final plan (auto and budget modes).
    pub fn needs_final_approval(&self) -> bool {
        self.phase == Phase::Finished
            && self.config.stop != StopMode::Approval
            && self.final_approval.is_none()
            && self.current_plan().is_some()
    }

    /// Records the user's verdict on the final plan (auto and budget modes).
    pub fn record_final_approval(&mut self, approved: bool) -> Result<(), BalError> {
        if self.phase != Phase::Finished {
            return Err(BalError::WrongPhase {
                operation: "record the final verdict",
                phase: self.phase.describe(),
            });
        }
        self.final_approval = Some(approved);
        Ok(())
    }

    /// The plan of the current φ_best, if it has been planned and the planner succeeded.
    pub fn current_plan(&self) -> Option<&P::Plan> {
        let best = self
            .work
            .as_ref()
            .map(|w| &w.best)
            .or(self.last_best.as_ref())?;
        match &self.plan {
            Some((formula, Ok(plan))) if *formula == best.formula => Some(plan),
            _ => None,
        }
    }

    /// The current φ_best, once a round has been computed.
    pub fn current_best(&self) -> Option<&Spec> {
        self.work
            .as_ref()
            .map(|w| &w.best.spec)
            .or(self.last_best.as_ref().map(|b| &b.spec))
    }

    /// The utility posterior at each current candidate, under the model fitted this round
    /// (for front ends that show "what the robot thinks": mean and uncertainty per candidate);
    /// `None` before the first fit or after the episode ended.
    pub fn candidate_posterior(&self) -> Option<Vec<(&Candidate, Prediction)>> {
        let work = self.work.as_ref()?;
        let predictions = work.gp.predict(&self.candidate_points).ok()?;
        Some(self.candidates.iter().zip(predictions).collect())
    }

    /// The journal record of the last completed round (for a front end that shows the model's
    /// state: hyperparameters, α of the query, entropy, pool size).
    pub fn last_round(&self) -> Option<&RoundRecord> {
        self.last_round.as_ref()
    }

    /// The dialogue so far.
    pub fn dialogue(&self) -> &[Turn] {
        &self.dialogue
    }

    /// The current candidate set C_t.
    pub fn candidates(&self) -> &[Candidate] {
        &self.candidates
    }

    /// Round t (questions answered so far).
    pub fn round(&self) -> usize {
        self.round
    }

    /// The instruction I_0.
    pub fn instruction(&self) -> &str {
        &self.instruction
    }

    /// The configuration.
    pub fn config(&self) -> &EpisodeConfig {
        &self.config
    }

    /// Milliseconds per stage so far.
    pub fn timings(&self) -> &StageTimings {
        &self.timings
    }

    /// Whether the episode is over.
    pub fn is_finished(&self) -> bool {
        self.phase == Phase::Finished
    }

    fn observations(&self) -> Vec<Observation> {
        // Priors of the current candidates (replaced every round) plus every answer so far.
        let priors = self
            .candidates
            .iter()
            .zip(&self.candidate_points)
            .map(|(c, z)| Observation {
                point: z.clone(),
                value: c.prior,
                noise_var: self.config.prior_noise_var,
            });
        let answers = self.answers.iter().map(|o| Observation {
            point: o.point.clone(),
            value: o.value,
            noise_var: o.noise_var,
        });
        priors.chain(answers).collect()
    }

    fn round_seed(&self, salt: u64) -> u64 {
        self.config
            .seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add((self.round as u64) << 8 | salt)
    }

    /// Algorithm 1, lines 3–6: fit, φ_best, plan, stopping test.
    fn begin_round(&mut self) -> Result<(), BalError> {
        let mut timings = StageTimings::default();
        let t = Instant::now();
        let gp_config = GpConfig {
            seed: self.round_seed(1),
            ..self.config.gp.clone()
        };
        let gp = GaussianProcess::fit_warm(&self.observations(), &gp_config, self.warm.as_ref())?;
        let predictions = gp.predict(&self.candidate_points)?;
        let best_index = self
            .plannable_best(&predictions)
            .ok_or(BalError::NoCandidates {
                instruction: self.instruction.clone(),
            })?;
        let cov = gp.joint_covariance(&self.candidate_points)?;
        let m = self.candidate_points.len();
        let entropy = match self.config.entropy_scope {
            EntropyScope::Total => posterior_entropy(&cov, m),
            EntropyScope::PerCandidate => posterior_entropy(&cov, m) / m as f64,
        };
        timings.gp_ms += ms(t);
        self.warm = Some(gp.hyperparameters().clone());
        // A round recomputed after an error must not count its entropy twice.
        self.plateau.truncate(self.round);
        let plateau = self.plateau.observe(entropy);
        let best_spec = &self.candidates[best_index].spec;
        let confirmed = self
            .verified
            .as_ref()
            .is_some_and(|v| v == best_spec || self.language.same_task(v, best_spec));
        let pending_stop = if self.round >= self.config.budget {
            Some(StopReason::BudgetExhausted)
        } else if self.config.stop == StopMode::Auto && confirmed {
            // The read-back that a plateau triggered was confirmed, and φ_best is still it.
            Some(StopReason::EntropyPlateau)
        } else if self.config.stop == StopMode::Auto && plateau {
            // A plateau says the questions stopped teaching; before acting on φ_best the
            // loop reads it back once, and stops only on a confirmation of that reading.
            self.verify_next = true;
            None
        } else {
            None
        };
        let gp_record = GpRecord {
            hyperparameters: gp.hyperparameters().clone(),
            fit: gp.report().clone(),
            n_observations: gp.n_observations(),
            answer_noise: gp.observation_noise(self.config.answer_noise_var),
        };
        let best = &self.candidates[best_index];
        self.work = Some(RoundWork {
            gp,
            gp_record,
            best: spec_record(&best.spec),
            best_point: self.candidate_points[best_index].clone(),
            best_mean: predictions[best_index].mean,
            entropy,
            pending_stop,
            plan: None,
            plan_error: None,
            unplannable: Vec::new(),
            approved: None,
            query: None,
            candidates: self.candidates.iter().map(CandidateRecord::of).collect(),
            timings,
        });
        if self.config.stop == StopMode::Approval {
            self.plan_best_or_fall_back()?;
            if self.current_plan().is_some() {
                self.phase = Phase::AwaitApproval;
                return Ok(());
            }
        }
        self.after_verdict()
    }

    /// The candidate of highest posterior mean that is not known to be unplannable; the overall
    /// best when every candidate is (the episode must still name one).
    fn plannable_best(&self, predictions: &[Prediction]) -> Option<usize> {
        // The common case: nothing has failed to plan, so no candidate needs its formula.
        if self.unplannable.is_empty() {
            return best_by_mean(predictions);
        }
        let open: Vec<Prediction> = predictions
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let formula = canonical_formula(&self.candidates[i].spec);
                if self.unplannable.contains_key(&formula) {
                    Prediction {
                        mean: f64::NEG_INFINITY,
                        ..*p
                    }
                } else {
                    *p
                }
            })
            .collect();
        match best_by_mean(&open) {
            Some(i) if open[i].mean > f64::NEG_INFINITY => Some(i),
            _ => best_by_mean(predictions),
        }
    }

    /// Plans φ_best; when the planner fails, φ_best falls back to the next reading by
    /// posterior mean, up to [`MAX_PLAN_FALLBACKS`] times. A reading the robot cannot realise
    /// is no use to the user whatever its utility, and the user cannot answer their way out
    /// of it: LM+P gets the same benefit by planning down its ranked list.
    fn plan_best_or_fall_back(&mut self) -> Result<(), BalError> {
        self.plan_best()?;
        if self.current_plan().is_some() {
            return Ok(());
        }
        let Some(work) = self.work.as_ref() else {
            return Ok(());
        };
        let predictions = work.gp.predict(&self.candidate_points)?;
        for _ in 0..MAX_PLAN_FALLBACKS {
            if self.current_plan().is_some() {
                break;
            }
            // `plan_best` filed the failed φ_best as unplannable, so this is the next reading;
            // an unplannable one back means every candidate has failed.
            let Some(next) = self.plannable_best(&predictions) else {
                break;
            };
            let spec = &self.candidates[next].spec;
            let Some(work) = self.work.as_mut() else {
                break;
            };
            if self.unplannable.contains_key(&canonical_formula(spec)) {
                break;
            }
            work.unplannable.push(work.best.clone());
            work.best = spec_record(spec);
            work.best_point = self.candidate_points[next].clone();
            work.best_mean = predictions[next].mean;
            self.plan_best()?;
        }
        Ok(())
    }

    /// Plans φ_best (eq. 4) unless the cached plan is for the same formula or the planner
    /// already failed on it.
    fn plan_best(&mut self) -> Result<(), BalError> {
        let Some(work) = self.work.as_mut() else {
            return Ok(());
        };
        let cached = matches!(&self.plan, Some((f, _)) if *f == work.best.formula);
        if !cached {
            let result = match self.unplannable.get(&work.best.formula) {
                Some(e) => Err(e.clone()),
                None => {
                    let t = Instant::now();
                    let result = self
                        .planner
                        .plan(&work.best.spec)
                        .map_err(|e| e.to_string());
                    work.timings.planning_ms += ms(t);
                    if let Err(e) = &result {
                        self.unplannable
                            .insert(work.best.formula.clone(), e.clone());
                    }
                    result
                }
            };
            self.plan = Some((work.best.formula.clone(), result));
        }
        match &self.plan {
            Some((_, Ok(plan))) => {
                work.plan = Some(plan.summary());
                work.plan_error = None;
            }
            Some((_, Err(e))) => {
                work.plan = None;
                work.plan_error = Some(e.clone());
            }
            None => {}
        }
        Ok(())
    }

    fn apply_approval(&mut self, approved: bool) -> Result<(), BalError> {
        if let Some(w) = self.work.as_mut() {
            w.approved = Some(approved);
        }
        if approved {
            return self.finish(StopReason::Approved);
        }
        self.after_verdict()
    }

    /// The plan was not approved (or not asked about): stop if a test fired, else query.
    fn after_verdict(&mut self) -> Result<(), BalError> {
        match self.work.as_ref().and_then(|w| w.pending_stop) {
            Some(reason) => self.finish(reason),
            None => self.prepare_question(),
        }
    }

    /// Algorithm 1, lines 7–8: the challenger over Z_t and the question.
    fn prepare_question(&mut self) -> Result<(), BalError> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.round_seed(2));
        let Some(work) = self.work.as_mut() else {
            return Ok(());
        };
        let pairs: Vec<(Spec, Vec<f64>)> = self
            .candidates
            .iter()
            .zip(&self.candidate_points)
            .map(|(c, z)| (c.spec.clone(), z.clone()))
            .collect();
        let pool = build_pool(
            &pairs,
            &work.best_point,
            &self.codec,
            &self.language,
            &self.config.pool,
            &mut rng,
        )?;
        work.timings.vae_ms += pool.vae_ms;
        work.timings.language_ms += pool.language_ms;
        let t = Instant::now();
        let points: Vec<Vec<f64>> = pool.entries.iter().map(|e| e.point.clone()).collect();
        let predictions = work.gp.predict(&points)?;
        let noise = work.gp.observation_noise(self.config.answer_noise_var);
        let best_formula = work.best.formula.clone();
        let language = &self.language;
        let best_spec = &work.best.spec;
        // Samples were grounded when drawn; a candidate kept from an earlier round may since
        // have been ruled out by an answer, and asking about it again would repeat a question.
        let ruled_out = |e: &PoolEntry| {
            matches!(e.origin, Origin::Candidate(_)) && language.ground(&e.spec).is_none()
        };
        let twin =
            |e: &PoolEntry| e.formula == best_formula || language.same_task(best_spec, &e.spec);
        // Who may be the challenger, tier by tier: a reading the user can tell from φ_best;
        // else a twin of it; else φ_best itself, read back (a confirmation an answer can still
        // correct). A pending auto-stop asks for the read-back first.
        let contrast = |e: &PoolEntry| !twin(e) && !ruled_out(e);
        let twin_only = |e: &PoolEntry| twin(e) && !ruled_out(e);
        let read_back = |e: &PoolEntry| e.formula == best_formula;
        let tiers: [&dyn Fn(&PoolEntry) -> bool; 3] = if std::mem::take(&mut self.verify_next) {
            [&read_back, &contrast, &twin_only]
        } else {
            [&contrast, &twin_only, &read_back]
        };
        let choice = tiers.iter().find_map(|allowed| {
            choose_challenger(&predictions, noise, self.config.lambda, |i| {
                !allowed(&pool.entries[i])
            })
        });
        work.timings.gp_ms += ms(t);
        let Some(choice) = choice else {
            return self.finish(StopReason::NoChallenger);
        };
        let entry = &pool.entries[choice.index];
        let t = Instant::now();
        let question = self
            .language
            .ask(&work.best.spec, &entry.spec, &self.dialogue)
            .map_err(|source| BalError::Language {
                stage: "ask a question",
                source,
            })?;
        work.timings.language_ms += ms(t);
        work.query = Some(Query {
            spec: entry.spec.clone(),
            point: entry.point.clone(),
            question,
            record: QueryRecord {
                challenger: spec_record(&entry.spec),
                origin: entry.origin,
                alpha: choice.alpha,
                information_gain: choice.information_gain,
                mean: predictions[choice.index].mean,
                variance: predictions[choice.index].variance,
                pool_size: pool.entries.len(),
                pool: pool.stats,
            },
        });
        self.phase = Phase::AwaitAnswer;
        Ok(())
    }

    /// Algorithm 1, line 10: score the answer, add the observations, regenerate C_{t+1}. On an
    /// error nothing changes, so the front end can offer the same question again.
    fn apply_answer(&mut self, answer: &str) -> Result<(), BalError> {
        let Some(mut work) = self.work.take() else {
            return Err(BalError::WrongPhase {
                operation: "answer a question",
                phase: self.phase.describe(),
            });
        };
        match self.answer_outcome(&mut work, answer) {
            Ok(outcome) => self.commit_answer(work, outcome, answer),
            Err(e) => {
                self.work = Some(work);
                Err(e)
            }
        }
    }

    /// Everything the answer changes, computed without changing the state yet.
    fn answer_outcome(
        &mut self,
        work: &mut RoundWork,
        answer: &str,
    ) -> Result<AnswerOutcome, BalError> {
        let Some(query) = work.query.as_ref() else {
            return Err(BalError::WrongPhase {
                operation: "answer a question",
                phase: "without a question",
            });
        };
        let t = Instant::now();
        let (u_best, u_challenger) = self
            .language
            .score(&work.best.spec, &query.spec, &query.question, answer)
            .map_err(|source| BalError::Language {
                stage: "score an answer",
                source,
            })?;
        work.timings.language_ms += ms(t);
        if !u_best.is_finite() || !u_challenger.is_finite() {
            return Err(BalError::LanguageOutput {
                what: "utility",
                detail: format!("({u_best}, {u_challenger}) for answer {answer:?}"),
            });
        }
        let added = vec![
            ObservationRecord {
                formula: work.best.formula.clone(),
                value: u_best.clamp(0.0, 1.0),
                noise_var: self.config.answer_noise_var,
                kind: ObservationKind::Answer,
                point: work.best_point.clone(),
            },
            ObservationRecord {
                formula: query.record.challenger.formula.clone(),
                value: u_challenger.clamp(0.0, 1.0),
                noise_var: self.config.answer_noise_var,
                kind: ObservationKind::Answer,
                point: query.point.clone(),
            },
        ];
        let turn = Turn {
            question: query.question.clone(),
            answer: answer.to_string(),
        };
        let mut dialogue = self.dialogue.clone();
        dialogue.push(turn.clone());
        let t = Instant::now();
        let regenerated = self
            .language
            .regenerate(&self.instruction, &dialogue, &self.candidates, &query.spec)
            .map_err(|source| BalError::Language {
                stage: "regenerate candidates",
                source,
            })?;
        work.timings.language_ms += ms(t);
        let mut next = sanitise(regenerated);
        if next.is_empty() {
            // Keep asking about the old set rather than end on an empty regeneration.
            next = self.candidates.clone();
        }
        // The paper keeps the queried challenger in C_{t+1}; enforce it if the module forgot.
        let challenger_formula = &query.record.challenger.formula;
        if !next
            .iter()
            .any(|c| canonical_formula(&c.spec) == *challenger_formula)
        {
            next.push(Candidate {
                spec: query.spec.clone(),
                prior: u_challenger.clamp(0.0, 1.0),
            });
        }
        let points = self.encode(&next, &mut work.timings)?;
        // A read-back (the challenger is φ_best itself), whatever led to it, that the user
        // confirms is the loop's evidence that it has the task; with cumulative scores a
        // confirmation leaves φ_best consistent with everything said.
        let read_back = query.record.challenger.formula == work.best.formula;
        let verified = (read_back && u_best >= CONFIRMED_UTILITY).then(|| work.best.spec.clone());
        Ok(AnswerOutcome {
            added,
            turn,
            next,
            points,
            verified,
        })
    }

    fn commit_answer(
        &mut self,
        work: RoundWork,
        outcome: AnswerOutcome,
        answer: &str,
    ) -> Result<(), BalError> {
        let query = work
            .query
            .as_ref()
            .map(|q| (q.record.clone(), q.question.clone()));
        let record = RoundRecord {
            round: self.round,
            candidates: work.candidates.clone(),
            gp: work.gp_record.clone(),
            best: work.best.clone(),
            best_mean: work.best_mean,
            entropy: work.entropy,
            plan: work.plan.clone(),
            plan_error: work.plan_error.clone(),
            unplannable: work.unplannable.clone(),
            approved: work.approved,
            query: query.as_ref().map(|q| q.0.clone()),
            question: query.map(|q| q.1),
            answer: Some(answer.to_string()),
            observations: outcome.added.clone(),
            next_candidates: outcome.next.iter().map(CandidateRecord::of).collect(),
            timings: work.timings,
        };
        // A cumulative score reflects everything said so far, so it supersedes an older one for
        // the same formula instead of contradicting it in the GP.
        if self.language.cumulative_scores() {
            self.answers
                .retain(|o| !outcome.added.iter().any(|n| n.formula == o.formula));
        }
        self.answers.extend(outcome.added);
        self.dialogue.push(outcome.turn);
        self.timings.add(&work.timings);
        self.candidates = outcome.next;
        self.verified = outcome.verified;
        self.candidate_points = outcome.points;
        self.last_best = Some(work.best);
        self.round += 1;
        self.phase = Phase::NeedRound;
        let record = Record::Round(Box::new(record));
        let written = self.journal_write(&record);
        if let Record::Round(r) = record {
            self.last_round = Some(*r);
        }
        written
    }

    /// Ends the episode: plans φ̂ if it was not planned yet and journals the last round.
    fn finish(&mut self, reason: StopReason) -> Result<(), BalError> {
        self.plan_best_or_fall_back()?;
        if let Some(mut work) = self.work.take() {
            let record = RoundRecord {
                round: self.round,
                candidates: std::mem::take(&mut work.candidates),
                gp: work.gp_record.clone(),
                best: work.best.clone(),
                best_mean: work.best_mean,
                entropy: work.entropy,
                plan: work.plan.clone(),
                plan_error: work.plan_error.clone(),
                unplannable: std::mem::take(&mut work.unplannable),
                approved: work.approved,
                query: None,
                question: None,
                answer: None,
                observations: Vec::new(),
                next_candidates: Vec::new(),
                timings: work.timings,
            };
            let record = Record::Round(Box::new(record));
            self.journal_write(&record)?;
            if let Record::Round(r) = record {
                self.last_round = Some(*r);
            }
            self.timings.add(&work.timings);
            self.last_best = Some(work.best);
        }
        self.replay.clear();
        self.reason = Some(reason);
        self.phase = Phase::Finished;
        if self.config.stop != StopMode::Approval
            && let Some(v) = self.replay_final_approval.take()
        {
            self.final_approval = Some(v);
        }
        Ok(())
    }

    /// Stops replaying: from here on the journal being resumed no longer describes this run.
    fn diverge(&mut self) {
        self.replay.clear();
        self.replay_final_approval = None;
    }

    /// The recorded verdict for this round, if the journal being replayed has one.
    fn replayed_approval(&mut self) -> Option<bool> {
        let rec = self.replay.front()?;
        let work = self.work.as_ref()?;
        if rec.round == self.round
            && rec.best.formula == work.best.formula
            && let Some(v) = rec.approved
        {
            if v {
                self.replay.pop_front();
            }
            self.replayed += usize::from(v);
            return Some(v);
        }
        self.diverge();
        None
    }

    /// The recorded answer for this round, if the replayed journal asked the same question.
    fn replayed_answer(&mut self) -> Option<String> {
        let rec = self.replay.front()?;
        let work = self.work.as_ref()?;
        let query = work.query.as_ref()?;
        let same = rec.round == self.round
            && rec.best.formula == work.best.formula
            && rec.query.as_ref().map(|q| &q.challenger.formula)
                == Some(&query.record.challenger.formula)
            && rec.question.as_ref() == Some(&query.question);
        match (same, rec.answer.clone()) {
            (true, Some(answer)) => {
                self.replay.pop_front();
                self.replayed += 1;
                Some(answer)
            }
            _ => {
                self.diverge();
                None
            }
        }
    }

    /// Writes the journal's end record once the episode is finished (a front end that keeps
    /// the state around calls it; [`EpisodeState::into_result`] does it too). Writing it twice
    /// is a no-op.
    pub fn close_journal(&mut self) -> Result<(), BalError> {
        if self.phase != Phase::Finished {
            return Err(BalError::WrongPhase {
                operation: "close the journal",
                phase: self.phase.describe(),
            });
        }
        if self.closed {
            return Ok(());
        }
        let best = self.last_best.clone().ok_or(BalError::NoCandidates {
            instruction: self.instruction.clone(),
        })?;
        let reason = self.reason.unwrap_or(StopReason::BudgetExhausted);
        let end = Record::End(EndRecord {
            reason,
            spec: best,
            rounds: self.round,
            plan: self.current_plan().map(PlanSummary::summary),
            approved: if reason == StopReason::Approved {
                Some(true)
            } else {
                self.final_approval
            },
            timings: self.timings,
        });
        self.journal_write(&end)?;
        self.closed = true;
        Ok(())
    }

    /// Closes the journal and returns the result.
    pub fn into_result(mut self) -> Result<EpisodeResult<P::Plan>, BalError> {
        self.close_journal().map_err(|e| match e {
            BalError::WrongPhase { phase, .. } => BalError::WrongPhase {
                operation: "take the result",
                phase,
            },
            other => other,
        })?;
        let best = self.last_best.clone().ok_or(BalError::NoCandidates {
            instruction: self.instruction.clone(),
        })?;
        let reason = self.reason.unwrap_or(StopReason::BudgetExhausted);
        let (plan, plan_error) = match self.plan.take() {
            Some((formula, Ok(plan))) if formula == best.formula => (Some(plan), None),
            Some((formula, Err(e))) if formula == best.formula => (None, Some(e)),
            _ => (None, None),
        };
        Ok(EpisodeResult {
            spec: best.spec,
            formula: best.formula,
            plan,
            plan_error,
            rounds: self.round,
            dialogue: self.dialogue,
            reason,
            approved: if reason == StopReason::Approved {
                Some(true)
            } else {
                self.final_approval
            },
            timings: self.timings,
            entropy: self.plateau.history().to_vec(),
            replayed_rounds: self.replayed,
        })
    }
}
