//! The MILP planner for point robots with linear dynamics (Go2 sites; the Panda TCP as a point
//! for comparison): big-M encoding of STL over polytope predicates (stlpy style, one indicator
//! per atom and sample), solved through `good_lp`.
//!
//! ```text
//!   geometry  scene shapes → unions of unit-normal polytopes (inner/outer approximations)
//!   nnf       STL → negation normal form over linear atoms, propositions grounded
//!   encode    dynamics + big-M encoding with tight per-atom M and hard-constraint shortcuts
//!   route     floor-plan route search and the convex free cells along it (Go2 sites)
//!   benchmark stlpy's reach-avoid problem, shared by the bench and bench/stlpy/
//!   solve     back ends (CBC default, microlp, HiGHS), time limit, margin bisection
//! ```
//!
//! Open solvers are slow at maximising robustness under big-M (solvers-and-gp.md §2), so the
//! planner solves feasibility with a margin ρ ≥ ρ_min and, when asked for the best margin,
//! bisects on ρ_min. The returned trajectory is the control sequence rolled out through the
//! dynamics (so it is dynamically feasible by construction) and re-verified with the exact
//! semantics by [`Plan::verified`].

pub mod benchmark;
mod encode;
pub mod geometry;
pub mod nnf;
pub mod route;
mod solve;

use std::time::{Duration, Instant};

use clarify_logic::Spec;
use clarify_logic::stl::Formula;
use clarify_scene::model::{KEEP_OUT_KINDS, STRUCTURE_KINDS};
use clarify_scene::{Domain, Scene};
use serde::{Deserialize, Serialize};

use crate::planner::{
    MetricTrajectory, Plan, PlanError, PlanOptions, Planner, SolverStats, Trajectory,
};

pub use solve::Backend;

/// Radius of the Unitree Go2's planning disc (robots.md §2.1).
pub const GO2_RADIUS: f64 = 0.40;

/// Clearance the Go2 plans keep beyond the disc (robots.md §2.2 asks for at least 0.1 m).
pub const GO2_SAFETY_MARGIN: f64 = 0.10;

/// How the robot point moves between samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum DynamicsKind {
    /// `p⁺ = p + dt·u`, with `u` the velocity.
    SingleIntegrator,
    /// `v⁺ = v + dt·a`, `p⁺ = p + dt·v (+ ½dt²·a)`, starting at rest.
    DoubleIntegrator {
        /// Drop the ½dt²·a term, as stlpy's `DoubleIntegrator` does.
        forward_euler: bool,
    },
}

/// Which norm the speed and acceleration limits bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SpeedNorm {
    /// Each axis separately (stlpy's box bounds).
    Box,
    /// The Euclidean norm, kept by an inscribed octagon (2-D) or cube (3-D).
    Euclidean,
}

/// Linear dynamics of the robot point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Dynamics {
    /// Integrator kind.
    pub kind: DynamicsKind,
    /// Spatial dimension: 2 (floor plan) or 3.
    pub dim: usize,
    /// Speed limit in m/s.
    pub max_speed: f64,
    /// Acceleration limit in m/s² (double integrator only).
    pub max_accel: f64,
    /// Norm of the limits.
    pub speed_norm: SpeedNorm,
}

/// What the MILP minimises besides satisfying the margin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Objective {
    /// Nothing: the first feasible point ends the search (fastest).
    Feasibility,
    /// The L1 norm of the controls, for shorter, calmer paths (slower to prove optimal, so
    /// the time limit usually ends it with a good incumbent).
    ControlL1,
}

/// Configuration of the MILP planner; [`MilpConfig::for_scene`] picks the defaults per domain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MilpConfig {
    /// Robot-point dynamics.
    pub dynamics: Dynamics,
    /// Footprint radius plus clearance; `avoid(o)` and the hard obstacles keep this disc out.
    pub robot_radius: f64,
    /// Solver back end.
    pub backend: Backend,
    /// Number of steps; `None` takes the scene's horizon.
    pub horizon_steps: Option<usize>,
    /// Objective.
    pub objective: Objective,
    /// Cap on the number of MILP steps: longer horizons are planned every k-th scene step.
    pub max_steps: Option<usize>,
    /// Seconds by which eventually/until deadlines are planned early (dropped when that makes
    /// the spec infeasible), so a tracker lagging behind the waypoints still meets them.
    pub deadline_slack: f64,
    /// Object kinds that are always avoided (with the footprint) unless a goal proposition of
    /// the spec names them: on the Go2 sites, walls, pillars and every keep-out kind, the same
    /// set the execution's safety filter keeps the robot out of.
    pub hard_avoid_kinds: Vec<String>,
    /// Bisection stops when the bracket on the best margin is narrower than this (metres).
    pub bisection_tolerance: f64,
    /// Plan around the hard obstacles through a corridor of free cells found by a route
    /// search (2-D only; see [`route`]) before falling back to lazy obstacle constraints.
    pub route_guide: bool,
    /// Most lazy obstacle rounds one solve may take, counting a retry without the deadline
    /// slack as a round (`None`: until the time limit). A work budget rather than a clock, so
    /// whether a spec plans within it is the same on an idle and on a loaded machine.
    pub max_lazy_rounds: Option<usize>,
}

