//! The four task-template families (single-goal, multi-goal, sequential, partial-order) over
//! abstract proposition slots, and seeded random sampling from them.
//!
//! The STL sampler mirrors TeLoGraF's generators (`generate_scene_v1.py`,
//! `generate_panda_scene.py`; see `shared/reference/telograf-templates.md`); the LTL sampler maps
//! Lang2LTL's pattern classes onto the same four families for the City domain.
//!
//! # Slots
//! Formulas are written over *slots*, not scene objects: goal slots `g0, g1, …` and obstacle
//! slots `o0, o1, …` ([`goal_slot`], [`obstacle_slot`]). In STL a goal slot appears as
//! `reach(gI)` and an obstacle slot as `avoid(oJ)`; in LTL the slots are the bare propositions
//! `gI`, `oJ`. [`ground_stl`] / [`ground_ltl`] rename slots to grounded ids (object, region or
//! landmark ids) with a map, so one abstract formula can be grounded in many scenes.
//! Slot numbers are dense and follow the template: in the sequential family `g0` is visited
//! first, `g1` second, and so on; in the partial family `g0..g4` are TeLoGraF's letters `A..E`.
//!
//! # Proposition meaning (fixed project-wide; robustness lives in `clarify-scene`)
//! `reach(x)` is positive inside x; `avoid(x)` is positive outside x (it is the negation of
//! being inside), so an obstacle term is `G[0,T] avoid(o)` — TeLoGraF's `G ¬R_obs`.
//!
//! # Time
//! Bounds are drawn as integer ticks exactly as TeLoGraF draws them and written in seconds
//! (`ticks · dt`). TeLoGraF evaluates `F/G[ts,te]` over the Python slice `s[t+ts : t+te]`, i.e.
//! the closed window `[ts, te − 1]`; we write that closed window, so `F[ta,tb)` in TeLoGraF's
//! code becomes `F[ta·dt, (tb−1)·dt]` here and the whole horizon `(0, nt)` becomes
//! `[0, (nt−1)·dt]`. Every bound is therefore a multiple of `dt` inside the planning horizon;
//! nested (sequential) windows are relative, as in TeLoGraF.

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use rand::Rng;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::ltl::Ltl;
use crate::stl::{Formula, Prop};

/// The four template families of TeLoGraF (paper names; code `stl_type_i = 0..3`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    /// Reach one goal in a time window (optionally stay there), avoiding obstacles.
    Single,
    /// Reach a valid subset of the goals: nested and/or of reach terms.
    Multi,
    /// Reach all goals in a strict temporal order.
    Sequential,
    /// Some goals must be reached before others (until constraints), no global order.
    Partial,
}

impl Family {
    /// All families, in TeLoGraF's order.
    pub const ALL: [Family; 4] = [
        Family::Single,
        Family::Multi,
        Family::Sequential,
        Family::Partial,
    ];

    /// TeLoGraF's training mix `--type_ratios 1 3 2 4` (single : multi : sequential : partial).
    pub const TRAINING_WEIGHTS: [(Family, u32); 4] = [
        (Family::Single, 1),
        (Family::Multi, 3),
        (Family::Sequential, 2),
        (Family::Partial, 4),
    ];

    /// The lower-case name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Family::Single => "single",
            Family::Multi => "multi",
            Family::Sequential => "sequential",
            Family::Partial => "partial",
        }
    }

    /// Draws a family from [`Family::TRAINING_WEIGHTS`], for grammar-VAE training corpora.
    pub fn sample_training_mix(rng: &mut impl Rng) -> Family {
        let total: u32 = Family::TRAINING_WEIGHTS.iter().map(|(_, w)| w).sum();
        let mut pick = rng.gen_range(0..total);
        for (family, weight) in Family::TRAINING_WEIGHTS {
            if pick < weight {
                return family;
            }
            pick -= weight;
        }
        Family::Partial
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Family {
    type Err = TemplateError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "single" | "single-goal" | "single_goal" => Ok(Family::Single),
            "multi" | "multi-goal" | "multi_goal" => Ok(Family::Multi),
            "sequential" | "seq" => Ok(Family::Sequential),
            "partial" | "partial-order" | "partial_order" => Ok(Family::Partial),
            _ => Err(TemplateError::UnknownFamily(s.to_string())),
        }
    }
}

/// Which of TeLoGraF's generators a sampler follows where they differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TemplateStyle {
    /// `generate_scene_v1.py` (2-D): used for the Go2 sites and the City LTL patterns.
    Planar,
    /// `generate_panda_scene.py`: single-goal window in the second half of the horizon,
    /// sequential with 2–3 goals, only the first five partial-order patterns (2–4 goals).
    Panda,
}

