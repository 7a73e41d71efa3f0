//! The offline language module: the embedded, deterministic default for the four roles of the
//! paper (propose, ask, score, regenerate) and for grounding decoded formulas, built from the
//! instruction analyser, candidate construction, question phrasing and the answer parser.

use clarify_bal::{BoxError, Candidate, LanguageModule, Question, Turn};
use clarify_logic::Spec;
use clarify_logic::ltl::Ltl;
use clarify_logic::stl::{Formula, Interval};
use clarify_scene::Scene;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::answer::{interpret, parse};
use crate::aspects::{Aspects, Difference, canonical, differences};
use crate::candidates::{CandidateConfig, build};
use crate::constraints::{Constraint, consistent, learn, utility};
use crate::error::LangError;
use crate::instruction::{Analysis, Role, analyse};
use crate::question::{Contrast, contrast};
use crate::vocab::{Logic, Vocabulary};

/// Settings of the offline module.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OfflineConfig {
    /// Seed for the choice of question phrasings.
    pub seed: u64,
    /// Candidate construction limits.
    pub candidates: CandidateConfig,
    /// Keep-clear questions asked before the module reads the whole task back instead: a plan
    /// that keeps clear of more than needed still does the task, so object-by-object
    /// keep-clear questions rarely find what sank a plan, while a read-back lets the user name
    /// it (a missing goal, a time, an order, or indeed something to stay away from). The
    /// default is none.
    pub keep_clear_questions: usize,
}

/// The offline language module, bound to one scene.
#[derive(Debug, Clone)]
pub struct OfflineLanguage {
    vocab: Vocabulary,
    config: OfflineConfig,
    instruction: String,
    analysis: Analysis,
    learned: Vec<Constraint>,
    asked: Vec<Contrast>,
}

impl OfflineLanguage {
    /// A module for this scene.
    pub fn new(scene: &Scene, config: OfflineConfig) -> Self {
        OfflineLanguage {
            vocab: Vocabulary::from_scene(scene),
            config,
            instruction: String::new(),
            analysis: Analysis::default(),
            learned: Vec::new(),
            asked: Vec::new(),
        }
    }

    /// The scene's vocabulary.
    pub fn vocabulary(&self) -> &Vocabulary {
        &self.vocab
    }

    /// Every constraint learned from the answers so far.
    pub fn learned(&self) -> &[Constraint] {
        &self.learned
    }

    /// The analysis of the current instruction.
    pub fn analysis(&self) -> &Analysis {
        &self.analysis
    }

    /// The contrast behind a question this module asked.
    pub fn contrast_of(&self, question: &Question) -> Option<&Contrast> {
        self.asked.iter().rev().find(|c| c.question == *question)
    }

    /// Records an answer's constraints without scoring (the baselines use this).
    pub fn learn_from(&mut self, contrast: &Contrast, answer: &str) -> Vec<Constraint> {
        let facts = parse(&self.vocab, answer);
        let taught = interpret(&self.vocab, contrast, &facts);
        for c in &taught {
            learn(&mut self.learned, c.clone());
        }
        taught
    }

    /// Remembers a contrast built elsewhere (an open question), so its answer can be read.
    pub fn remember(&mut self, contrast: Contrast) {
        self.asked.push(contrast);
    }

