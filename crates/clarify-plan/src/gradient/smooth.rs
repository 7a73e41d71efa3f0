//! STL robustness over uniformly sampled leaf signals, exact or smoothed, with the gradient of the
//! smoothed value at t = 0 with respect to every leaf sample (reverse mode, one pass per node).
//!
//! Smoothing is temperature-scaled log-sum-exp (DESIGN §3): `max_τ(v) = m + ln Σ e^{τ(v−m)} / τ`
//! with `m = max v`, and `min_τ(v) = −max_τ(−v)`; as τ → ∞ both become exact. Windows follow the
//! exact semantics: `W(i) = { j ≥ i : t_j − t_i ∈ [a, b] }` clipped to the trace, closed until,
//! weak next, and an empty window gives −∞ (F, U) or +∞ (G).

use clarify_logic::stl::{Formula, Predicate, Prop};

/// Window tolerance in time units, as the exact semantics uses.
const WINDOW_TOL: f64 = 1e-9;

/// What a leaf column is.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Leaf {
    /// A scene proposition.
    Prop(Prop),
    /// A linear predicate over trajectory signals.
    Pred(Predicate),
}

#[derive(Debug, Clone, PartialEq)]
enum Node {
    Const(f64),
    Leaf(usize),
    Not(usize),
    And(Vec<usize>),
    Or(Vec<usize>),
    Next(usize),
    Eventually {
        lo: usize,
        hi: usize,
        arg: usize,
    },
    Always {
        lo: usize,
        hi: usize,
        arg: usize,
    },
    Until {
        lo: usize,
        hi: usize,
        lhs: usize,
        rhs: usize,
    },
}

/// A formula flattened into nodes in post-order (children before parents) over `n` samples
/// `dt` apart, with windows turned into sample offsets.
#[derive(Debug, Clone)]
pub(crate) struct Compiled {
    nodes: Vec<Node>,
    leaves: Vec<Leaf>,
    samples: usize,
}

impl Compiled {
    /// Compiles `formula` for `samples` samples spaced `dt` seconds apart.
    pub(crate) fn new(formula: &Formula, dt: f64, samples: usize) -> Self {
        let mut compiled = Compiled {
            nodes: Vec::new(),
            leaves: Vec::new(),
            samples,
        };
        compiled.add(formula, dt);
        compiled
    }

    /// The distinct leaves, in column order.
    pub(crate) fn leaves(&self) -> &[Leaf] {
        &self.leaves
    }

    fn push(&mut self, node: Node) -> usize {
        self.nodes.push(node);
        self.nodes.len() - 1
    }

    fn leaf(&mut self, leaf: Leaf) -> usize {
        let index = match self.leaves.iter().position(|l| *l == leaf) {
            Some(i) => i,
            None => {
                self.leaves.push(leaf);
                self.leaves.len() - 1
            }
        };
        self.push(Node::Leaf(index))
    }

    fn offsets(&self, lo: f64, hi: f64, dt: f64) -> (usize, usize) {
        let first = ((lo - WINDOW_TOL) / dt).ceil().max(0.0);
        let last = ((hi + WINDOW_TOL) / dt).floor();
        let cap = self.samples as f64;
        (first.min(cap) as usize, last.min(cap) as usize)
    }

    fn add(&mut self, f: &Formula, dt: f64) -> usize {
        match f {
            Formula::True => self.push(Node::Const(f64::INFINITY)),
            Formula::False => self.push(Node::Const(f64::NEG_INFINITY)),
            Formula::Prop(p) => self.leaf(Leaf::Prop(p.clone())),
            Formula::Pred(p) => self.leaf(Leaf::Pred(p.clone())),
            Formula::Not(a) => {
                let a = self.add(a, dt);
                self.push(Node::Not(a))
            }
            Formula::And(v) => {
                let kids = v.iter().map(|c| self.add(c, dt)).collect();
                self.push(Node::And(kids))
            }
            Formula::Or(v) => {
                let kids = v.iter().map(|c| self.add(c, dt)).collect();
                self.push(Node::Or(kids))
            }
            Formula::Implies(a, b) => {
                let a = self.add(a, dt);
                let na = self.push(Node::Not(a));
                let b = self.add(b, dt);
                self.push(Node::Or(vec![na, b]))
            }
            Formula::Iff(a, b) => {
                let (a, b) = (self.add(a, dt), self.add(b, dt));
                let (na, nb) = (self.push(Node::Not(a)), self.push(Node::Not(b)));
                let ab = self.push(Node::Or(vec![na, b]));
                let ba = self.push(Node::Or(vec![nb, a]));
                self.push(Node::And(vec![ab, ba]))
            }
            Formula::Next(a) => {
                let a = self.add(a, dt);
                self.push(Node::Next(a))
            }
            Formula::Eventually(w, a) => {
                let arg = self.add(a, dt);
                let (lo, hi) = self.offsets(w.lo, w.hi, dt);
                self.push(Node::Eventually { lo, hi, arg })
            }
            Formula::Always(w, a) => {
                let arg = self.add(a, dt);
                let (lo, hi) = self.offsets(w.lo, w.hi, dt);
                self.push(Node::Always { lo, hi, arg })
            }
            Formula::Until(w, a, b) => {
                let lhs = self.add(a, dt);
                let rhs = self.add(b, dt);
                let (lo, hi) = self.offsets(w.lo, w.hi, dt);
                self.push(Node::Until { lo, hi, lhs, rhs })
            }
        }
    }