impl MilpConfig {
    /// Defaults for a scene: Go2 sites plan a 2-D single integrator at 0.8 m/s (slack for the
    /// unicycle tracker below its 1 m/s limit) with the 0.40 m disc plus 0.10 m clearance; the
    /// Panda TCP is a 3-D single integrator at 0.5 m/s with no footprint.
    pub fn for_scene(scene: &Scene) -> MilpConfig {
        let go2 = !matches!(scene.domain, Domain::Panda);
        MilpConfig {
            dynamics: Dynamics {
                kind: DynamicsKind::SingleIntegrator,
                dim: if go2 { 2 } else { 3 },
                max_speed: if go2 { 0.8 } else { 0.5 },
                max_accel: 1.0,
                speed_norm: SpeedNorm::Euclidean,
            },
            robot_radius: if go2 {
                GO2_RADIUS + GO2_SAFETY_MARGIN
            } else {
                0.0
            },
            backend: Backend::default(),
            horizon_steps: None,
            objective: Objective::Feasibility,
            max_steps: if go2 { Some(20) } else { None },
            deadline_slack: if go2 { 3.0 } else { 0.0 },
            hard_avoid_kinds: if go2 {
                STRUCTURE_KINDS
                    .iter()
                    .chain(KEEP_OUT_KINDS.iter())
                    .map(|k| k.to_string())
                    .collect()
            } else {
                vec![]
            },
            bisection_tolerance: 0.01,
            route_guide: go2,
            max_lazy_rounds: None,
        }
    }
}

/// Why the MILP planner failed; converts into [`PlanError`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MilpError {
    /// The spec names something the scene does not have, or is malformed.
    #[error("{0}")]
    BadSpec(String),
    /// The spec is outside the linear/polytopic fragment the MILP handles.
    #[error("{0}")]
    Unsupported(String),
    /// A scene shape cannot be turned into polytopes.
    #[error("scene geometry: {0}")]
    Geometry(String),
    /// The solver proved there is no trajectory with the requested margin.
    #[error("{0}")]
    Infeasible(String),
    /// The time limit ran out first.
    #[error("{0}")]
    TimedOut(String),
    /// The solver failed for reasons unrelated to the spec.
    #[error("{0}")]
    Solver(String),
}

impl From<MilpError> for PlanError {
    fn from(e: MilpError) -> PlanError {
        match e {
            MilpError::BadSpec(m) | MilpError::Geometry(m) => {
                PlanError::BadSpec(format!("milp: {m}"))
            }
            MilpError::Unsupported(m) => PlanError::Unsupported(format!("milp: {m}")),
            MilpError::Infeasible(m) => PlanError::Infeasible {
                reason: format!("milp: {m}"),
                best_robustness: None,
            },
            MilpError::TimedOut(m) => PlanError::TimedOut {
                reason: format!("milp: {m}"),
                elapsed_s: 0.0,
            },
            MilpError::Solver(m) => PlanError::Solver(format!("milp: {m}")),
        }
    }
}

/// One solved MILP: the rolled-out trajectory and how it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct MilpSolution {
    /// Sampled robot-point trajectory (controls rolled out through the dynamics).
    pub trajectory: MetricTrajectory,
    /// The margin ρ_min the MILP enforced.
    pub margin: f64,
    /// Solver statistics of this solve.
    pub stats: SolverStats,
}

/// The MILP planner behind the [`Planner`] trait.
#[derive(Debug, Clone, PartialEq)]
pub struct MilpPlanner {
    /// Its configuration; `None` picks [`MilpConfig::for_scene`] for every scene.
    pub config: Option<MilpConfig>,
}

impl MilpPlanner {
    /// A planner that picks its configuration from each scene's domain.
    pub fn new() -> Self {
        MilpPlanner { config: None }
    }

    /// A planner with a fixed configuration.
    pub fn with_config(config: MilpConfig) -> Self {
        MilpPlanner {
            config: Some(config),
        }
    }

