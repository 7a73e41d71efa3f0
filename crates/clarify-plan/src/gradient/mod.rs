//! The gradient planner for the Franka Panda (DESIGN §5): a joint-space trajectory over the
//! scene's horizon (64 steps of 0.05 s) that maximises the smooth robustness of the spec on the
//! TCP, under joint-position limits, tanh-bounded joint velocities, table and obstacle clearance
//! of the whole arm, optimised with Adam from seeded multi-starts. Each start stops as soon as
//! the exact robustness reaches the requested margin with every constraint met; the result is
//! then re-verified by [`Plan::verified`].
//!
//! ```text
//!   smooth     STL robustness over sampled leaves: exact, log-sum-exp smooth, and its gradient
//!   leaves     propositions and predicates on the TCP and joints, with gradients
//!   objective  rollout, penalties and the end-to-end analytic gradient
//! ```

pub(crate) mod init;
pub(crate) mod leaves;
pub(crate) mod objective;
pub(crate) mod smooth;

use std::time::Instant;

use clarify_logic::Spec;
use clarify_logic::stl::Formula;
use clarify_scene::{Domain, Scene};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub use objective::Weights;

use crate::kinematics::{DOF, PandaKinematics, QD_MAX, READY};
use crate::planner::{
    MetricTrajectory, Plan, PlanError, PlanOptions, Planner, SolverStats, Trajectory,
};
use leaves::LeafModel;
use objective::{Evaluation, Objective};
use smooth::{Compiled, Leaf};

/// Settings of the gradient planner, with TeLoGraF-like defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct GradientConfig {
    /// Smooth-robustness temperature τ in 1/m (log-sum-exp sharpness).
    pub tau: f64,
    /// Adam step size on the velocity parameters.
    pub learning_rate: f64,
    /// Adam steps per start unless [`PlanOptions::max_iterations`] says otherwise.
    pub iterations: usize,
    /// Seeded starts unless [`PlanOptions::starts`] says otherwise.
    pub starts: usize,
    /// Joint velocity bound as a fraction of the datasheet limit (keeps a margin).
    pub velocity_fraction: f64,
    /// How far above the margin the smooth robustness is pushed before the spec term rests.
    pub target_extra: f64,
    /// Penalty weights.
    pub weights: Weights,
}

impl Default for GradientConfig {
    fn default() -> Self {
        GradientConfig {
            tau: 200.0,
            learning_rate: 0.03,
            iterations: 300,
            starts: 8,
            velocity_fraction: 0.8,
            target_extra: 0.02,
            weights: Weights::default(),
        }
    }
}

/// Smooth-robustness trajectory optimisation for the Panda.
#[derive(Debug, Clone, Default)]
pub struct GradientPlanner {
    /// Settings.
    pub config: GradientConfig,
}

impl GradientPlanner {
    /// A planner with the given settings.
    pub fn new(config: GradientConfig) -> Self {
        GradientPlanner { config }
    }

    fn objective(
        &self,
        scene: &Scene,
        formula: &Formula,
        margin: f64,
    ) -> Result<Objective, PlanError> {
        if scene.dt <= 0.0 || scene.horizon_steps == 0 {
            return Err(PlanError::BadSpec(format!(
                "scene `{}` has dt {} and horizon {}; both must be positive",
                scene.name, scene.dt, scene.horizon_steps
            )));
        }
        let steps = scene.horizon_steps;
        let compiled = Compiled::new(formula, scene.dt, steps + 1);
        let leaves = compiled
            .leaves()
            .iter()
            .map(|l| LeafModel::ground(scene, l))
            .collect::<Result<Vec<_>, _>>()?;
        let goals: Vec<&str> = compiled
            .leaves()
            .iter()
            .filter_map(|l| match l {
                Leaf::Prop(p) if p.name != "avoid" => p.args.first().map(String::as_str),
                _ => None,
            })
            .collect();
        let obstacles = scene
            .objects
            .iter()
            .filter(|o| o.kind == "obstacle" && !goals.contains(&o.id.as_str()))
            .map(|o| o.geometry.clone())
            .collect();
        let kinematics = PandaKinematics::default();
        let q0 = start_configuration(&kinematics, scene.start)?;
        Ok(Objective {
            kinematics,
            compiled,
            leaves,
            obstacles,
            q0,
            steps,
            dt: scene.dt,
            velocity_limit: QD_MAX.map(|v| self.config.velocity_fraction * v),
            table_z: scene.bounds[0][2],
            tau: self.config.tau,
            target: margin + self.config.target_extra,
            weights: self.config.weights.clone(),
        })
    }