    /// Exact robustness at t = 0 of the leaf columns `leaves[l][i]`.
    pub(crate) fn exact(&self, leaves: &[Vec<f64>]) -> f64 {
        let values = self.forward(leaves, None);
        values.last().map_or(f64::NAN, |root| root[0])
    }

    /// Smoothed robustness at t = 0 with temperature `tau`, and its gradient with respect to
    /// every leaf sample (same shape as `leaves`).
    pub(crate) fn smooth(&self, leaves: &[Vec<f64>], tau: f64) -> (f64, Vec<Vec<f64>>) {
        let values = self.forward(leaves, Some(tau));
        let n = self.samples;
        let mut grads: Vec<Vec<f64>> = vec![vec![0.0; n]; self.nodes.len()];
        let mut leaf_grads = vec![vec![0.0; n]; self.leaves.len()];
        let Some(root) = values.last() else {
            return (f64::NAN, leaf_grads);
        };
        let value = root[0];
        if let Some(g) = grads.last_mut() {
            g[0] = 1.0;
        }
        for id in (0..self.nodes.len()).rev() {
            let g = std::mem::take(&mut grads[id]);
            if g.iter().all(|x| *x == 0.0) {
                continue;
            }
            self.backward(id, &g, &values, tau, &mut grads, &mut leaf_grads);
        }
        (value, leaf_grads)
    }

    fn window(&self, i: usize, lo: usize, hi: usize) -> std::ops::Range<usize> {
        let start = (i + lo).min(self.samples);
        let end = (i + hi + 1).min(self.samples);
        start..end.max(start)
    }

    fn forward(&self, leaves: &[Vec<f64>], tau: Option<f64>) -> Vec<Vec<f64>> {
        let n = self.samples;
        let mut values: Vec<Vec<f64>> = Vec::with_capacity(self.nodes.len());
        for node in &self.nodes {
            let column: Vec<f64> = match node {
                Node::Const(c) => vec![*c; n],
                Node::Leaf(l) => leaves[*l].clone(),
                Node::Not(a) => values[*a].iter().map(|v| -v).collect(),
                Node::And(kids) => (0..n)
                    .map(|i| soft_min(kids.iter().map(|k| values[*k][i]), tau))
                    .collect(),
                Node::Or(kids) => (0..n)
                    .map(|i| soft_max(kids.iter().map(|k| values[*k][i]), tau))
                    .collect(),
                Node::Next(a) => (0..n)
                    .map(|i| values[*a].get(i + 1).copied().unwrap_or(f64::INFINITY))
                    .collect(),
                Node::Eventually { lo, hi, arg } => (0..n)
                    .map(|i| soft_max(self.window(i, *lo, *hi).map(|j| values[*arg][j]), tau))
                    .collect(),
                Node::Always { lo, hi, arg } => (0..n)
                    .map(|i| soft_min(self.window(i, *lo, *hi).map(|j| values[*arg][j]), tau))
                    .collect(),
                Node::Until { lo, hi, lhs, rhs } => (0..n)
                    .map(|i| {
                        let (phi, psi) = (&values[*lhs], &values[*rhs]);
                        let win = self.window(i, *lo, *hi);
                        let mut hold = f64::INFINITY;
                        let mut candidates = Vec::with_capacity(win.len());
                        for j in i..win.end {
                            hold = soft_min([hold, phi[j]].into_iter(), tau);
                            if j >= win.start {
                                candidates.push(soft_min([psi[j], hold].into_iter(), tau));
                            }
                        }
                        soft_max(candidates.into_iter(), tau)
                    })
                    .collect(),
            };
            values.push(column);
        }
        values
    }

