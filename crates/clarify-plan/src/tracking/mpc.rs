//! Linear time-varying MPC for the unicycle: track a timed reference of positions over a
//! horizon of N steps, with speed, turn-rate and acceleration limits, solved by Clarabel.
//!
//! The dynamics are linearised about the previous solution shifted by one step (or about
//! holding the current heading on the first call). Decision vector
//! `z = [x₁ … x_N, u₀ … u_{N−1}]` with `x = (x, y, θ)` and `u = (v, ω)`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};

use super::unicycle::{Input, State};

/// MPC weights and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcConfig {
    /// Horizon in steps.
    pub horizon: usize,
    /// Step length in seconds.
    pub dt: f64,
    /// Speed limits (m/s): reverse (≤ 0) and forward.
    pub v_min: f64,
    /// Forward speed limit (m/s).
    pub v_max: f64,
    /// Turn-rate limit (rad/s).
    pub omega_max: f64,
    /// Change of speed per second limit (m/s²).
    pub accel_max: f64,
    /// Weight on position error (per m²).
    pub q_position: f64,
    /// Extra weight on the last step's position error.
    pub q_terminal: f64,
    /// Weight on speed² and turn rate².
    pub r_input: f64,
    /// Weight on the change of inputs between steps.
    pub r_rate: f64,
}

impl Default for MpcConfig {
    fn default() -> Self {
        MpcConfig {
            horizon: 20,
            dt: 0.1,
            v_min: -0.3,
            v_max: 1.0,
            omega_max: 1.0,
            accel_max: 1.0,
            q_position: 10.0,
            q_terminal: 20.0,
            r_input: 0.05,
            r_rate: 0.5,
        }
    }
}

/// The tracker; it keeps the last solution for warm linearisation.
#[derive(Debug, Clone)]
pub struct Mpc {
    /// Configuration.
    pub config: MpcConfig,
    previous: Option<(Vec<State>, Vec<Input>)>,
}

impl Mpc {
    /// A tracker with no history.
    pub fn new(config: MpcConfig) -> Self {
        Mpc {
            config,
            previous: None,
        }
    }