/// Parameters of a template sampler.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TemplateConfig {
    /// Horizon `nt` in ticks (TeLoGraF: 64); must be at least 18 so every window rule fits.
    pub horizon_steps: usize,
    /// Seconds per tick; bounds are written as `ticks · dt`.
    pub dt: f64,
    /// Which generator's variant rules to follow.
    pub style: TemplateStyle,
    /// Most goal slots a formula may use (the scene's supply); larger draws are rejected.
    pub max_goals: usize,
    /// Most obstacle slots a formula may use; larger draws are rejected.
    pub max_obstacles: usize,
    /// Probability of the stay wrapper `F[a,b] G[0,d] reach` (TeLoGraF: 0.5). Ignored in LTL.
    pub stay_probability: f64,
}

impl TemplateConfig {
    /// TeLoGraF's Panda setting: 64 ticks of 0.05 s, up to 8 goals and 6 obstacles.
    pub fn panda() -> Self {
        TemplateConfig {
            horizon_steps: 64,
            dt: 0.05,
            style: TemplateStyle::Panda,
            max_goals: 8,
            max_obstacles: 6,
            stay_probability: 0.5,
        }
    }

    /// TeLoGraF's 2-D rules on a horizon of `horizon_steps` ticks of `dt` seconds.
    pub fn planar(horizon_steps: usize, dt: f64) -> Self {
        TemplateConfig {
            horizon_steps,
            dt,
            style: TemplateStyle::Planar,
            max_goals: 8,
            max_obstacles: 6,
            stay_probability: 0.5,
        }
    }

    /// The City LTL setting (time fields unused): up to 8 goals and 6 avoided landmarks.
    pub fn city() -> Self {
        TemplateConfig::planar(64, 1.0)
    }

    fn validate(&self) -> Result<(), TemplateError> {
        if self.horizon_steps < 18 {
            return Err(TemplateError::InvalidConfig(format!(
                "horizon_steps = {} is below 18 ticks; the sequential windows need at least that",
                self.horizon_steps
            )));
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(TemplateError::InvalidConfig(format!(
                "dt = {} must be a positive number of seconds",
                self.dt
            )));
        }
        if !(0.0..=1.0).contains(&self.stay_probability) {
            return Err(TemplateError::InvalidConfig(format!(
                "stay_probability = {} must lie in [0, 1]",
                self.stay_probability
            )));
        }
        Ok(())
    }
}

/// Why a template could not be sampled.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TemplateError {
    /// The family name is not one of single, multi, sequential, partial.
    #[error("unknown template family `{0}`; use single, multi, sequential or partial")]
    UnknownFamily(String),
    /// A configuration field is out of range.
    #[error("invalid template configuration: {0}")]
    InvalidConfig(String),
    /// The scene offers too few goal or obstacle slots for this family.
    #[error(
        "family {family} needs at least {need_goals} goal slots but the configuration allows \
         {max_goals}; raise max_goals or pick another family"
    )]
    TooFewSlots {
        /// The family asked for.
        family: Family,
        /// The fewest goals any draw of this family uses.
        need_goals: usize,
        /// The configured cap.
        max_goals: usize,
    },
}

/// The name of goal slot `i`: `g{i}`.
pub fn goal_slot(i: usize) -> String {
    format!("g{i}")
}

/// The name of obstacle slot `j`: `o{j}`.
pub fn obstacle_slot(j: usize) -> String {
    format!("o{j}")
}

/// TeLoGraF's obstacle-count distribution `{0:.20, 1:.15, 2:.15, 3:.15, 4:.15, 5:.10, 6:.10}`.
pub const OBSTACLE_COUNT_WEIGHTS: [u32; 7] = [20, 15, 15, 15, 15, 10, 10];

/// A partial-order pattern: `(X, Y)` pairs mean `¬X U Y`, singles mean `F X`.
/// Letters are goal-slot indices (A = 0).
pub type PartialPattern = (&'static [(usize, usize)], &'static [usize]);

/// TeLoGraF's twelve active partial-order patterns (2–5 letters), in its order; the first five
/// are the Panda subset.
pub const PARTIAL_PATTERNS: [PartialPattern; 12] = [
    (&[(0, 1)], &[0]),
    (&[(0, 1), (1, 2)], &[0]),
    (&[(0, 1), (0, 2)], &[0]),
    (&[(1, 0), (2, 0)], &[1, 2]),
    (&[(0, 1), (1, 2), (2, 3)], &[0]),
    (&[(0, 1), (0, 2), (0, 3)], &[0]),
    (&[(0, 1), (1, 2), (1, 3)], &[0]),
    (&[(0, 1), (0, 2), (2, 3)], &[0]),
    (&[(0, 1), (2, 3)], &[0, 2]),
    (&[(1, 0), (2, 0), (3, 0)], &[1, 2, 3]),
    (&[(0, 1), (1, 2), (3, 4)], &[0, 3]),
    (&[(0, 1), (2, 4), (3, 4)], &[0, 2, 3]),
];

