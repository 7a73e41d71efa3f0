//! CBF-QP safety filter for the unicycle with a circulation bias against deadlock.
//!
//! A unicycle's position does not depend on the turn rate to first order, so a barrier on the
//! base point can only brake. The filter therefore guards the look-ahead point
//! `p_ℓ = p + ℓ·(cos θ, sin θ)`, whose velocity `J(θ)·(v, ω)` is fully actuated, with
//! `h = sd(p_ℓ) − (r + δ + ℓ)`: `h ≥ 0` implies the base disc of radius `r` clears every
//! obstacle by δ. Each nearby obstacle adds `∇h·J·u ≥ −α·h`; the QP finds the input nearest
//! the tracker's. Plain CBF filters deadlock when the nominal input points straight into an
//! obstacle (the QP just brakes); before filtering, the nominal look-ahead velocity near the
//! closest obstacle is rotated towards that obstacle's tangent (a circulation field whose side
//! is chosen once and kept until the obstacle is left behind).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};

use super::obstacles::Obstacle;
use super::unicycle::{Input, State};

/// Safety-filter parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CbfConfig {
    /// Robot disc radius (m).
    pub robot_radius: f64,
    /// Extra clearance δ the filter keeps (m).
    pub safety_margin: f64,
    /// Look-ahead distance ℓ (m).
    pub lookahead: f64,
    /// Class-K gain α (1/s).
    pub alpha: f64,
    /// Obstacles with `h` above this (m) get no constraint row.
    pub activation: f64,
    /// Circulation strength in [0, 1]; 0 turns the deadlock remedy off.
    pub circulation_gain: f64,
    /// Distance (m of `h`) below which circulation acts.
    pub circulation_range: f64,
    /// Reverse speed limit (m/s, ≤ 0).
    pub v_min: f64,
    /// Forward speed limit (m/s).
    pub v_max: f64,
    /// Turn-rate limit (rad/s).
    pub omega_max: f64,
    /// Weight of turn-rate changes against speed changes in the QP objective.
    pub omega_weight: f64,
}

impl Default for CbfConfig {
    fn default() -> Self {
        CbfConfig {
            robot_radius: 0.40,
            safety_margin: 0.05,
            lookahead: 0.05,
            alpha: 2.0,
            activation: 1.5,
            circulation_gain: 1.0,
            circulation_range: 0.8,
            v_min: -0.3,
            v_max: 1.0,
            omega_max: 1.0,
            omega_weight: 0.1,
        }
    }
}

/// What one filter step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Filtered {
    /// The safe input.
    pub input: Input,
    /// Barrier rows in the QP.
    pub active: usize,
    /// Whether the circulation bias changed the nominal input.
    pub circulating: bool,
    /// Whether the QP solved (otherwise the filter stopped the robot).
    pub solved: bool,
}

/// The filter; it remembers the circulation side per obstacle.
#[derive(Debug, Clone)]
pub struct CbfFilter {
    /// Configuration.
    pub config: CbfConfig,
    side: Option<(usize, f64)>,
}

impl CbfFilter {
    /// A filter with no memory.
    pub fn new(config: CbfConfig) -> Self {
        CbfFilter { config, side: None }
    }

    /// The look-ahead point of `s`.
    pub fn lookahead_point(&self, s: State) -> [f64; 2] {
        let l = self.config.lookahead;
        [s.x + l * s.theta.cos(), s.y + l * s.theta.sin()]
    }

    /// Barrier value of obstacle `o` at `s`, and the gradient at the look-ahead point.
    pub fn barrier(&self, s: State, o: &Obstacle) -> (f64, [f64; 2]) {
        let c = &self.config;
        let (d, g) = o.distance(self.lookahead_point(s));
        (d - (c.robot_radius + c.safety_margin + c.lookahead), g)
    }