    fn backward(
        &self,
        id: usize,
        g: &[f64],
        values: &[Vec<f64>],
        tau: f64,
        grads: &mut [Vec<f64>],
        leaf_grads: &mut [Vec<f64>],
    ) {
        let n = self.samples;
        match &self.nodes[id] {
            Node::Const(_) => {}
            Node::Leaf(l) => add_into(&mut leaf_grads[*l], g),
            Node::Not(a) => {
                for (t, gi) in grads[*a].iter_mut().zip(g) {
                    *t -= gi;
                }
            }
            Node::And(kids) | Node::Or(kids) => {
                let sign = if matches!(self.nodes[id], Node::And(_)) {
                    -1.0
                } else {
                    1.0
                };
                for i in 0..n {
                    if g[i] == 0.0 {
                        continue;
                    }
                    let v: Vec<f64> = kids.iter().map(|k| sign * values[*k][i]).collect();
                    for (k, w) in kids.iter().zip(softmax_weights(&v, tau)) {
                        grads[*k][i] += g[i] * w;
                    }
                }
            }
            Node::Next(a) => {
                for i in 0..n.saturating_sub(1) {
                    grads[*a][i + 1] += g[i];
                }
            }
            Node::Eventually { lo, hi, arg } | Node::Always { lo, hi, arg } => {
                let sign = if matches!(self.nodes[id], Node::Always { .. }) {
                    -1.0
                } else {
                    1.0
                };
                for (i, &gi) in g.iter().enumerate() {
                    if gi == 0.0 {
                        continue;
                    }
                    let win = self.window(i, *lo, *hi);
                    let v: Vec<f64> = win.clone().map(|j| sign * values[*arg][j]).collect();
                    for (j, w) in win.zip(softmax_weights(&v, tau)) {
                        grads[*arg][j] += gi * w;
                    }
                }
            }
            Node::Until { lo, hi, lhs, rhs } => {
                for (i, &gi) in g.iter().enumerate() {
                    if gi != 0.0 {
                        self.until_backward(i, gi, (*lo, *hi), (*lhs, *rhs), values, tau, grads);
                    }
                }
            }
        }
    }

    /// Reverse pass of one until sample: val_i = max_τ_{j∈W} min_τ(ψ_j, h_ij) with the running
    /// soft-min h_ij = min_τ(φ_i..φ_j). The φ gradient Σ_{j≥k} G_j e^{−τ(φ_k − h_ij)} is summed
    /// backwards in k with every exponent ≤ 0 (h is non-increasing in j), so nothing overflows.
    #[allow(clippy::too_many_arguments)]
    fn until_backward(
        &self,
        i: usize,
        g: f64,
        (lo, hi): (usize, usize),
        (lhs, rhs): (usize, usize),
        values: &[Vec<f64>],
        tau: f64,
        grads: &mut [Vec<f64>],
    ) {
        let (phi, psi) = (&values[lhs], &values[rhs]);
        let win = self.window(i, lo, hi);
        if win.is_empty() {
            return;
        }
        let mut hold = Vec::with_capacity(win.end - i);
        let mut h = f64::INFINITY;
        for &p in &phi[i..win.end] {
            h = soft_min([h, p].into_iter(), Some(tau));
            hold.push(h);
        }
        let candidates: Vec<f64> = win
            .clone()
            .map(|j| soft_min([psi[j], hold[j - i]].into_iter(), Some(tau)))
            .collect();
        let a = softmax_weights(&candidates, tau);
        let mut to_hold = vec![0.0; win.end - i];
        for (idx, j) in win.clone().enumerate() {
            let b = softmax_weights(&[-psi[j], -hold[j - i]], tau);
            grads[rhs][j] += g * a[idx] * b[0];
            to_hold[j - i] = g * a[idx] * b[1];
        }
        let mut suffix = 0.0;
        for k in (i..win.end).rev() {
            let here = hold[k - i];
            if k + 1 < win.end {
                let next = hold[k + 1 - i];
                let decay = if here.is_finite() && next.is_finite() {
                    (tau * (next - here)).exp()
                } else {
                    0.0
                };
                suffix *= decay;
            }
            suffix += to_hold[k - i];
            if here.is_finite() && phi[k].is_finite() {
                grads[lhs][k] += suffix * (tau * (here - phi[k])).exp();
            }
        }
    }
}

