//! Go2 execution: the MILP planner's timed waypoints tracked by a unicycle MPC through a
//! CBF-QP safety filter, simulated, and exported for a real robot.
//!
//! ```text
//!   unicycle   state, input, exact arc integration
//!   obstacles  the keep-out set (walls, pillars, keep-out zones) with signed distances
//!   mpc        LTV MPC over N = 20 steps with speed/turn/acceleration limits (Clarabel)
//!   cbf        look-ahead-point CBF-QP with a circulation bias against deadlock (Clarabel)
//!   export     timestamped waypoints as JSON and CSV (frame and units stated)
//! ```
//!
//! [`execute`] runs the closed loop at `sim_dt` and reports collisions of the 0.40 m disc
//! (must be 0), the minimum clearance, the tracking error, the per-step solver times and the
//! exact robustness of the executed trajectory under the spec.

pub mod cbf;
pub mod export;
pub mod mpc;
pub mod obstacles;
pub mod unicycle;

use std::time::Instant;

use clarify_logic::Spec;
use clarify_scene::Scene;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::planner::{MetricTrajectory, PlanError, Trajectory, verify};
use cbf::{CbfConfig, CbfFilter};
use mpc::{Mpc, MpcConfig};
use obstacles::{Obstacle, keep_out_set};
use unicycle::{Input, State};

/// Why an execution could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrackingError {
    /// The plan has no samples or its times are not increasing.
    #[error("tracking: bad plan: {0}")]
    Plan(String),
    /// The scene's obstacles cannot be used (bad polygon).
    #[error("tracking: scene: {0}")]
    Scene(String),
    /// The spec is not an STL spec over a metric scene.
    #[error("tracking: spec: {0}")]
    Spec(String),
    /// Checking the executed trajectory against the spec failed.
    #[error("tracking: verification: {0}")]
    Verify(#[from] PlanError),
}

/// Closed-loop simulation settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExecuteOptions {
    /// Control period (s); also the MPC step.
    pub sim_dt: f64,
    /// Tracker settings (`horizon` 20, ≤ 1 m/s, ≤ 1 rad/s by default).
    pub mpc: MpcConfig,
    /// Safety-filter settings (0.40 m disc, 0.05 m margin by default).
    pub cbf: CbfConfig,
    /// Seed of the actuation noise and the initial heading perturbation.
    pub seed: u64,
    /// Standard deviation of additive speed noise (m/s).
    pub speed_noise: f64,
    /// Standard deviation of additive turn-rate noise (rad/s).
    pub turn_noise: f64,
    /// Standard deviation of the initial heading error (rad) around the first path direction.
    pub heading_noise: f64,
    /// Time allowed after the plan's last waypoint to settle (s).
    pub settle_time: f64,
}

impl Default for ExecuteOptions {
    fn default() -> Self {
        let mpc = MpcConfig::default();
        ExecuteOptions {
            sim_dt: mpc.dt,
            mpc,
            cbf: CbfConfig::default(),
            seed: 0,
            speed_noise: 0.0,
            turn_noise: 0.0,
            heading_noise: 0.0,
            settle_time: 5.0,
        }
    }
}

impl ExecuteOptions {
    /// Defaults with seeded actuation noise (2 cm/s, 0.02 rad/s) and a 0.3 rad heading spread.
    pub fn noisy(seed: u64) -> Self {
        ExecuteOptions {
            seed,
            speed_noise: 0.02,
            turn_noise: 0.02,
            heading_noise: 0.3,
            ..ExecuteOptions::default()
        }
    }
}

/// The numbers an execution is judged by.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExecutionReport {
    /// Control steps at which the robot disc overlapped an obstacle (must be 0).
    pub collisions: usize,
    /// Smallest distance between the robot disc and any guarded obstacle (m).
    pub min_clearance: f64,
    /// The obstacle at that distance.
    pub closest_obstacle: String,
    /// Mean distance to the time-indexed reference over the plan's duration (m).
    pub tracking_error_mean: f64,
    /// Largest such distance (m).
    pub tracking_error_max: f64,
    /// Distance to the last waypoint at the end (m).
    pub final_error: f64,
    /// Exact robustness of the executed trajectory under the spec.
    pub robustness: f64,
    /// Whether that robustness is ≥ 0.
    pub satisfied: bool,
    /// Simulated duration (s).
    pub duration_s: f64,
    /// Mean and max MPC solve time per step (µs).
    pub mpc_mean_us: f64,
    /// Max MPC solve time (µs).
    pub mpc_max_us: f64,
    /// Mean CBF-QP time per step (µs).
    pub cbf_mean_us: f64,
    /// Max CBF-QP time (µs).
    pub cbf_max_us: f64,
    /// Steps where the filter had barrier rows.
    pub filter_active_steps: usize,
    /// Steps where the circulation bias acted.
    pub circulation_steps: usize,
    /// Steps where a QP failed and the robot was stopped.
    pub solver_failures: usize,
    /// Wall time of the simulation (ms).
    pub wall_ms: f64,
}