    /// The safe input nearest `nominal` at state `s`.
    pub fn filter(&mut self, s: State, nominal: Input, obstacles: &[Obstacle]) -> Filtered {
        let c = self.config;
        let barriers: Vec<(usize, f64, [f64; 2])> = obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let (h, g) = self.barrier(s, o);
                (i, h, g)
            })
            .filter(|(_, h, _)| *h < c.activation)
            .collect();
        let (desired, circulating) = self.circulate(s, nominal, &barriers);
        let (sin, cos) = s.theta.sin_cos();
        let l = c.lookahead;
        // Rows of A u ≤ b: −(g·J) u ≤ α h for each barrier, then the box.
        let mut rows: Vec<([f64; 2], f64)> = barriers
            .iter()
            .map(|(_, h, g)| {
                let gv = g[0] * cos + g[1] * sin;
                let gw = l * (-g[0] * sin + g[1] * cos);
                ([-gv, -gw], c.alpha * h)
            })
            .collect();
        let active = rows.len();
        rows.push(([1.0, 0.0], c.v_max));
        rows.push(([-1.0, 0.0], -c.v_min));
        rows.push(([0.0, 1.0], c.omega_max));
        rows.push(([0.0, -1.0], c.omega_max));
        let w = c.omega_weight;
        let p = CscMatrix::new_from_triplets(2, 2, vec![0, 1], vec![0, 1], vec![2.0, 2.0 * w]);
        let q = vec![-2.0 * desired.v, -2.0 * w * desired.omega];
        let (mut ai, mut aj, mut av, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (r, (a, bound)) in rows.iter().enumerate() {
            for (j, coef) in a.iter().enumerate() {
                if *coef != 0.0 {
                    ai.push(r);
                    aj.push(j);
                    av.push(*coef);
                }
            }
            b.push(*bound);
        }
        let a = CscMatrix::new_from_triplets(rows.len(), 2, ai, aj, av);
        let settings = DefaultSettings {
            verbose: false,
            max_iter: 40,
            ..DefaultSettings::default()
        };
        let stop = Filtered {
            input: Input::default(),
            active,
            circulating,
            solved: false,
        };
        let Ok(mut solver) =
            DefaultSolver::new(&p, &q, &a, &b, &[NonnegativeConeT(rows.len())], settings)
        else {
            return stop;
        };
        solver.solve();
        if !matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            return stop;
        }
        let x = &solver.solution.x;
        Filtered {
            input: Input {
                v: x[0].clamp(c.v_min, c.v_max),
                omega: x[1].clamp(-c.omega_max, c.omega_max),
            },
            active,
            circulating,
            solved: true,
        }
    }

    /// Rotates the nominal look-ahead velocity towards the closest obstacle's tangent when it
    /// heads into that obstacle within the circulation range.
    fn circulate(
        &mut self,
        s: State,
        nominal: Input,
        barriers: &[(usize, f64, [f64; 2])],
    ) -> (Input, bool) {
        let c = self.config;
        let closest = barriers
            .iter()
            .filter(|(_, h, _)| *h < c.circulation_range)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some(&(i, h, g)) = closest else {
            self.side = None;
            return (nominal, false);
        };
        if c.circulation_gain <= 0.0 {
            return (nominal, false);
        }
        let (sin, cos) = s.theta.sin_cos();
        let l = c.lookahead;
        let pdot = [
            nominal.v * cos - l * nominal.omega * sin,
            nominal.v * sin + l * nominal.omega * cos,
        ];
        // Only driving into the obstacle can deadlock; the look-ahead point's sideways motion
        // while the robot turns in place is the tracker re-aiming, and biasing it would fight
        // the turn (the robot then rocks on the spot).
        let inward = nominal.v * (cos * g[0] + sin * g[1]);
        if inward >= 0.0 {
            return (nominal, false);
        }
        let perp = [-g[1], g[0]];
        let side = match self.side {
            Some((j, sd)) if j == i => sd,
            _ => {
                let along = pdot[0] * perp[0] + pdot[1] * perp[1];
                let sd = if along < 0.0 { -1.0 } else { 1.0 };
                self.side = Some((i, sd));
                sd
            }
        };
        let weight = c.circulation_gain * (1.0 - (h / c.circulation_range).max(0.0)).min(1.0);
        let k = -inward * weight;
        let biased = [
            pdot[0] + k * (g[0] + side * perp[0]),
            pdot[1] + k * (g[1] + side * perp[1]),
        ];
        let v = biased[0] * cos + biased[1] * sin;
        let omega = (-biased[0] * sin + biased[1] * cos) / l;
        (
            Input {
                v: v.clamp(c.v_min, c.v_max),
                omega: omega.clamp(-c.omega_max, c.omega_max),
            },
            true,
        )
    }
}