fn add_into(target: &mut [f64], g: &[f64]) {
    for (t, gi) in target.iter_mut().zip(g) {
        *t += gi;
    }
}

/// Log-sum-exp maximum with temperature `tau` (exact maximum when `tau` is `None`); −∞ when
/// empty.
fn soft_max(values: impl Iterator<Item = f64> + Clone, tau: Option<f64>) -> f64 {
    let m = values.clone().fold(f64::NEG_INFINITY, f64::max);
    match tau {
        Some(t) if m.is_finite() => {
            let s: f64 = values.map(|v| (t * (v - m)).exp()).sum();
            m + s.ln() / t
        }
        _ => m,
    }
}

/// Log-sum-exp minimum, `−max_τ(−v)`; +∞ when empty.
fn soft_min(values: impl Iterator<Item = f64> + Clone, tau: Option<f64>) -> f64 {
    -soft_max(values.map(|v| -v), tau)
}

/// ∂max_τ(v)/∂v: the softmax of τ·v; all zero when the maximum is infinite (no finite gradient).
fn softmax_weights(v: &[f64], tau: f64) -> Vec<f64> {
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return vec![0.0; v.len()];
    }
    let e: Vec<f64> = v.iter().map(|x| (tau * (x - m)).exp()).collect();
    let s: f64 = e.iter().sum();
    e.into_iter().map(|x| x / s).collect()
}

#[cfg(test)]
mod tests {
    use clarify_logic::stl::{CmpOp, Expr};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    fn prop(name: &str) -> Formula {
        Formula::prop("reach", name)
    }

    fn formulas() -> Vec<Formula> {
        let x_lt = Formula::Pred(Predicate {
            lhs: Expr::Var("x".into()),
            op: CmpOp::Lt,
            rhs: Expr::Num(0.5),
        });
        vec![
            Formula::eventually(0.1, 0.4, prop("a")),
            Formula::always(
                0.0,
                0.3,
                Formula::or(vec![prop("a"), Formula::not(prop("b"))]),
            ),
            Formula::until(0.0, 0.6, Formula::not(prop("a")), prop("b")),
            Formula::until(
                0.1,
                0.3,
                prop("a"),
                Formula::and(vec![prop("b"), x_lt.clone()]),
            ),
            Formula::eventually(
                0.0,
                0.5,
                Formula::and(vec![prop("a"), Formula::eventually(0.0, 0.2, prop("b"))]),
            ),
            Formula::Implies(
                Box::new(prop("a")),
                Box::new(Formula::Next(Box::new(prop("b")))),
            ),
            Formula::Iff(Box::new(prop("a")), Box::new(x_lt)),
        ]
    }

    fn random_leaves(c: &Compiled, rng: &mut ChaCha8Rng, n: usize) -> Vec<Vec<f64>> {
        c.leaves()
            .iter()
            .map(|_| (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect())
            .collect()
    }

    #[test]
    fn smooth_robustness_gradient_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 9;
        for f in formulas() {
            let c = Compiled::new(&f, 0.1, n);
            let leaves = random_leaves(&c, &mut rng, n);
            let tau = 8.0;
            let (_, grad) = c.smooth(&leaves, tau);
            let h = 1e-6;
            for l in 0..leaves.len() {
                for i in 0..n {
                    let (mut up, mut down) = (leaves.clone(), leaves.clone());
                    up[l][i] += h;
                    down[l][i] -= h;
                    let fd = (c.smooth(&up, tau).0 - c.smooth(&down, tau).0) / (2.0 * h);
                    assert!(
                        (fd - grad[l][i]).abs() < 1e-6,
                        "{f:?} leaf {l} sample {i}: analytic {} vs fd {fd}",
                        grad[l][i]
                    );
                }
            }
        }
    }

    #[test]
    fn smooth_robustness_tends_to_the_exact_value_at_high_temperature() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 9;
        for f in formulas() {
            let c = Compiled::new(&f, 0.1, n);
            let leaves = random_leaves(&c, &mut rng, n);
            let exact = c.exact(&leaves);
            let (smooth, _) = c.smooth(&leaves, 1e5);
            assert!((smooth - exact).abs() < 1e-3, "{f:?}: {smooth} vs {exact}");
        }
    }

    #[test]
    fn an_eventually_window_past_the_trace_is_minus_infinity() {
        let c = Compiled::new(&Formula::eventually(2.0, 3.0, prop("a")), 0.1, 5);
        assert_eq!(c.exact(&[vec![1.0; 5]]), f64::NEG_INFINITY);
    }
}
