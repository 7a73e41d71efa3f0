//! Smooth robustness for gradient-based planners, with exact gradients with respect to every
//! signal sample (DESIGN §3; stlcg-style).
//!
//! Every max/min of the exact semantics (∧, ∨, →, ↔, F, G, U) becomes a smooth one at
//! temperature `T`: log-sum-exp `maxish(v) = ln Σ exp(T·v) / T` (in `[max, max + ln n / T]`, so it
//! can flip a sign) or the softmax-weighted mean `Σ softmax(T·v)_i v_i` (inside `[min, max]`);
//! `minish(v) = −maxish(−v)`. Until is the flat smooth version of its definition,
//! `maxish_j minish(ψ_j, φ_i, …, φ_j)`, O(n·w) forward and O(n·w²) backward.
//!
//! The gradient is reverse mode over the formula tree: one forward pass records each node's
//! robustness trace, one backward pass in pre-order (parents before children) pushes adjoints
//! down to the atoms and from there to the trace columns.

use super::ast::{CmpOp, Expr, Formula, Interval};
use super::atoms::{compare, expr_values, predicate_sides, proposition_column};
use super::options::{EvalError, EvalOptions, NextAtEnd, UntilSemantics, check_covered};
use super::trace::Trace;
use super::window::{Windows, windows};

/// Which smooth maximum replaces max/min.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SmoothKind {
    /// `ln Σ exp(T·v) / T`: an upper bound of the max, off by at most `ln n / T`.
    #[default]
    LogSumExp,
    /// `Σ softmax(T·v)_i · v_i`: stays inside `[min, max]`.
    Softmax,
}

/// Settings of the smooth semantics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothOptions {
    /// Temperature `T > 0`; larger is closer to the exact semantics and less smooth.
    pub temperature: f64,
    /// The smooth maximum used.
    pub kind: SmoothKind,
    /// Until, end-of-trace and next conventions, as for the exact semantics.
    pub eval: EvalOptions,
}

impl Default for SmoothOptions {
    /// Temperature 10, log-sum-exp, the default conventions.
    fn default() -> Self {
        SmoothOptions {
            temperature: 10.0,
            kind: SmoothKind::LogSumExp,
            eval: EvalOptions::default(),
        }
    }
}

/// `∂ρ/∂sample` for every column of the trace, in the trace's column order.
#[derive(Debug, Clone, PartialEq)]
pub struct Gradient {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Gradient {
    /// A zero gradient shaped like `trace`.
    pub fn zeros_like(trace: &Trace) -> Self {
        Gradient {
            names: trace.names().to_vec(),
            columns: vec![vec![0.0; trace.len()]; trace.names().len()],
        }
    }

    /// `∂ρ/∂column[i]` for every sample `i`, if the trace has that column.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.columns[k].as_slice())
    }

    /// Column names, in the trace's order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    fn reset(&mut self, trace: &Trace) {
        if self.names != trace.names() || self.columns.first().map(Vec::len) != Some(trace.len()) {
            *self = Gradient::zeros_like(trace);
        } else {
            self.columns.iter_mut().for_each(|c| c.fill(0.0));
        }
    }

    fn add(&mut self, name: &str, adj: &[f64]) {
        if let Some(k) = self.names.iter().position(|n| n == name) {
            self.columns[k]
                .iter_mut()
                .zip(adj)
                .for_each(|(g, a)| *g += a);
        }
    }
}

/// Smooth robustness at the first sample.
pub fn robustness(f: &Formula, trace: &Trace, opts: &SmoothOptions) -> Result<f64, EvalError> {
    check_covered(f, trace, &opts.eval, 0)?;
    let tape = forward(f, trace, opts)?;
    Ok(tape.nodes[0].value[0])
}

/// Smooth robustness at every sample (windows clipped to the trace).
pub fn robustness_trace(
    f: &Formula,
    trace: &Trace,
    opts: &SmoothOptions,
) -> Result<Vec<f64>, EvalError> {
    let mut tape = forward(f, trace, opts)?;
    Ok(std::mem::take(&mut tape.nodes[0].value))
}

