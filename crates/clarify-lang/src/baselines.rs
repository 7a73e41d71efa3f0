//! The LM and LM+P baselines (paper §VII-B), offline: free-form clarification driven by the
//! offline module's own confidence — ask about the least certain slot of its candidate set,
//! stop when every slot is confident — with no GP and no latent pool, so that the difference
//! to BAL isolates the Bayesian part. LM then hands over a plan request made of waypoints (no
//! specification); LM+P hands the specification to the same planner BAL uses.

use clarify_bal::{BoxError, Candidate, LanguageModule, Question, Turn, User};
use clarify_logic::Spec;
use clarify_scene::Scene;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::aspects::{Aspects, Difference, differences};
use crate::offline::{OfflineConfig, OfflineLanguage};
use crate::question::{Contrast, open_question};

/// Which baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BaselineKind {
    /// Clarify, then plan directly (waypoints), without a specification.
    Lm,
    /// Clarify, then write a specification for the planner.
    Lmp,
}

/// One stop of a direct (LM) plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Waypoint {
    /// Referent id to go to.
    pub target: String,
    /// When to be there, in seconds (the middle of the window said), if any.
    pub time: Option<f64>,
    /// How long to stay, in seconds, if any.
    pub hold: Option<f64>,
}

/// What a baseline asks the planner for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PlanRequest {
    /// LM+P: a specification for the formal planner.
    Spec {
        /// The specification.
        spec: Spec,
    },
    /// LM: waypoints to visit in order, and referents the model meant to keep clear of (a
    /// direct trajectory builder may use them; nothing enforces them formally).
    Waypoints {
        /// Stops in order.
        stops: Vec<Waypoint>,
        /// Referents to keep clear of.
        keep_away: Vec<String>,
    },
}

/// When a baseline stops asking.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StopRule {
    /// Plan every round and stop when the user approves (the paper's main setting).
    Approval,
    /// Stop when the module is confident, then plan once (the paper's auto-stop).
    Auto,
}

/// Settings of a baseline run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaselineConfig {
    /// Most questions (the paper's B = 10).
    pub budget: usize,
    /// Stopping rule.
    pub stop: StopRule,
    /// A slot is confident when the best reading holds at least this share of its mass.
    pub confidence: f64,
    /// Seed for question phrasing.
    pub seed: u64,
}

impl Default for BaselineConfig {
    fn default() -> Self {
        BaselineConfig {
            budget: 10,
            stop: StopRule::Approval,
            confidence: 0.75,
            seed: 0,
        }
    }
}

/// The result of one baseline episode.
#[derive(Debug)]
pub struct BaselineOutcome<P> {
    /// Questions and answers.
    pub dialogue: Vec<Turn>,
    /// The final plan request.
    pub request: PlanRequest,
    /// The final specification the module believes in (what LM+P sends; LM keeps it private).
    pub spec: Spec,
    /// The final plan, if planning succeeded.
    pub plan: Option<P>,
    /// Number of clarification rounds.
    pub rounds: usize,
    /// Whether the user approved the final plan.
    pub approved: bool,
}

/// The step-wise policy behind both baselines.
pub struct SlotPolicy {
    lang: OfflineLanguage,
    instruction: String,
    candidates: Vec<Candidate>,
    confidence: f64,
    rng: ChaCha8Rng,
}

impl SlotPolicy {
    /// Starts from the instruction's candidate set.
    pub fn new(
        scene: &Scene,
        instruction: &str,
        config: &BaselineConfig,
    ) -> Result<Self, BoxError> {
        let offline = OfflineConfig {
            seed: config.seed,
            ..OfflineConfig::default()
        };
        let mut lang = OfflineLanguage::new(scene, offline);
        let candidates = lang.propose(instruction)?;
        Ok(SlotPolicy {
            lang,
            instruction: instruction.to_string(),
            candidates,
            confidence: config.confidence,
            rng: ChaCha8Rng::seed_from_u64(config.seed ^ 0x5107),
        })
    }

    /// The specification the module currently believes in.
    pub fn best(&self) -> &Spec {
        &self.candidates[0].spec
    }

    /// The current candidate set, best first.
    pub fn candidates(&self) -> &[Candidate] {
        &self.candidates
    }

    /// The plan request of a baseline for the current belief.
    pub fn request(&self, kind: BaselineKind) -> PlanRequest {
        match kind {
            BaselineKind::Lmp => PlanRequest::Spec {
                spec: self.best().clone(),
            },
            BaselineKind::Lm => waypoints(&Aspects::of(self.best(), self.lang.vocabulary())),
        }
    }

    /// The uncertain slots: for each difference from the best candidate, the best's share of
    /// the prior mass it and the readings differing there hold, least certain first.
    fn slots(&self) -> Vec<(f64, usize, Difference)> {
        let v = self.lang.vocabulary();
        let best = Aspects::of(self.best(), v);
        let p0 = self.candidates[0].prior.max(1e-9);
        let mut slots: Vec<(String, f64, usize, Difference)> = Vec::new();
        for (j, c) in self.candidates.iter().enumerate().skip(1) {
            let d = differences(&best, &Aspects::of(&c.spec, v)).remove(0);
            if d == Difference::Same {
                continue;
            }
            let key = format!("{d:?}");
            match slots.iter_mut().find(|s| s.0 == key) {
                Some(s) => s.1 += c.prior,
                None => slots.push((key, c.prior, j, d)),
            }
        }
        let mut out: Vec<(f64, usize, Difference)> = slots
            .into_iter()
            .map(|(_, mass, j, d)| (p0 / (p0 + mass), j, d))
            .collect();
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }

