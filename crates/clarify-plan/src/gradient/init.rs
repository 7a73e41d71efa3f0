//! Goal-directed initialisations for the multi-start: read a visiting order off the formula
//! (which goals, in which order), put the hand on each goal by inverse kinematics, and turn the
//! joint-space path through those poses into velocity parameters.
//!
//! Smooth robustness cannot reorder visits on its own (swapping two goals means passing through
//! worse trajectories), so each start commits to one order consistent with the spec's ordering
//! cues and lets Adam do the rest: `F(a ∧ F b)` visits a before b, `¬x U y` visits y before x,
//! a disjunction picks one branch at random, and unconstrained goals are shuffled.

use clarify_logic::stl::{Formula, Prop};
use clarify_scene::Scene;
use clarify_scene::geometry::centroid;
use rand::Rng;
use rand::seq::SliceRandom;

use crate::kinematics::{DOF, PandaKinematics, Q_MAX, Q_MIN};

/// Height above a goal the hand passes through on the way in and out (m).
const HOVER: f64 = 0.12;
/// Time between the hover point and the goal (s).
const HOVER_TIME: f64 = 0.25;

/// One goal to visit: when the formula wants it (absolute seconds, an estimate for nested
/// windows) and how long it wants the hand held there.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Visit {
    /// Object id.
    pub id: String,
    /// Earliest wanted arrival (s).
    pub lo: f64,
    /// Latest wanted arrival (s).
    pub hi: f64,
    /// Hold time (s), from a stay wrapper `G[0,d]`.
    pub dwell: f64,
}

/// Goals to visit and "a before b" constraints between them (object ids).
#[derive(Debug, Default, Clone, PartialEq)]
pub(crate) struct VisitPlan {
    /// Goals in first-mention order.
    pub goals: Vec<Visit>,
    /// Pairs (earlier, later).
    pub before: Vec<(String, String)>,
}

/// The time context a subformula is evaluated in.
#[derive(Debug, Clone, Copy)]
struct Window {
    lo: f64,
    hi: f64,
    dwell: f64,
}

/// Samples the goals one start will visit: disjunctions choose a random branch.
pub(crate) fn sample_visits(formula: &Formula, rng: &mut impl Rng) -> VisitPlan {
    let mut plan = VisitPlan::default();
    let now = Window {
        lo: 0.0,
        hi: 0.0,
        dwell: 0.0,
    };
    collect(formula, now, rng, &mut plan);
    plan
}

fn reach_target(f: &Formula) -> Option<&Prop> {
    match f {
        Formula::Prop(p) if p.name != "avoid" => Some(p),
        _ => None,
    }
}

/// Whether `f` talks about the present sample (a proposition, possibly held by `G`), not about
/// a later time that `F` or `U` chooses.
fn is_immediate(f: &Formula) -> bool {
    match f {
        Formula::Prop(_) | Formula::Not(_) => true,
        Formula::Always(_, a) => is_immediate(a),
        _ => false,
    }
}

/// Adds the goals of `f` (evaluated within `win`) to `plan`; returns the ids it added.
fn collect(f: &Formula, win: Window, rng: &mut impl Rng, plan: &mut VisitPlan) -> Vec<String> {
    match f {
        Formula::Prop(p) if p.name != "avoid" => {
            let id = p.args.first().cloned().unwrap_or_default();
            if !plan.goals.iter().any(|g| g.id == id) {
                plan.goals.push(Visit {
                    id: id.clone(),
                    lo: win.lo,
                    hi: win.hi,
                    dwell: win.dwell,
                });
            }
            vec![id]
        }
        Formula::Eventually(i, a) => {
            let inner = Window {
                lo: win.lo + i.lo,
                hi: win.hi + i.hi,
                dwell: win.dwell,
            };
            collect(a, inner, rng, plan)
        }
        Formula::Always(i, a) => {
            let inner = Window {
                lo: win.lo + i.lo,
                hi: win.hi + i.lo,
                dwell: win.dwell.max(i.hi - i.lo),
            };
            collect(a, inner, rng, plan)
        }
        Formula::Next(a) => collect(a, win, rng, plan),
        Formula::Or(kids) => match kids.as_slice().choose(rng) {
            Some(kid) => collect(kid, win, rng, plan),
            None => vec![],
        },
        Formula::And(kids) => {
            // Goals reached "here" come before goals inside nested temporal operators:
            // F(a ∧ F b) means a, then b.
            let (here, later): (Vec<&Formula>, Vec<&Formula>) =
                kids.iter().partition(|k| is_immediate(k));
            let now: Vec<String> = here
                .iter()
                .flat_map(|k| collect(k, win, rng, plan))
                .collect();
            let mut all = now.clone();
            for k in later {
                let nested = collect(k, win, rng, plan);
                if matches!(k, Formula::Eventually(..) | Formula::Until(..)) {
                    for a in &now {
                        for b in &nested {
                            plan.before.push((a.clone(), b.clone()));
                        }
                    }
                }
                all.extend(nested);
            }
            all
        }
        Formula::Until(i, lhs, rhs) => {
            let inner = Window {
                lo: win.lo + i.lo,
                hi: win.hi + i.hi,
                dwell: win.dwell,
            };
            let first = collect(rhs, inner, rng, plan);
            if let Formula::Not(held_off) = lhs.as_ref()
                && let Some(p) = reach_target(held_off)
            {
                let id = p.args.first().cloned().unwrap_or_default();
                for a in &first {
                    plan.before.push((a.clone(), id.clone()));
                }
            }
            first
        }
        _ => vec![],
    }
}