/// Smooth robustness at the first sample and its gradient with respect to every sample.
pub fn robustness_and_gradient(
    f: &Formula,
    trace: &Trace,
    opts: &SmoothOptions,
) -> Result<(f64, Gradient), EvalError> {
    let mut grad = Gradient::zeros_like(trace);
    let rho = robustness_and_gradient_into(f, trace, opts, &mut grad)?;
    Ok((rho, grad))
}

/// As [`robustness_and_gradient`], writing into `grad` (reused across optimiser iterations).
pub fn robustness_and_gradient_into(
    f: &Formula,
    trace: &Trace,
    opts: &SmoothOptions,
    grad: &mut Gradient,
) -> Result<f64, EvalError> {
    check_covered(f, trace, &opts.eval, 0)?;
    grad.reset(trace);
    let tape = forward(f, trace, opts)?;
    let rho = tape.nodes[0].value[0];
    let mut seed = vec![0.0; trace.len()];
    seed[0] = 1.0;
    backward(&tape, seed, trace, opts, grad)?;
    Ok(rho)
}

/// One formula node's robustness trace and its children's tape indices.
struct Node<'f> {
    formula: &'f Formula,
    value: Vec<f64>,
    children: Vec<usize>,
}

struct Tape<'f> {
    nodes: Vec<Node<'f>>,
}

/// Running smooth maximum of `u` values (the caller negates for a minimum).
#[derive(Clone, Copy)]
struct Acc {
    t: f64,
    max: f64,
    z: f64,
    y: f64,
    pos_inf: bool,
}

impl Acc {
    fn new(t: f64) -> Self {
        Acc {
            t,
            max: f64::NEG_INFINITY,
            z: 0.0,
            y: 0.0,
            pos_inf: false,
        }
    }

    fn add(&mut self, u: f64) {
        if u == f64::INFINITY {
            self.pos_inf = true;
        } else if u > f64::NEG_INFINITY {
            if u > self.max {
                // Rescale so every exponent stays ≤ 0 (no overflow at any temperature).
                let s = (self.t * (self.max - u)).exp();
                self.z *= s;
                self.y *= s;
                self.max = u;
            }
            let e = (self.t * (u - self.max)).exp();
            self.z += e;
            self.y += e * u;
        }
    }

    fn value(&self, kind: SmoothKind) -> f64 {
        if self.pos_inf {
            f64::INFINITY
        } else if self.z == 0.0 {
            f64::NEG_INFINITY
        } else {
            match kind {
                SmoothKind::LogSumExp => self.max + self.z.ln() / self.t,
                SmoothKind::Softmax => self.y / self.z,
            }
        }
    }

    /// `∂value/∂u` for one finite element `u`, given `out = self.value(kind)` finite.
    fn weight(&self, kind: SmoothKind, u: f64, out: f64) -> f64 {
        if !u.is_finite() {
            return 0.0;
        }
        match kind {
            SmoothKind::LogSumExp => (self.t * (u - out)).exp(),
            SmoothKind::Softmax => {
                (self.t * (u - self.max)).exp() / self.z * (1.0 + self.t * (u - out))
            }
        }
    }
}

/// `+1` for a smooth max, `−1` for a smooth min (computed as `−maxish(−v)`).
type Sign = f64;

fn smooth(vals: impl Iterator<Item = f64>, sign: Sign, opts: &SmoothOptions) -> f64 {
    let mut acc = Acc::new(opts.temperature);
    vals.for_each(|v| acc.add(sign * v));
    sign * acc.value(opts.kind)
}

/// Adds `adj · ∂(smooth extremum)/∂v_k` to `emit(k, ·)` for every element.
fn smooth_back(
    vals: &[f64],
    sign: Sign,
    adj: f64,
    opts: &SmoothOptions,
    mut emit: impl FnMut(usize, f64),
) {
    if adj == 0.0 {
        return;
    }
    let mut acc = Acc::new(opts.temperature);
    vals.iter().for_each(|v| acc.add(sign * v));
    let out = acc.value(opts.kind);
    if !out.is_finite() {
        return;
    }
    for (k, v) in vals.iter().enumerate() {
        emit(k, adj * acc.weight(opts.kind, sign * v, out));
    }
}

