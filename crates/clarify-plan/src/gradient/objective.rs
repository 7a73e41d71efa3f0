//! The trajectory-optimisation objective for one Panda task and its analytic gradient.
//!
//! Decision variables are raw velocity parameters `w[t][j]`; the joint velocity is
//! `u = u_max · tanh(w)` (TeLoGraF's parametrisation, so velocity limits hold by construction)
//! and the joints integrate `q_{t+1} = q_t + dt · u_t` from the start configuration. The loss is
//!
//! ```text
//!   ReLU(target − ρ̃(φ))                    smooth robustness of the spec on the TCP signals
//! + w_joint Σ ReLU(q − q_max + δ)² + ReLU(q_min + δ − q)²
//! + w_table Σ ReLU(z_min,k − z_k)²          every body point above the table top
//! + w_obstacle Σ ReLU(r_k − sd(p_k, O))²    body points clear of obstacles
//! + w_down Σ ReLU(c_min − (−z_flange · ẑ))²  the hand roughly pointing down
//! + w_smooth Σ |u_{t+1} − u_t|²
//! ```
//!
//! and its gradient is exact: leaf gradients from [`Compiled::smooth`], through the positional
//! Jacobians of the TCP and body points, back through the integrator and the tanh.

use clarify_scene::Geometry;

use super::leaves::{LeafModel, SIGNALS, signed_distance_gradient};
use super::smooth::Compiled;
use crate::kinematics::{DOF, PandaFrames, PandaKinematics, Q_MAX, Q_MIN};

/// Penalty weights and thresholds; the defaults follow TeLoGraF's Panda loss, rescaled to
/// robustness in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Weights {
    /// Joint-limit penalty weight (per rad²).
    pub joint: f64,
    /// Safety band inside the joint limits (rad).
    pub joint_band: f64,
    /// Table-clearance penalty weight (per m²).
    pub table: f64,
    /// Obstacle-clearance penalty weight (per m²).
    pub obstacle: f64,
    /// Hand-down penalty weight.
    pub down: f64,
    /// Minimum cosine between the flange axis and straight down.
    pub down_cos: f64,
    /// Velocity-smoothness weight (per (rad/s)²).
    pub smooth: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            joint: 10.0,
            joint_band: 0.05,
            table: 100.0,
            obstacle: 100.0,
            down: 0.1,
            down_cos: 0.7,
            smooth: 1e-4,
        }
    }
}

/// A point on the arm used for clearance: which frame carries it and how to place it.
#[derive(Debug, Clone, Copy)]
struct BodyPoint {
    /// Link whose joints move it (1–7).
    link: usize,
    /// Height it must keep above the table top (m).
    table_gap: f64,
    /// Radius it must keep from obstacles (m).
    radius: f64,
    place: Place,
}

#[derive(Debug, Clone, Copy)]
enum Place {
    /// Origin of frame `i` (1-based).
    Joint(usize),
    /// Midpoint of the origins of frames `i` and `j`.
    Between(usize, usize),
    /// The flange origin.
    Flange,
    /// Midway between flange and TCP (the hand body).
    Hand,
    /// The TCP.
    Tcp,
}

const BODY: [BodyPoint; 9] = [
    BodyPoint {
        link: 2,
        table_gap: 0.06,
        radius: 0.06,
        place: Place::Between(2, 3),
    },
    BodyPoint {
        link: 3,
        table_gap: 0.06,
        radius: 0.06,
        place: Place::Joint(3),
    },
    BodyPoint {
        link: 4,
        table_gap: 0.06,
        radius: 0.06,
        place: Place::Joint(4),
    },
    BodyPoint {
        link: 4,
        table_gap: 0.06,
        radius: 0.06,
        place: Place::Between(4, 5),
    },
    BodyPoint {
        link: 5,
        table_gap: 0.06,
        radius: 0.06,
        place: Place::Joint(5),
    },
    BodyPoint {
        link: 7,
        table_gap: 0.06,
        radius: 0.06,
        place: Place::Joint(7),
    },
    BodyPoint {
        link: 7,
        table_gap: 0.08,
        radius: 0.05,
        place: Place::Flange,
    },
    BodyPoint {
        link: 7,
        table_gap: 0.04,
        radius: 0.04,
        place: Place::Hand,
    },
    BodyPoint {
        link: 7,
        table_gap: 0.005,
        radius: 0.0,
        place: Place::Tcp,
    },
];

