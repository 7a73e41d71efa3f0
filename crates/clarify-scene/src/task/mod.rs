//! Benchmark tasks: a ground-truth specification φ* from a template family, grounded in a
//! scene, and the ambiguous instruction a low-initiative user would give for it, with the
//! facts that instruction hides (paper §VII; TeLoGraF families, see `clarify_logic::templates`).
//!
//! Generation per seed (deterministic; same seed, same bytes):
//! 1. the scene: `panda:SEED`, a city map drawn by the seed, or the fixed site;
//! 2. the family (given, or TeLoGraF's 1:3:2:4 training mix) and an abstract template φ over
//!    slots, capped by the scene's supply of goals and obstacles;
//! 3. a grounding: distinct goal objects and obstacles drawn uniformly; φ* = φ renamed, with
//!    `reach` → `at` in the sites;
//! 4. the caller's feasibility callback (a planner, usually) may reject φ*; then 2–3 repeat;
//! 5. the ambiguity types: one primary type drawn uniformly from those the task allows, each
//!    other allowed type added with probability 0.4:
//!    * **referential** — one goal is named by a description that fits several objects;
//!    * **safety** — the avoidance constraints are left unsaid;
//!    * **preference** — timing and stays (STL), and where present the order of a sequence,
//!      precedences, alternatives of an `or`, or repetition, are left unsaid;
//! 6. the instruction, in varied phrasings, and the hidden facts it leaves out.
//!
//! [`GenerationStats`] counts every attempt and why it was rejected.

mod describe;
mod phrasing;
mod reach;
mod reading;

pub use describe::{Description, ambiguous, descriptions, precise};
pub use phrasing::seconds;
pub use reach::{reachable_in_time, top_speed};
pub use reading::{Core, Reading, Visit, read_ltl, read_stl};

use std::collections::BTreeMap;

use clarify_logic::Spec;
use clarify_logic::stl::{Formula, Prop};
use clarify_logic::templates::{self, Family, TemplateConfig, TemplateError};
use rand::Rng;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::error::SceneError;
use crate::model::{Domain, Scene, SceneObject};
use crate::{city, panda, sites};
use phrasing::{Naming, Omissions};

/// The three ambiguity types of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AmbiguityKind {
    /// The description fits several objects.
    Referential,
    /// A commonsense safety (avoidance) constraint is left unsaid.
    Safety,
    /// Timing, order or which goals are left unsaid.
    Preference,
}

impl AmbiguityKind {
    /// All kinds, in the paper's order.
    pub const ALL: [AmbiguityKind; 3] = [
        AmbiguityKind::Referential,
        AmbiguityKind::Safety,
        AmbiguityKind::Preference,
    ];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            AmbiguityKind::Referential => "referential",
            AmbiguityKind::Safety => "safety",
            AmbiguityKind::Preference => "preference",
        }
    }
}

/// One thing the instruction leaves out, and of which kind.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct HiddenFact {
    /// The ambiguity type this omission creates.
    pub kind: AmbiguityKind,
    /// What was left out, in words naming the grounded ids.
    pub fact: String,
}

impl std::fmt::Display for HiddenFact {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.kind.name(), self.fact)
    }
}

/// A generated benchmark task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Task {
    /// The domain.
    pub domain: Domain,
    /// The template family of φ*.
    pub family: Family,
    /// The seed it was generated from.
    pub seed: u64,
    /// The scene it is grounded in.
    pub scene: Scene,
    /// The ground truth φ*.
    pub spec: Spec,
    /// The ambiguous instruction.
    pub instruction: String,
    /// The ambiguity types present (sorted, no repeats).
    pub ambiguity: Vec<AmbiguityKind>,
    /// What the instruction leaves out.
    pub hidden: Vec<HiddenFact>,
    /// Template slot → grounded id.
    pub grounding: BTreeMap<String, String>,
}

impl Task {
    /// φ* in canonical text.
    pub fn spec_text(&self) -> String {
        spec_text(&self.spec)
    }
}

/// Canonical text of a specification.
pub fn spec_text(spec: &Spec) -> String {
    match spec {
        Spec::Stl(f) => f.to_string(),
        Spec::Ltl(f) => f.to_string(),
    }
}

