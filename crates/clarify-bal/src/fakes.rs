//! Small deterministic stand-ins for the traits, used by this crate's tests and benchmarks and
//! handy for front-end tests that need an episode without a VAE, an LLM or a planner.
//!
//! The world is a finite universe of LTL tasks over propositions `p0 … p{k−1}`: single goals
//! `F p_i`, pairs `F p_i & F p_j` and sequences `F (p_i & F p_j)`. A task's features are its
//! goals and its ordering; the utility of a task for a user is the Jaccard similarity of its
//! features with the user's true task, so answers are graded, as an LLM's scores would be.

use std::cell::RefCell;
use std::collections::{BTreeSet, HashMap};

use clarify_logic::Spec;
use clarify_logic::ltl::Ltl;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::pool::canonical_formula;
use crate::synthetic::SplitMix64;
use crate::traits::{
    BoxError, Candidate, LanguageModule, LatentCodec, PlanSummary, Question, SpecPlanner, Turn,
    User,
};

/// One task of the universe.
#[derive(Debug, Clone)]
struct Task {
    spec: Spec,
    features: BTreeSet<String>,
    point: Vec<f64>,
}

/// The finite task universe with a latent embedding in which similar tasks lie close.
#[derive(Debug, Clone)]
pub struct Universe {
    tasks: Vec<Task>,
    by_formula: HashMap<String, usize>,
    dim: usize,
}

/// A task before embedding: formula, goal propositions, ordering.
type RawTask = (Ltl, Vec<usize>, Option<(usize, usize)>);

fn eventually(a: Ltl) -> Ltl {
    Ltl::Finally(Box::new(a))
}

impl Universe {
    /// All single, pair and sequence tasks over `n_props` propositions, embedded in `dim`
    /// dimensions: a task's point is the sum of a random vector per goal and per ordering.
    pub fn new(n_props: usize, dim: usize, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut draw = |scale: f64| -> Vec<f64> {
            (0..dim)
                .map(|_| scale * Distribution::<f64>::sample(&StandardNormal, &mut rng))
                .collect::<Vec<f64>>()
        };
        let goal: Vec<Vec<f64>> = (0..n_props).map(|_| draw(0.6)).collect();
        let mut order: HashMap<(usize, usize), Vec<f64>> = HashMap::new();
        for i in 0..n_props {
            for j in 0..n_props {
                if i != j {
                    order.insert((i, j), draw(0.4));
                }
            }
        }
        let p = |i: usize| Ltl::prop(format!("p{i}"));
        let mut raw: Vec<RawTask> = Vec::new();
        for i in 0..n_props {
            raw.push((eventually(p(i)), vec![i], None));
        }
        for i in 0..n_props {
            for j in i + 1..n_props {
                raw.push((
                    Ltl::and(eventually(p(i)), eventually(p(j))),
                    vec![i, j],
                    None,
                ));
            }
        }
        for i in 0..n_props {
            for j in 0..n_props {
                if i != j {
                    raw.push((
                        eventually(Ltl::and(p(i), eventually(p(j)))),
                        vec![i, j],
                        Some((i, j)),
                    ));
                }
            }
        }
        let mut tasks = Vec::new();
        let mut by_formula = HashMap::new();
        for (ltl, goals, ord) in raw {
            let mut point = vec![0.0; dim];
            let mut features = BTreeSet::new();
            for g in &goals {
                features.insert(format!("goal:{g}"));
                for (v, d) in point.iter_mut().zip(&goal[*g]) {
                    *v += d;
                }
            }
            if let Some((i, j)) = ord {
                features.insert(format!("order:{i}<{j}"));
                for (v, d) in point.iter_mut().zip(&order[&(i, j)]) {
                    *v += d;
                }
            }
            let spec = Spec::Ltl(ltl);
            let formula = canonical_formula(&spec);
            by_formula.insert(formula.clone(), tasks.len());
            tasks.push(Task {
                spec,
                features,
                point,
            });
        }
        Universe {
            tasks,
            by_formula,
            dim,
        }
    }

    /// Number of tasks.
    pub fn len(&self) -> usize {
        self.tasks.len()
    }

    /// Whether the universe is empty.
    pub fn is_empty(&self) -> bool {
        self.tasks.is_empty()
    }

    /// The i-th task.
    pub fn spec(&self, i: usize) -> &Spec {
        &self.tasks[i].spec
    }

    /// The task with this canonical formula.
    pub fn find(&self, formula: &str) -> Option<&Spec> {
        self.by_formula.get(formula).map(|&i| &self.tasks[i].spec)
    }

    /// Jaccard similarity of two tasks' features (0 for a formula outside the universe).
    pub fn similarity(&self, a: &str, b: &str) -> f64 {
        match (self.by_formula.get(a), self.by_formula.get(b)) {
            (Some(&i), Some(&j)) => {
                let (fa, fb) = (&self.tasks[i].features, &self.tasks[j].features);
                let inter = fa.intersection(fb).count() as f64;
                let union = fa.union(fb).count() as f64;
                if union == 0.0 { 0.0 } else { inter / union }
            }
            _ => 0.0,
        }
    }
}