impl Place {
    fn point(self, f: &PandaFrames) -> [f64; 3] {
        match self {
            Place::Joint(i) => f.joints[i - 1].p,
            Place::Between(i, j) => {
                let (a, b) = (f.joints[i - 1].p, f.joints[j - 1].p);
                std::array::from_fn(|k| 0.5 * (a[k] + b[k]))
            }
            Place::Flange => f.flange.p,
            Place::Hand => std::array::from_fn(|k| 0.5 * (f.flange.p[k] + f.tcp[k])),
            Place::Tcp => f.tcp,
        }
    }
}

/// One task's objective: everything fixed while Adam moves the velocity parameters.
#[derive(Debug, Clone)]
pub(crate) struct Objective {
    /// Arm placement.
    pub kinematics: PandaKinematics,
    /// The spec over the leaf columns.
    pub compiled: Compiled,
    /// One model per compiled leaf.
    pub leaves: Vec<LeafModel>,
    /// Obstacles the whole arm keeps clear of.
    pub obstacles: Vec<Geometry>,
    /// Start configuration (rad).
    pub q0: [f64; DOF],
    /// Control steps (the trajectory has `steps + 1` samples).
    pub steps: usize,
    /// Time step (s).
    pub dt: f64,
    /// Velocity bound per joint (rad/s).
    pub velocity_limit: [f64; DOF],
    /// Table-top height (m).
    pub table_z: f64,
    /// Smooth-robustness temperature (1/m).
    pub tau: f64,
    /// Smooth robustness above which the spec term stops pulling.
    pub target: f64,
    /// Penalty weights.
    pub weights: Weights,
}

/// The objective at one point.
#[derive(Debug, Clone)]
pub(crate) struct Evaluation {
    /// Total loss.
    pub loss: f64,
    /// Smooth robustness of the spec.
    pub smooth: f64,
    /// Exact robustness of the spec (hard max/min on the same leaf signals).
    pub exact: f64,
    /// Whether joint limits, table and obstacle clearance hold at every sample.
    pub admissible: bool,
    /// Smallest body-point distance to an obstacle surface (m), +∞ without obstacles.
    pub min_clearance: f64,
    /// ∂loss/∂w, laid out like `w` (`steps × DOF`, row-major).
    pub gradient: Vec<f64>,
}

/// Joint angles of every sample, from velocity parameters.
pub(crate) struct Rollout {
    /// `steps + 1` configurations.
    pub q: Vec<[f64; DOF]>,
    /// `steps` velocities.
    pub u: Vec<[f64; DOF]>,
    /// `tanh(w)` per step, kept for the chain rule.
    pub th: Vec<[f64; DOF]>,
}

impl Objective {
    /// Integrates the velocities `u_max · tanh(w)` from the start configuration.
    pub(crate) fn rollout(&self, w: &[f64]) -> Rollout {
        let mut q = Vec::with_capacity(self.steps + 1);
        let mut u = Vec::with_capacity(self.steps);
        let mut th = Vec::with_capacity(self.steps);
        let mut current = self.q0;
        q.push(current);
        for t in 0..self.steps {
            let tt: [f64; DOF] = std::array::from_fn(|j| w[t * DOF + j].tanh());
            let ut: [f64; DOF] = std::array::from_fn(|j| self.velocity_limit[j] * tt[j]);
            for j in 0..DOF {
                current[j] += self.dt * ut[j];
            }
            q.push(current);
            u.push(ut);
            th.push(tt);
        }
        Rollout { q, u, th }
    }

