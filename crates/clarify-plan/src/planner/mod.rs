//! The planner interface every back end implements (DESIGN §5): a [`Planner`] turns a scene and a
//! specification into a [`Plan`], and every plan it returns has been re-checked with the exact
//! semantics of clarify-logic by [`verify`] (a plan whose exact robustness is negative is an
//! [`PlanError::Infeasible`], never a success).

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use clarify_logic::Spec;
use clarify_scene::Scene;
use serde::{Deserialize, Serialize};

mod auto;
mod check;
pub mod draw;

pub use auto::{AutoPlanner, PlannerKind};

/// Knobs shared by every planner; each back end documents which ones it reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanOptions {
    /// Seed for every random choice (initialisations, restarts); equal seeds give equal plans.
    pub seed: u64,
    /// Wall-clock budget; a planner that runs out returns [`PlanError::TimedOut`].
    pub time_limit: Duration,
    /// Robustness margin ρ_min the planner aims for (gradient: early-stop threshold on the exact
    /// robustness; MILP: the margin constraint ρ ≥ ρ_min). A returned plan only needs ρ ≥ 0.
    pub margin: f64,
    /// Ask for the best margin instead of the first plan above `margin` (MILP: bisect on ρ_min;
    /// gradient: keep optimising all starts to the iteration limit).
    pub best_margin: bool,
    /// Iteration cap per start (gradient: Adam steps; MILP: lazy obstacle rounds per solve);
    /// `None` means the planner's default. Unlike the time limit it is a deterministic budget:
    /// a plan found within it does not depend on how loaded the machine is.
    pub max_iterations: Option<usize>,
    /// Number of seeded starts (gradient multi-start); `None` means the planner's default.
    pub starts: Option<usize>,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            seed: 0,
            time_limit: Duration::from_secs(30),
            margin: 0.01,
            best_margin: false,
            max_iterations: None,
            starts: None,
        }
    }
}

/// A sampled trajectory in a metric domain (Panda tabletop, Go2 sites).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricTrajectory {
    /// Sample times in seconds, strictly increasing, starting at 0.
    pub times: Vec<f64>,
    /// The robot point the propositions talk about at each sample, world frame, metres: the
    /// Panda TCP, or the Go2 base centre (z = 0 on a floor plan).
    pub positions: Vec<[f64; 3]>,
    /// Full configuration at each sample where the robot has one (Panda: 7 joint angles in
    /// radians); empty for point robots.
    pub configurations: Vec<Vec<f64>>,
}

/// A path through a graph domain's transition system (City).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraphPath {
    /// Node indices into the scene's transition system, from the start node on.
    pub nodes: Vec<usize>,
    /// The node names, one per entry of `nodes`.
    pub names: Vec<String>,
    /// The word the path reads: the propositions true at each visited node.
    pub word: Vec<Vec<String>>,
    /// For an ω-task, where the repeated cycle starts in `nodes` (the run is
    /// `nodes[..c] · nodes[c..]^ω`); `None` for a finite (LTLf) path.
    pub cycle_start: Option<usize>,
    /// Total edge length in metres (prefix plus one pass of the cycle).
    pub length: f64,
}

/// What a planner produced: timed states for metric domains, a node path and word for graphs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Trajectory {
    /// Timed states (Panda, school, factory).
    Metric(MetricTrajectory),
    /// A landmark path (City).
    Graph(GraphPath),
}

/// How the solver got there: the kind of record Clarabel keeps for its solutions.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SolverStats {
    /// Solver status in the back end's words, e.g. `early_stop`, `optimal`, `feasible`.
    pub status: String,
    /// Iterations summed over all starts (Adam steps, simplex/B&B nodes, search pops).
    pub iterations: u64,
    /// Starts or restarts tried.
    pub starts: u32,
    /// Final objective value where the solver has one (e.g. the smooth robustness).
    pub objective: Option<f64>,
    /// Back-end specific counters, e.g. `binaries`, `constraints`, `product_states`.
    pub counters: BTreeMap<String, f64>,
}

/// A verified plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Which planner produced it (`gradient`, `milp`, `automaton`).
    pub planner: String,
    /// The trajectory or path.
    pub trajectory: Trajectory,
    /// Exact robustness under the spec (clarify-logic semantics, evaluated at t = 0); always
    /// ≥ 0 in a returned plan. For an LTL plan: +∞ when the word satisfies the formula.
    pub robustness: f64,
    /// Solver statistics.
    pub stats: SolverStats,
    /// Wall time of the whole `plan` call, verification included.
    pub wall_time: Duration,
}