/// Samples an abstract STL formula of `family` over goal/obstacle slots.
///
/// Draws whose slot counts exceed the configured caps are redrawn (up to 1000 times), so the
/// result follows TeLoGraF's distribution conditioned on fitting the scene.
pub fn sample_stl(
    family: Family,
    config: &TemplateConfig,
    rng: &mut impl Rng,
) -> Result<Formula, TemplateError> {
    config.validate()?;
    check_supply(family, config)?;
    let sampler = StlSampler { config };
    for _ in 0..1000 {
        let (core, goals) = match family {
            Family::Single => (sampler.single(rng), 1),
            Family::Multi => sampler.multi(rng),
            Family::Sequential => sampler.sequential(rng),
            Family::Partial => sampler.partial(rng),
        };
        let obstacles = sample_obstacle_count(rng);
        if goals <= config.max_goals && obstacles <= config.max_obstacles {
            return Ok(sampler.with_avoids(core, obstacles));
        }
    }
    Err(TemplateError::TooFewSlots {
        family,
        need_goals: min_goals(family),
        max_goals: config.max_goals,
    })
}

/// Samples an abstract LTL formula of `family` over the slot propositions `gI`, `oJ`.
///
/// Lang2LTL pattern classes per family: single = visit `F g0`; multi = nested and/or of visits
/// (as the STL multi family) or, with probability 1/4, patrolling `⋀ G F gI`; sequential =
/// sequenced visit `F(g0 ∧ F(g1 ∧ …))` or ordered visit `F gN ∧ ⋀ (¬gI+1 U gI)` (p = 1/2
/// each, 2–4 goals); partial = TeLoGraF's until patterns with `F`. Avoidance in every family is
/// global avoidance `G ¬oJ` with TeLoGraF's obstacle-count distribution.
pub fn sample_ltl(
    family: Family,
    config: &TemplateConfig,
    rng: &mut impl Rng,
) -> Result<Ltl, TemplateError> {
    check_supply(family, config)?;
    for _ in 0..1000 {
        let (core, goals) = match family {
            Family::Single => (Ltl::finally(Ltl::prop(goal_slot(0))), 1),
            Family::Multi => ltl_multi(rng),
            Family::Sequential => ltl_sequential(rng),
            Family::Partial => ltl_partial(config.style, rng),
        };
        let obstacles = sample_obstacle_count(rng);
        if goals <= config.max_goals && obstacles <= config.max_obstacles {
            let avoids =
                (0..obstacles).map(|j| Ltl::globally(Ltl::not(Ltl::prop(obstacle_slot(j)))));
            return Ok(Ltl::all(std::iter::once(core).chain(avoids)));
        }
    }
    Err(TemplateError::TooFewSlots {
        family,
        need_goals: min_goals(family),
        max_goals: config.max_goals,
    })
}

/// Renames slot arguments of every proposition (`reach(g0)` → `reach(red_cube)`); arguments
/// not in `map` are kept.
pub fn ground_stl(formula: &Formula, map: &BTreeMap<String, String>) -> Formula {
    let rename = |f: &Formula| ground_stl(f, map);
    match formula {
        Formula::Prop(p) => Formula::Prop(Prop {
            name: p.name.clone(),
            args: p
                .args
                .iter()
                .map(|a| map.get(a).cloned().unwrap_or_else(|| a.clone()))
                .collect(),
        }),
        Formula::True | Formula::False | Formula::Pred(_) => formula.clone(),
        Formula::Not(a) => Formula::not(rename(a)),
        Formula::Next(a) => Formula::Next(Box::new(rename(a))),
        Formula::And(v) => Formula::And(v.iter().map(rename).collect()),
        Formula::Or(v) => Formula::Or(v.iter().map(rename).collect()),
        Formula::Implies(a, b) => Formula::Implies(Box::new(rename(a)), Box::new(rename(b))),
        Formula::Iff(a, b) => Formula::Iff(Box::new(rename(a)), Box::new(rename(b))),
        Formula::Eventually(i, a) => Formula::Eventually(*i, Box::new(rename(a))),
        Formula::Always(i, a) => Formula::Always(*i, Box::new(rename(a))),
        Formula::Until(i, a, b) => Formula::Until(*i, Box::new(rename(a)), Box::new(rename(b))),
    }
}