    /// Builds (and remembers) the question for a contrast of two formulas.
    pub fn contrast(&mut self, best: &Spec, challenger: &Spec, round: usize) -> Contrast {
        let (a, b) = (
            Aspects::of(best, &self.vocab),
            Aspects::of(challenger, &self.vocab),
        );
        let diffs = differences(&a, &b);
        let fresh = diffs
            .iter()
            .find(|d| !self.asked.iter().any(|c| c.difference == **d))
            .or(diffs.first())
            .cloned()
            .unwrap_or(Difference::Same);
        // See `OfflineConfig::keep_clear_questions`.
        let avoid_asked = self
            .asked
            .iter()
            .filter(|c| matches!(c.difference, Difference::Avoid { .. }))
            .count();
        let fresh = match fresh {
            Difference::Avoid { .. } if avoid_asked >= self.config.keep_clear_questions => {
                Difference::Same
            }
            d => d,
        };
        let seed = self.config.seed ^ (round as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let c = contrast(&self.vocab, &a, &b, fresh, &mut rng);
        self.asked.push(c.clone());
        c
    }

    /// Every referent a goal mention of the instruction may mean, and every goal an answer
    /// named; empty when the instruction names no goal at all.
    fn spoken_goals(&self) -> std::collections::BTreeSet<&str> {
        let mut out: std::collections::BTreeSet<&str> = self
            .analysis
            .mentions
            .iter()
            .filter(|m| m.role == Role::Goal)
            .flat_map(|m| m.matches.iter().map(|x| x.id.as_str()))
            .collect();
        if out.is_empty() {
            return out;
        }
        for c in &self.learned {
            if let Constraint::Goal { id, wanted: true } = c {
                out.insert(id.as_str());
            }
        }
        out
    }

    fn ensure_analysis(&mut self, instruction: &str) {
        if instruction != self.instruction {
            self.instruction = instruction.to_string();
            self.analysis = analyse(&self.vocab, instruction);
        }
    }
}

impl LanguageModule for OfflineLanguage {
    fn propose(&mut self, instruction: &str) -> Result<Vec<Candidate>, BoxError> {
        self.ensure_analysis(instruction);
        self.learned.clear();
        self.asked.clear();
        let c = build(
            &self.vocab,
            &self.analysis,
            &self.learned,
            self.config.candidates,
        );
        if c.is_empty() {
            return Err(Box::new(LangError::NothingGrounded {
                instruction: instruction.to_string(),
            }));
        }
        Ok(c)
    }

    fn ask(
        &mut self,
        best: &Spec,
        challenger: &Spec,
        dialogue: &[Turn],
    ) -> Result<Question, BoxError> {
        Ok(self.contrast(best, challenger, dialogue.len()).question)
    }

    fn score(
        &mut self,
        best: &Spec,
        challenger: &Spec,
        question: &Question,
        answer: &str,
    ) -> Result<(f64, f64), BoxError> {
        let c = match self.contrast_of(question) {
            Some(c) => c.clone(),
            None => self.contrast(best, challenger, self.asked.len()),
        };
        self.learn_from(&c, answer);
        let (a, b) = (
            Aspects::of(best, &self.vocab),
            Aspects::of(challenger, &self.vocab),
        );
        // Every answer so far, not only this one: a challenger that matches the aspect just
        // asked about but breaks an earlier answer is not a good reading.
        Ok((utility(&self.learned, &a), utility(&self.learned, &b)))
    }

    fn regenerate(
        &mut self,
        instruction: &str,
        _dialogue: &[Turn],
        current: &[Candidate],
        challenger: &Spec,
    ) -> Result<Vec<Candidate>, BoxError> {
        self.ensure_analysis(instruction);
        let mut out = build(
            &self.vocab,
            &self.analysis,
            &self.learned,
            self.config.candidates,
        );
        let mut keys: Vec<String> = out.iter().map(|c| canonical(&c.spec)).collect();
        for c in current {
            let a = Aspects::of(&c.spec, &self.vocab);
            if consistent(&self.learned, &a) && !keys.contains(&canonical(&c.spec)) {
                keys.push(canonical(&c.spec));
                out.push(Candidate {
                    spec: c.spec.clone(),
                    prior: (c.prior * 0.8).clamp(0.0, 1.0),
                });
            }
        }
        if !keys.contains(&canonical(challenger)) {
            let a = Aspects::of(challenger, &self.vocab);
            out.push(Candidate {
                spec: challenger.clone(),
                prior: utility(&self.learned, &a),
            });
        }
        out.sort_by(|a, b| b.prior.total_cmp(&a.prior));
        Ok(out)
    }