/// Counts of generation attempts, for the rejection rates.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GenerationStats {
    /// Grounded candidates drawn.
    pub attempts: usize,
    /// Tasks returned.
    pub accepted: usize,
    /// Candidates the feasibility callback rejected.
    pub rejected_infeasible: usize,
    /// Candidates whose instruction would hide nothing (no ambiguity possible).
    pub rejected_unambiguous: usize,
}

impl GenerationStats {
    /// Fraction of attempts rejected by the feasibility callback.
    pub fn infeasible_rate(&self) -> f64 {
        ratio(self.rejected_infeasible, self.attempts)
    }

    /// Fraction of attempts rejected for having no ambiguity.
    pub fn unambiguous_rate(&self) -> f64 {
        ratio(self.rejected_unambiguous, self.attempts)
    }

    /// Adds another run's counts.
    pub fn absorb(&mut self, other: GenerationStats) {
        self.attempts += other.attempts;
        self.accepted += other.accepted;
        self.rejected_infeasible += other.rejected_infeasible;
        self.rejected_unambiguous += other.rejected_unambiguous;
    }
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 { 0.0 } else { a as f64 / b as f64 }
}

/// Why no task could be generated.
#[derive(Debug, Error)]
pub enum TaskError {
    /// The scene could not be built.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The template could not be sampled for this scene.
    #[error(transparent)]
    Template(#[from] TemplateError),
    /// Every attempt was rejected.
    #[error(
        "no {domain} task for seed {seed} after {attempts} attempts ({infeasible} infeasible); \
         try another seed or family, or loosen the feasibility check"
    )]
    Exhausted {
        /// Domain name.
        domain: &'static str,
        /// Seed.
        seed: u64,
        /// Attempts made.
        attempts: usize,
        /// Of which the callback rejected.
        infeasible: usize,
    },
}

/// Attempts per task before giving up.
pub const MAX_ATTEMPTS: usize = 200;

/// Accepts every specification (no planner check).
pub fn always_feasible(_: &Scene, _: &Spec) -> bool {
    true
}

/// The scene a task of `domain` with `seed` is grounded in.
pub fn scene_for(domain: Domain, seed: u64) -> Result<Scene, SceneError> {
    match domain {
        Domain::Panda => panda::generate(seed),
        Domain::School => sites::school(),
        Domain::Factory => sites::factory(),
        Domain::City => {
            let maps = city::map_names();
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xc17c);
            city::load(maps[rng.gen_range(0..maps.len())])
        }
    }
}

/// Generates one task; `feasible` may reject a grounded φ* (it is called once per attempt).
pub fn generate(
    domain: Domain,
    family: Option<Family>,
    seed: u64,
    feasible: &mut impl FnMut(&Scene, &Spec) -> bool,
) -> Result<(Task, GenerationStats), TaskError> {
    let scene = scene_for(domain, seed)?;
    generate_in(scene, family, seed, feasible)
}

/// Generates one task in a given scene (e.g. a scene file).
pub fn generate_in(
    scene: Scene,
    family: Option<Family>,
    seed: u64,
    feasible: &mut impl FnMut(&Scene, &Spec) -> bool,
) -> Result<(Task, GenerationStats), TaskError> {
    // Mix the domain in so equal seeds in different domains draw different templates.
    let domain_salt = scene.domain as u64 + 1;
    let mut rng = ChaCha8Rng::seed_from_u64(
        seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ domain_salt.wrapping_mul(0x7a5c_1d3b),
    );
    let family = family.unwrap_or_else(|| Family::sample_training_mix(&mut rng));
    let mut stats = GenerationStats::default();
    let config = template_config(&scene);
    for _ in 0..MAX_ATTEMPTS {
        stats.attempts += 1;
        let (abstract_spec, reading) = sample_abstract(&scene, family, &config, &mut rng)?;
        let grounding = draw_grounding(&scene, &reading, &mut rng);
        let spec = ground(&scene, &abstract_spec, &grounding);
        if !feasible(&scene, &spec) {
            stats.rejected_infeasible += 1;
            continue;
        }
        let reading = as_spoken(family, reading);
        let Some((instruction, hidden)) = instruct(&scene, &reading, &grounding, &mut rng) else {
            stats.rejected_unambiguous += 1;
            continue;
        };
        let mut ambiguity: Vec<AmbiguityKind> = hidden.iter().map(|h| h.kind).collect();
        ambiguity.sort_unstable();
        ambiguity.dedup();
        stats.accepted += 1;
        let task = Task {
            domain: scene.domain,
            family,
            seed,
            scene,
            spec,
            instruction,
            ambiguity,
            hidden,
            grounding,
        };
        return Ok((task, stats));
    }
    Err(TaskError::Exhausted {
        domain: scene.domain.name(),
        seed,
        attempts: stats.attempts,
        infeasible: stats.rejected_infeasible,
    })
}