    /// Runs Adam from one initialisation; returns the best admissible point seen and the
    /// iterations used.
    fn descend(
        &self,
        objective: &Objective,
        mut w: Vec<f64>,
        iterations: usize,
        options: &PlanOptions,
        started: Instant,
    ) -> Descent {
        let mut adam = Adam::new(w.len(), self.config.learning_rate);
        let mut best: Option<(Vec<f64>, Evaluation)> = None;
        let mut used = 0;
        let mut timed_out = false;
        for _ in 0..iterations {
            if started.elapsed() > options.time_limit {
                timed_out = true;
                break;
            }
            let eval = objective.evaluate(&w);
            used += 1;
            let better = eval.admissible && best.as_ref().is_none_or(|(_, b)| eval.exact > b.exact);
            let done = eval.admissible && eval.exact >= options.margin && !options.best_margin;
            let step = eval.gradient.clone();
            if better {
                best = Some((w.clone(), eval));
            }
            if done {
                break;
            }
            adam.step(&mut w, &step);
        }
        Descent {
            best,
            iterations: used,
            timed_out,
        }
    }
}

struct Descent {
    best: Option<(Vec<f64>, Evaluation)>,
    iterations: usize,
    timed_out: bool,
}

impl Planner for GradientPlanner {
    fn name(&self) -> &'static str {
        "gradient"
    }

    fn plan(&self, scene: &Scene, spec: &Spec, options: &PlanOptions) -> Result<Plan, PlanError> {
        let started = Instant::now();
        if scene.domain != Domain::Panda {
            return Err(PlanError::Unsupported(format!(
                "the gradient planner plans for the Panda arm; scene `{}` is a {:?} scene (use milp or automaton)",
                scene.name, scene.domain
            )));
        }
        let Spec::Stl(formula) = spec else {
            return Err(PlanError::Unsupported(
                "the gradient planner needs an STL spec; LTL tasks go to the automaton planner"
                    .into(),
            ));
        };
        let objective = self.objective(scene, formula, options.margin)?;
        let starts = options.starts.unwrap_or(self.config.starts).max(1);
        let iterations = options
            .max_iterations
            .unwrap_or(self.config.iterations)
            .max(1);
        let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
        let mut best: Option<(Vec<f64>, Evaluation)> = None;
        let mut stats = SolverStats::default();
        let mut timed_out = false;
        for k in 0..starts {
            let w0 = initial_parameters(k, scene, formula, &objective, &mut rng);
            let run = self.descend(&objective, w0, iterations, options, started);
            stats.iterations += run.iterations as u64;
            stats.starts += 1;
            if let Some((w, eval)) = run.best
                && best.as_ref().is_none_or(|(_, b)| eval.exact > b.exact)
            {
                best = Some((w, eval));
            }
            timed_out = run.timed_out;
            let reached = best
                .as_ref()
                .is_some_and(|(_, b)| b.exact >= options.margin);
            if timed_out || (reached && !options.best_margin) {
                break;
            }
        }
        let best_exact = best.as_ref().map(|(_, b)| b.exact);
        let Some((w, eval)) = best.filter(|(_, b)| b.exact >= 0.0) else {
            return Err(no_plan(timed_out, started, &stats, starts, best_exact));
        };
        stats.status = if eval.exact >= options.margin {
            "margin_reached".into()
        } else {
            "below_margin".into()
        };
        stats.objective = Some(eval.smooth);
        stats.counters.insert("loss".into(), eval.loss);
        stats
            .counters
            .insert("min_obstacle_clearance_m".into(), eval.min_clearance);
        let trajectory = Trajectory::Metric(trajectory(&objective, &w));
        Plan::verified(self.name(), scene, spec, trajectory, stats, started)
    }
}

fn no_plan(
    timed_out: bool,
    started: Instant,
    stats: &SolverStats,
    starts: usize,
    best_robustness: Option<f64>,
) -> PlanError {
    if timed_out {
        PlanError::TimedOut {
            reason: format!(
                "gradient: no admissible trajectory with robustness ≥ 0 after {} of {starts} starts",
                stats.starts
            ),
            elapsed_s: started.elapsed().as_secs_f64(),
        }
    } else {
        PlanError::Infeasible {
            reason: format!(
                "gradient: {} starts × Adam found no trajectory within joint limits and clear of \
                 the table and obstacles with robustness ≥ 0 (best {})",
                stats.starts,
                best_robustness.map_or("none admissible".to_string(), |r| format!("{r:.4}"))
            ),
            best_robustness,
        }
    }
}