    /// The first input of the optimal plan from `state` (last applied input `last`) towards
    /// `reference` (positions at steps 1..=N); `None` if the QP failed.
    pub fn control(&mut self, state: State, last: Input, reference: &[[f64; 2]]) -> Option<Input> {
        let n = self.config.horizon;
        debug_assert_eq!(reference.len(), n);
        let (xs, us) = self.nominal(state, last);
        let (p, q, a, b, cones) = self.build(state, last, reference, &xs, &us);
        let settings = DefaultSettings {
            verbose: false,
            max_iter: 50,
            ..DefaultSettings::default()
        };
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
        solver.solve();
        if !matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            self.previous = None;
            return None;
        }
        let z = &solver.solution.x;
        let states: Vec<State> = (0..n)
            .map(|k| State {
                x: z[3 * k],
                y: z[3 * k + 1],
                theta: z[3 * k + 2],
            })
            .collect();
        let inputs: Vec<Input> = (0..n)
            .map(|k| Input {
                v: z[3 * n + 2 * k],
                omega: z[3 * n + 2 * k + 1],
            })
            .collect();
        let first = inputs[0];
        self.previous = Some((states, inputs));
        Some(Input {
            v: first.v.clamp(self.config.v_min, self.config.v_max),
            omega: first
                .omega
                .clamp(-self.config.omega_max, self.config.omega_max),
        })
    }

    /// Linearisation points x̄₀…x̄_{N−1}, ū₀…ū_{N−1}: last solution shifted, or a rollout.
    fn nominal(&self, state: State, last: Input) -> (Vec<State>, Vec<Input>) {
        let n = self.config.horizon;
        let dt = self.config.dt;
        let mut us: Vec<Input> = match &self.previous {
            Some((_, prev)) => prev[1..].iter().copied().chain([prev[n - 1]]).collect(),
            None => vec![last; n],
        };
        for u in &mut us {
            // A zero nominal speed hides the heading's effect on position; keep a little.
            if u.v.abs() < 0.05 {
                u.v = 0.05;
            }
        }
        let mut xs = Vec::with_capacity(n);
        let mut x = state;
        for u in &us {
            xs.push(x);
            x = x.step(*u, dt);
        }
        (xs, us)
    }

    #[allow(clippy::type_complexity)]
    fn build(
        &self,
        state: State,
        last: Input,
        reference: &[[f64; 2]],
        xs: &[State],
        us: &[Input],
    ) -> (
        CscMatrix<f64>,
        Vec<f64>,
        CscMatrix<f64>,
        Vec<f64>,
        Vec<SupportedConeT<f64>>,
    ) {
        let c = &self.config;
        let n = c.horizon;
        let dt = c.dt;
        let nz = 5 * n;
        let xi = |k: usize, j: usize| 3 * k + j; // state x_{k+1}, component j
        let ui = |k: usize, j: usize| 3 * n + 2 * k + j;

        // Cost ½zᵀPz + qᵀz (P upper triangle).
        let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
        let mut q = vec![0.0; nz];
        for k in 0..n {
            let w = if k + 1 == n {
                c.q_position + c.q_terminal
            } else {
                c.q_position
            };
            for j in 0..2 {
                pi.push(xi(k, j));
                pj.push(xi(k, j));
                pv.push(2.0 * w);
                q[xi(k, j)] = -2.0 * w * reference[k][j];
            }
            // Tiny heading weight keeps P positive definite in θ.
            pi.push(xi(k, 2));
            pj.push(xi(k, 2));
            pv.push(1e-6);
        }
        for k in 0..n {
            for j in 0..2 {
                // r|u_k|² + s|u_k − u_{k−1}|², with u_{−1} the input applied last: u_k sits in
                // the rate terms k and k+1 (the latter only before the last step).
                let rate_terms = if k + 1 < n { 2.0 } else { 1.0 };
                let diag = 2.0 * c.r_input + 2.0 * c.r_rate * rate_terms;
                pi.push(ui(k, j));
                pj.push(ui(k, j));
                pv.push(diag);
                if k > 0 {
                    pi.push(ui(k - 1, j));
                    pj.push(ui(k, j));
                    pv.push(-2.0 * c.r_rate);
                }
            }
            let prev = [last.v, last.omega];
            if k == 0 {
                for (j, pv0) in prev.iter().enumerate() {
                    q[ui(0, j)] -= 2.0 * c.r_rate * pv0;
                }
            }
        }
        let p = CscMatrix::new_from_triplets(nz, nz, pi, pj, pv);

        // Constraints A z + s = b.
        let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
        let mut b = Vec::new();
        let mut row = 0;
        // θ̄_k accumulated from the current heading (the rollout's states are wrapped).
        let unwrapped: Vec<f64> = us
            .iter()
            .scan(state.theta, |theta, u| {
                let here = *theta;
                *theta += dt * u.omega;
                Some(here)
            })
            .collect();
        // Dynamics: x_{k+1} = A_k x_k + B_k u_k + c_k, linearised at (x̄_k, ū_k).
        for k in 0..n {
            let (xb, ub) = (xs[k], us[k]);
            // The QP's θ runs on from the current heading without wrapping, so the point it is
            // linearised about must too: a wrapped θ̄ puts a 2π error into the affine term of
            // every step after the rollout crosses ±π, and the tracker turns the wrong way.
            let theta_bar = unwrapped[k];
            let (s, co) = theta_bar.sin_cos();
            // f(x̄, ū) by Euler, consistent with the Jacobians below.
            let f = [
                xb.x + dt * ub.v * co,
                xb.y + dt * ub.v * s,
                theta_bar + dt * ub.omega,
            ];
            let a_mat = [
                [1.0, 0.0, -dt * ub.v * s],
                [0.0, 1.0, dt * ub.v * co],
                [0.0, 0.0, 1.0],
            ];
            let b_mat = [[dt * co, 0.0], [dt * s, 0.0], [0.0, dt]];
            let xbar = [xb.x, xb.y, theta_bar];
            let x_now = [state.x, state.y, state.theta];
            for r in 0..3 {
                // Affine term c = f − A x̄ − B ū.
                let mut cst = f[r];
                for j in 0..3 {
                    cst -= a_mat[r][j] * xbar[j];
                }
                cst -= b_mat[r][0] * ub.v + b_mat[r][1] * ub.omega;
                ai.push(row);
                aj.push(xi(k, r));
                av.push(1.0);
                let mut rhs = cst;
                for j in 0..3 {
                    if a_mat[r][j] == 0.0 {
                        continue;
                    }
                    if k == 0 {
                        rhs += a_mat[r][j] * x_now[j];
                    } else {
                        ai.push(row);
                        aj.push(xi(k - 1, j));
                        av.push(-a_mat[r][j]);
                    }
                }
                for (j, coef) in b_mat[r].iter().enumerate() {
                    if *coef != 0.0 {
                        ai.push(row);
                        aj.push(ui(k, j));
                        av.push(-coef);
                    }
                }
                b.push(rhs);
                row += 1;
            }
        }
        let equalities = row;
        // Input limits and the acceleration limit.
        let dv = c.accel_max * dt;
        for k in 0..n {
            for (j, lo, hi) in [(0, c.v_min, c.v_max), (1, -c.omega_max, c.omega_max)] {
                ai.push(row);
                aj.push(ui(k, j));
                av.push(1.0);
                b.push(hi);
                row += 1;
                ai.push(row);
                aj.push(ui(k, j));
                av.push(-1.0);
                b.push(-lo);
                row += 1;
            }
            for sign in [1.0, -1.0] {
                ai.push(row);
                aj.push(ui(k, 0));
                av.push(sign);
                if k == 0 {
                    b.push(dv + sign * last.v);
                } else {
                    ai.push(row);
                    aj.push(ui(k - 1, 0));
                    av.push(-sign);
                    b.push(dv);
                }
                row += 1;
            }
        }
        let a = CscMatrix::new_from_triplets(row, nz, ai, aj, av);
        let cones = vec![ZeroConeT(equalities), NonnegativeConeT(row - equalities)];
        (p, q, a, b, cones)
    }
}
