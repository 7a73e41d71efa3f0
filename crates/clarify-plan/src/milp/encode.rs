//! The mixed-integer program: linear dynamics over a sampled horizon plus the big-M encoding of
//! an STL formula in normal form (stlpy style, one indicator per atom and sample).
//!
//! An atom `a(p_t) ≥ ρ` gets a binary `z` with `a(p_t) + M(1 − z) ≥ ρ`, where `M` is the
//! tightest constant the workspace bounds allow (not stlpy's fixed 1000), and an atom that the
//! bounds already decide becomes a constant. A conjunction of atoms at one sample (the faces of
//! a polytope) shares one binary. Conjunctions and disjunctions of indicators are continuous
//! `z ∈ [0,1]` with `z ≤ zᵢ` and `z ≤ Σ zᵢ`; because negations sit at the leaves, these one-sided
//! implications are enough for soundness. Subformulas that must hold (under the root's
//! conjunctions and always) are posted as hard constraints without any indicator, which is what
//! keeps obstacle avoidance and invariants cheap.

use std::collections::HashMap;

use good_lp::{Constraint, Expression, ProblemVariables, Variable, variable};

use super::geometry::Region;
use super::nnf::{LinAtom, Nnf, Node};
use super::{Dynamics, DynamicsKind, SpeedNorm};

/// Window tolerance of the exact semantics (DESIGN §3).
const WINDOW_TOL: f64 = 1e-9;

/// One robot-point coordinate at one sample: a decision variable or a known constant.
#[derive(Debug, Clone, Copy)]
pub enum Coord {
    /// Fixed (the start state, or an axis the dynamics do not move).
    Fixed(f64),
    /// A decision variable with these bounds.
    Free(Variable, f64, f64),
}

impl Coord {
    fn range(self) -> (f64, f64) {
        match self {
            Coord::Fixed(v) => (v, v),
            Coord::Free(_, lo, hi) => (lo, hi),
        }
    }
}

/// An indicator: a decided truth value or a variable in [0, 1].
#[derive(Debug, Clone, Copy)]
enum Lit {
    True,
    False,
    Var(Variable),
}

/// The built program: variables, constraints, and the handles to read a solution back.
pub struct Program {
    /// All decision variables.
    pub vars: ProblemVariables,
    /// All constraints.
    pub constraints: Vec<Constraint>,
    /// Robot point per sample.
    pub positions: Vec<[Coord; 3]>,
    /// Control input per step (velocity for a single integrator, acceleration for a double).
    pub controls: Vec<Vec<Variable>>,
    /// Objective to minimise (zero for a pure feasibility problem).
    pub objective: Expression,
    /// Binary variables created.
    pub binaries: usize,
    /// The formula is false whatever the trajectory (a required atom the bounds rule out).
    pub trivially_false: bool,
}

