//! The exact re-check behind [`super::verify`]: turn a trajectory into the signals a formula reads
//! (the robot point's `x`, `y`, `z`, the joint angles `q1`…`q7`, and each grounded proposition's
//! robustness from the scene), then evaluate the exact semantics at t = 0.
//!
//! Evaluation is clarify-logic's exact semantics with the DESIGN §3 defaults: closed until,
//! truncated end of trace, weak next.

use clarify_logic::ltl::{FiniteWord, Lasso, Ltl, holds_on_finite, holds_on_lasso, letter};
use clarify_logic::stl::{EvalOptions, Formula, Prop, Trace, robustness};
use clarify_scene::Scene;

use super::{GraphPath, MetricTrajectory, PlanError};

/// Exact STL robustness of a metric trajectory at t = 0, by clarify-logic's evaluator.
pub(super) fn stl_robustness(
    scene: &Scene,
    formula: &Formula,
    traj: &MetricTrajectory,
) -> Result<f64, PlanError> {
    if traj.times.is_empty() || traj.times.len() != traj.positions.len() {
        return Err(PlanError::Solver(format!(
            "trajectory has {} times and {} positions; they must be equal and non-zero",
            traj.times.len(),
            traj.positions.len()
        )));
    }
    let trace = signals(scene, formula, traj)?;
    robustness(formula, &trace, &EvalOptions::default())
        .map_err(|e| PlanError::BadSpec(e.to_string()))
}

/// The columns a formula can read: `x`, `y`, `z`, `t`, the joint angles `q1`…`q7` where the
/// trajectory has them, and one column per proposition (its key, e.g. `reach(red_cube)`).
fn signals(scene: &Scene, formula: &Formula, traj: &MetricTrajectory) -> Result<Trace, PlanError> {
    let axis = |k: usize| traj.positions.iter().map(|p| p[k]).collect::<Vec<f64>>();
    let mut columns = vec![
        ("x".to_string(), axis(0)),
        ("y".to_string(), axis(1)),
        ("z".to_string(), axis(2)),
        ("t".to_string(), traj.times.clone()),
    ];
    let joints = traj.configurations.first().map_or(0, Vec::len);
    if traj.configurations.len() == traj.times.len() {
        for j in 0..joints {
            let column = traj
                .configurations
                .iter()
                .map(|q| q.get(j).copied().unwrap_or(f64::NAN))
                .collect();
            columns.push((format!("q{}", j + 1), column));
        }
    }
    for prop in formula.props() {
        let column = traj
            .positions
            .iter()
            .map(|p| proposition_robustness(scene, &prop, *p))
            .collect::<Result<Vec<_>, _>>()?;
        columns.push((prop.key(), column));
    }
    Trace::new(traj.times.clone(), columns).map_err(|e| PlanError::Solver(e.to_string()))
}

/// Exact LTL verdict of a graph path; +∞ when satisfied, −∞ when not. The word is re-read from
/// the scene's transition system (not taken from the planner), and every step must follow an
/// edge or stay put; a lasso's closing step from its last node back to the cycle start too.
pub(super) fn ltl_robustness(
    scene: &Scene,
    formula: &Ltl,
    path: &GraphPath,
) -> Result<f64, PlanError> {
    let graph = scene.graph.as_ref().ok_or_else(|| {
        PlanError::BadSpec(format!(
            "scene `{}` has no transition system to check a graph path against",
            scene.name
        ))
    })?;
    if path.nodes.is_empty() {
        return Err(PlanError::Solver("the graph path has no nodes".into()));
    }
    let adjacency = graph.adjacency();
    let step_ok = |a: usize, b: usize| {
        a == b
            || adjacency
                .get(a)
                .is_some_and(|next| next.iter().any(|(n, _)| *n == b))
    };
    let mut letters = Vec::with_capacity(path.nodes.len());
    for (i, &node) in path.nodes.iter().enumerate() {
        let labels = graph.labels.get(node).ok_or_else(|| {
            PlanError::Solver(format!(
                "graph path visits node {node}, which the scene lacks"
            ))
        })?;
        if i > 0 && !step_ok(path.nodes[i - 1], node) {
            return Err(PlanError::Solver(format!(
                "graph path steps from node {} to node {node} without an edge",
                path.nodes[i - 1]
            )));
        }
        // A City proposition is spelt `X` or `at(X)` (DESIGN §9 lists `at(ID)`); the node's
        // letter holds both spellings so either formula is checked against the same map.
        let spelt: Vec<String> = labels
            .iter()
            .flat_map(|l| [l.clone(), format!("at({l})")])
            .collect();
        letters.push(letter(&spelt));
    }
    let holds = match path.cycle_start {
        None => {
            let word = FiniteWord::new(letters).map_err(|e| PlanError::Solver(e.to_string()))?;
            holds_on_finite(formula, &word)
        }
        Some(c) => {
            let (Some(&last), Some(&first)) = (path.nodes.last(), path.nodes.get(c)) else {
                return Err(PlanError::Solver(format!(
                    "graph path cycle starts at step {c} of {}",
                    path.nodes.len()
                )));
            };
            if !step_ok(last, first) {
                return Err(PlanError::Solver(format!(
                    "graph path cycle does not close: no edge from node {last} back to node {first}"
                )));
            }
            let cycle = letters.split_off(c);
            let word = Lasso::new(letters, cycle).map_err(|e| PlanError::Solver(e.to_string()))?;
            holds_on_lasso(formula, &word)
        }
    };
    Ok(if holds {
        f64::INFINITY
    } else {
        f64::NEG_INFINITY
    })
}

/// Robustness of a grounded proposition at a robot point, as the scene defines it.
fn proposition_robustness(scene: &Scene, prop: &Prop, point: [f64; 3]) -> Result<f64, PlanError> {
    scene
        .proposition_robustness(prop, point)
        .map_err(|e| PlanError::BadSpec(e.to_string()))
}
