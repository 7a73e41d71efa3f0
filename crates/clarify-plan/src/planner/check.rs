//! The exact re-check behind [`super::verify`]: turn a trajectory into the signals a formula reads
//! (the robot point's `x`, `y`, `z`, the joint angles `q1`…`q7`, and each grounded proposition's
//! robustness from the scene), then evaluate the exact semantics at t = 0.
//!
//! The evaluator here is by definition (DESIGN §3): windows in time units with a 1e-9 tolerance,
//! closed until, truncated end of trace, weak next.

use clarify_logic::ltl::{FiniteWord, Lasso, Ltl, holds_on_finite, holds_on_lasso, letter};
use clarify_logic::stl::{CmpOp, Expr, Formula, Interval, Prop};
use clarify_scene::Scene;

use super::{GraphPath, MetricTrajectory, PlanError};

const WINDOW_TOL: f64 = 1e-9;

/// Exact STL robustness of a metric trajectory at t = 0.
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
    let signals = Signals::build(scene, formula, traj)?;
    Ok(signals.rho(formula, 0))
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
        letters.push(letter(labels));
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

/// The columns a formula reads, sampled on the trajectory's times.
struct Signals<'a> {
    times: &'a [f64],
    traj: &'a MetricTrajectory,
    props: Vec<(Prop, Vec<f64>)>,
}

impl<'a> Signals<'a> {
    fn build(
        scene: &Scene,
        formula: &Formula,
        traj: &'a MetricTrajectory,
    ) -> Result<Self, PlanError> {
        let mut props = Vec::new();
        for prop in formula.props() {
            let column = traj
                .positions
                .iter()
                .map(|p| proposition_robustness(scene, &prop, *p))
                .collect::<Result<Vec<_>, _>>()?;
            props.push((prop, column));
        }
        let signals = Signals {
            times: &traj.times,
            traj,
            props,
        };
        signals.check_vars(formula)?;
        Ok(signals)
    }

    fn check_vars(&self, formula: &Formula) -> Result<(), PlanError> {
        let mut missing = None;
        formula.visit(&mut |f| {
            if let Formula::Pred(p) = f {
                for e in [&p.lhs, &p.rhs] {
                    visit_vars(e, &mut |name| {
                        if self.var(name, 0).is_none() && missing.is_none() {
                            missing = Some(name.to_string());
                        }
                    });
                }
            }
        });
        match missing {
            Some(name) => Err(PlanError::BadSpec(format!(
                "signal `{name}` is not part of a trajectory (use x, y, z or q1..q7)"
            ))),
            None => Ok(()),
        }
    }

    fn var(&self, name: &str, i: usize) -> Option<f64> {
        let p = self.traj.positions[i];
        match name {
            "x" => Some(p[0]),
            "y" => Some(p[1]),
            "z" => Some(p[2]),
            "t" | "time" => Some(self.times[i]),
            _ => {
                let k: usize = name.strip_prefix('q')?.parse().ok()?;
                self.traj
                    .configurations
                    .get(i)?
                    .get(k.checked_sub(1)?)
                    .copied()
            }
        }
    }

    fn expr(&self, e: &Expr, i: usize) -> f64 {
        match e {
            Expr::Num(v) => *v,
            Expr::Var(name) => self.var(name, i).unwrap_or(f64::NAN),
            Expr::Neg(a) => -self.expr(a, i),
            Expr::Add(a, b) => self.expr(a, i) + self.expr(b, i),
            Expr::Sub(a, b) => self.expr(a, i) - self.expr(b, i),
            Expr::Mul(a, b) => self.expr(a, i) * self.expr(b, i),
            Expr::Div(a, b) => self.expr(a, i) / self.expr(b, i),
        }
    }

    fn window(&self, interval: &Interval, i: usize) -> impl Iterator<Item = usize> + '_ {
        let t0 = self.times[i];
        let (lo, hi) = (interval.lo, interval.hi);
        (i..self.times.len()).filter(move |&j| {
            let d = self.times[j] - t0;
            d >= lo - WINDOW_TOL && d <= hi + WINDOW_TOL
        })
    }

    fn rho(&self, f: &Formula, i: usize) -> f64 {
        match f {
            Formula::True => f64::INFINITY,
            Formula::False => f64::NEG_INFINITY,
            Formula::Pred(p) => {
                let (a, b) = (self.expr(&p.lhs, i), self.expr(&p.rhs, i));
                match p.op {
                    CmpOp::Gt | CmpOp::Ge => a - b,
                    CmpOp::Lt | CmpOp::Le => b - a,
                    CmpOp::Eq => -(a - b).abs(),
                    CmpOp::Ne => (a - b).abs(),
                }
            }
            Formula::Prop(p) => self
                .props
                .iter()
                .find(|(q, _)| q == p)
                .map_or(f64::NAN, |(_, col)| col[i]),
            Formula::Not(a) => -self.rho(a, i),
            Formula::And(v) => v
                .iter()
                .map(|c| self.rho(c, i))
                .fold(f64::INFINITY, f64::min),
            Formula::Or(v) => v
                .iter()
                .map(|c| self.rho(c, i))
                .fold(f64::NEG_INFINITY, f64::max),
            Formula::Implies(a, b) => (-self.rho(a, i)).max(self.rho(b, i)),
            Formula::Iff(a, b) => {
                let (ra, rb) = (self.rho(a, i), self.rho(b, i));
                (-ra).max(rb).min((-rb).max(ra))
            }
            Formula::Next(a) => {
                if i + 1 < self.times.len() {
                    self.rho(a, i + 1)
                } else {
                    f64::INFINITY
                }
            }
            Formula::Eventually(w, a) => self
                .window(w, i)
                .map(|j| self.rho(a, j))
                .fold(f64::NEG_INFINITY, f64::max),
            Formula::Always(w, a) => self
                .window(w, i)
                .map(|j| self.rho(a, j))
                .fold(f64::INFINITY, f64::min),
            Formula::Until(w, a, b) => self
                .window(w, i)
                .map(|j| {
                    let hold = (i..=j)
                        .map(|k| self.rho(a, k))
                        .fold(f64::INFINITY, f64::min);
                    self.rho(b, j).min(hold)
                })
                .fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

fn visit_vars(e: &Expr, f: &mut impl FnMut(&str)) {
    match e {
        Expr::Num(_) => {}
        Expr::Var(name) => f(name),
        Expr::Neg(a) => visit_vars(a, f),
        Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
            visit_vars(a, f);
            visit_vars(b, f);
        }
    }
}