/// Builds the dynamics part: positions, controls, bounds and the speed polygon.
pub fn dynamics_program(
    dynamics: &Dynamics,
    start: [f64; 3],
    bounds: [[f64; 3]; 2],
    steps: usize,
    dt: f64,
) -> Program {
    let mut vars = ProblemVariables::new();
    let mut constraints = Vec::new();
    let dim = dynamics.dim;
    let mut positions = Vec::with_capacity(steps + 1);
    positions.push(start.map(Coord::Fixed));
    let control_bound = match dynamics.kind {
        DynamicsKind::SingleIntegrator => dynamics.max_speed,
        DynamicsKind::DoubleIntegrator { .. } => dynamics.max_accel,
    };
    let axis_bound = axis_limit(dynamics.speed_norm, dim, control_bound);
    // Reachable box per sample: the workspace cut down to what the speed limit allows since
    // the start. Tighter bounds give tighter big-M constants and decide far-away atoms outright.
    let axis_speed = axis_limit(dynamics.speed_norm, dim, dynamics.max_speed);
    for t in 1..=steps {
        let mut p = start.map(Coord::Fixed);
        let reach = axis_speed * dt * t as f64;
        for (k, c) in p.iter_mut().enumerate().take(dim) {
            let lo = bounds[0][k].min(start[k]).max(start[k] - reach);
            let hi = bounds[1][k].max(start[k]).min(start[k] + reach);
            *c = Coord::Free(vars.add(variable().min(lo).max(hi)), lo, hi);
        }
        positions.push(p);
    }
    let controls: Vec<Vec<Variable>> = (0..steps)
        .map(|_| {
            (0..dim)
                .map(|_| vars.add(variable().min(-axis_bound).max(axis_bound)))
                .collect()
        })
        .collect();
    for u in &controls {
        polygon_norm(&mut constraints, dynamics.speed_norm, u, control_bound);
    }
    match dynamics.kind {
        DynamicsKind::SingleIntegrator => {
            for t in 0..steps {
                for k in 0..dim {
                    // p_{t+1} = p_t + dt·u_t
                    let next = coord_expr(positions[t + 1][k]);
                    let mut rhs = coord_expr(positions[t][k]);
                    rhs.add_mul(dt, controls[t][k]);
                    constraints.push(next.eq(rhs));
                }
            }
        }
        DynamicsKind::DoubleIntegrator { forward_euler } => {
            let vb = axis_limit(dynamics.speed_norm, dim, dynamics.max_speed);
            let mut velocity: Vec<Vec<Expression>> = vec![vec![Expression::from(0.0); dim]];
            for t in 0..steps {
                let v: Vec<Variable> = (0..dim)
                    .map(|_| vars.add(variable().min(-vb).max(vb)))
                    .collect();
                polygon_norm(
                    &mut constraints,
                    dynamics.speed_norm,
                    &v,
                    dynamics.max_speed,
                );
                for k in 0..dim {
                    // v_{t+1} = v_t + dt·a_t;  p_{t+1} = p_t + dt·v_t (+ ½dt²·a_t exactly)
                    let mut v_next = velocity[t][k].clone();
                    v_next.add_mul(dt, controls[t][k]);
                    constraints.push(Expression::from(v[k]).eq(v_next));
                    let mut p_next = coord_expr(positions[t][k]);
                    p_next.add_mul(dt, velocity[t][k].clone());
                    if !forward_euler {
                        p_next.add_mul(0.5 * dt * dt, controls[t][k]);
                    }
                    constraints.push(coord_expr(positions[t + 1][k]).eq(p_next));
                }
                velocity.push(v.into_iter().map(Expression::from).collect());
            }
        }
    }
    Program {
        vars,
        constraints,
        positions,
        controls,
        objective: Expression::from(0.0),
        binaries: 0,
        trivially_false: false,
    }
}

/// Per-axis bound implied by the norm: the box itself, or the inscribed polygon's extent.
pub fn axis_limit(norm: SpeedNorm, dim: usize, bound: f64) -> f64 {
    match (norm, dim) {
        (SpeedNorm::Box, _) => bound,
        (SpeedNorm::Euclidean, 2) => bound,
        (SpeedNorm::Euclidean, _) => bound / 3f64.sqrt(),
    }
}

/// Cosine factor of the inscribed octagon: its faces sit at `bound·cos(π/8)`.
pub fn octagon_face(bound: f64) -> f64 {
    bound * (std::f64::consts::PI / 8.0).cos()
}

/// In 2-D, the Euclidean bound is kept by the octagon inscribed in the disc.
fn polygon_norm(constraints: &mut Vec<Constraint>, norm: SpeedNorm, u: &[Variable], bound: f64) {
    if norm != SpeedNorm::Euclidean || u.len() != 2 {
        return;
    }
    let face = octagon_face(bound);
    for k in 0..8 {
        let a = std::f64::consts::PI * k as f64 / 4.0;
        let mut e = Expression::from(0.0);
        e.add_mul(a.cos(), u[0]);
        e.add_mul(a.sin(), u[1]);
        constraints.push(e.leq(face));
    }
}

fn coord_expr(c: Coord) -> Expression {
    match c {
        Coord::Fixed(v) => Expression::from(v),
        Coord::Free(var, _, _) => Expression::from(var),
    }
}

