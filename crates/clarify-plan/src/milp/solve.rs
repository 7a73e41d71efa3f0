//! Solving the program: back-end choice, the time limit, and reading a trajectory back.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use clarify_logic::stl::Formula;
use clarify_scene::Scene;
use good_lp::{
    Expression, ResolutionError, Solution, SolutionStatus, SolverModel, Variable, WithTimeLimit,
    variable,
};
use serde::{Deserialize, Serialize};

use super::encode::{
    Program, add_segment_avoidance, axis_limit, dynamics_program, encode_formula, octagon_face,
};
use super::geometry::{Approx, Region, region_of};
use super::nnf::{Grounding, Nnf, normal_form};
use super::route::{FreeSpace, add_corridor, segments_in_cells, timed_route};
use super::{Dynamics, DynamicsKind, MilpConfig, MilpError, MilpSolution, Objective, SpeedNorm};
use crate::planner::{MetricTrajectory, SolverStats, Trajectory, verify};
use clarify_logic::Spec;

#[cfg(not(any(feature = "cbc", feature = "microlp", feature = "highs")))]
compile_error!("clarify-plan needs one MILP back end: enable feature `cbc`, `microlp` or `highs`");

/// A MILP back end; only those compiled in (cargo features) can be chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// COIN-OR CBC (feature `cbc`, the default; Debian `coinor-libcbc-dev`).
    Cbc,
    /// microlp, pure Rust (feature `microlp`).
    Microlp,
    /// HiGHS (feature `highs`).
    Highs,
}

impl Default for Backend {
    fn default() -> Self {
        if cfg!(feature = "cbc") {
            Backend::Cbc
        } else if cfg!(feature = "microlp") {
            Backend::Microlp
        } else {
            Backend::Highs
        }
    }
}

impl Backend {
    /// The back ends compiled into this build.
    pub fn available() -> Vec<Backend> {
        let mut out = Vec::new();
        if cfg!(feature = "cbc") {
            out.push(Backend::Cbc);
        }
        if cfg!(feature = "microlp") {
            out.push(Backend::Microlp);
        }
        if cfg!(feature = "highs") {
            out.push(Backend::Highs);
        }
        out
    }
}