    fn config_for(&self, scene: &Scene) -> MilpConfig {
        self.config
            .clone()
            .unwrap_or_else(|| MilpConfig::for_scene(scene))
    }

    /// Solves one feasibility MILP with margin `margin` for `formula` in `scene`.
    pub fn solve_margin(
        &self,
        scene: &Scene,
        formula: &Formula,
        margin: f64,
        time_limit: Duration,
    ) -> Result<MilpSolution, MilpError> {
        let config = self.config_for(scene);
        solve::solve_once(scene, formula, &config, margin, time_limit)
    }

    fn plan_stl(
        &self,
        scene: &Scene,
        spec: &Spec,
        formula: &Formula,
        options: &PlanOptions,
        started: Instant,
    ) -> Result<Plan, PlanError> {
        let mut config = self.config_for(scene);
        if options.max_iterations.is_some() {
            config.max_lazy_rounds = options.max_iterations;
        }
        let deadline = started + options.time_limit;
        let first = solve::solve_once(scene, formula, &config, options.margin, options.time_limit)
            .map_err(|e| with_elapsed(e.into(), started))?;
        let mut best = verified(scene, spec, first, started)?;
        if !options.best_margin {
            return Ok(best);
        }
        let mut solves = 1u32;
        let mut lo = options.margin;
        let cap = workspace_diameter(scene);
        let mut step = lo.abs().max(0.05);
        let mut hi = None;
        // Exponential search for an infeasible margin, then bisection; each solve gets the time
        // that is left, and running out simply keeps the best plan so far.
        loop {
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            let trial = match hi {
                None if lo + step > cap => break,
                None => lo + step,
                Some(h) if h - lo <= config.bisection_tolerance => break,
                Some(h) => 0.5 * (lo + h),
            };
            solves += 1;
            match solve::solve_once(scene, formula, &config, trial, deadline - now) {
                Ok(sol) => {
                    lo = trial;
                    step *= 2.0;
                    if let Ok(plan) = verified(scene, spec, sol, started)
                        && plan.robustness >= best.robustness
                    {
                        best = plan;
                    }
                }
                Err(MilpError::Infeasible(_)) => hi = Some(trial),
                Err(MilpError::TimedOut(_)) => break,
                Err(e) => return Err(e.into()),
            }
        }
        best.stats.starts = solves;
        best.stats.counters.insert("best_margin_lower".into(), lo);
        if let Some(h) = hi {
            best.stats.counters.insert("best_margin_upper".into(), h);
        }
        best.stats.status = "best_margin".into();
        best.wall_time = started.elapsed();
        Ok(best)
    }
}

impl Default for MilpPlanner {
    fn default() -> Self {
        MilpPlanner::new()
    }
}

fn verified(
    scene: &Scene,
    spec: &Spec,
    sol: MilpSolution,
    started: Instant,
) -> Result<Plan, PlanError> {
    let mut stats = sol.stats;
    stats.counters.insert("margin".into(), sol.margin);
    let time_limited = stats.status == "time_limit";
    let result = Plan::verified(
        "milp",
        scene,
        spec,
        Trajectory::Metric(sol.trajectory),
        stats,
        started,
    );
    match result {
        // A time-limited solve may hand back a point that is not a solution at all.
        Err(PlanError::Infeasible {
            best_robustness, ..
        }) if time_limited => Err(PlanError::TimedOut {
            reason: format!(
                "milp: the solver stopped at its time limit without a verified plan (best exact \
                 robustness {best_robustness:?})"
            ),
            elapsed_s: started.elapsed().as_secs_f64(),
        }),
        other => other,
    }
}

fn with_elapsed(e: PlanError, started: Instant) -> PlanError {
    match e {
        PlanError::TimedOut { reason, .. } => PlanError::TimedOut {
            reason,
            elapsed_s: started.elapsed().as_secs_f64(),
        },
        other => other,
    }
}

fn workspace_diameter(scene: &Scene) -> f64 {
    let [lo, hi] = scene.bounds;
    (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt()
}

impl Planner for MilpPlanner {
    fn name(&self) -> &'static str {
        "milp"
    }

    fn plan(&self, scene: &Scene, spec: &Spec, options: &PlanOptions) -> Result<Plan, PlanError> {
        let started = Instant::now();
        match spec {
            Spec::Stl(formula) => self.plan_stl(scene, spec, formula, options, started),
            Spec::Ltl(_) => Err(PlanError::Unsupported(
                "milp plans STL specs in metric scenes; use the automaton planner for LTL".into(),
            )),
        }
    }
}

#[cfg(test)]
mod tests;