/// Encoder/decoder over the universe: encoding looks a task up, decoding returns the nearest
/// task (so every latent point decodes, as with a grammar-masked VAE).
#[derive(Debug, Clone)]
pub struct FakeCodec {
    universe: Universe,
}

impl FakeCodec {
    /// A codec over `universe`.
    pub fn new(universe: Universe) -> Self {
        FakeCodec { universe }
    }

    /// The universe it encodes.
    pub fn universe(&self) -> &Universe {
        &self.universe
    }
}

impl LatentCodec for FakeCodec {
    fn dim(&self) -> usize {
        self.universe.dim
    }

    fn encode(&self, specs: &[Spec]) -> Result<Vec<Vec<f64>>, BoxError> {
        specs
            .iter()
            .map(|s| {
                let f = canonical_formula(s);
                self.universe
                    .by_formula
                    .get(&f)
                    .map(|&i| self.universe.tasks[i].point.clone())
                    .ok_or_else(|| {
                        format!("fake codec cannot encode {f}: not in its universe").into()
                    })
            })
            .collect()
    }

    fn decode(&self, points: &[Vec<f64>]) -> Result<Vec<Option<Spec>>, BoxError> {
        Ok(points
            .iter()
            .map(|z| {
                self.universe
                    .tasks
                    .iter()
                    .map(|t| {
                        let d: f64 = t.point.iter().zip(z).map(|(a, b)| (a - b) * (a - b)).sum();
                        (d, t)
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(_, t)| t.spec.clone())
            })
            .collect())
    }
}

/// A codec whose every latent point decodes to its own formula (`F[0,T] reach(o_k)` with T and k
/// read off the coordinates) and which encodes by hashing the formula, for benchmarks that need
/// a pool of hundreds of distinct decoded points at negligible codec cost.
#[derive(Debug, Clone)]
pub struct HashCodec {
    /// Latent dimension.
    pub dim: usize,
}

impl LatentCodec for HashCodec {
    fn dim(&self) -> usize {
        self.dim
    }

    fn encode(&self, specs: &[Spec]) -> Result<Vec<Vec<f64>>, BoxError> {
        Ok(specs
            .iter()
            .map(|s| {
                let text = canonical_formula(s);
                let seed = text.bytes().fold(0xCBF2_9CE4_8422_2325u64, |h, b| {
                    (h ^ u64::from(b)).wrapping_mul(0x100_0000_01B3)
                });
                let mut r = SplitMix64::new(seed);
                (0..self.dim).map(|_| r.normal()).collect()
            })
            .collect())
    }

    fn decode(&self, points: &[Vec<f64>]) -> Result<Vec<Option<Spec>>, BoxError> {
        use clarify_logic::stl::ast::Formula;
        Ok(points
            .iter()
            .map(|z| {
                let horizon = (z.first().copied().unwrap_or(0.0).abs() * 1000.0).round() + 1.0;
                let object = (z.get(1).copied().unwrap_or(0.0).abs() * 1000.0).round() as usize;
                Some(Spec::Stl(Formula::eventually(
                    0.0,
                    horizon,
                    Formula::prop("reach", &format!("o{object}")),
                )))
            })
            .collect())
    }
}

/// Extracts the two «…»-quoted formulas of a fake question.
fn quoted(text: &str) -> Vec<String> {
    text.split('«')
        .skip(1)
        .filter_map(|s| s.split('»').next().map(str::to_string))
        .collect()
}

/// A language module over the universe: fixed initial candidates, questions that quote both
/// formulas, answers parsed from `best=U challenger=V`, and regeneration that keeps every
/// candidate and challenger with its latest utility as the new prior.
#[derive(Debug, Clone)]
pub struct FakeLanguage {
    initial: Vec<Candidate>,
    ungroundable: Vec<String>,
    learned: RefCell<HashMap<String, f64>>,
    /// Calls per role, for tests: propose, ask, score, regenerate.
    pub calls: [usize; 4],
}

impl FakeLanguage {
    /// A module that proposes `initial` and grounds everything except formulas mentioning one of
    /// `ungroundable` (proposition names the scene lacks).
    pub fn new(initial: Vec<Candidate>, ungroundable: Vec<String>) -> Self {
        FakeLanguage {
            initial,
            ungroundable,
            learned: RefCell::new(HashMap::new()),
            calls: [0; 4],
        }
    }
}

fn parse_utilities(answer: &str) -> Option<(f64, f64)> {
    let mut best = None;
    let mut challenger = None;
    for part in answer.split_whitespace() {
        if let Some(v) = part.strip_prefix("best=") {
            best = v.parse().ok();
        } else if let Some(v) = part.strip_prefix("challenger=") {
            challenger = v.parse().ok();
        }
    }
    Some((best?, challenger?))
}

impl LanguageModule for FakeLanguage {
    fn propose(&mut self, _instruction: &str) -> Result<Vec<Candidate>, BoxError> {
        self.calls[0] += 1;
        Ok(self.initial.clone())
    }