/// Renames slot propositions of an LTL formula (`g0` → `cafe_2`); others are kept.
pub fn ground_ltl(formula: &Ltl, map: &BTreeMap<String, String>) -> Ltl {
    let r = |f: &Ltl| Box::new(ground_ltl(f, map));
    match formula {
        Ltl::Prop(p) => Ltl::Prop(map.get(p).cloned().unwrap_or_else(|| p.clone())),
        Ltl::True | Ltl::False => formula.clone(),
        Ltl::Not(a) => Ltl::Not(r(a)),
        Ltl::Next(a) => Ltl::Next(r(a)),
        Ltl::Finally(a) => Ltl::Finally(r(a)),
        Ltl::Globally(a) => Ltl::Globally(r(a)),
        Ltl::And(a, b) => Ltl::And(r(a), r(b)),
        Ltl::Or(a, b) => Ltl::Or(r(a), r(b)),
        Ltl::Implies(a, b) => Ltl::Implies(r(a), r(b)),
        Ltl::Iff(a, b) => Ltl::Iff(r(a), r(b)),
        Ltl::Until(a, b) => Ltl::Until(r(a), r(b)),
        Ltl::Release(a, b) => Ltl::Release(r(a), r(b)),
        Ltl::WeakUntil(a, b) => Ltl::WeakUntil(r(a), r(b)),
    }
}

/// The slot names a formula uses, split into (goal slots, obstacle slots), each sorted by index.
pub fn stl_slots(formula: &Formula) -> (Vec<String>, Vec<String>) {
    split_slots(formula.props().into_iter().flat_map(|p| p.args))
}

/// The slot names an LTL formula uses, split into (goal slots, obstacle slots).
pub fn ltl_slots(formula: &Ltl) -> (Vec<String>, Vec<String>) {
    split_slots(formula.props())
}

fn split_slots(names: impl IntoIterator<Item = String>) -> (Vec<String>, Vec<String>) {
    let index = |s: &str, prefix: char| -> Option<usize> {
        s.strip_prefix(prefix).and_then(|rest| rest.parse().ok())
    };
    let mut goals: Vec<usize> = Vec::new();
    let mut obstacles: Vec<usize> = Vec::new();
    for name in names {
        if let Some(i) = index(&name, 'g') {
            goals.push(i);
        } else if let Some(j) = index(&name, 'o') {
            obstacles.push(j);
        }
    }
    for v in [&mut goals, &mut obstacles] {
        v.sort_unstable();
        v.dedup();
    }
    (
        goals.into_iter().map(goal_slot).collect(),
        obstacles.into_iter().map(obstacle_slot).collect(),
    )
}

fn min_goals(family: Family) -> usize {
    match family {
        Family::Single => 1,
        _ => 2,
    }
}

fn check_supply(family: Family, config: &TemplateConfig) -> Result<(), TemplateError> {
    if config.max_goals < min_goals(family) {
        return Err(TemplateError::TooFewSlots {
            family,
            need_goals: min_goals(family),
            max_goals: config.max_goals,
        });
    }
    Ok(())
}

fn sample_obstacle_count(rng: &mut impl Rng) -> usize {
    let total: u32 = OBSTACLE_COUNT_WEIGHTS.iter().sum();
    let mut pick = rng.gen_range(0..total);
    for (k, w) in OBSTACLE_COUNT_WEIGHTS.iter().enumerate() {
        if pick < *w {
            return k;
        }
        pick -= w;
    }
    OBSTACLE_COUNT_WEIGHTS.len() - 1
}

/// The shape of a multi-goal and/or tree: a leaf is a goal, a node has the opposite type of
/// its parent.
enum Shape {
    Leaf,
    Node(Vec<Shape>),
}

impl Shape {
    fn goals(&self) -> usize {
        match self {
            Shape::Leaf => 1,
            Shape::Node(c) => c.iter().map(Shape::goals).sum(),
        }
    }
}

/// TeLoGraF's and/or pattern table: depth 0 any of four patterns; depth 1 AND only
/// `reach,reach`, depth 1 OR three patterns; depth 2 `reach,reach`.
fn multi_shape(depth: usize, is_and: bool, rng: &mut impl Rng) -> Shape {
    use Shape::Leaf;
    let pattern: usize = match (depth, is_and) {
        (0, _) => rng.gen_range(0..4),
        (1, false) => [0, 2, 3][rng.gen_range(0..3)],
        _ => 0,
    };
    let sub = |rng: &mut _| multi_shape(depth + 1, !is_and, rng);
    Shape::Node(match pattern {
        0 => vec![Leaf, Leaf],
        1 => vec![Leaf, Leaf, Leaf],
        2 => vec![sub(rng), Leaf],
        _ => vec![sub(rng), sub(rng)],
    })
}