    /// Whether every slot is confident.
    pub fn confident(&self) -> bool {
        self.slots().first().is_none_or(|s| s.0 >= self.confidence)
    }

    /// The next question: about the least certain slot, or (when `open_if_confident`) an
    /// open question once every slot is confident; `None` when confident and not open.
    pub fn next_question(&mut self, round: usize, open_if_confident: bool) -> Option<Question> {
        let slots = self.slots();
        match slots.first() {
            Some((conf, j, _)) if *conf < self.confidence || !open_if_confident => {
                let best = self.best().clone();
                let other = self.candidates[*j].spec.clone();
                Some(self.lang.contrast(&best, &other, round).question)
            }
            _ if open_if_confident => {
                let c = open_question(&mut self.rng);
                self.lang_remember(c.clone());
                Some(c.question)
            }
            _ => None,
        }
    }

    fn lang_remember(&mut self, c: Contrast) {
        self.lang.remember(c);
    }

    /// Takes in the user's answer and rebuilds the candidate set under everything learned.
    pub fn observe(&mut self, question: &Question, answer: &str) -> Result<(), BoxError> {
        if let Some(c) = self.lang.contrast_of(question).cloned() {
            self.lang.learn_from(&c, answer);
        }
        let best = self.best().clone();
        let current = self.candidates.clone();
        let next = self
            .lang
            .regenerate(&self.instruction, &[], &current, &best)?;
        if !next.is_empty() {
            self.candidates = next;
        }
        Ok(())
    }
}

/// The waypoint plan for a task's aspects: goals in an order that respects every ordering,
/// with the middle of each window as its time.
fn waypoints(a: &Aspects) -> PlanRequest {
    let mut ids = a.goal_ids();
    if a.choice {
        ids.truncate(1);
    }
    let mut ordered: Vec<String> = Vec::new();
    while ordered.len() < ids.len() {
        let next = ids
            .iter()
            .find(|g| {
                !ordered.contains(g)
                    && a.before
                        .iter()
                        .all(|(e, l)| l != *g || ordered.contains(e) || !ids.contains(e))
            })
            .or_else(|| ids.iter().find(|g| !ordered.contains(g)))
            .cloned();
        match next {
            Some(g) => ordered.push(g),
            None => break,
        }
    }
    let stops = ordered
        .into_iter()
        .map(|g| {
            let info = a.goals.get(&g);
            Waypoint {
                time: info.and_then(|i| i.window).map(|w| (w.lo + w.hi) / 2.0),
                hold: info.and_then(|i| i.stay),
                target: g,
            }
        })
        .collect();
    PlanRequest::Waypoints {
        stops,
        keep_away: a.avoid.iter().cloned().collect(),
    }
}

/// Runs one baseline episode with a user and a planner callback (which turns a plan request
/// into the plan the user inspects).
pub fn run_baseline<P>(
    kind: BaselineKind,
    scene: &Scene,
    instruction: &str,
    user: &mut dyn User<P>,
    plan: &mut dyn FnMut(&PlanRequest) -> Result<P, BoxError>,
    config: &BaselineConfig,
) -> Result<BaselineOutcome<P>, BoxError> {
    let mut policy = SlotPolicy::new(scene, instruction, config)?;
    let mut dialogue: Vec<Turn> = Vec::new();
    let mut last: Option<P> = None;
    let mut approved = false;
    loop {
        let round = dialogue.len();
        if config.stop == StopRule::Approval {
            // a planner failure is a plan the user cannot approve
            last = plan(&policy.request(kind)).ok();
            if let Some(p) = &last
                && user.approves(p)?
            {
                approved = true;
                break;
            }
        }
        if round >= config.budget {
            break;
        }
        let open = config.stop == StopRule::Approval;
        let Some(question) = policy.next_question(round, open) else {
            break;
        };
        let answer = user.answer(&question, &dialogue)?;
        policy.observe(&question, &answer)?;
        dialogue.push(Turn { question, answer });
    }
    if config.stop == StopRule::Auto {
        last = plan(&policy.request(kind)).ok();
        if let Some(p) = &last {
            approved = user.approves(p)?;
        }
    }
    Ok(BaselineOutcome {
        rounds: dialogue.len(),
        dialogue,
        request: policy.request(kind),
        spec: policy.best().clone(),
        plan: last,
        approved,
    })
}

/// The LM baseline: clarification, then waypoints.
pub fn run_lm<P>(
    scene: &Scene,
    instruction: &str,
    user: &mut dyn User<P>,
    plan: &mut dyn FnMut(&PlanRequest) -> Result<P, BoxError>,
    config: &BaselineConfig,
) -> Result<BaselineOutcome<P>, BoxError> {
    run_baseline(BaselineKind::Lm, scene, instruction, user, plan, config)
}

/// The LM+P baseline: clarification, then a specification for the planner.
pub fn run_lmp<P>(
    scene: &Scene,
    instruction: &str,
    user: &mut dyn User<P>,
    plan: &mut dyn FnMut(&PlanRequest) -> Result<P, BoxError>,
    config: &BaselineConfig,
) -> Result<BaselineOutcome<P>, BoxError> {
    run_baseline(BaselineKind::Lmp, scene, instruction, user, plan, config)
}