/// Start k's velocity parameters: three of every four starts follow a visiting order read off
/// the formula (goal-directed waypoints); every fourth sweeps each joint in a random direction
/// with per-step jitter, for diversity.
fn initial_parameters(
    k: usize,
    scene: &Scene,
    formula: &Formula,
    objective: &Objective,
    rng: &mut ChaCha8Rng,
) -> Vec<f64> {
    let steps = objective.steps;
    if k % 4 != 3 {
        let visits = init::sample_visits(formula, rng);
        if !visits.goals.is_empty() {
            let order = init::random_order(&visits, rng);
            return init::waypoint_parameters(
                &objective.kinematics,
                scene,
                &order,
                objective.q0,
                steps,
                objective.dt,
                &objective.velocity_limit,
            );
        }
    }
    let sweep: [f64; DOF] = std::array::from_fn(|_| rng.gen_range(-0.8..0.8));
    (0..steps * DOF)
        .map(|i| sweep[i % DOF] + rng.gen_range(-0.2..0.2))
        .collect()
}

/// The sampled trajectory of parameters `w`: TCP positions and joint angles.
fn trajectory(objective: &Objective, w: &[f64]) -> MetricTrajectory {
    let roll = objective.rollout(w);
    MetricTrajectory {
        times: (0..roll.q.len()).map(|t| t as f64 * objective.dt).collect(),
        positions: roll.q.iter().map(|q| objective.kinematics.tcp(q)).collect(),
        configurations: roll.q.iter().map(|q| q.to_vec()).collect(),
    }
}

/// The arm configuration whose TCP is at the scene's start position: the ready pose, refined
/// by damped least squares when the scene starts elsewhere.
fn start_configuration(kin: &PandaKinematics, start: [f64; 3]) -> Result<[f64; DOF], PlanError> {
    let mut q = READY;
    for _ in 0..100 {
        let f = kin.frames(&q);
        let e: [f64; 3] = std::array::from_fn(|k| start[k] - f.tcp[k]);
        if e.iter().map(|v| v * v).sum::<f64>().sqrt() < 1e-4 {
            return Ok(q);
        }
        // Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e
        let j = f.tcp_jacobian();
        let mut a = [[0.0; 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                a[r][c] = (0..DOF).map(|k| j[r][k] * j[c][k]).sum::<f64>();
            }
            a[r][r] += 1e-4;
        }
        let y = solve3(a, e).ok_or_else(|| {
            PlanError::BadSpec(format!(
                "start position {start:?} is at a singular configuration"
            ))
        })?;
        for k in 0..DOF {
            q[k] += (0..3).map(|r| j[r][k] * y[r]).sum::<f64>();
        }
    }
    Err(PlanError::BadSpec(format!(
        "scene start position {start:?} is out of the Panda's reach from the ready pose"
    )))
}

fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if d.abs() < 1e-15 {
        return None;
    }
    Some(std::array::from_fn(|k| {
        let mut m = a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        det(m) / d
    }))
}

/// Adam (Kingma & Ba) with the usual β₁ = 0.9, β₂ = 0.999.
struct Adam {
    lr: f64,
    m: Vec<f64>,
    v: Vec<f64>,
    t: i32,
}

impl Adam {
    fn new(n: usize, lr: f64) -> Self {
        Adam {
            lr,
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
        }
    }

    fn step(&mut self, x: &mut [f64], g: &[f64]) {
        const B1: f64 = 0.9;
        const B2: f64 = 0.999;
        self.t += 1;
        let (c1, c2) = (1.0 - B1.powi(self.t), 1.0 - B2.powi(self.t));
        for i in 0..x.len() {
            self.m[i] = B1 * self.m[i] + (1.0 - B1) * g[i];
            self.v[i] = B2 * self.v[i] + (1.0 - B2) * g[i] * g[i];
            x[i] -= self.lr * (self.m[i] / c1) / ((self.v[i] / c2).sqrt() + 1e-8);
        }
    }
}

#[cfg(test)]
mod tests;