struct StlSampler<'a> {
    config: &'a TemplateConfig,
}

impl StlSampler<'_> {
    /// Seconds for a tick count, rounded so decimal grids print exactly (0.05·3 = 0.15).
    fn secs(&self, ticks: usize) -> f64 {
        ((ticks as f64) * self.config.dt * 1e9).round() / 1e9
    }

    fn nt(&self) -> usize {
        self.config.horizon_steps
    }

    /// `_random_f_interval`: ta ∈ [0, nt−2], tb ∈ [ta+1, nt−1] (numpy's exclusive high),
    /// or with `small_a` (sequential) the early-start / late-end variant. Returned as TeLoGraF
    /// ticks `(ta, tb)`, half-open.
    fn f_interval(&self, small_a: bool, rng: &mut impl Rng) -> (usize, usize) {
        let nt = self.nt();
        if small_a {
            let (a_hi, b_lo) = if nt > 64 {
                (16, nt - 16)
            } else if nt > 32 {
                (8, nt - 8)
            } else {
                (4, nt - 4)
            };
            (rng.gen_range(0..a_hi), rng.gen_range(b_lo..nt))
        } else {
            let ta = rng.gen_range(0..nt - 1);
            (ta, rng.gen_range(ta + 1..nt))
        }
    }

    /// The Panda single-goal window: ta ∈ [nt/2, nt−2], tb ∈ [ta+1, nt−1].
    fn second_half_interval(&self, rng: &mut impl Rng) -> (usize, usize) {
        let nt = self.nt();
        let ta = rng.gen_range(nt / 2..nt - 1);
        (ta, rng.gen_range(ta + 1..nt))
    }

    /// `F` over TeLoGraF's half-open tick window, written as the closed window in seconds.
    fn eventually(&self, (ta, tb): (usize, usize), arg: Formula) -> Formula {
        Formula::eventually(self.secs(ta), self.secs(tb - 1), arg)
    }

    fn whole(&self) -> (usize, usize) {
        (0, self.nt())
    }

    fn reach(&self, goal: usize) -> Formula {
        Formula::prop("reach", &goal_slot(goal))
    }

    /// `_wrap_with_random_stay`: with probability p, `R` becomes `G[0,td) R`, td ∈ [3, 9].
    fn maybe_stay(&self, arg: Formula, rng: &mut impl Rng) -> Formula {
        if rng.gen_bool(self.config.stay_probability) {
            let td = rng.gen_range(3..10);
            Formula::always(0.0, self.secs(td - 1), arg)
        } else {
            arg
        }
    }

    /// A reach leaf `F[a,b] (G[0,d])? reach(g)`.
    fn reach_leaf(&self, goal: usize, window: (usize, usize), rng: &mut impl Rng) -> Formula {
        let body = self.maybe_stay(self.reach(goal), rng);
        self.eventually(window, body)
    }

    fn single(&self, rng: &mut impl Rng) -> Formula {
        let window = match self.config.style {
            TemplateStyle::Panda => self.second_half_interval(rng),
            TemplateStyle::Planar => self.f_interval(false, rng),
        };
        self.reach_leaf(0, window, rng)
    }

    fn multi(&self, rng: &mut impl Rng) -> (Formula, usize) {
        let root_is_and = rng.gen_bool(0.5);
        let shape = multi_shape(0, root_is_and, rng);
        let goals = shape.goals();
        let mut next = 0;
        let formula = self.build_multi(&shape, root_is_and, &mut next, rng);
        (formula, goals)
    }

    fn build_multi(
        &self,
        shape: &Shape,
        is_and: bool,
        next: &mut usize,
        rng: &mut impl Rng,
    ) -> Formula {
        match shape {
            Shape::Leaf => {
                let goal = *next;
                *next += 1;
                let window = self.f_interval(false, rng);
                self.reach_leaf(goal, window, rng)
            }
            Shape::Node(children) => {
                let parts = children
                    .iter()
                    .map(|c| self.build_multi(c, !is_and, next, rng))
                    .collect();
                if is_and {
                    Formula::And(parts)
                } else {
                    Formula::Or(parts)
                }
            }
        }
    }

    /// Inside-out nesting `F[a,b] (R_k ∧ ψ)`, so `g0` (outermost) is reached first.
    fn sequential(&self, rng: &mut impl Rng) -> (Formula, usize) {
        let n = match self.config.style {
            TemplateStyle::Panda => rng.gen_range(2..4),
            TemplateStyle::Planar => rng.gen_range(2..5),
        };
        let mut psi: Option<Formula> = None;
        for goal in (0..n).rev() {
            let window = self.f_interval(true, rng);
            let here = self.maybe_stay(self.reach(goal), rng);
            let body = match psi.take() {
                None => here,
                Some(inner) => Formula::And(vec![here, inner]),
            };
            psi = Some(self.eventually(window, body));
        }
        (psi.unwrap_or(Formula::True), n)
    }

    fn partial(&self, rng: &mut impl Rng) -> (Formula, usize) {
        let (untils, reaches) = pick_partial_pattern(self.config.style, rng);
        let whole = self.whole();
        let mut parts: Vec<Formula> = untils
            .iter()
            .map(|&(x, y)| {
                Formula::until(
                    self.secs(whole.0),
                    self.secs(whole.1 - 1),
                    Formula::not(self.reach(x)),
                    self.reach(y),
                )
            })
            .collect();
        for &x in reaches {
            parts.push(self.reach_leaf(x, whole, rng));
        }
        (Formula::and(parts), pattern_goals(untils, reaches))
    }

    /// `_wrap_with_avoids`: append `G[0,T] avoid(oJ)` to a root conjunction, else conjoin.
    fn with_avoids(&self, core: Formula, obstacles: usize) -> Formula {
        if obstacles == 0 {
            return core;
        }
        let whole = self.whole();
        let avoids = (0..obstacles).map(|j| {
            Formula::always(
                self.secs(whole.0),
                self.secs(whole.1 - 1),
                Formula::prop("avoid", &obstacle_slot(j)),
            )
        });
        match core {
            Formula::And(mut parts) => {
                parts.extend(avoids);
                Formula::And(parts)
            }
            other => Formula::And(std::iter::once(other).chain(avoids).collect()),
        }
    }
}