/// Generates tasks for `count` consecutive seeds from `first_seed`, skipping seeds that
/// exhaust their attempts; returns the tasks and the summed statistics.
pub fn generate_many(
    domain: Domain,
    family: Option<Family>,
    first_seed: u64,
    count: usize,
    feasible: &mut impl FnMut(&Scene, &Spec) -> bool,
) -> Result<(Vec<Task>, GenerationStats), TaskError> {
    let mut tasks = Vec::with_capacity(count);
    let mut total = GenerationStats::default();
    for seed in first_seed..first_seed + count as u64 {
        match generate(domain, family, seed, feasible) {
            Ok((task, stats)) => {
                total.absorb(stats);
                tasks.push(task);
            }
            Err(TaskError::Exhausted {
                attempts,
                infeasible,
                ..
            }) => {
                total.attempts += attempts;
                total.rejected_infeasible += infeasible;
                total.rejected_unambiguous += attempts - infeasible;
            }
            Err(other) => return Err(other),
        }
    }
    Ok((tasks, total))
}

/// The template sampler configuration a scene supports.
pub fn template_config(scene: &Scene) -> TemplateConfig {
    let mut config = match scene.domain {
        Domain::Panda => TemplateConfig::panda(),
        Domain::City => TemplateConfig::city(),
        Domain::School | Domain::Factory => TemplateConfig::planar(scene.horizon_steps, scene.dt),
    };
    let goals = scene.goal_ids().len();
    config.max_goals = config.max_goals.min(goals);
    let obstacles = if scene.domain.is_graph() {
        // Avoided landmarks must be distinct from the goals.
        scene.objects.len().saturating_sub(config.max_goals)
    } else {
        scene.obstacle_ids().len()
    };
    config.max_obstacles = config.max_obstacles.min(obstacles);
    config
}

fn sample_abstract(
    scene: &Scene,
    family: Family,
    config: &TemplateConfig,
    rng: &mut impl Rng,
) -> Result<(Spec, Reading), TemplateError> {
    if scene.domain.is_graph() {
        let f = templates::sample_ltl(family, config, rng)?;
        let reading = read_ltl(&f);
        Ok((Spec::Ltl(f), reading))
    } else {
        let f = templates::sample_stl(family, config, rng)?;
        let whole = ((config.horizon_steps - 1) as f64 * config.dt * 1e9).round() / 1e9;
        let reading = read_stl(&f, whole);
        Ok((Spec::Stl(f), reading))
    }
}

fn draw_grounding(
    scene: &Scene,
    reading: &Reading,
    rng: &mut impl Rng,
) -> BTreeMap<String, String> {
    let mut goals: Vec<&str> = scene.goal_ids();
    goals.shuffle(rng);
    let goal_slots = reading.goal_slots();
    let mut map: BTreeMap<String, String> = goal_slots
        .iter()
        .zip(goals.iter())
        .map(|(s, id)| (s.clone(), (*id).to_string()))
        .collect();
    let used: Vec<String> = map.values().cloned().collect();
    let mut obstacles: Vec<&str> = scene
        .obstacle_ids()
        .into_iter()
        .filter(|id| !used.iter().any(|u| u == id))
        .collect();
    obstacles.shuffle(rng);
    for (slot, id) in reading.avoids.iter().zip(obstacles) {
        map.insert(slot.clone(), id.to_string());
    }
    map
}

