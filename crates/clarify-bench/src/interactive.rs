//! An episode driven by a person, one step at a time: the terminal dialogue (`clarify ask`) and
//! the web UI (`clarify serve`) both sit on [`Interactive`]. Every round is journaled as it
//! happens, so an interrupted dialogue can be resumed from its journal.

use std::path::PathBuf;
use std::sync::Arc;

use clarify_bal::{
    EpisodeConfig, EpisodeState, Journal, PlanSummary, Prompt, Question, StopReason, read_journal,
};
use clarify_lang::aspects::Aspects;
use clarify_lang::question::summary;
use clarify_lang::vocab::Vocabulary;
use clarify_lang::{OfflineConfig, OfflineLanguage};
use clarify_logic::Spec;
use clarify_scene::task::{always_feasible, generate_in, spec_text};
use clarify_scene::{Domain, Scene};
use serde_json::{Value, json};

use crate::BenchError;
use crate::pipeline::{Codec, ScenePlan, ScenePlanner, plan_options, scene_codec};

/// Settings of an interactive episode.
#[derive(Debug, Clone, PartialEq)]
pub struct InteractiveOptions {
    /// Language backend name (`offline` is the embedded default).
    pub language: String,
    /// Seed of every random choice.
    pub seed: u64,
    /// Question budget B.
    pub budget: usize,
    /// Journal file to write (JSON lines).
    pub journal: Option<PathBuf>,
    /// Journal of an earlier, unfinished dialogue to continue.
    pub resume: Option<PathBuf>,
}

impl Default for InteractiveOptions {
    fn default() -> Self {
        InteractiveOptions {
            language: "offline".into(),
            seed: 0,
            budget: 10,
            journal: None,
            resume: None,
        }
    }
}

/// What the episode waits for from the person.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// A verdict on the plan of the current best specification.
    Approval,
    /// An answer to this question.
    Asking(Question),
    /// Nothing: the episode is over.
    Done,
}

type State = EpisodeState<OfflineLanguage, Codec, ScenePlanner>;

/// One person-driven episode.
pub struct Interactive {
    scene: Arc<Scene>,
    vocab: Vocabulary,
    state: State,
    prompt: Prompt,
    approved: Option<bool>,
}

fn bal(e: clarify_bal::BalError) -> BenchError {
    BenchError::Episode(e.to_string())
}

impl Interactive {
    /// Starts (or, with `options.resume`, continues) an episode on `scene` for `instruction`.
    pub fn start(
        scene: Scene,
        instruction: &str,
        options: InteractiveOptions,
    ) -> Result<Self, BenchError> {
        if options.language != "offline" {
            return Err(BenchError::Episode(format!(
                "language backend '{}' is not available here; use --language offline",
                options.language
            )));
        }
        let scene = Arc::new(scene);
        let language = OfflineLanguage::new(&scene, OfflineConfig::default());
        let codec = scene_codec(&scene)?;
        let planner = ScenePlanner::new(scene.clone(), plan_options(options.seed));
        let previous = match &options.resume {
            Some(p) => Some(read_journal(p).map_err(bal)?),
            None => None,
        };
        let journal = match &options.journal {
            Some(p) => Some(Journal::create(p).map_err(bal)?),
            None => None,
        };
        let mut state = match previous {
            Some(prev) => {
                EpisodeState::resume(language, codec, planner, prev, journal).map_err(bal)?
            }
            None => {
                if instruction.trim().is_empty() {
                    return Err(BenchError::Episode(
                        "the instruction is empty: say what the robot should do".into(),
                    ));
                }
                let config = EpisodeConfig {
                    budget: options.budget,
                    seed: options.seed,
                    ..EpisodeConfig::default()
                };
                EpisodeState::new(language, codec, planner, instruction, config, journal)
                    .map_err(bal)?
            }
        };
        let prompt = state.next_prompt().map_err(bal)?;
        let vocab = Vocabulary::from_scene(&scene);
        let mut episode = Interactive {
            scene,
            vocab,
            state,
            prompt,
            approved: None,
        };
        episode.close_if_done()?;
        Ok(episode)
    }

    /// What the episode waits for.
    pub fn status(&self) -> Status {
        match &self.prompt {
            Prompt::Approval { .. } => Status::Approval,
            Prompt::Question { question, .. } => Status::Asking(question.clone()),
            Prompt::Finished { .. } => Status::Done,
        }
    }