/// The atom's value at sample `t` (time `time`) as an expression, and its range over the
/// sample's reachable box.
fn linear_value(program: &Program, a: &LinAtom, t: usize, time: f64) -> (Expression, f64, f64) {
    let base = a.constant + a.time_coef * time;
    let mut e = Expression::from(base);
    let (mut lo, mut hi) = (base, base);
    for k in 0..3 {
        let c = a.coef[k];
        if c == 0.0 {
            continue;
        }
        let coord = program.positions[t][k];
        let (clo, chi) = coord.range();
        match coord {
            Coord::Fixed(v) => e += c * v,
            Coord::Free(var, _, _) => e.add_mul(c, var),
        }
        lo += (c * clo).min(c * chi);
        hi += (c * clo).max(c * chi);
    }
    (e, lo, hi)
}

/// Keeps every segment `p_t p_{t+1}` out of `region` by `margin`: for each convex piece some
/// face has both endpoints on its far side (Sun et al. 2022), which, unlike a per-sample
/// test, also rules out cutting a corner between samples. Faces the reachable boxes already
/// decide cost nothing.
pub fn add_segment_avoidance(program: &mut Program, region: &Region, margin: f64) {
    let steps = program.positions.len() - 1;
    for piece in &region.pieces {
        for t in 0..steps {
            let mut open = Vec::new();
            let mut decided = false;
            for face in &piece.faces {
                // Outside the face: n·p − offset ≥ margin.
                let atom = LinAtom {
                    coef: face.normal,
                    time_coef: 0.0,
                    constant: -face.offset,
                };
                let (ea, loa, hia) = linear_value(program, &atom, t, 0.0);
                let (eb, lob, hib) = linear_value(program, &atom, t + 1, 0.0);
                if loa >= margin && lob >= margin {
                    decided = true;
                    break;
                }
                if hia >= margin && hib >= margin {
                    open.push((ea, loa, eb, lob));
                }
            }
            if decided {
                continue;
            }
            if open.is_empty() {
                program.trivially_false = true;
                return;
            }
            let mut any = Expression::from(0.0);
            for (ea, loa, eb, lob) in open {
                program.binaries += 1;
                let z = program.vars.add(variable().binary());
                for (e, lo) in [(ea, loa), (eb, lob)] {
                    let big_m = (margin - lo).max(0.0);
                    let mut lhs = e;
                    lhs += big_m;
                    lhs.add_mul(-big_m, z);
                    program.constraints.push(lhs.geq(margin));
                }
                any += z;
            }
            program.constraints.push(any.geq(1.0));
        }
    }
}

/// Adds the formula `nnf` at sample 0 with margin `margin` to `program`.
///
/// `deadline_slack` (seconds) pulls the upper bound of every eventually and until window in by
/// that much where the window stays non-empty: a plan for the stricter formula satisfies the
/// original one and leaves a tracker that lags behind the timed waypoints time to catch up.
pub fn encode_formula(
    program: &mut Program,
    nnf: &Nnf,
    times: &[f64],
    margin: f64,
    deadline_slack: f64,
) {
    let mut enc = Encoder {
        nnf,
        times,
        margin,
        deadline_slack,
        program,
        memo: HashMap::new(),
    };
    enc.require(nnf.root(), 0);
}

struct Encoder<'a> {
    nnf: &'a Nnf,
    deadline_slack: f64,
    times: &'a [f64],
    margin: f64,
    program: &'a mut Program,
    memo: HashMap<(usize, usize), Lit>,
}