    fn ask(
        &mut self,
        best: &Spec,
        challenger: &Spec,
        _dialogue: &[Turn],
    ) -> Result<Question, BoxError> {
        self.calls[1] += 1;
        Ok(Question {
            text: format!(
                "Do you mean «{}» or «{}»?",
                canonical_formula(best),
                canonical_formula(challenger)
            ),
            attribute: "choice".to_string(),
        })
    }

    fn score(
        &mut self,
        best: &Spec,
        challenger: &Spec,
        _question: &Question,
        answer: &str,
    ) -> Result<(f64, f64), BoxError> {
        self.calls[2] += 1;
        let (u, v) = parse_utilities(answer)
            .ok_or_else(|| format!("fake language cannot read the answer {answer:?}"))?;
        let mut learned = self.learned.borrow_mut();
        learned.insert(canonical_formula(best), u);
        learned.insert(canonical_formula(challenger), v);
        Ok((u, v))
    }

    fn regenerate(
        &mut self,
        _instruction: &str,
        _dialogue: &[Turn],
        current: &[Candidate],
        challenger: &Spec,
    ) -> Result<Vec<Candidate>, BoxError> {
        self.calls[3] += 1;
        let learned = self.learned.borrow();
        let mut next: Vec<Candidate> = current.to_vec();
        next.push(Candidate {
            spec: challenger.clone(),
            prior: 0.5,
        });
        for c in &mut next {
            if let Some(u) = learned.get(&canonical_formula(&c.spec)) {
                c.prior = *u;
            }
        }
        next.sort_by(|a, b| b.prior.total_cmp(&a.prior));
        Ok(next)
    }

    fn ground(&self, spec: &Spec) -> Option<Spec> {
        let f = canonical_formula(spec);
        if self.ungroundable.iter().any(|p| f.contains(p.as_str())) {
            None
        } else {
            Some(spec.clone())
        }
    }
}

/// The plan of the fake planner: just the formula it was made for.
#[derive(Debug, Clone, PartialEq)]
pub struct FakePlan {
    /// Canonical formula planned.
    pub formula: String,
}

impl PlanSummary for FakePlan {
    fn feasible(&self) -> bool {
        true
    }

    fn summary(&self) -> serde_json::Value {
        serde_json::json!({ "feasible": true, "formula": self.formula })
    }
}

/// A planner that always succeeds, counting its calls; optionally failing on one formula.
#[derive(Debug, Clone, Default)]
pub struct FakePlanner {
    /// Number of `plan` calls.
    pub calls: usize,
    /// A canonical formula the planner reports as infeasible.
    pub fails_on: Option<String>,
}

impl SpecPlanner for FakePlanner {
    type Plan = FakePlan;

    fn plan(&mut self, spec: &Spec) -> Result<FakePlan, BoxError> {
        self.calls += 1;
        let formula = canonical_formula(spec);
        if self.fails_on.as_deref() == Some(formula.as_str()) {
            return Err(format!("fake planner: {formula} is infeasible").into());
        }
        Ok(FakePlan { formula })
    }
}

/// A simulated user with a true task: answers with the similarity of each quoted formula to
/// the truth, and approves exactly the plan of the true task.
#[derive(Debug, Clone)]
pub struct FakeUser {
    universe: Universe,
    truth: String,
    /// Questions answered.
    pub answered: usize,
    /// Plans judged.
    pub judged: usize,
}

impl FakeUser {
    /// A user who means `truth` (a canonical formula of the universe).
    pub fn new(universe: Universe, truth: &str) -> Self {
        FakeUser {
            universe,
            truth: truth.to_string(),
            answered: 0,
            judged: 0,
        }
    }
}

impl User<FakePlan> for FakeUser {
    fn answer(&mut self, question: &Question, _dialogue: &[Turn]) -> Result<String, BoxError> {
        self.answered += 1;
        let q = quoted(&question.text);
        let [best, challenger] = q.as_slice() else {
            return Err(format!("fake user cannot read the question {:?}", question.text).into());
        };
        Ok(format!(
            "best={:.3} challenger={:.3}",
            self.universe.similarity(best, &self.truth),
            self.universe.similarity(challenger, &self.truth)
        ))
    }

    fn approves(&mut self, plan: &FakePlan) -> Result<bool, BoxError> {
        self.judged += 1;
        Ok(plan.formula == self.truth)
    }
}

/// A user that must never be asked (replay of a complete journal); asking is an error.
#[derive(Debug, Clone, Default)]
pub struct SilentUser;

impl<P> User<P> for SilentUser {
    fn answer(&mut self, question: &Question, _dialogue: &[Turn]) -> Result<String, BoxError> {
        Err(format!("silent user was asked {:?}", question.text).into())
    }

    fn approves(&mut self, _plan: &P) -> Result<bool, BoxError> {
        Err("silent user was asked to approve a plan".into())
    }
}