/// An executed run: the sampled states and inputs plus the report.
#[derive(Debug, Clone, PartialEq)]
pub struct Execution {
    /// The base point per control step (z = 0), times from 0.
    pub trajectory: MetricTrajectory,
    /// Heading per control step (rad).
    pub headings: Vec<f64>,
    /// Applied (v, ω) per control step; one fewer than samples.
    pub inputs: Vec<[f64; 2]>,
    /// The judgement.
    pub report: ExecutionReport,
}

/// Simulates tracking `plan` (the MILP waypoints) in `scene` and judges the result under `spec`.
pub fn execute(
    scene: &Scene,
    spec: &Spec,
    plan: &MetricTrajectory,
    options: &ExecuteOptions,
) -> Result<Execution, TrackingError> {
    let started = Instant::now();
    let Spec::Stl(formula) = spec else {
        return Err(TrackingError::Spec(
            "execution simulates STL plans in the Go2 sites; LTL plans are graph paths".into(),
        ));
    };
    check_plan(plan)?;
    let obstacles = keep_out_set(scene, formula)?;
    let reference = Reference::new(plan);
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let gauss = |sd: f64| Normal::new(0.0, sd.max(0.0)).ok();
    let (speed_noise, turn_noise) = (gauss(options.speed_noise), gauss(options.turn_noise));
    let heading0 = reference.initial_heading()
        + gauss(options.heading_noise).map_or(0.0, |n| n.sample(&mut rng));
    let p0 = plan.positions[0];
    let mut state = State {
        x: p0[0],
        y: p0[1],
        theta: unicycle::wrap(heading0),
    };
    let mut mpc_config = options.mpc;
    mpc_config.dt = options.sim_dt;
    let mut mpc = Mpc::new(mpc_config);
    let mut filter = CbfFilter::new(options.cbf);
    let dt = options.sim_dt;
    let end = reference.end_time();
    let steps = ((end + options.settle_time) / dt).ceil() as usize;
    let mut run = Recorder::new(state, &obstacles, options.cbf.robot_radius);
    let mut last = Input::default();
    for k in 0..steps {
        let t = k as f64 * dt;
        let refs: Vec<[f64; 2]> = (1..=mpc_config.horizon)
            .map(|i| reference.at(t + i as f64 * dt))
            .collect();
        let tic = Instant::now();
        let nominal = mpc.control(state, last, &refs);
        let mpc_us = tic.elapsed().as_secs_f64() * 1e6;
        let tic = Instant::now();
        let filtered = filter.filter(state, nominal.unwrap_or_default(), &obstacles);
        let cbf_us = tic.elapsed().as_secs_f64() * 1e6;
        let mut applied = filtered.input;
        if let Some(n) = &speed_noise {
            applied.v += n.sample(&mut rng);
        }
        if let Some(n) = &turn_noise {
            applied.omega += n.sample(&mut rng);
        }
        state = state.step(applied, dt);
        last = filtered.input;
        run.step(
            state,
            applied,
            &obstacles,
            t + dt,
            reference.at(t + dt),
            t + dt <= end,
        );
        run.timing(
            mpc_us,
            cbf_us,
            filtered.active > 0,
            filtered.circulating,
            nominal.is_none() || !filtered.solved,
        );
        let goal = reference.at(end);
        if t + dt >= end && dist(state.position(), goal) < 0.05 {
            break;
        }
    }
    let goal = reference.at(end);
    let trajectory = run.trajectory();
    let robustness = verify(scene, spec, &Trajectory::Metric(trajectory.clone()))?;
    let report = run.report(goal, robustness, started);
    Ok(Execution {
        trajectory,
        headings: run.headings,
        inputs: run.inputs,
        report,
    })
}

fn check_plan(plan: &MetricTrajectory) -> Result<(), TrackingError> {
    if plan.times.is_empty() || plan.times.len() != plan.positions.len() {
        return Err(TrackingError::Plan(format!(
            "{} times and {} positions; need equal, non-zero counts",
            plan.times.len(),
            plan.positions.len()
        )));
    }
    if plan
        .times
        .windows(2)
        .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(TrackingError::Plan(
            "sample times must be strictly increasing".into(),
        ));
    }
    Ok(())
}

/// The plan as a time-indexed reference, linearly interpolated and held at its end.
struct Reference<'a> {
    plan: &'a MetricTrajectory,
}

impl<'a> Reference<'a> {
    fn new(plan: &'a MetricTrajectory) -> Self {
        Reference { plan }
    }