    /// Loss, robustness, admissibility and the gradient at `w`.
    pub(crate) fn evaluate(&self, w: &[f64]) -> Evaluation {
        let roll = self.rollout(w);
        let n = self.steps + 1;
        let mut frames = Vec::with_capacity(n);
        let mut leaf_values = vec![vec![0.0; n]; self.leaves.len()];
        let mut leaf_grads = vec![vec![[0.0; SIGNALS]; n]; self.leaves.len()];
        let mut dq = vec![[0.0; DOF]; n];
        let mut loss = 0.0;
        let mut admissible = true;
        let mut min_clearance = f64::INFINITY;
        for (t, q) in roll.q.iter().enumerate() {
            let f = self.kinematics.frames(q);
            let mut signals = [0.0; SIGNALS];
            signals[..3].copy_from_slice(&f.tcp);
            signals[3..3 + DOF].copy_from_slice(q);
            signals[SIGNALS - 1] = t as f64 * self.dt;
            for (l, leaf) in self.leaves.iter().enumerate() {
                let (v, g) = leaf.eval(&signals);
                leaf_values[l][t] = v;
                leaf_grads[l][t] = g;
            }
            let body = self.body_penalties(&f, &mut dq[t]);
            loss += body.loss;
            admissible &= body.admissible;
            min_clearance = min_clearance.min(body.min_clearance);
            let (joint_loss, joint_ok) = self.joint_penalty(q, &mut dq[t]);
            loss += joint_loss;
            admissible &= joint_ok;
            frames.push(f);
        }
        let exact = self.compiled.exact(&leaf_values);
        let (smooth, d_leaf) = self.compiled.smooth(&leaf_values, self.tau);
        if smooth < self.target {
            loss += self.target - smooth;
            for t in 0..n {
                let mut d_sig = [0.0; SIGNALS];
                for l in 0..self.leaves.len() {
                    let c = -d_leaf[l][t];
                    if c != 0.0 {
                        for k in 0..SIGNALS {
                            d_sig[k] += c * leaf_grads[l][t][k];
                        }
                    }
                }
                let jac = frames[t].tcp_jacobian();
                for j in 0..DOF {
                    dq[t][j] += (0..3).map(|r| jac[r][j] * d_sig[r]).sum::<f64>() + d_sig[3 + j];
                }
            }
        }
        let (smooth_loss, du) = self.smoothness(&roll.u);
        loss += smooth_loss;
        Evaluation {
            loss,
            smooth,
            exact,
            admissible,
            min_clearance,
            gradient: self.chain_to_parameters(&roll, &dq, du),
        }
    }

    /// ∂loss/∂w from ∂loss/∂q_t and ∂loss/∂u_t: q_t depends on u_s for s < t.
    fn chain_to_parameters(
        &self,
        roll: &Rollout,
        dq: &[[f64; DOF]],
        mut du: Vec<[f64; DOF]>,
    ) -> Vec<f64> {
        let mut suffix = [0.0; DOF];
        let mut grad = vec![0.0; self.steps * DOF];
        for s in (0..self.steps).rev() {
            for j in 0..DOF {
                suffix[j] += dq[s + 1][j];
                du[s][j] += self.dt * suffix[j];
                let th = roll.th[s][j];
                grad[s * DOF + j] = du[s][j] * self.velocity_limit[j] * (1.0 - th * th);
            }
        }
        grad
    }

    fn joint_penalty(&self, q: &[f64; DOF], dq: &mut [f64; DOF]) -> (f64, bool) {
        let (wj, band) = (self.weights.joint, self.weights.joint_band);
        let mut loss = 0.0;
        let mut ok = true;
        for j in 0..DOF {
            ok &= q[j] >= Q_MIN[j] && q[j] <= Q_MAX[j];
            let over = q[j] - (Q_MAX[j] - band);
            let under = (Q_MIN[j] + band) - q[j];
            if over > 0.0 {
                loss += wj * over * over;
                dq[j] += 2.0 * wj * over;
            }
            if under > 0.0 {
                loss += wj * under * under;
                dq[j] -= 2.0 * wj * under;
            }
        }
        (loss, ok)
    }