    fn ground(&self, spec: &Spec) -> Option<Spec> {
        // A decoded formula that contradicts an answer already given, or that sends the robot
        // to a place neither the instruction nor an answer spoke of, is not a reading of
        // what this user said: asking about it would spend a question on nothing.
        let grounded = ground_spec(&self.vocab, spec)?;
        // Nor one that says where the robot is before it moves (a place outside every temporal
        // operator): no instruction asks that, the robot never starts at a goal, and the VAE's
        // far-off samples decode to such run-on conjunctions.
        if places_at_start(&grounded) {
            return None;
        }
        let a = Aspects::of(&grounded, &self.vocab);
        let spoken = self.spoken_goals();
        let plausible = spoken.is_empty() || a.goals.keys().all(|g| spoken.contains(g.as_str()));
        // Nor one that drops a goal the instruction named: every goal mention must still be
        // served by one of the referents it may mean (and has not been ruled out).
        let ruled_out = |id: &str| {
            self.learned
                .iter()
                .any(|c| matches!(c, Constraint::Goal { id: g, wanted: false } if g == id))
        };
        // A goal an answer insisted on that no mention offered may be what a vague one meant.
        let offered: std::collections::BTreeSet<&str> = self
            .analysis
            .mentions
            .iter()
            .flat_map(|m| m.matches.iter().map(|x| x.id.as_str()))
            .collect();
        let insisted: Vec<&str> = self
            .learned
            .iter()
            .filter_map(|c| match c {
                Constraint::Goal { id, wanted: true } if !offered.contains(id.as_str()) => {
                    Some(id.as_str())
                }
                _ => None,
            })
            .collect();
        let keeps_goals = self
            .analysis
            .mentions
            .iter()
            .filter(|m| m.role == Role::Goal)
            .all(|m| {
                let open: Vec<&str> = m
                    .matches
                    .iter()
                    .map(|x| x.id.as_str())
                    .filter(|id| !ruled_out(id))
                    .collect();
                open.is_empty()
                    || open.iter().any(|id| a.goals.contains_key(*id))
                    || insisted.iter().any(|id| a.goals.contains_key(*id))
            });
        (plausible && keeps_goals && consistent(&self.learned, &a)).then_some(grounded)
    }

    fn same_task(&self, a: &Spec, b: &Spec) -> bool {
        let (x, y) = (Aspects::of(a, &self.vocab), Aspects::of(b, &self.vocab));
        differences(&x, &y).iter().all(|d| *d == Difference::Same)
    }