/// Builds and solves one feasibility MILP with margin `margin`.
pub fn solve_once(
    scene: &Scene,
    formula: &Formula,
    config: &MilpConfig,
    margin: f64,
    time_limit: Duration,
) -> Result<MilpSolution, MilpError> {
    let started = Instant::now();
    let steps = horizon_steps(scene, formula, config);
    if steps == 0 {
        return Err(MilpError::BadSpec(format!(
            "scene `{}` has a horizon of 0 steps; set horizon_steps",
            scene.name
        )));
    }
    if !(scene.dt > 0.0 && scene.dt.is_finite()) {
        return Err(MilpError::BadSpec(format!(
            "scene `{}` has time step {}; it must be positive",
            scene.name, scene.dt
        )));
    }
    let dim = config.dynamics.dim;
    if !(2..=3).contains(&dim) {
        return Err(MilpError::Unsupported(format!(
            "dynamics of dimension {dim}; the MILP planner handles 2 or 3"
        )));
    }
    // Long horizons are planned on a coarser grid (a whole multiple of the scene's step, so
    // interval bounds that are multiples of the scene step stay exact on the coarse samples
    // whenever they are multiples of the coarse one; the verifier checks the samples we return
    // either way).
    let stride = config
        .max_steps
        .map_or(1, |m| steps.div_ceil(m.max(1)).max(1));
    let dt = scene.dt * stride as f64;
    let steps = steps.div_ceil(stride);
    let times: Vec<f64> = (0..=steps).map(|k| k as f64 * dt).collect();
    let nnf = normal_form(
        scene,
        formula,
        Grounding {
            dim,
            robot_radius: config.robot_radius,
        },
    )?;
    let hard = hard_regions(scene, formula, config)?;
    let mut slack = config.deadline_slack;
    if config.route_guide && dim == 2 && !hard.is_empty() {
        let problem = Guide {
            scene,
            formula,
            nnf: &nnf,
            hard: &hard,
            config,
            margin,
            steps,
            dt,
            times: &times,
        };
        match problem.solve(&mut slack, started, time_limit) {
            Guided::Solved(sol) => return Ok(sol),
            Guided::Infeasible(e) => return Err(e),
            Guided::Fallback => {}
        }
    }
    // Lazy constraint generation for the static structure: solve with the obstacles that a
    // previous solution ran into, check every segment against all of them, add the ones hit,
    // repeat. A site has dozens of walls but a route only ever meets a few of them.
    let mut active: Vec<usize> = Vec::new();
    let mut rounds = 0u32;
    loop {
        rounds += 1;
        if config
            .max_lazy_rounds
            .is_some_and(|max| rounds as usize > max)
        {
            return Err(MilpError::TimedOut(format!(
                "the budget of {} lazy rounds is spent ({} obstacles active)",
                rounds - 1,
                active.len()
            )));
        }
        let left = time_limit.saturating_sub(started.elapsed());
        if left.is_zero() {
            return Err(MilpError::TimedOut(format!(
                "time limit reached after {rounds} lazy rounds ({} obstacles active)",
                active.len()
            )));
        }
        let mut program = dynamics_program(&config.dynamics, scene.start, scene.bounds, steps, dt);
        if config.objective == Objective::ControlL1 {
            add_control_l1(&mut program);
        }
        encode_formula(&mut program, &nnf, &times, margin, slack);
        for &i in &active {
            add_segment_avoidance(&mut program, &hard[i].1, 0.0);
        }
        if program.trivially_false && slack > 0.0 {
            slack = 0.0;
            continue;
        }
        if program.trivially_false {
            return Err(MilpError::Infeasible(format!(
                "the spec cannot hold with margin {margin} inside the workspace bounds of `{}` \
                 over {steps} steps",
                scene.name
            )));
        }
        let mut counters = BTreeMap::new();
        counters.insert("binaries".to_string(), program.binaries as f64);
        counters.insert("variables".to_string(), program.vars.len() as f64);
        counters.insert("constraints".to_string(), program.constraints.len() as f64);
        counters.insert("steps".to_string(), steps as f64);
        counters.insert("plan_dt".to_string(), dt);
        let controls = program.controls.clone();
        let solved = run_backend(
            config.backend,
            program,
            &controls,
            left,
            margin,
            Effort::Optimal,
        );
        let (values, status) = match solved {
            // Without the slack the spec may still be feasible: retry as written.
            Err(MilpError::Infeasible(_)) if slack > 0.0 => {
                slack = 0.0;
                continue;
            }
            other => other?,
        };
        let trajectory = rollout(&config.dynamics, scene.start, &values, dt);
        let hit: Vec<usize> = (0..hard.len())
            .filter(|i| !active.contains(i) && enters(&hard[*i].1, &trajectory))
            .collect();
        if hit.is_empty() {
            counters.insert("lazy_rounds".to_string(), f64::from(rounds));
            counters.insert("deadline_slack_s".to_string(), slack);
            counters.insert("obstacles_active".to_string(), active.len() as f64);
            counters.insert(
                "solve_ms".to_string(),
                started.elapsed().as_secs_f64() * 1e3,
            );
            return Ok(MilpSolution {
                trajectory,
                margin,
                stats: SolverStats {
                    status: status.to_string(),
                    iterations: u64::from(rounds),
                    starts: 1,
                    objective: None,
                    counters,
                },
            });
        }
        active.extend(hit);
    }
}

/// Share of the time limit the obstacle-free relaxation may use to find its guide path.
const RELAXATION_SHARE: f64 = 0.25;

/// Most time the relaxation may take. It stops at its first incumbent ([`Effort::First`]),
/// which CBC finds in well under this, so the cap is only a safety net: a guide chosen by
/// where a clock stopped the search would make plans differ between runs and machines.
/// (CBC takes its limit in whole CPU seconds, rounded up.)
const RELAXATION_CAP: Duration = Duration::from_secs(3);

/// How hard the solver works on a program.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Effort {
    /// To proven optimality (or the time limit).
    Optimal,
    /// Until the first feasible point: the guide needs a feasible visiting order and rough
    /// places, not the shortest controls, and the first incumbent is deterministic where a
    /// time-limited search is not. CBC only; the other back ends solve to optimality.
    First,
}

/// How a route-guided attempt ended.
enum Guided {
    /// A plan inside the corridor.
    Solved(MilpSolution),
    /// The relaxation without obstacles is infeasible, so the spec is too.
    Infeasible(MilpError),
    /// No corridor plan; the lazy encoding takes over with the time that is left.
    Fallback,
}