fn ground(scene: &Scene, spec: &Spec, grounding: &BTreeMap<String, String>) -> Spec {
    match spec {
        Spec::Ltl(f) => Spec::Ltl(templates::ground_ltl(f, grounding)),
        Spec::Stl(f) => {
            let grounded = templates::ground_stl(f, grounding);
            let goal = scene.goal_predicate();
            Spec::Stl(if goal == "reach" {
                grounded
            } else {
                rename_predicate(&grounded, "reach", goal)
            })
        }
    }
}

/// Renames a predicate everywhere (`reach(x)` → `at(x)` for the sites).
pub fn rename_predicate(formula: &Formula, from: &str, to: &str) -> Formula {
    let mut map = BTreeMap::new();
    map.insert(from.to_string(), to.to_string());
    rename_with(formula, &map)
}

fn rename_with(f: &Formula, names: &BTreeMap<String, String>) -> Formula {
    let r = |g: &Formula| Box::new(rename_with(g, names));
    match f {
        Formula::Prop(p) => Formula::Prop(Prop {
            name: names
                .get(&p.name)
                .cloned()
                .unwrap_or_else(|| p.name.clone()),
            args: p.args.clone(),
        }),
        Formula::True | Formula::False | Formula::Pred(_) => f.clone(),
        Formula::Not(a) => Formula::Not(r(a)),
        Formula::Next(a) => Formula::Next(r(a)),
        Formula::And(v) => Formula::And(v.iter().map(|g| rename_with(g, names)).collect()),
        Formula::Or(v) => Formula::Or(v.iter().map(|g| rename_with(g, names)).collect()),
        Formula::Implies(a, b) => Formula::Implies(r(a), r(b)),
        Formula::Iff(a, b) => Formula::Iff(r(a), r(b)),
        Formula::Eventually(i, a) => Formula::Eventually(*i, r(a)),
        Formula::Always(i, a) => Formula::Always(*i, r(a)),
        Formula::Until(i, a, b) => Formula::Until(*i, r(a), r(b)),
    }
}

/// The sequential family's LTL "ordered visit" form reads as precedences; a person says it
/// as a sequence, so speak it as one.
fn as_spoken(family: Family, mut reading: Reading) -> Reading {
    if family != Family::Sequential || reading.befores.is_empty() {
        return reading;
    }
    let order = reading.goal_slots();
    reading.befores.clear();
    reading.core = vec![Core::Sequence(
        order
            .into_iter()
            .map(|slot| Visit {
                slot,
                window: None,
                stay: None,
                repeat: false,
            })
            .collect(),
    )];
    reading
}

/// What could be left out of this task, per ambiguity type.
struct Options {
    referential: Vec<(String, Description)>,
    safety: bool,
    timing: bool,
    order: bool,
    befores: bool,
    alternatives: bool,
    repeat: bool,
}

fn options(scene: &Scene, reading: &Reading, grounding: &BTreeMap<String, String>) -> Options {
    let pool = goal_pool(scene);
    let referential = reading
        .goal_slots()
        .into_iter()
        .filter_map(|slot| {
            let id = grounding.get(&slot)?;
            let object = scene.object(id)?;
            let options = ambiguous(scene, object, &pool);
            (!options.is_empty()).then(|| options.into_iter().map(move |d| (slot.clone(), d)))
        })
        .flatten()
        .collect();
    let mut timing = false;
    let mut order = false;
    let mut alternatives = false;
    let mut repeat = false;
    fn walk(c: &Core, t: &mut bool, o: &mut bool, a: &mut bool, r: &mut bool) {
        match c {
            Core::Visit(v) => {
                *t |= v.window.is_some() || v.stay.is_some();
                *r |= v.repeat;
            }
            Core::Sequence(vs) => {
                *o = true;
                *t |= vs.iter().any(|v| v.window.is_some() || v.stay.is_some());
            }
            Core::Tree { all, parts } => {
                *a |= !*all;
                parts.iter().for_each(|p| walk(p, t, o, a, r));
            }
        }
    }
    for c in &reading.core {
        walk(c, &mut timing, &mut order, &mut alternatives, &mut repeat);
    }
    Options {
        referential,
        safety: !reading.avoids.is_empty(),
        timing,
        order,
        befores: !reading.befores.is_empty(),
        alternatives,
        repeat,
    }
}