impl Encoder<'_> {
    /// The upper bound of an eventually/until window after the deadline slack.
    fn deadline(&self, lo: f64, hi: f64) -> f64 {
        let pulled = hi - self.deadline_slack;
        if pulled >= lo { pulled } else { hi }
    }

    fn window(&self, lo: f64, hi: f64, t: usize) -> std::ops::Range<usize> {
        let t0 = self.times[t];
        let first = (t..self.times.len()).find(|&j| self.times[j] - t0 >= lo - WINDOW_TOL);
        match first {
            Some(a) => {
                let b = (a..self.times.len())
                    .take_while(|&j| self.times[j] - t0 <= hi + WINDOW_TOL)
                    .last()
                    .map_or(a, |j| j + 1);
                a..b
            }
            None => t..t,
        }
    }

    fn atom_value(&self, a: &LinAtom, t: usize) -> (Expression, f64, f64) {
        linear_value(self.program, a, t, self.times[t])
    }

    fn fresh_binary(&mut self) -> Variable {
        self.program.binaries += 1;
        self.program.vars.add(variable().binary())
    }

    fn fresh_unit(&mut self) -> Variable {
        self.program.vars.add(variable().min(0.0).max(1.0))
    }

    /// One indicator for a conjunction of atoms at one sample (a polytope's faces).
    fn atoms_indicator(&mut self, atoms: &[LinAtom], t: usize) -> Lit {
        let mut open = Vec::new();
        for a in atoms {
            let (e, lo, hi) = self.atom_value(a, t);
            if hi < self.margin {
                return Lit::False;
            }
            if lo < self.margin {
                open.push((e, lo));
            }
        }
        if open.is_empty() {
            return Lit::True;
        }
        let z = self.fresh_binary();
        for (e, lo) in open {
            // z = 1 ⇒ e ≥ ρ; z = 0 leaves e ≥ lo, which the bounds already guarantee.
            let big_m = self.margin - lo;
            let mut lhs = e;
            lhs += big_m;
            lhs.add_mul(-big_m, z);
            self.program.constraints.push(lhs.geq(self.margin));
        }
        Lit::Var(z)
    }

    fn and(&mut self, lits: Vec<Lit>) -> Lit {
        let mut open = Vec::new();
        for l in lits {
            match l {
                Lit::False => return Lit::False,
                Lit::True => {}
                Lit::Var(v) => open.push(v),
            }
        }
        match open.len() {
            0 => Lit::True,
            1 => Lit::Var(open[0]),
            _ => {
                let z = self.fresh_unit();
                for v in open {
                    self.program
                        .constraints
                        .push(Expression::from(z).leq(Expression::from(v)));
                }
                Lit::Var(z)
            }
        }
    }

    fn or(&mut self, lits: Vec<Lit>) -> Lit {
        let mut open = Vec::new();
        for l in lits {
            match l {
                Lit::True => return Lit::True,
                Lit::False => {}
                Lit::Var(v) => open.push(v),
            }
        }
        match open.len() {
            0 => Lit::False,
            1 => Lit::Var(open[0]),
            _ => {
                let z = self.fresh_unit();
                let sum: Expression = open.iter().map(|v| Expression::from(*v)).sum();
                self.program.constraints.push(Expression::from(z).leq(sum));
                Lit::Var(z)
            }
        }
    }

    /// Posts "at least one of `lits` holds".
    fn require_any(&mut self, lits: Vec<Lit>) {
        let mut open = Vec::new();
        for l in lits {
            match l {
                Lit::True => return,
                Lit::False => {}
                Lit::Var(v) => open.push(v),
            }
        }
        if open.is_empty() {
            self.program.trivially_false = true;
            return;
        }
        let sum: Expression = open.iter().map(|v| Expression::from(*v)).sum();
        self.program.constraints.push(sum.geq(1.0));
    }

    /// Indicator for node `n` at sample `t`.
    fn holds(&mut self, n: usize, t: usize) -> Lit {
        if let Some(l) = self.memo.get(&(n, t)) {
            return *l;
        }
        let lit = match &self.nnf.nodes[n] {
            Node::Const(b) => {
                if *b {
                    Lit::True
                } else {
                    Lit::False
                }
            }
            Node::Atom(a) => self.atoms_indicator(&[*a], t),
            Node::And(kids) => match self.all_atoms(kids) {
                Some(atoms) => self.atoms_indicator(&atoms, t),
                None => {
                    let lits = kids.iter().map(|&k| self.holds(k, t)).collect();
                    self.and(lits)
                }
            },
            Node::Or(kids) => {
                let lits = kids.iter().map(|&k| self.holds(k, t)).collect();
                self.or(lits)
            }
            Node::Next { weak, arg } => {
                if t + 1 < self.times.len() {
                    self.holds(*arg, t + 1)
                } else if *weak {
                    Lit::True
                } else {
                    Lit::False
                }
            }
            Node::Eventually(i, a) => {
                let lits = self
                    .window(i.lo, self.deadline(i.lo, i.hi), t)
                    .map(|j| self.holds(*a, j))
                    .collect();
                self.or(lits)
            }
            Node::Always(i, a) => {
                let lits = self
                    .window(i.lo, i.hi, t)
                    .map(|j| self.holds(*a, j))
                    .collect();
                self.and(lits)
            }
            Node::Until(i, a, b) => {
                let (a, b) = (*a, *b);
                let lits = self.until_terms(i.lo, self.deadline(i.lo, i.hi), t, a, b, false);
                self.or(lits)
            }
            Node::Release(i, a, b) => {
                let (a, b) = (*a, *b);
                let lits = self.until_terms(i.lo, i.hi, t, a, b, true);
                self.and(lits)
            }
        };
        self.memo.insert((n, t), lit);
        lit
    }

    /// Per switch time j in the window: until, `ψ_j ∧ ⋀_{k∈[t,j]} φ_k`; release (dual),
    /// `ψ_j ∨ ⋁_{k∈[t,j]} φ_k`. The prefix over k is chained so it costs one indicator per j.
    fn until_terms(
        &mut self,
        lo: f64,
        hi: f64,
        t: usize,
        a: usize,
        b: usize,
        dual: bool,
    ) -> Vec<Lit> {
        let window = self.window(lo, hi, t);
        let mut out = Vec::with_capacity(window.len());
        let mut prefix = if dual { Lit::False } else { Lit::True };
        let mut k = t;
        for j in window {
            while k <= j {
                let phi = self.holds(a, k);
                prefix = if dual {
                    self.or(vec![prefix, phi])
                } else {
                    self.and(vec![prefix, phi])
                };
                k += 1;
            }
            let psi = self.holds(b, j);
            out.push(if dual {
                self.or(vec![psi, prefix])
            } else {
                self.and(vec![psi, prefix])
            });
        }
        out
    }

    fn all_atoms(&self, kids: &[usize]) -> Option<Vec<LinAtom>> {
        kids.iter()
            .map(|&k| match &self.nnf.nodes[k] {
                Node::Atom(a) => Some(*a),
                _ => None,
            })
            .collect()
    }

    /// Posts node `n` at sample `t` as a hard requirement.
    fn require(&mut self, n: usize, t: usize) {
        match &self.nnf.nodes[n] {
            Node::Const(b) => {
                if !*b {
                    self.program.trivially_false = true;
                }
            }
            Node::Atom(a) => {
                let (e, _, hi) = self.atom_value(a, t);
                if hi < self.margin {
                    self.program.trivially_false = true;
                } else {
                    self.program.constraints.push(e.geq(self.margin));
                }
            }
            Node::And(kids) => {
                for k in kids.clone() {
                    self.require(k, t);
                }
            }
            Node::Always(i, a) => {
                let a = *a;
                for j in self.window(i.lo, i.hi, t) {
                    self.require(a, j);
                }
            }
            Node::Next { weak, arg } => {
                if t + 1 < self.times.len() {
                    self.require(*arg, t + 1);
                } else if !*weak {
                    self.program.trivially_false = true;
                }
            }
            Node::Or(kids) => {
                let lits = kids.clone().into_iter().map(|k| self.holds(k, t)).collect();
                self.require_any(lits);
            }
            Node::Eventually(i, a) => {
                let a = *a;
                let lits = self
                    .window(i.lo, self.deadline(i.lo, i.hi), t)
                    .map(|j| self.holds(a, j))
                    .collect();
                self.require_any(lits);
            }
            Node::Until(i, a, b) => {
                let (a, b) = (*a, *b);
                let lits = self.until_terms(i.lo, self.deadline(i.lo, i.hi), t, a, b, false);
                self.require_any(lits);
            }
            Node::Release(i, a, b) => {
                let (a, b) = (*a, *b);
                for lit in self.until_terms(i.lo, i.hi, t, a, b, true) {
                    self.require_any(vec![lit]);
                }
            }
        }
    }
}