/// Draws a partial-order pattern uniformly from the style's list.
fn pick_partial_pattern(style: TemplateStyle, rng: &mut impl Rng) -> PartialPattern {
    let count = match style {
        TemplateStyle::Panda => 5,
        TemplateStyle::Planar => PARTIAL_PATTERNS.len(),
    };
    PARTIAL_PATTERNS[rng.gen_range(0..count)]
}

fn pattern_goals(untils: &[(usize, usize)], reaches: &[usize]) -> usize {
    let top = untils
        .iter()
        .flat_map(|&(x, y)| [x, y])
        .chain(reaches.iter().copied())
        .max()
        .unwrap_or(0);
    top + 1
}

fn ltl_goal(i: usize) -> Ltl {
    Ltl::prop(goal_slot(i))
}

fn ltl_multi(rng: &mut impl Rng) -> (Ltl, usize) {
    if rng.gen_bool(0.25) {
        let n = rng.gen_range(2..5);
        let patrol = Ltl::all((0..n).map(|i| Ltl::globally(Ltl::finally(ltl_goal(i)))));
        return (patrol, n);
    }
    let root_is_and = rng.gen_bool(0.5);
    let shape = multi_shape(0, root_is_and, rng);
    let goals = shape.goals();
    let mut next = 0;
    (ltl_tree(&shape, root_is_and, &mut next), goals)
}

fn ltl_tree(shape: &Shape, is_and: bool, next: &mut usize) -> Ltl {
    match shape {
        Shape::Leaf => {
            let goal = *next;
            *next += 1;
            Ltl::finally(ltl_goal(goal))
        }
        Shape::Node(children) => {
            let parts: Vec<Ltl> = children
                .iter()
                .map(|c| ltl_tree(c, !is_and, next))
                .collect();
            if is_and {
                Ltl::all(parts)
            } else {
                Ltl::any(parts)
            }
        }
    }
}

fn ltl_sequential(rng: &mut impl Rng) -> (Ltl, usize) {
    let n = rng.gen_range(2..5);
    let formula = if rng.gen_bool(0.5) {
        // Sequenced visit: F(g0 ∧ F(g1 ∧ … F g_{n−1})).
        (0..n - 1)
            .rev()
            .fold(Ltl::finally(ltl_goal(n - 1)), |inner, i| {
                Ltl::finally(Ltl::and(ltl_goal(i), inner))
            })
    } else {
        // Ordered visit: F g_{n−1} ∧ ⋀_i (¬g_{i+1} U g_i).
        let orders = (0..n - 1).map(|i| Ltl::until(Ltl::not(ltl_goal(i + 1)), ltl_goal(i)));
        Ltl::all(std::iter::once(Ltl::finally(ltl_goal(n - 1))).chain(orders))
    };
    (formula, n)
}