fn forward<'f>(f: &'f Formula, trace: &Trace, opts: &SmoothOptions) -> Result<Tape<'f>, EvalError> {
    let mut tape = Tape { nodes: Vec::new() };
    record(f, trace, opts, &mut tape)?;
    Ok(tape)
}

/// Evaluates `f` into the tape in pre-order and returns its index.
fn record<'f>(
    f: &'f Formula,
    trace: &Trace,
    opts: &SmoothOptions,
    tape: &mut Tape<'f>,
) -> Result<usize, EvalError> {
    let id = tape.nodes.len();
    tape.nodes.push(Node {
        formula: f,
        value: Vec::new(),
        children: Vec::new(),
    });
    let mut children = Vec::new();
    for c in f.children() {
        children.push(record(c, trace, opts, tape)?);
    }
    let n = trace.len();
    let kid = |k: usize| tape.nodes[children[k]].value.as_slice();
    let value = match f {
        Formula::True => vec![f64::INFINITY; n],
        Formula::False => vec![f64::NEG_INFINITY; n],
        Formula::Pred(p) => {
            let (l, r) = predicate_sides(p, trace)?;
            l.iter()
                .zip(&r)
                .map(|(a, b)| compare(p.op, *a, *b))
                .collect()
        }
        Formula::Prop(p) => proposition_column(p, trace)?.to_vec(),
        Formula::Not(_) => kid(0).iter().map(|x| -x).collect(),
        Formula::And(_) | Formula::Or(_) => {
            let sign = if matches!(f, Formula::And(_)) {
                -1.0
            } else {
                1.0
            };
            (0..n)
                .map(|i| smooth(children.iter().map(|&c| tape.nodes[c].value[i]), sign, opts))
                .collect()
        }
        Formula::Implies(..) => {
            let (a, b) = (kid(0), kid(1));
            (0..n)
                .map(|i| smooth([-a[i], b[i]].into_iter(), 1.0, opts))
                .collect()
        }
        Formula::Iff(..) => {
            let (a, b) = (kid(0), kid(1));
            (0..n).map(|i| iff_value(a[i], b[i], opts)).collect()
        }
        Formula::Next(_) => {
            let mut v = kid(0)[1..].to_vec();
            v.push(next_at_end(opts));
            v
        }
        Formula::Eventually(iv, _) | Formula::Always(iv, _) => {
            let sign = if matches!(f, Formula::Always(..)) {
                -1.0
            } else {
                1.0
            };
            let w = windows(trace.times(), *iv);
            let a = kid(0);
            (0..n)
                .map(|i| smooth(a[w.lo[i]..w.hi[i]].iter().copied(), sign, opts))
                .collect()
        }
        Formula::Until(iv, ..) => until_forward(kid(0), kid(1), trace, *iv, opts),
    };
    tape.nodes[id].value = value;
    tape.nodes[id].children = children;
    Ok(id)
}

fn next_at_end(opts: &SmoothOptions) -> f64 {
    match opts.eval.next {
        NextAtEnd::Weak => f64::INFINITY,
        NextAtEnd::Strong => f64::NEG_INFINITY,
    }
}

/// `minish(maxish(−a, b), maxish(−b, a))`.
fn iff_value(a: f64, b: f64, opts: &SmoothOptions) -> f64 {
    let p = smooth([-a, b].into_iter(), 1.0, opts);
    let q = smooth([-b, a].into_iter(), 1.0, opts);
    smooth([p, q].into_iter(), -1.0, opts)
}

/// The φ samples a witness `j` requires at start `i`: `[i, j]` closed, `[i, j)` strict.
fn phi_range(i: usize, j: usize, sem: UntilSemantics) -> std::ops::Range<usize> {
    match sem {
        UntilSemantics::Closed => i..j + 1,
        UntilSemantics::Strict => i..j,
    }
}