/// A random order of the goals that respects every `before` pair it can (cycles are broken by
/// taking any remaining goal).
pub(crate) fn random_order(plan: &VisitPlan, rng: &mut impl Rng) -> Vec<Visit> {
    let mut left = plan.goals.clone();
    left.shuffle(rng);
    let mut order = Vec::with_capacity(left.len());
    while !left.is_empty() {
        let free = left
            .iter()
            .position(|g| {
                !plan
                    .before
                    .iter()
                    .any(|(a, b)| *b == g.id && *a != g.id && left.iter().any(|l| l.id == *a))
            })
            .unwrap_or(0);
        order.push(left.remove(free));
    }
    order
}

/// Velocity parameters that drive the arm from `q0` through a hand-down pose on each goal in
/// `order`, at times spread over the horizon and pulled into each goal's window, holding each
/// for its dwell time.
pub(crate) fn waypoint_parameters(
    kin: &PandaKinematics,
    scene: &Scene,
    order: &[Visit],
    q0: [f64; DOF],
    steps: usize,
    dt: f64,
    velocity_limit: &[f64; DOF],
) -> Vec<f64> {
    let horizon = steps as f64 * dt;
    let mut waypoints = vec![(0usize, q0)];
    let mut q = q0;
    let mut free_from = 0.0;
    for (k, visit) in order.iter().enumerate() {
        let Some(object) = scene.object(&visit.id) else {
            continue;
        };
        let goal = centroid(&object.geometry);
        let hover = [goal[0], goal[1], goal[2] + HOVER];
        let q_hover = hand_down_ik(kin, hover, q);
        q = hand_down_ik(kin, goal, q_hover);
        let even = (k + 1) as f64 * horizon / (order.len() + 1) as f64;
        let hi = visit.hi.min(horizon - visit.dwell);
        let arrive = even
            .clamp(visit.lo.min(hi), hi)
            .max(free_from + HOVER_TIME + dt)
            .min(horizon);
        let leave = (arrive + visit.dwell).min(horizon);
        let step = |t: f64| (t / dt).round().max(0.0) as usize;
        push_after(&mut waypoints, step(arrive - HOVER_TIME), q_hover);
        push_after(&mut waypoints, step(arrive), q);
        push_after(&mut waypoints, step(leave), q);
        push_after(&mut waypoints, step(leave + HOVER_TIME), q_hover);
        q = q_hover;
        free_from = leave + HOVER_TIME;
    }
    let mut w = vec![0.0; steps * DOF];
    let mut current = q0;
    for s in 0..steps {
        let target = interpolate(&waypoints, s + 1);
        for j in 0..DOF {
            let ratio = ((target[j] - current[j]) / dt / velocity_limit[j]).clamp(-0.95, 0.95);
            w[s * DOF + j] = ratio.atanh();
            current[j] += dt * velocity_limit[j] * ratio;
        }
    }
    w
}

/// Appends a waypoint strictly after the last one (and within the horizon's samples, which the
/// interpolation holds beyond).
fn push_after(waypoints: &mut Vec<(usize, [f64; DOF])>, t: usize, q: [f64; DOF]) {
    let last = waypoints.last().map_or(0, |w| w.0);
    waypoints.push((t.max(last + 1), q));
}