impl Plan {
    /// Checks `trajectory` against `spec` with the exact semantics and wraps it as a plan; the
    /// one way a planner should build its result, so no unverified plan escapes.
    pub fn verified(
        planner: &str,
        scene: &Scene,
        spec: &Spec,
        trajectory: Trajectory,
        stats: SolverStats,
        started: Instant,
    ) -> Result<Plan, PlanError> {
        let robustness = verify(scene, spec, &trajectory)?;
        if robustness.is_nan() || robustness < 0.0 {
            return Err(PlanError::Infeasible {
                reason: format!(
                    "{planner}: best trajectory found has exact robustness {robustness:.4} < 0"
                ),
                best_robustness: Some(robustness),
            });
        }
        Ok(Plan {
            planner: planner.to_string(),
            trajectory,
            robustness,
            stats,
            wall_time: started.elapsed(),
        })
    }
}

/// Why no plan came back.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// No trajectory satisfying the spec was found (or the best one violates it).
    #[error("infeasible: {reason}")]
    Infeasible {
        /// What was tried and why it failed.
        reason: String,
        /// Exact robustness of the best trajectory found, if any.
        best_robustness: Option<f64>,
    },
    /// The planner cannot handle this domain or spec fragment; try another planner.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// The time limit ran out before a verified plan was found.
    #[error("timed out after {elapsed_s:.2} s: {reason}")]
    TimedOut {
        /// What was still running.
        reason: String,
        /// Seconds spent.
        elapsed_s: f64,
    },
    /// The spec is malformed for this scene (unknown object, wrong logic, bad interval).
    #[error("bad specification: {0}")]
    BadSpec(String),
    /// The back-end solver failed in a way that says nothing about the spec.
    #[error("solver failure: {0}")]
    Solver(String),
}

/// Something that plans trajectories for specifications (paper eq. 4).
pub trait Planner {
    /// The planner's name as the CLI and the journal show it.
    fn name(&self) -> &'static str;

    /// Plans a trajectory for `spec` in `scene`; the returned plan is verified with [`verify`].
    fn plan(&self, scene: &Scene, spec: &Spec, options: &PlanOptions) -> Result<Plan, PlanError>;
}