fn until_forward(
    phi: &[f64],
    psi: &[f64],
    trace: &Trace,
    iv: Interval,
    opts: &SmoothOptions,
) -> Vec<f64> {
    let w = windows(trace.times(), iv);
    let t = opts.temperature;
    (0..phi.len())
        .map(|i| {
            let mut outer = Acc::new(t);
            for_each_witness(phi, psi, i, (w.lo[i], w.hi[i]), opts, |_, _, c| {
                outer.add(c)
            });
            outer.value(opts.kind)
        })
        .collect()
}

/// Calls `visit(j, acc, c_j)` for every witness `j ∈ [lo, hi)` of start `i`, where `acc` is the
/// smooth max over `−ψ_j` and the negated φ samples the witness requires, so
/// `c_j = −acc.value()` is their smooth min.
fn for_each_witness(
    phi: &[f64],
    psi: &[f64],
    i: usize,
    (lo, hi): (usize, usize),
    opts: &SmoothOptions,
    mut visit: impl FnMut(usize, &Acc, f64),
) {
    let mut held = Acc::new(opts.temperature);
    let mut next_phi = i;
    for (j, psi_j) in psi.iter().enumerate().take(hi).skip(lo) {
        let end = phi_range(i, j, opts.eval.until).end;
        while next_phi < end {
            held.add(-phi[next_phi]);
            next_phi += 1;
        }
        let mut witness = held;
        witness.add(-psi_j);
        visit(j, &witness, -witness.value(opts.kind));
    }
}

fn backward(
    tape: &Tape<'_>,
    seed: Vec<f64>,
    trace: &Trace,
    opts: &SmoothOptions,
    grad: &mut Gradient,
) -> Result<(), EvalError> {
    let n = trace.len();
    let mut adjoints: Vec<Vec<f64>> = vec![Vec::new(); tape.nodes.len()];
    adjoints[0] = seed;
    for id in 0..tape.nodes.len() {
        let adj = std::mem::take(&mut adjoints[id]);
        if adj.iter().all(|a| *a == 0.0) {
            continue;
        }
        let node = &tape.nodes[id];
        let kids = &node.children;
        for &c in kids {
            if adjoints[c].is_empty() {
                adjoints[c] = vec![0.0; n];
            }
        }
        match node.formula {
            Formula::True | Formula::False => {}
            Formula::Pred(p) => {
                let (l, r) = predicate_sides(p, trace)?;
                let dl: Vec<f64> = (0..n)
                    .map(|i| adj[i] * compare_slope(p.op, l[i], r[i]))
                    .collect();
                let dr: Vec<f64> = dl.iter().map(|d| -d).collect();
                expr_backward(&p.lhs, trace, &dl, grad)?;
                expr_backward(&p.rhs, trace, &dr, grad)?;
            }
            Formula::Prop(p) => grad.add(&p.key(), &adj),
            Formula::Not(_) => {
                let d = &mut adjoints[kids[0]];
                d.iter_mut().zip(&adj).for_each(|(x, a)| *x -= a);
            }
            Formula::And(_) | Formula::Or(_) => {
                let sign = if matches!(node.formula, Formula::And(_)) {
                    -1.0
                } else {
                    1.0
                };
                let mut vals = vec![0.0; kids.len()];
                for i in 0..n {
                    for (k, &c) in kids.iter().enumerate() {
                        vals[k] = tape.nodes[c].value[i];
                    }
                    smooth_back(&vals, sign, adj[i], opts, |k, d| adjoints[kids[k]][i] += d);
                }
            }
            Formula::Implies(..) => {
                let (a, b) = (&tape.nodes[kids[0]].value, &tape.nodes[kids[1]].value);
                for i in 0..n {
                    let mut d = [0.0; 2];
                    smooth_back(&[-a[i], b[i]], 1.0, adj[i], opts, |k, g| d[k] = g);
                    adjoints[kids[0]][i] -= d[0];
                    adjoints[kids[1]][i] += d[1];
                }
            }
            Formula::Iff(..) => {
                let (a, b) = (&tape.nodes[kids[0]].value, &tape.nodes[kids[1]].value);
                for i in 0..n {
                    let (da, db) = iff_back(a[i], b[i], adj[i], opts);
                    adjoints[kids[0]][i] += da;
                    adjoints[kids[1]][i] += db;
                }
            }
            Formula::Next(_) => {
                let d = &mut adjoints[kids[0]];
                for i in 0..n - 1 {
                    d[i + 1] += adj[i];
                }
            }
            Formula::Eventually(iv, _) | Formula::Always(iv, _) => {
                let sign = if matches!(node.formula, Formula::Always(..)) {
                    -1.0
                } else {
                    1.0
                };
                let w = windows(trace.times(), *iv);
                let a = &tape.nodes[kids[0]].value;
                let d = &mut adjoints[kids[0]];
                for i in 0..n {
                    let lo = w.lo[i];
                    smooth_back(&a[lo..w.hi[i]], sign, adj[i], opts, |k, g| d[lo + k] += g);
                }
            }
            Formula::Until(iv, ..) => {
                let w = windows(trace.times(), *iv);
                let (phi, psi) = (&tape.nodes[kids[0]].value, &tape.nodes[kids[1]].value);
                let (mut dphi, mut dpsi) = (vec![0.0; n], vec![0.0; n]);
                until_backward(phi, psi, &w, &adj, opts, &mut dphi, &mut dpsi);
                adjoints[kids[0]]
                    .iter_mut()
                    .zip(&dphi)
                    .for_each(|(x, d)| *x += d);
                adjoints[kids[1]]
                    .iter_mut()
                    .zip(&dpsi)
                    .for_each(|(x, d)| *x += d);
            }
        }
    }
    Ok(())
}