/// One route-guided solve (2-D sites): the spec without the hard obstacles gives the order
/// and rough places of the visits, a grid route joins them around the obstacles, and the
/// spec is solved again with every segment kept inside the free cells along that route.
struct Guide<'a> {
    scene: &'a Scene,
    formula: &'a Formula,
    nnf: &'a Nnf,
    hard: &'a [(String, Region)],
    config: &'a MilpConfig,
    margin: f64,
    steps: usize,
    dt: f64,
    times: &'a [f64],
}

impl Guide<'_> {
    /// Exact robustness of a candidate under the spec (−∞ when it cannot be evaluated).
    fn exact_robustness(&self, trajectory: &MetricTrajectory) -> f64 {
        let spec = Spec::Stl(self.formula.clone());
        verify(self.scene, &spec, &Trajectory::Metric(trajectory.clone()))
            .unwrap_or(f64::NEG_INFINITY)
    }

    fn program(&self, slack: f64, objective: Objective) -> Program {
        let c = self.config;
        let mut program = dynamics_program(
            &c.dynamics,
            self.scene.start,
            self.scene.bounds,
            self.steps,
            self.dt,
        );
        if objective == Objective::ControlL1 {
            add_control_l1(&mut program);
        }
        encode_formula(&mut program, self.nnf, self.times, self.margin, slack);
        program
    }

    /// The regions of the spec's goal propositions (every object it names outside `avoid`).
    fn goal_regions(&self) -> Vec<Region> {
        self.formula
            .props()
            .into_iter()
            .filter(|p| p.name != "avoid")
            .filter_map(|p| self.scene.object(p.args.first()?))
            .filter_map(|o| region_of(&o.geometry, 2, Approx::Inner).ok())
            .collect()
    }

    /// Solves `program`, or says why not; `Ok(None)` when the solver proved it infeasible.
    fn run(
        &self,
        program: Program,
        time_limit: Duration,
        effort: Effort,
    ) -> Result<Option<(MetricTrajectory, &'static str, usize)>, MilpError> {
        if program.trivially_false {
            return Ok(None);
        }
        let binaries = program.binaries;
        let controls = program.controls.clone();
        match run_backend(
            self.config.backend,
            program,
            &controls,
            time_limit,
            self.margin,
            effort,
        ) {
            Ok((values, status)) => Ok(Some((
                rollout(&self.config.dynamics, self.scene.start, &values, self.dt),
                status,
                binaries,
            ))),
            Err(MilpError::Infeasible(_)) => Ok(None),
            Err(e) => Err(e),
        }
    }

    fn solve(&self, slack: &mut f64, started: Instant, time_limit: Duration) -> Guided {
        let left = || time_limit.saturating_sub(started.elapsed());
        // The relaxation: shortest controls (L1) make the guide go straight to each visit.
        let (relaxed, clock_stopped) = loop {
            let budget = left().mul_f64(RELAXATION_SHARE).min(RELAXATION_CAP);
            match self.run(
                self.program(*slack, Objective::ControlL1),
                budget,
                Effort::First,
            ) {
                Ok(Some(found)) => break (found.0, found.1 == "time_limit"),
                Ok(None) if *slack > 0.0 => *slack = 0.0,
                Ok(None) => {
                    return Guided::Infeasible(MilpError::Infeasible(format!(
                        "no trajectory satisfies the spec with margin {} even without the \
                         walls and keep-out zones of `{}`",
                        self.margin, self.scene.name
                    )));
                }
                Err(_) => return Guided::Fallback,
            }
        };
        let relaxed_ms = started.elapsed().as_secs_f64() * 1e3;
        let pieces = self
            .hard
            .iter()
            .flat_map(|(_, r)| r.pieces.iter().cloned())
            .collect();
        let space = FreeSpace::new(self.scene.bounds, pieces);
        let goals = self.goal_regions();
        let (guide, guide_times) = key_points(&relaxed, &goals);
        // A guide point inside goal regions must stay inside them (by the margin) when it is
        // moved off the inflated obstacles.
        let keeps = |p: [f64; 2], c: [f64; 2]| {
            goals.iter().all(|g| {
                let depth = |q: [f64; 2]| {
                    g.pieces
                        .iter()
                        .map(|piece| piece.depth([q[0], q[1], 0.0]))
                        .fold(f64::NEG_INFINITY, f64::max)
                };
                depth(p) < 0.0 || depth(c) >= self.margin
            })
        };
        let Some((route, guide_at)) = space.route(&guide, &keeps) else {
            return Guided::Fallback;
        };
        let Some((cells, switches)) = space.corridor(&route) else {
            return Guided::Fallback;
        };
        // First try the route itself, timed after the guide: often it already meets the spec
        // with the margin, and then no second MILP is needed.
        let c = self.config;
        let horizon = self.steps as f64 * self.dt;
        if let Some((times, points)) = timed_route(
            &route,
            &guide_at
                .iter()
                .copied()
                .zip(guide_times.iter().copied())
                .collect::<Vec<_>>(),
            &cells,
            &switches,
            c.dynamics.max_speed,
            self.scene.dt,
            horizon,
        ) {
            let trajectory = MetricTrajectory {
                times,
                positions: points.iter().map(|p| [p[0], p[1], 0.0]).collect(),
                configurations: Vec::new(),
            };
            if self.exact_robustness(&trajectory) >= self.margin {
                let mut counters = guided_counters(0, cells.len(), relaxed_ms, clock_stopped);
                counters.insert(
                    "solve_ms".to_string(),
                    started.elapsed().as_secs_f64() * 1e3,
                );
                return Guided::Solved(MilpSolution {
                    trajectory,
                    margin: self.margin,
                    stats: SolverStats {
                        status: "timed_route".into(),
                        iterations: 1,
                        starts: 1,
                        objective: None,
                        counters,
                    },
                });
            }
        }
        let route_ms = started.elapsed().as_secs_f64() * 1e3 - relaxed_ms;
        let mut program = self.program(*slack, self.config.objective);
        add_corridor(&mut program, &cells);
        let Ok(Some((trajectory, status, binaries))) = self.run(program, left(), Effort::Optimal)
        else {
            return Guided::Fallback;
        };
        let planar: Vec<[f64; 2]> = trajectory.positions.iter().map(|p| [p[0], p[1]]).collect();
        // The rollout clamps controls; make sure that kept every segment in the corridor.
        if !segments_in_cells(&planar, &cells)
            && self.hard.iter().any(|(_, r)| enters(r, &trajectory))
        {
            return Guided::Fallback;
        }
        let mut counters = guided_counters(binaries, cells.len(), relaxed_ms, clock_stopped);
        counters.insert("route_ms".to_string(), route_ms);
        counters.insert("steps".to_string(), self.steps as f64);
        counters.insert("plan_dt".to_string(), self.dt);
        counters.insert("deadline_slack_s".to_string(), *slack);
        counters.insert(
            "solve_ms".to_string(),
            started.elapsed().as_secs_f64() * 1e3,
        );
        Guided::Solved(MilpSolution {
            trajectory,
            margin: self.margin,
            stats: SolverStats {
                status: status.to_string(),
                iterations: 1,
                starts: 1,
                objective: None,
                counters,
            },
        })
    }
}