/// The piecewise-linear joint path through timed waypoints at sample `t`, held after the last.
fn interpolate(waypoints: &[(usize, [f64; DOF])], t: usize) -> [f64; DOF] {
    for pair in waypoints.windows(2) {
        let ((t0, a), (t1, b)) = (pair[0], pair[1]);
        if t <= t1 {
            let frac = (t.saturating_sub(t0)) as f64 / (t1 - t0).max(1) as f64;
            return std::array::from_fn(|j| a[j] + frac * (b[j] - a[j]));
        }
    }
    waypoints.last().map_or([0.0; DOF], |w| w.1)
}

/// Damped-least-squares IK for a TCP position with the flange axis pointing down, from `seed`,
/// clamped to the joint limits; returns the best configuration found.
pub(crate) fn hand_down_ik(
    kin: &PandaKinematics,
    target: [f64; 3],
    seed: [f64; DOF],
) -> [f64; DOF] {
    let mut q = seed;
    for _ in 0..60 {
        let f = kin.frames(&q);
        let jp = f.tcp_jacobian();
        let a = f.flange.z_axis();
        let down = [0.0, 0.0, -1.0];
        // Orientation error: the rotation taking the flange axis onto straight down.
        let rot = [
            a[1] * down[2] - a[2] * down[1],
            a[2] * down[0] - a[0] * down[2],
            a[0] * down[1] - a[1] * down[0],
        ];
        let mut e = [0.0; 6];
        let mut jac = [[0.0; DOF]; 6];
        for r in 0..3 {
            e[r] = target[r] - f.tcp[r];
            e[3 + r] = 0.5 * rot[r];
            jac[r] = jp[r];
        }
        for (j, frame) in f.joints.iter().enumerate() {
            let z = frame.z_axis();
            for r in 0..3 {
                jac[3 + r][j] = 0.5 * z[r];
            }
        }
        if e.iter().map(|v| v * v).sum::<f64>() < 1e-8 {
            break;
        }
        let mut m = [[0.0; 6]; 6];
        for r in 0..6 {
            for c in 0..6 {
                m[r][c] = (0..DOF).map(|k| jac[r][k] * jac[c][k]).sum();
            }
            m[r][r] += 1e-3;
        }
        let Some(y) = solve(m, e) else {
            break;
        };
        for k in 0..DOF {
            let step: f64 = (0..6).map(|r| jac[r][k] * y[r]).sum();
            q[k] = (q[k] + step.clamp(-0.3, 0.3)).clamp(Q_MIN[k] + 0.05, Q_MAX[k] - 0.05);
        }
    }
    q
}

/// Gaussian elimination with partial pivoting for a small dense system.
fn solve<const N: usize>(mut m: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    for col in 0..N {
        let pivot = (col..N).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[pivot][col].abs() < 1e-12 {
            return None;
        }
        m.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..N {
            let f = m[row][col] / m[col][col];
            let pivot_row = m[col];
            for (cell, p) in m[row].iter_mut().zip(pivot_row).skip(col) {
                *cell -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; N];
    for row in (0..N).rev() {
        let s: f64 = (row + 1..N).map(|k| m[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / m[row][row];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::kinematics::READY;

    fn reach(id: &str) -> Formula {
        Formula::prop("reach", id)
    }

    #[test]
    fn until_and_nested_eventually_give_the_visiting_order() {
        let f = Formula::and(vec![
            Formula::until(0.0, 3.0, Formula::not(reach("a")), reach("b")),
            Formula::until(0.0, 3.0, Formula::not(reach("b")), reach("c")),
            Formula::eventually(0.0, 3.0, reach("a")),
        ]);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let plan = sample_visits(&f, &mut rng);
        let ids = |o: Vec<Visit>| o.into_iter().map(|v| v.id).collect::<Vec<_>>();
        for _ in 0..10 {
            assert_eq!(ids(random_order(&plan, &mut rng)), ["c", "b", "a"]);
        }
        let seq = Formula::eventually(
            0.0,
            3.0,
            Formula::and(vec![reach("x"), Formula::eventually(0.0, 1.0, reach("y"))]),
        );
        let plan = sample_visits(&seq, &mut rng);
        assert_eq!(ids(random_order(&plan, &mut rng)), ["x", "y"]);
        assert_eq!(plan.goals[1].hi, 4.0);
    }

    #[test]
    fn hand_down_ik_reaches_a_table_point_pointing_down() {
        let kin = PandaKinematics::default();
        let target = [0.5, -0.2, 0.66];
        let q = hand_down_ik(&kin, target, READY);
        let f = kin.frames(&q);
        let err: f64 = (0..3)
            .map(|k| (f.tcp[k] - target[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(err < 1e-3, "TCP error {err}");
        assert!(f.flange.z_axis()[2] < -0.99);
    }
}