/// `∂ρ/∂lhs` of a comparison (`∂ρ/∂rhs` is its negative).
fn compare_slope(op: CmpOp, l: f64, r: f64) -> f64 {
    match op {
        CmpOp::Gt | CmpOp::Ge => 1.0,
        CmpOp::Lt | CmpOp::Le => -1.0,
        CmpOp::Eq => -(l - r).signum(),
        CmpOp::Ne => (l - r).signum(),
    }
}

fn iff_back(a: f64, b: f64, adj: f64, opts: &SmoothOptions) -> (f64, f64) {
    let p = smooth([-a, b].into_iter(), 1.0, opts);
    let q = smooth([-b, a].into_iter(), 1.0, opts);
    let mut dpq = [0.0; 2];
    smooth_back(&[p, q], -1.0, adj, opts, |k, g| dpq[k] = g);
    let (mut da, mut db) = (0.0, 0.0);
    smooth_back(&[-a, b], 1.0, dpq[0], opts, |k, g| {
        if k == 0 { da -= g } else { db += g }
    });
    smooth_back(&[-b, a], 1.0, dpq[1], opts, |k, g| {
        if k == 0 { db -= g } else { da += g }
    });
    (da, db)
}

/// Backward pass of [`until_forward`]: per start `i`, the outer smooth max over witnesses and,
/// per witness, the flat smooth min over `ψ_j` and the φ samples it requires.
fn until_backward(
    phi: &[f64],
    psi: &[f64],
    w: &Windows,
    adj: &[f64],
    opts: &SmoothOptions,
    dphi: &mut [f64],
    dpsi: &mut [f64],
) {
    let t = opts.temperature;
    let mut witnesses: Vec<(usize, Acc, f64)> = Vec::new();
    for (i, &adj_i) in adj.iter().enumerate() {
        if adj_i == 0.0 || w.lo[i] >= w.hi[i] {
            continue;
        }
        witnesses.clear();
        let mut outer = Acc::new(t);
        for_each_witness(phi, psi, i, (w.lo[i], w.hi[i]), opts, |j, acc, c| {
            witnesses.push((j, *acc, c));
            outer.add(c);
        });
        let out = outer.value(opts.kind);
        if !out.is_finite() {
            continue;
        }
        for (j, witness, c) in &witnesses {
            // ρ_i = maxish_j c_j and c_j = −maxish(−ψ_j, −φ_i, …): the two negations cancel.
            let a = adj_i * outer.weight(opts.kind, *c, out);
            if a == 0.0 || !c.is_finite() {
                continue;
            }
            dpsi[*j] += a * witness.weight(opts.kind, -psi[*j], -c);
            for m in phi_range(i, *j, opts.eval.until) {
                dphi[m] += a * witness.weight(opts.kind, -phi[m], -c);
            }
        }
    }
}