/// The counters every route-guided plan reports, whichever way it ends.
fn guided_counters(
    binaries: usize,
    cells: usize,
    relaxed_ms: f64,
    clock_stopped: bool,
) -> BTreeMap<String, f64> {
    let mut counters = BTreeMap::new();
    counters.insert("binaries".to_string(), binaries as f64);
    counters.insert("corridor_cells".to_string(), cells as f64);
    counters.insert("route_guided".to_string(), 1.0);
    counters.insert("relaxation_ms".to_string(), relaxed_ms);
    // 1 when the clock, not the first incumbent, ended the relaxation: the one case where the
    // guide (and so the plan) can depend on the machine's speed.
    counters.insert(
        "relaxation_time_limited".to_string(),
        f64::from(u8::from(clock_stopped)),
    );
    counters
}

/// The guide's visits with their times: the start, then each sample inside a goal region
/// where the guide enters or leaves a region, turns or changes speed. The moves between
/// visits say nothing the route search does not redo around the walls (and following them
/// would drag the route through whatever room lies on the straight line).
fn key_points(guide: &MetricTrajectory, goals: &[Region]) -> (Vec<[f64; 2]>, Vec<f64>) {
    let p = &guide.positions;
    let inside = |i: usize| -> Vec<bool> {
        goals
            .iter()
            .map(|g| g.pieces.iter().any(|piece| piece.depth(p[i]) >= 0.0))
            .collect()
    };
    let keep = |i: usize| {
        if i == 0 {
            return true;
        }
        let here = inside(i);
        if !here.iter().any(|b| *b) {
            return false;
        }
        if i + 1 == p.len() || here != inside(i - 1) || here != inside(i + 1) {
            return true;
        }
        let before = [p[i][0] - p[i - 1][0], p[i][1] - p[i - 1][1]];
        let after = [p[i + 1][0] - p[i][0], p[i + 1][1] - p[i][1]];
        (before[0] - after[0]).hypot(before[1] - after[1]) > 1e-3
    };
    (0..p.len())
        .filter(|&i| keep(i))
        .map(|i| ([p[i][0], p[i][1]], guide.times[i]))
        .unzip()
}