    fn end_time(&self) -> f64 {
        self.plan.times[self.plan.times.len() - 1] - self.plan.times[0]
    }

    fn at(&self, t: f64) -> [f64; 2] {
        let times = &self.plan.times;
        let pos = &self.plan.positions;
        let t = t + times[0];
        let i = times.partition_point(|&s| s <= t);
        if i == 0 {
            return [pos[0][0], pos[0][1]];
        }
        if i >= times.len() {
            let p = pos[pos.len() - 1];
            return [p[0], p[1]];
        }
        let (a, b) = (pos[i - 1], pos[i]);
        let w = (t - times[i - 1]) / (times[i] - times[i - 1]);
        [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])]
    }

    /// Direction to the first waypoint that moves, or +x for a plan that stays put.
    fn initial_heading(&self) -> f64 {
        let p0 = self.plan.positions[0];
        self.plan
            .positions
            .iter()
            .find(|p| dist([p[0], p[1]], [p0[0], p0[1]]) > 0.05)
            .map_or(0.0, |p| (p[1] - p0[1]).atan2(p[0] - p0[0]))
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Accumulates the samples and the judgement while the loop runs.
struct Recorder {
    times: Vec<f64>,
    positions: Vec<[f64; 3]>,
    headings: Vec<f64>,
    inputs: Vec<[f64; 2]>,
    radius: f64,
    collisions: usize,
    min_clearance: f64,
    closest: String,
    errors: Vec<f64>,
    mpc_us: Vec<f64>,
    cbf_us: Vec<f64>,
    active: usize,
    circulating: usize,
    failures: usize,
}

impl Recorder {
    fn new(s: State, obstacles: &[Obstacle], radius: f64) -> Self {
        let mut r = Recorder {
            times: vec![0.0],
            positions: vec![[s.x, s.y, 0.0]],
            headings: vec![s.theta],
            inputs: Vec::new(),
            radius,
            collisions: 0,
            min_clearance: f64::INFINITY,
            closest: String::new(),
            errors: Vec::new(),
            mpc_us: Vec::new(),
            cbf_us: Vec::new(),
            active: 0,
            circulating: 0,
            failures: 0,
        };
        r.clearance(s, obstacles);
        r
    }

    fn clearance(&mut self, s: State, obstacles: &[Obstacle]) {
        let mut hit = false;
        for o in obstacles {
            let c = o.distance(s.position()).0 - self.radius;
            if c < self.min_clearance {
                self.min_clearance = c;
                self.closest = o.id.clone();
            }
            hit |= c < 0.0;
        }
        if hit {
            self.collisions += 1;
        }
    }

    fn step(
        &mut self,
        s: State,
        u: Input,
        obstacles: &[Obstacle],
        t: f64,
        reference: [f64; 2],
        tracking: bool,
    ) {
        self.times.push(t);
        self.positions.push([s.x, s.y, 0.0]);
        self.headings.push(s.theta);
        self.inputs.push([u.v, u.omega]);
        if tracking {
            self.errors.push(dist(s.position(), reference));
        }
        self.clearance(s, obstacles);
    }

    fn timing(&mut self, mpc_us: f64, cbf_us: f64, active: bool, circulating: bool, failed: bool) {
        self.mpc_us.push(mpc_us);
        self.cbf_us.push(cbf_us);
        self.active += usize::from(active);
        self.circulating += usize::from(circulating);
        self.failures += usize::from(failed);
    }

    fn trajectory(&self) -> MetricTrajectory {
        MetricTrajectory {
            times: self.times.clone(),
            positions: self.positions.clone(),
            configurations: Vec::new(),
        }
    }

    fn report(&self, goal: [f64; 2], robustness: f64, started: Instant) -> ExecutionReport {
        let mean = |v: &[f64]| {
            if v.is_empty() {
                0.0
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
        let last = self.positions[self.positions.len() - 1];
        ExecutionReport {
            collisions: self.collisions,
            min_clearance: self.min_clearance,
            closest_obstacle: self.closest.clone(),
            tracking_error_mean: mean(&self.errors),
            tracking_error_max: max(&self.errors),
            final_error: dist([last[0], last[1]], goal),
            robustness,
            satisfied: robustness >= 0.0,
            duration_s: self.times[self.times.len() - 1],
            mpc_mean_us: mean(&self.mpc_us),
            mpc_max_us: max(&self.mpc_us),
            cbf_mean_us: mean(&self.cbf_us),
            cbf_max_us: max(&self.cbf_us),
            filter_active_steps: self.active,
            circulation_steps: self.circulating,
            solver_failures: self.failures,
            wall_ms: started.elapsed().as_secs_f64() * 1e3,
        }
    }
}

#[cfg(test)]
mod tests;