/// Pushes `adj = ∂ρ/∂e` (per sample) down an expression into the trace columns.
fn expr_backward(
    e: &Expr,
    trace: &Trace,
    adj: &[f64],
    grad: &mut Gradient,
) -> Result<(), EvalError> {
    match e {
        Expr::Num(_) => Ok(()),
        Expr::Var(name) => {
            grad.add(name, adj);
            Ok(())
        }
        Expr::Neg(a) => {
            let d: Vec<f64> = adj.iter().map(|x| -x).collect();
            expr_backward(a, trace, &d, grad)
        }
        Expr::Add(a, b) => {
            expr_backward(a, trace, adj, grad)?;
            expr_backward(b, trace, adj, grad)
        }
        Expr::Sub(a, b) => {
            expr_backward(a, trace, adj, grad)?;
            let d: Vec<f64> = adj.iter().map(|x| -x).collect();
            expr_backward(b, trace, &d, grad)
        }
        Expr::Mul(a, b) => {
            let (va, vb) = (expr_values(a, trace)?, expr_values(b, trace)?);
            let da: Vec<f64> = adj.iter().zip(&vb).map(|(g, y)| g * y).collect();
            let db: Vec<f64> = adj.iter().zip(&va).map(|(g, x)| g * x).collect();
            expr_backward(a, trace, &da, grad)?;
            expr_backward(b, trace, &db, grad)
        }
        Expr::Div(a, b) => {
            let (va, vb) = (expr_values(a, trace)?, expr_values(b, trace)?);
            let da: Vec<f64> = adj.iter().zip(&vb).map(|(g, y)| g / y).collect();
            let db: Vec<f64> = (0..adj.len())
                .map(|i| -adj[i] * va[i] / (vb[i] * vb[i]))
                .collect();
            expr_backward(a, trace, &da, grad)?;
            expr_backward(b, trace, &db, grad)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::naive::eval_formula;
    use super::super::parser::parse;
    use super::super::robustness::robustness as exact;
    use super::*;
    use proptest::prelude::*;

    /// Traces of 1–12 samples with continuous values (no ties, so every kink has measure zero).
    fn smooth_trace() -> impl Strategy<Value = Trace> {
        (1usize..12, any::<bool>()).prop_flat_map(|(n, uniform)| {
            let col = || prop::collection::vec(-3.0f64..3.0, n);
            let gaps = prop::collection::vec(
                if uniform {
                    Just(1.0).boxed()
                } else {
                    (0.3f64..1.7).boxed()
                },
                n,
            );
            (gaps, col(), col(), col(), col(), col()).prop_map(|(gaps, x, y, z, s, r)| {
                let times = gaps.iter().scan(0.0, |t, g| {
                    let now = *t;
                    *t += g;
                    Some(now)
                });
                Trace::new(
                    times.collect(),
                    vec![
                        ("x".into(), x),
                        ("y".into(), y),
                        ("z_1".into(), z),
                        ("speed".into(), s),
                        ("reach(a)".into(), r),
                    ],
                )
                .expect("generated traces are well formed")
            })
        })
    }

    fn options() -> impl Strategy<Value = SmoothOptions> {
        (
            prop::sample::select(vec![1.0, 4.0, 10.0]),
            any::<bool>(),
            any::<bool>(),
        )
            .prop_map(|(temperature, softmax, strict)| SmoothOptions {
                temperature,
                kind: if softmax {
                    SmoothKind::Softmax
                } else {
                    SmoothKind::LogSumExp
                },
                eval: EvalOptions {
                    until: if strict {
                        UntilSemantics::Strict
                    } else {
                        UntilSemantics::Closed
                    },
                    ..EvalOptions::default()
                },
            })
    }

    fn with_sample(trace: &Trace, name: &str, i: usize, delta: f64) -> Trace {
        let mut t = trace.clone();
        t.column_mut(name).expect("column exists")[i] += delta;
        t
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn gradients_match_central_finite_differences(f in eval_formula(), tr in smooth_trace(), o in options()) {
            let (rho, grad) = robustness_and_gradient(&f, &tr, &o).unwrap();
            prop_assume!(rho.is_finite());
            let h = 1e-6;
            for name in tr.names() {
                for i in 0..tr.len() {
                    let up = robustness(&f, &with_sample(&tr, name, i, h), &o).unwrap();
                    let down = robustness(&f, &with_sample(&tr, name, i, -h), &o).unwrap();
                    let fd = (up - down) / (2.0 * h);
                    let g = grad.column(name).unwrap()[i];
                    prop_assert!((fd - g).abs() <= 1e-4 * (1.0 + g.abs()),
                        "{} d/d{}[{}]: analytic {} vs numeric {}", f, name, i, g, fd);
                }
            }
        }

        #[test]
        fn smooth_robustness_tends_to_the_exact_one_at_high_temperature(f in eval_formula(), tr in smooth_trace(), softmax in any::<bool>()) {
            let o = SmoothOptions {
                temperature: 1e5,
                kind: if softmax { SmoothKind::Softmax } else { SmoothKind::LogSumExp },
                ..SmoothOptions::default()
            };
            let e = exact(&f, &tr, &o.eval).unwrap();
            let s = robustness(&f, &tr, &o).unwrap();
            if e.is_finite() {
                prop_assert!((e - s).abs() < 1e-2, "{}: exact {} smooth {}", f, e, s);
            } else {
                prop_assert_eq!(e, s);
            }
        }
    }

    #[test]
    fn log_sum_exp_bounds_the_max_from_above_and_softmax_stays_inside() {
        let tr = Trace::uniform(1.0, vec![("x".into(), vec![0.0, 1.0, 0.5])]).unwrap();
        let f = parse("F x > 0").unwrap();
        let lse = robustness(&f, &tr, &SmoothOptions::default()).unwrap();
        assert!(lse > 1.0 && lse <= 1.0 + 3f64.ln() / 10.0, "{lse}");
        let soft = SmoothOptions {
            kind: SmoothKind::Softmax,
            ..SmoothOptions::default()
        };
        let s = robustness(&f, &tr, &soft).unwrap();
        assert!(s > 0.0 && s < 1.0, "{s}");
    }

    #[test]
    fn gradient_of_always_points_at_the_worst_sample() {
        let tr = Trace::uniform(1.0, vec![("x".into(), vec![2.0, -1.0, 3.0])]).unwrap();
        let o = SmoothOptions {
            temperature: 50.0,
            ..SmoothOptions::default()
        };
        let (rho, g) = robustness_and_gradient(&parse("G x > 0").unwrap(), &tr, &o).unwrap();
        assert!((rho + 1.0).abs() < 1e-3);
        let gx = g.column("x").unwrap();
        assert!(gx[1] > 0.99 && gx[0] < 1e-3 && gx[2] < 1e-3, "{gx:?}");
        let sum: f64 = gx.iter().sum();
        assert!((sum - 1.0).abs() < 1e-9);
    }

    #[test]
    fn gradient_buffer_is_reused_and_reset() {
        let tr = Trace::uniform(1.0, vec![("x".into(), vec![1.0, 2.0])]).unwrap();
        let f = parse("F[0,1] 2 * x > 1").unwrap();
        let mut g = Gradient::zeros_like(&tr);
        let o = SmoothOptions::default();
        robustness_and_gradient_into(&f, &tr, &o, &mut g).unwrap();
        let first = g.clone();
        robustness_and_gradient_into(&f, &tr, &o, &mut g).unwrap();
        assert_eq!(g, first);
        assert!(first.column("x").unwrap()[1] > 1.9);
    }
}