/// The static obstacles every plan keeps its footprint out of, inflated by the robot radius.
fn hard_regions(
    scene: &Scene,
    formula: &Formula,
    config: &MilpConfig,
) -> Result<Vec<(String, Region)>, MilpError> {
    // Only goal propositions exempt an object: the robot has to enter those.
    let named: Vec<String> = formula
        .props()
        .into_iter()
        .filter(|p| p.name != "avoid")
        .flat_map(|p| p.args)
        .collect();
    scene
        .objects
        .iter()
        .filter(|o| config.hard_avoid_kinds.contains(&o.kind) && !named.contains(&o.id))
        .map(|o| {
            let region = region_of(&o.geometry, config.dynamics.dim, Approx::Outer)
                .map_err(|e| MilpError::Geometry(format!("object `{}`: {e}", o.id)))?;
            Ok((o.id.clone(), region.inflated(config.robot_radius)))
        })
        .collect()
}

fn enters(region: &Region, trajectory: &MetricTrajectory) -> bool {
    trajectory.positions.windows(2).any(|w| {
        region
            .pieces
            .iter()
            .any(|piece| piece.segment_enters(w[0], w[1], 1e-6))
    })
}

/// The configured horizon, or the scene's cut down to the formula's own horizon when that is
/// finite (the exact semantics clip windows to the trace, so later samples change nothing).
fn horizon_steps(scene: &Scene, formula: &Formula, config: &MilpConfig) -> usize {
    if let Some(n) = config.horizon_steps {
        return n;
    }
    let needed = formula.horizon() / scene.dt;
    if needed.is_finite() {
        scene
            .horizon_steps
            .min((needed - 1e-9).ceil().max(1.0) as usize)
    } else {
        scene.horizon_steps
    }
}

fn add_control_l1(program: &mut Program) {
    let mut objective = Expression::from(0.0);
    let controls = program.controls.clone();
    for u in controls.iter().flatten() {
        let s = program.vars.add(variable().min(0.0));
        program
            .constraints
            .push(Expression::from(s).geq(Expression::from(*u)));
        program
            .constraints
            .push(Expression::from(s).geq(-Expression::from(*u)));
        objective += s;
    }
    program.objective = objective;
}

fn run_backend(
    backend: Backend,
    program: Program,
    controls: &[Vec<Variable>],
    time_limit: Duration,
    margin: f64,
    effort: Effort,
) -> Result<(Vec<Vec<f64>>, &'static str), MilpError> {
    let Program {
        vars,
        constraints,
        objective,
        ..
    } = program;
    let problem = vars.minimise(objective);
    let secs = time_limit.as_secs_f64().max(0.01);
    // Only CBC takes an early stop; the other back ends solve to optimality.
    #[cfg(not(feature = "cbc"))]
    let _ = effort;
    match backend {
        #[cfg(feature = "cbc")]
        Backend::Cbc => {
            let mut model = problem.using(good_lp::coin_cbc);
            model.set_parameter("log", "0");
            if effort == Effort::First {
                // Any gap is allowed: CBC stops at its first incumbent.
                model.set_parameter("allowableGap", "1e30");
            }
            finish(model.with_time_limit(secs), constraints, controls, margin)
        }
        #[cfg(feature = "microlp")]
        Backend::Microlp => finish(
            problem.using(good_lp::microlp).with_time_limit(secs),
            constraints,
            controls,
            margin,
        ),
        #[cfg(feature = "highs")]
        Backend::Highs => finish(
            problem.using(good_lp::highs).with_time_limit(secs),
            constraints,
            controls,
            margin,
        ),
        #[allow(unreachable_patterns)]
        other => Err(MilpError::Unsupported(format!(
            "MILP back end {other:?} is not compiled in; available: {:?} (cargo features cbc, \
             microlp, highs)",
            Backend::available()
        ))),
    }
}