/// Exact robustness of `trajectory` under `spec` at t = 0 with the default semantics (closed
/// until, truncated end of trace, weak next); for LTL, +∞ if the word satisfies it, else −∞.
pub fn verify(scene: &Scene, spec: &Spec, trajectory: &Trajectory) -> Result<f64, PlanError> {
    match (spec, trajectory) {
        (Spec::Stl(formula), Trajectory::Metric(traj)) => {
            check::stl_robustness(scene, formula, traj)
        }
        (Spec::Ltl(formula), Trajectory::Graph(path)) => {
            check::ltl_robustness(scene, formula, path)
        }
        (Spec::Stl(_), Trajectory::Graph(_)) => Err(PlanError::BadSpec(
            "an STL spec cannot be checked on a graph path; write the City task in LTL".into(),
        )),
        (Spec::Ltl(_), Trajectory::Metric(_)) => Err(PlanError::BadSpec(
            "an LTL spec cannot be checked on a metric trajectory; write the task in STL".into(),
        )),
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use clarify_logic::stl::Formula;
    use clarify_scene::{Domain, Geometry, SceneObject};

    use super::*;

    fn one_ball_scene() -> Scene {
        Scene {
            name: "test".into(),
            domain: Domain::Panda,
            bounds: [[0.0, -1.0, 0.0], [1.0, 1.0, 1.0]],
            start: [0.0, 0.0, 0.0],
            dt: 0.5,
            horizon_steps: 2,
            objects: vec![SceneObject {
                id: "ball".into(),
                name: "ball".into(),
                kind: "object".into(),
                attributes: BTreeMap::new(),
                geometry: Geometry::Sphere {
                    center: [1.0, 0.0, 0.0],
                    radius: 0.2,
                },
            }],
            graph: None,
        }
    }

    fn straight_line(end_x: f64) -> Trajectory {
        Trajectory::Metric(MetricTrajectory {
            times: vec![0.0, 0.5, 1.0],
            positions: vec![[0.0, 0.0, 0.0], [end_x / 2.0, 0.0, 0.0], [end_x, 0.0, 0.0]],
            configurations: vec![],
        })
    }

    #[test]
    fn a_trajectory_that_reaches_the_ball_is_a_verified_plan() {
        let scene = one_ball_scene();
        let spec = Spec::Stl(Formula::eventually(
            0.0,
            1.0,
            Formula::prop("reach", "ball"),
        ));
        let plan = Plan::verified(
            "test",
            &scene,
            &spec,
            straight_line(1.0),
            SolverStats::default(),
            Instant::now(),
        )
        .expect("reaching trajectory verifies");
        assert!((plan.robustness - 0.2).abs() < 1e-12);
    }

    #[test]
    fn a_trajectory_with_negative_robustness_is_reported_infeasible() {
        let scene = one_ball_scene();
        let spec = Spec::Stl(Formula::eventually(
            0.0,
            1.0,
            Formula::prop("reach", "ball"),
        ));
        let result = Plan::verified(
            "test",
            &scene,
            &spec,
            straight_line(0.5),
            SolverStats::default(),
            Instant::now(),
        );
        match result {
            Err(PlanError::Infeasible {
                best_robustness: Some(r),
                ..
            }) => assert!((r + 0.3).abs() < 1e-12),
            other => panic!("expected infeasible, got {other:?}"),
        }
    }

    #[test]
    fn a_proposition_on_an_unknown_object_is_a_bad_spec() {
        let scene = one_ball_scene();
        let spec = Spec::Stl(Formula::prop("reach", "ghost"));
        let err = verify(&scene, &spec, &straight_line(1.0)).expect_err("unknown object");
        assert!(
            matches!(err, PlanError::BadSpec(ref m) if m.contains("ghost")),
            "{err}"
        );
    }

    #[test]
    fn until_window_is_closed_and_time_based() {
        let scene = one_ball_scene();
        // x stays below 0.6 until the ball is reached: violated at t = 1 (x = 1 > 0.6 while the
        // closed until also needs φ at the switch time).
        let spec = Spec::Stl(Formula::until(
            0.0,
            1.0,
            Formula::Pred(clarify_logic::stl::Predicate {
                lhs: clarify_logic::stl::Expr::Var("x".into()),
                op: clarify_logic::stl::CmpOp::Lt,
                rhs: clarify_logic::stl::Expr::Num(0.6),
            }),
            Formula::prop("reach", "ball"),
        ));
        let r = verify(&scene, &spec, &straight_line(1.0)).expect("evaluates");
        assert!((r - -0.3).abs() < 1e-12, "r = {r}");
    }

    fn line_graph() -> Scene {
        Scene {
            name: "line".into(),
            domain: Domain::City,
            bounds: [[0.0, 0.0, 0.0], [2.0, 1.0, 0.0]],
            start: [0.0, 0.0, 0.0],
            dt: 1.0,
            horizon_steps: 10,
            objects: vec![],
            graph: Some(clarify_scene::TransitionSystem {
                nodes: vec!["a".into(), "b".into(), "c".into()],
                positions: vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]],
                edges: vec![(0, 1, 1.0), (1, 2, 1.0)],
                start: 0,
                labels: vec![vec!["a".into()], vec!["b".into()], vec!["c".into()]],
            }),
        }
    }

    fn graph_path(nodes: &[usize], cycle_start: Option<usize>) -> Trajectory {
        let names = ["a", "b", "c"];
        Trajectory::Graph(GraphPath {
            nodes: nodes.to_vec(),
            names: nodes.iter().map(|&n| names[n].to_string()).collect(),
            word: nodes.iter().map(|&n| vec![names[n].to_string()]).collect(),
            cycle_start,
            length: 0.0,
        })
    }

    #[test]
    fn ltl_paths_are_checked_on_the_scene_graph() {
        use clarify_logic::ltl::Ltl;
        let scene = line_graph();
        let reach_c = Spec::Ltl(Ltl::finally(Ltl::prop("c")));
        assert_eq!(
            verify(&scene, &reach_c, &graph_path(&[0, 1, 2], None)),
            Ok(f64::INFINITY)
        );
        assert_eq!(
            verify(&scene, &reach_c, &graph_path(&[0, 1], None)),
            Ok(f64::NEG_INFINITY)
        );
        let reach_at_c = Spec::Ltl(Ltl::finally(Ltl::prop("at(c)")));
        assert_eq!(
            verify(&scene, &reach_at_c, &graph_path(&[0, 1, 2], None)),
            Ok(f64::INFINITY),
            "at(c) reads the label c"
        );
        assert_eq!(
            verify(&scene, &reach_at_c, &graph_path(&[0, 1], None)),
            Ok(f64::NEG_INFINITY)
        );
        let patrol = Spec::Ltl(Ltl::and(
            Ltl::globally(Ltl::finally(Ltl::prop("a"))),
            Ltl::globally(Ltl::finally(Ltl::prop("c"))),
        ));
        let lasso = graph_path(&[0, 1, 2, 1], Some(0));
        assert_eq!(verify(&scene, &patrol, &lasso), Ok(f64::INFINITY));
        let jump = graph_path(&[0, 2], None);
        assert!(matches!(
            verify(&scene, &reach_c, &jump),
            Err(PlanError::Solver(_))
        ));
        let open_cycle = graph_path(&[0, 1, 2], Some(0));
        assert!(matches!(
            verify(&scene, &patrol, &open_cycle),
            Err(PlanError::Solver(_))
        ));
    }
}