    /// The instruction I_0.
    pub fn instruction(&self) -> &str {
        self.state.instruction()
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The person's answer to the current question.
    pub fn answer(&mut self, text: &str) -> Result<(), BenchError> {
        if !matches!(self.prompt, Prompt::Question { .. }) {
            return Err(BenchError::Episode(
                "no question is waiting for an answer".into(),
            ));
        }
        if text.trim().is_empty() {
            return Err(BenchError::Episode(
                "the answer is empty: type a reply to the question".into(),
            ));
        }
        self.prompt = self.state.give_answer(text).map_err(bal)?;
        self.close_if_done()
    }

    /// Journals the end of a finished episode (once no final verdict is pending), so the
    /// journal of a finished dialogue says so.
    fn close_if_done(&mut self) -> Result<(), BenchError> {
        if matches!(self.prompt, Prompt::Finished { .. }) && !self.state.needs_final_approval() {
            self.state.close_journal().map_err(bal)?;
        }
        Ok(())
    }

    /// The person's verdict on the current plan: approve it (ends the episode) or ask on.
    pub fn decide(&mut self, approve: bool) -> Result<(), BenchError> {
        match self.prompt {
            Prompt::Approval { .. } => {
                if approve && self.state.current_plan().is_none() {
                    return Err(BenchError::Episode(
                        "there is no feasible plan to approve yet".into(),
                    ));
                }
                self.approved = Some(approve);
                self.prompt = self.state.approve(approve).map_err(bal)?;
                self.close_if_done()
            }
            Prompt::Finished { .. } if self.state.needs_final_approval() => {
                self.approved = Some(approve);
                self.state.record_final_approval(approve).map_err(bal)?;
                self.close_if_done()
            }
            _ => Err(BenchError::Episode(
                "no plan is waiting for approval; answer the question first".into(),
            )),
        }
    }

    /// Approves the current plan.
    pub fn approve(&mut self) -> Result<(), BenchError> {
        self.decide(true)
    }

    /// The current best specification in plain words and as a formula.
    pub fn best_reading(&self) -> Option<(String, String)> {
        let spec = self.state.current_best()?;
        Some((self.words(spec), spec_text(spec)))
    }

    fn words(&self, spec: &Spec) -> String {
        summary(&self.vocab, &Aspects::of(spec, &self.vocab))
    }

    /// The plan of the current best specification, if it has one.
    pub fn current_plan(&self) -> Option<&ScenePlan> {
        self.state.current_plan()
    }

    /// The `n` candidates with the highest posterior mean: formula, mean, standard deviation.
    pub fn top_candidates(&self, n: usize) -> Vec<(String, f64, f64)> {
        let mut out: Vec<(String, f64, f64)> = match self.state.candidate_posterior() {
            Some(post) => post
                .into_iter()
                .map(|(c, p)| (spec_text(&c.spec), p.mean, p.variance.max(0.0).sqrt()))
                .collect(),
            // Before the first fit the language module's priors are all there is.
            None => self
                .state
                .candidates()
                .iter()
                .map(|c| (spec_text(&c.spec), c.prior, 0.0))
                .collect(),
        };
        out.sort_by(|a, b| b.1.total_cmp(&a.1));
        out.truncate(n);
        out
    }

    /// The current plan in one line.
    pub fn plan_line(&self) -> String {
        match self.state.current_plan() {
            Some(p) => plan_words(p),
            None => "no feasible plan for this reading yet".into(),
        }
    }

    /// A closing sentence for the end of the dialogue.
    pub fn closing_line(&self) -> String {
        let why = match &self.prompt {
            Prompt::Finished {
                reason: StopReason::Approved,
            } => "you approved the plan",
            Prompt::Finished {
                reason: StopReason::BudgetExhausted,
            } => "the question budget is spent",
            Prompt::Finished {
                reason: StopReason::EntropyPlateau,
            } => "further questions would teach little",
            Prompt::Finished {
                reason: StopReason::NoChallenger,
            } => "no other reading is left to ask about",
            _ => "the dialogue was interrupted",
        };
        match self.best_reading() {
            Some((words, spec)) => format!("Done ({why}). Final task: {words}\n  {spec}"),
            None => format!("Done ({why})."),
        }
    }

    /// The scene drawn with the current plan, as SVG.
    pub fn svg(&self) -> String {
        clarify_plan::planner::draw::svg(&self.scene, self.state.current_plan().map(|p| &p.0), None)
    }

    /// The rule-based simulated user's answer to the current question, for a person who knows
    /// the hidden specification `truth` (browser tests, demonstrations).
    pub fn simulated_answer(&self, truth: &str) -> Result<String, BenchError> {
        let Prompt::Question { question, .. } = &self.prompt else {
            return Err(BenchError::Episode(
                "no question is waiting for an answer".into(),
            ));
        };
        let spec = parse_spec(self.scene.domain, truth)?;
        let mut user: clarify_lang::users::RuleUser<ScenePlan> = clarify_lang::users::RuleUser::new(
            &self.scene,
            &spec,
            self.instruction().to_string(),
            clarify_lang::users::UserConfig {
                seed: self.state.round() as u64,
                noise: 0.0,
            },
            Box::new(|_| Ok(false)),
        );
        Ok(user.reply(question))
    }

    /// Everything a front end shows, as JSON (the web API's episode object).
    pub fn view(&self, id: &str) -> Value {
        let status = match self.status() {
            Status::Approval => "approval",
            Status::Asking(_) => "asking",
            Status::Done => "done",
        };
        let question = match &self.prompt {
            Prompt::Question { question, .. } => {
                json!({ "text": question.text, "attribute": question.attribute })
            }
            _ => Value::Null,
        };
        let dialogue: Vec<Value> = self
            .state
            .dialogue()
            .iter()
            .map(|t| json!({ "question": t.question.text, "answer": t.answer }))
            .collect();
        let best = self
            .best_reading()
            .map(|(words, spec)| json!({ "words": words, "spec": spec }))
            .unwrap_or(Value::Null);
        let candidates: Vec<Value> = self
            .top_candidates(6)
            .into_iter()
            .map(|(spec, mean, sd)| json!({ "spec": spec, "mean": mean, "sd": sd }))
            .collect();
        let plan = match self.state.current_plan() {
            Some(p) => {
                let s = p.summary();
                json!({ "feasible": p.feasible(), "planner": s["planner"], "robustness": s["robustness"], "summary": plan_words(p) })
            }
            None => {
                json!({ "feasible": false, "planner": "", "robustness": "-inf", "summary": "no feasible plan for this reading yet" })
            }
        };
        json!({
            "id": id,
            "scene": self.scene.name,
            "domain": self.scene.domain.name(),
            "instruction": self.instruction(),
            "status": status,
            "round": self.state.round(),
            "question": question,
            "dialogue": dialogue,
            "best": best,
            "candidates": candidates,
            "plan": plan,
            "approved": self.approved,
            "svg": self.svg(),
        })
    }
}

fn plan_words(p: &ScenePlan) -> String {
    use clarify_plan::planner::Trajectory;
    let plan = &p.0;
    match &plan.trajectory {
        Trajectory::Metric(m) => format!(
            "{} samples over {:.2} s by the {} planner, robustness {:.3}",
            m.times.len(),
            m.times.last().copied().unwrap_or(0.0),
            plan.planner,
            plan.robustness
        ),
        Trajectory::Graph(g) => format!("visit {} ({:.0} m)", g.names.join(" → "), g.length),
    }
}

/// Parses a specification in the logic of `domain` (LTL for City, STL elsewhere).
pub fn parse_spec(domain: Domain, text: &str) -> Result<Spec, BenchError> {
    match domain {
        Domain::City => clarify_logic::ltl::parse(text)
            .map(Spec::Ltl)
            .map_err(|e| BenchError::Episode(format!("bad LTL formula: {e}"))),
        _ => clarify_logic::stl::parse(text)
            .map(Spec::Stl)
            .map_err(|e| BenchError::Episode(format!("bad STL formula: {e}"))),
    }
}

/// The built-in scene names a front end offers.
pub fn builtin_scene_names() -> Vec<String> {
    let mut names = vec![
        "panda".to_string(),
        "panda:1".into(),
        "panda:2".into(),
        "school".into(),
        "factory".into(),
    ];
    names.extend(
        clarify_scene::city::map_names()
            .iter()
            .map(|m| format!("city:{m}")),
    );
    names
}

/// A scene from uploaded JSON, validated like a scene file.
pub fn scene_from_json(value: Value) -> Result<Scene, BenchError> {
    let text = value.to_string();
    Scene::from_json(&text, "uploaded scene").map_err(|e| BenchError::Episode(e.to_string()))
}

/// An example task in a built-in scene: its instruction and hidden specification.
pub fn example_task(scene_name: &str, seed: u64) -> Result<Value, BenchError> {
    let scene = clarify_scene::load(scene_name).map_err(|e| BenchError::Episode(e.to_string()))?;
    let (task, _) = generate_in(scene, None, seed, &mut always_feasible)
        .map_err(|e| BenchError::Episode(e.to_string()))?;
    Ok(
        json!({ "instruction": task.instruction, "truth": task.spec_text(), "family": task.family.name() }),
    )
}