    fn body_penalties(&self, f: &PandaFrames, dq: &mut [f64; DOF]) -> BodyTerms {
        let w = &self.weights;
        let mut terms = BodyTerms {
            loss: 0.0,
            admissible: true,
            min_clearance: f64::INFINITY,
        };
        for bp in &BODY {
            let p = bp.place.point(f);
            let mut dp = [0.0; 3];
            let gap = self.table_z + bp.table_gap - p[2];
            terms.admissible &= p[2] >= self.table_z;
            if gap > 0.0 {
                terms.loss += w.table * gap * gap;
                dp[2] -= 2.0 * w.table * gap;
            }
            for obstacle in &self.obstacles {
                let (d, g) = signed_distance_gradient(obstacle, p);
                terms.min_clearance = terms.min_clearance.min(d);
                terms.admissible &= d >= 0.0;
                let pen = bp.radius - d;
                if pen > 0.0 {
                    terms.loss += w.obstacle * pen * pen;
                    for k in 0..3 {
                        dp[k] -= 2.0 * w.obstacle * pen * g[k];
                    }
                }
            }
            if dp != [0.0; 3] {
                let jac = f.point_jacobian(p, bp.link);
                for j in 0..DOF {
                    dq[j] += (0..3).map(|r| jac[r][j] * dp[r]).sum::<f64>();
                }
            }
        }
        let z = f.flange.z_axis();
        let short = w.down_cos + z[2];
        if short > 0.0 && w.down > 0.0 {
            terms.loss += w.down * short * short;
            // ∂z_flange/∂θ_j = z_j × z_flange; only its z component enters.
            for (j, frame) in f.joints.iter().enumerate() {
                let a = frame.z_axis();
                let dz = a[0] * z[1] - a[1] * z[0];
                dq[j] += 2.0 * w.down * short * dz;
            }
        }
        terms
    }

    fn smoothness(&self, u: &[[f64; DOF]]) -> (f64, Vec<[f64; DOF]>) {
        let ws = self.weights.smooth;
        let mut du = vec![[0.0; DOF]; u.len()];
        let mut loss = 0.0;
        for s in 1..u.len() {
            for j in 0..DOF {
                let d = u[s][j] - u[s - 1][j];
                loss += ws * d * d;
                du[s][j] += 2.0 * ws * d;
                du[s - 1][j] -= 2.0 * ws * d;
            }
        }
        (loss, du)
    }
}

struct BodyTerms {
    loss: f64,
    admissible: bool,
    min_clearance: f64,
}

#[cfg(test)]
mod tests {
    use clarify_logic::stl::Formula;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::gradient::leaves::LeafModel;
    use crate::kinematics::{QD_MAX, READY};

    fn objective() -> Objective {
        let goal = Geometry::Box {
            center: [0.33, 0.05, 1.05],
            half_extents: [0.04; 3],
        };
        let obstacle = Geometry::Sphere {
            center: [0.35, 0.0, 1.1],
            radius: 0.05,
        };
        let formula = Formula::and(vec![
            Formula::eventually(0.5, 1.5, Formula::prop("reach", "goal")),
            Formula::always(0.0, 3.2, Formula::prop("avoid", "obstacle")),
        ]);
        let steps = 12;
        let compiled = Compiled::new(&formula, 0.05, steps + 1);
        let leaves = vec![
            LeafModel::Region {
                sign: -1.0,
                geometry: goal,
            },
            LeafModel::Region {
                sign: 1.0,
                geometry: obstacle.clone(),
            },
        ];
        Objective {
            kinematics: PandaKinematics::default(),
            compiled,
            leaves,
            obstacles: vec![obstacle],
            q0: READY,
            steps,
            dt: 0.05,
            velocity_limit: QD_MAX.map(|v| 0.5 * v),
            table_z: 1.06,
            tau: 30.0,
            target: 10.0,
            weights: Weights {
                down_cos: 0.999,
                ..Weights::default()
            },
        }
    }

    #[test]
    fn loss_gradient_matches_finite_differences_end_to_end() {
        let obj = objective();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let w: Vec<f64> = (0..obj.steps * DOF)
            .map(|_| rng.gen_range(-1.5..1.5))
            .collect();
        let eval = obj.evaluate(&w);
        assert!(eval.loss > 0.0);
        let h = 1e-6;
        for i in 0..w.len() {
            let (mut up, mut down) = (w.clone(), w.clone());
            up[i] += h;
            down[i] -= h;
            let fd = (obj.evaluate(&up).loss - obj.evaluate(&down).loss) / (2.0 * h);
            let tol = 1e-5 * (1.0 + fd.abs());
            assert!(
                (fd - eval.gradient[i]).abs() < tol,
                "parameter {i}: analytic {} vs fd {fd}",
                eval.gradient[i]
            );
        }
    }
}