fn finish<M: SolverModel<Error = ResolutionError>>(
    mut model: M,
    constraints: Vec<good_lp::Constraint>,
    controls: &[Vec<Variable>],
    margin: f64,
) -> Result<(Vec<Vec<f64>>, &'static str), MilpError> {
    for c in constraints {
        model.add_constraint(c);
    }
    match model.solve() {
        Ok(sol) => {
            let status = match sol.status() {
                SolutionStatus::Optimal => "optimal",
                SolutionStatus::TimeLimit => "time_limit",
                SolutionStatus::GapLimit => "gap_limit",
            };
            let values = controls
                .iter()
                .map(|u| u.iter().map(|v| sol.value(*v)).collect())
                .collect();
            Ok((values, status))
        }
        Err(ResolutionError::Infeasible) => Err(MilpError::Infeasible(format!(
            "no trajectory satisfies the spec with margin {margin} (MILP proven infeasible)"
        ))),
        Err(ResolutionError::Unbounded) => Err(MilpError::Solver(
            "the MILP is unbounded, which bounded controls rule out; report this".into(),
        )),
        Err(ResolutionError::Other("Stopped")) => Err(MilpError::TimedOut(
            "the solver hit its time limit without a feasible point".into(),
        )),
        Err(e) => Err(MilpError::Solver(e.to_string())),
    }
}

/// Rolls the controls out through the dynamics after clamping them to the limits, so the
/// returned samples are dynamically feasible whatever the solver's tolerances.
pub fn rollout(
    dynamics: &Dynamics,
    start: [f64; 3],
    controls: &[Vec<f64>],
    dt: f64,
) -> MetricTrajectory {
    let dim = dynamics.dim;
    let mut p = start;
    let mut v = [0.0; 3];
    let mut positions = vec![p];
    let control_bound = match dynamics.kind {
        DynamicsKind::SingleIntegrator => dynamics.max_speed,
        DynamicsKind::DoubleIntegrator { .. } => dynamics.max_accel,
    };
    for u in controls {
        let u = clamp(u, dynamics.speed_norm, dim, control_bound);
        match dynamics.kind {
            DynamicsKind::SingleIntegrator => {
                for k in 0..dim {
                    p[k] += dt * u[k];
                }
            }
            DynamicsKind::DoubleIntegrator { forward_euler } => {
                let half = if forward_euler { 0.0 } else { 0.5 * dt * dt };
                let mut v_next = [0.0; 3];
                for (k, vn) in v_next.iter_mut().enumerate().take(dim) {
                    *vn = v[k] + dt * u[k];
                }
                let v_next = clamp(&v_next[..dim], dynamics.speed_norm, dim, dynamics.max_speed);
                for k in 0..dim {
                    // Re-derive the acceleration from the clamped velocity for consistency.
                    let a = (v_next[k] - v[k]) / dt;
                    p[k] += dt * v[k] + half * a;
                }
                v[..dim].copy_from_slice(&v_next[..dim]);
            }
        }
        positions.push(p);
    }
    MetricTrajectory {
        times: (0..positions.len()).map(|k| k as f64 * dt).collect(),
        positions,
        configurations: Vec::new(),
    }
}

fn clamp(u: &[f64], norm: SpeedNorm, dim: usize, bound: f64) -> [f64; 3] {
    let axis = axis_limit(norm, dim, bound);
    let mut out = [0.0; 3];
    for k in 0..dim {
        out[k] = u[k].clamp(-axis, axis);
    }
    if norm == SpeedNorm::Euclidean && dim == 2 {
        let face = octagon_face(bound);
        let worst = (0..8)
            .map(|k| {
                let a = std::f64::consts::PI * k as f64 / 4.0;
                a.cos() * out[0] + a.sin() * out[1]
            })
            .fold(0.0, f64::max);
        if worst > face {
            out[0] *= face / worst;
            out[1] *= face / worst;
        }
    }
    out
}