fn goal_pool(scene: &Scene) -> Vec<&SceneObject> {
    let ids = scene.goal_ids();
    scene
        .objects
        .iter()
        .filter(|o| ids.contains(&o.id.as_str()))
        .collect()
}

fn obstacle_pool(scene: &Scene) -> Vec<&SceneObject> {
    let ids = scene.obstacle_ids();
    scene
        .objects
        .iter()
        .filter(|o| ids.contains(&o.id.as_str()))
        .collect()
}

/// Chooses the ambiguity types, names every slot, and renders; `None` if nothing can be hidden.
fn instruct(
    scene: &Scene,
    reading: &Reading,
    grounding: &BTreeMap<String, String>,
    rng: &mut impl Rng,
) -> Option<(String, Vec<HiddenFact>)> {
    let opts = options(scene, reading, grounding);
    let preference = opts.timing || opts.order || opts.befores || opts.alternatives || opts.repeat;
    let mut allowed: Vec<AmbiguityKind> = Vec::new();
    if !opts.referential.is_empty() {
        allowed.push(AmbiguityKind::Referential);
    }
    if opts.safety {
        allowed.push(AmbiguityKind::Safety);
    }
    if preference {
        allowed.push(AmbiguityKind::Preference);
    }
    let primary = *allowed.get(rng.gen_range(0..allowed.len().max(1)))?;
    let chosen: Vec<AmbiguityKind> = allowed
        .iter()
        .copied()
        .filter(|k| *k == primary || rng.gen_bool(0.4))
        .collect();
    let mut omit = Omissions {
        avoids: chosen.contains(&AmbiguityKind::Safety),
        ..Omissions::default()
    };
    if chosen.contains(&AmbiguityKind::Preference) {
        omit.timing = opts.timing;
        let mut optional = Vec::new();
        if opts.order {
            optional.push(&mut omit.order);
        }
        if opts.befores {
            optional.push(&mut omit.befores);
        }
        if opts.alternatives {
            optional.push(&mut omit.alternatives);
        }
        if opts.repeat {
            optional.push(&mut omit.repeat);
        }
        let force =
            (!opts.timing && !optional.is_empty()).then(|| rng.gen_range(0..optional.len()));
        for (i, flag) in optional.into_iter().enumerate() {
            *flag = Some(i) == force || rng.gen_bool(0.5);
        }
        // Without the order the relative windows of a sequence cannot be said either.
        omit.timing |= omit.order;
    }
    let names = name_slots(scene, reading, grounding, &opts, &chosen, rng);
    let (text, hidden) = phrasing::render(scene.domain, reading, &names, omit, rng);
    (!hidden.is_empty()).then_some((text, hidden))
}

fn name_slots(
    scene: &Scene,
    reading: &Reading,
    grounding: &BTreeMap<String, String>,
    opts: &Options,
    chosen: &[AmbiguityKind],
    rng: &mut impl Rng,
) -> BTreeMap<String, Naming> {
    let vague = if chosen.contains(&AmbiguityKind::Referential) {
        opts.referential.choose(rng).cloned()
    } else {
        None
    };
    let goal_pool = goal_pool(scene);
    let obstacle_pool = obstacle_pool(scene);
    let slots = reading.goal_slots().into_iter().map(|s| (s, true));
    let avoid_slots = reading.avoids.iter().cloned().map(|s| (s, false));
    let mut names = BTreeMap::new();
    for (slot, is_goal) in slots.chain(avoid_slots) {
        let Some(object) = grounding.get(&slot).and_then(|id| scene.object(id)) else {
            continue;
        };
        let description = match &vague {
            Some((s, d)) if *s == slot => d.clone(),
            _ => {
                let pool = if is_goal { &goal_pool } else { &obstacle_pool };
                precise(scene, object, pool)
            }
        };
        let others = description
            .referents
            .iter()
            .filter(|r| **r != object.id)
            .cloned()
            .collect();
        names.insert(
            slot,
            Naming {
                phrase: description.phrase,
                id: object.id.clone(),
                others,
            },
        );
    }
    names
}

#[cfg(test)]
mod tests;