    fn cumulative_scores(&self) -> bool {
        true
    }
}

/// Checks a specification against the scene: every proposition names a referent the scene
/// admits in that role, at least one goal is reached, and every bound is snapped to the time
/// grid inside the horizon. `None` when it does not fit the scene.
pub fn ground_spec(vocab: &Vocabulary, spec: &Spec) -> Option<Spec> {
    let grounded = match (vocab.logic, spec) {
        (Logic::Ltl, Spec::Ltl(f)) => {
            let ok = f.props().iter().all(|p| vocab.get(p).is_some());
            ok.then(|| Spec::Ltl(f.clone()))?
        }
        (Logic::StlReach | Logic::StlAt, Spec::Stl(f)) => Spec::Stl(snap_stl(vocab, f)?),
        _ => return None,
    };
    let a = Aspects::of(&grounded, vocab);
    (!a.goals.is_empty()).then_some(grounded)
}

/// Whether `spec` requires the robot to be at a place at time 0: a positive place
/// proposition (LTL landmark, STL `at`/`reach`) outside every temporal operator (the right
/// side of an until counts as inside one).
pub fn places_at_start(spec: &Spec) -> bool {
    fn ltl(f: &Ltl) -> bool {
        match f {
            Ltl::Prop(_) => true,
            Ltl::True | Ltl::False | Ltl::Not(_) => false,
            Ltl::And(a, b) | Ltl::Or(a, b) | Ltl::Implies(a, b) | Ltl::Iff(a, b) => {
                ltl(a) || ltl(b)
            }
            Ltl::Next(_) | Ltl::Finally(_) | Ltl::Globally(_) => false,
            Ltl::Until(a, _) | Ltl::WeakUntil(a, _) => ltl(a),
            Ltl::Release(_, b) => ltl(b),
        }
    }
    fn stl(f: &Formula) -> bool {
        match f {
            Formula::Prop(p) => matches!(p.name.as_str(), "at" | "reach"),
            Formula::True | Formula::False | Formula::Pred(_) | Formula::Not(_) => false,
            Formula::And(parts) | Formula::Or(parts) => parts.iter().any(stl),
            Formula::Implies(a, b) | Formula::Iff(a, b) => stl(a) || stl(b),
            Formula::Next(_) | Formula::Eventually(..) | Formula::Always(..) => false,
            Formula::Until(_, a, _) => stl(a),
        }
    }
    match spec {
        Spec::Ltl(f) => ltl(f),
        Spec::Stl(f) => stl(f),
    }
}

/// Why a specification does not fit a scene, for repair prompts and error messages.
pub fn grounding_error(vocab: &Vocabulary, spec: &Spec) -> Option<String> {
    match (vocab.logic, spec) {
        (Logic::Ltl, Spec::Stl(_)) => {
            return Some("this scene needs an LTL formula over landmark ids".into());
        }
        (Logic::StlReach | Logic::StlAt, Spec::Ltl(_)) => {
            return Some("this scene needs an STL formula with time bounds".into());
        }
        (Logic::Ltl, Spec::Ltl(f)) => {
            if let Some(p) = f.props().into_iter().find(|p| vocab.get(p).is_none()) {
                return Some(format!("`{p}` is not a landmark id in this scene"));
            }
        }
        (_, Spec::Stl(f)) => {
            if let Some(p) = f.props().into_iter().find(|p| vocab.read_prop(p).is_none()) {
                return Some(format!("`{}` is not a proposition of this scene", p.key()));
            }
            let mut bad = None;
            f.visit(&mut |g| {
                if let Formula::Eventually(i, _) | Formula::Always(i, _) | Formula::Until(i, _, _) =
                    g
                    && i.lo > vocab.horizon + 1e-9
                {
                    bad = Some(format!(
                        "the bound {} lies past the horizon of {} s",
                        i.lo, vocab.horizon
                    ));
                }
            });
            if bad.is_some() {
                return bad;
            }
        }
    }
    if ground_spec(vocab, spec).is_none() {
        return Some("the formula reaches no goal".into());
    }
    None
}

fn snap_interval(vocab: &Vocabulary, i: &Interval) -> Option<Interval> {
    if i.lo > vocab.horizon + 1e-9 || i.lo > i.hi {
        return None;
    }
    let lo = vocab.snap(i.lo);
    let hi = vocab.snap(i.hi).max(lo);
    Some(Interval::new(lo, hi))
}

fn snap_stl(vocab: &Vocabulary, f: &Formula) -> Option<Formula> {
    let b = |x: &Formula| snap_stl(vocab, x).map(Box::new);
    Some(match f {
        Formula::Prop(p) => {
            vocab.read_prop(p)?;
            f.clone()
        }
        Formula::True | Formula::False | Formula::Pred(_) => f.clone(),
        Formula::Not(a) => Formula::Not(b(a)?),
        Formula::Next(a) => Formula::Next(b(a)?),
        Formula::And(v) => Formula::And(
            v.iter()
                .map(|x| snap_stl(vocab, x))
                .collect::<Option<_>>()?,
        ),
        Formula::Or(v) => Formula::Or(
            v.iter()
                .map(|x| snap_stl(vocab, x))
                .collect::<Option<_>>()?,
        ),
        Formula::Implies(x, y) => Formula::Implies(b(x)?, b(y)?),
        Formula::Iff(x, y) => Formula::Iff(b(x)?, b(y)?),
        Formula::Eventually(i, a) => Formula::Eventually(snap_interval(vocab, i)?, b(a)?),
        Formula::Always(i, a) => Formula::Always(snap_interval(vocab, i)?, b(a)?),
        Formula::Until(i, x, y) => Formula::Until(snap_interval(vocab, i)?, b(x)?, b(y)?),
    })
}

/// Whether an LTL formula is only propositions of the scene (used by the LLM grounding).
pub fn ltl_in_scene(vocab: &Vocabulary, f: &Ltl) -> bool {
    f.props().iter().all(|p| vocab.get(p).is_some())
}