fn ltl_partial(style: TemplateStyle, rng: &mut impl Rng) -> (Ltl, usize) {
    let (untils, reaches) = pick_partial_pattern(style, rng);
    let parts = untils
        .iter()
        .map(|&(x, y)| Ltl::until(Ltl::not(ltl_goal(x)), ltl_goal(y)))
        .chain(reaches.iter().map(|&x| Ltl::finally(ltl_goal(x))));
    (Ltl::all(parts), pattern_goals(untils, reaches))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn draws(family: Family, config: &TemplateConfig, n: u64) -> Vec<Formula> {
        (0..n)
            .map(|seed| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                sample_stl(family, config, &mut rng).expect("default configs always sample")
            })
            .collect()
    }

    fn bounds(f: &Formula, out: &mut Vec<f64>) {
        f.visit(&mut |g| match g {
            Formula::Eventually(i, _) | Formula::Always(i, _) | Formula::Until(i, _, _) => {
                out.push(i.lo);
                out.push(i.hi);
            }
            _ => {}
        });
    }

    #[test]
    fn same_seed_gives_the_same_formula() {
        for family in Family::ALL {
            let a = draws(family, &TemplateConfig::panda(), 20);
            let b = draws(family, &TemplateConfig::panda(), 20);
            assert_eq!(a, b);
        }
    }

    #[test]
    fn obstacle_counts_follow_telograf_categorical() {
        let n = 4000;
        let mut counts = [0usize; 7];
        for f in draws(Family::Single, &TemplateConfig::planar(64, 0.5), n) {
            counts[stl_slots(&f).1.len()] += 1;
        }
        for (k, w) in OBSTACLE_COUNT_WEIGHTS.iter().enumerate() {
            let expected = *w as f64 / 100.0;
            let got = counts[k] as f64 / n as f64;
            assert!((got - expected).abs() < 0.025, "k={k}: {got} vs {expected}");
        }
    }

    #[test]
    fn every_bound_is_a_multiple_of_dt_inside_the_horizon() {
        let config = TemplateConfig::panda();
        let last = (config.horizon_steps - 1) as f64 * config.dt + 1e-9;
        for family in Family::ALL {
            for f in draws(family, &config, 200) {
                let mut b = Vec::new();
                bounds(&f, &mut b);
                assert!(!b.is_empty());
                for x in b {
                    let ticks = x / config.dt;
                    assert!((ticks - ticks.round()).abs() < 1e-6, "{x} in {f:?}");
                    assert!((0.0..=last).contains(&x), "{x} outside horizon");
                }
            }
        }
    }

    #[test]
    fn panda_single_goal_window_lies_in_the_second_half() {
        let config = TemplateConfig::panda();
        for f in draws(Family::Single, &config, 300) {
            let first = match &f {
                Formula::And(v) => v[0].clone(),
                other => other.clone(),
            };
            match first {
                Formula::Eventually(i, _) => assert!(i.lo >= 32.0 * 0.05 - 1e-9),
                other => panic!("single-goal core must be F: {other:?}"),
            }
        }
    }

    #[test]
    fn stay_wrapper_appears_about_half_the_time() {
        let n = 2000;
        let stays = draws(Family::Single, &TemplateConfig::panda(), n)
            .iter()
            .filter(|f| {
                let mut found = false;
                f.visit(&mut |g| {
                    if let Formula::Eventually(_, inner) = g {
                        found |= matches!(**inner, Formula::Always(..));
                    }
                });
                found
            })
            .count();
        let p = stays as f64 / n as f64;
        assert!((p - 0.5).abs() < 0.04, "stay rate {p}");
    }

    #[test]
    fn sequential_goal_counts_are_uniform_per_style() {
        let n = 3000;
        let mut planar = [0usize; 6];
        for f in draws(Family::Sequential, &TemplateConfig::planar(64, 0.5), n) {
            planar[stl_slots(&f).0.len()] += 1;
        }
        for (k, count) in planar.iter().enumerate().take(5).skip(2) {
            let p = *count as f64 / n as f64;
            assert!((p - 1.0 / 3.0).abs() < 0.04, "planar n={k}: {p}");
        }
        assert_eq!(planar[5] + planar[1] + planar[0], 0);
        let mut panda = [0usize; 6];
        for f in draws(Family::Sequential, &TemplateConfig::panda(), n) {
            panda[stl_slots(&f).0.len()] += 1;
        }
        assert_eq!(panda[4], 0, "panda sequential uses 2–3 goals");
        let p2 = panda[2] as f64 / n as f64;
        assert!((p2 - 0.5).abs() < 0.04, "panda n=2: {p2}");
    }

    #[test]
    fn multi_goal_uses_two_to_eight_goals_with_both_root_types() {
        let (mut and_roots, mut or_roots) = (0, 0);
        let mut max = 0;
        for f in draws(Family::Multi, &TemplateConfig::planar(64, 0.5), 2000) {
            let (goals, obstacles) = stl_slots(&f);
            assert!((2..=8).contains(&goals.len()));
            max = max.max(goals.len());
            // An OR root is wrapped as AND(or, avoids…); an AND root absorbs the avoids.
            match &f {
                Formula::Or(_) => or_roots += 1,
                Formula::And(v) if v.len() == obstacles.len() + 1 => or_roots += 1,
                Formula::And(_) => and_roots += 1,
                other => panic!("multi root must be and/or: {other:?}"),
            }
        }
        assert_eq!(max, 8);
        let p = and_roots as f64 / (and_roots + or_roots) as f64;
        assert!((p - 0.5).abs() < 0.05, "and-root rate {p}");
    }

    #[test]
    fn partial_patterns_are_uniform_and_panda_uses_the_first_five() {
        let n = 3000;
        let mut goal_counts = [0usize; 6];
        for f in draws(Family::Partial, &TemplateConfig::panda(), n) {
            goal_counts[stl_slots(&f).0.len()] += 1;
        }
        // Panda patterns: one with 2 letters, three with 3, one with 4.
        let p2 = goal_counts[2] as f64 / n as f64;
        let p3 = goal_counts[3] as f64 / n as f64;
        assert!(
            (p2 - 0.2).abs() < 0.03 && (p3 - 0.6).abs() < 0.04,
            "{goal_counts:?}"
        );
        assert_eq!(goal_counts[5], 0);
        let mut planar5 = 0;
        for f in draws(Family::Partial, &TemplateConfig::planar(64, 0.5), n) {
            planar5 += usize::from(stl_slots(&f).0.len() == 5);
        }
        let p5 = planar5 as f64 / n as f64;
        assert!(
            (p5 - 2.0 / 12.0).abs() < 0.03,
            "planar five-letter rate {p5}"
        );
    }

    #[test]
    fn caps_on_goals_and_obstacles_are_respected() {
        let mut config = TemplateConfig::panda();
        config.max_goals = 3;
        config.max_obstacles = 1;
        for family in Family::ALL {
            for f in draws(family, &config, 100) {
                let (g, o) = stl_slots(&f);
                assert!(g.len() <= 3 && o.len() <= 1);
            }
        }
    }

    #[test]
    fn too_few_goal_slots_is_an_error_not_a_panic() {
        let mut config = TemplateConfig::panda();
        config.max_goals = 1;
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let err = sample_stl(Family::Sequential, &config, &mut rng).unwrap_err();
        assert!(matches!(err, TemplateError::TooFewSlots { .. }));
        assert!(sample_stl(Family::Single, &config, &mut rng).is_ok());
    }

    #[test]
    fn grounding_renames_slots_only() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut config = TemplateConfig::panda();
        config.max_obstacles = 6;
        let f = sample_stl(Family::Sequential, &config, &mut rng).expect("samples");
        let map: BTreeMap<String, String> = [("g0", "red_cube"), ("g1", "blue_cube")]
            .into_iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
        let grounded = ground_stl(&f, &map);
        let args: Vec<String> = grounded.props().into_iter().flat_map(|p| p.args).collect();
        assert!(args.contains(&"red_cube".to_string()));
        assert!(!args.contains(&"g0".to_string()));
        assert_eq!(f.size(), grounded.size());
    }

    #[test]
    fn ltl_families_use_their_slots() {
        let config = TemplateConfig::city();
        for family in Family::ALL {
            for seed in 0..200 {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let f = sample_ltl(family, &config, &mut rng).expect("city config samples");
                let (goals, _) = ltl_slots(&f);
                assert!(goals.len() >= min_goals(family), "{family}: {f:?}");
                let names = f.props();
                assert!(
                    names
                        .iter()
                        .all(|p| p.starts_with('g') || p.starts_with('o'))
                );
            }
        }
    }

    #[test]
    fn training_mix_follows_one_three_two_four() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let n = 10_000;
        let mut counts = BTreeMap::new();
        for _ in 0..n {
            *counts
                .entry(Family::sample_training_mix(&mut rng))
                .or_insert(0usize) += 1;
        }
        for (family, w) in Family::TRAINING_WEIGHTS {
            let p = counts[&family] as f64 / n as f64;
            assert!((p - w as f64 / 10.0).abs() < 0.02, "{family}: {p}");
        }
    }

    #[test]
    fn family_names_round_trip() {
        for family in Family::ALL {
            assert_eq!(family.name().parse::<Family>(), Ok(family));
        }
        assert!("zigzag".parse::<Family>().is_err());
    }
}
