//! One direction of an LSTM layer (PyTorch gate order i, f, g, o) with hand-written BPTT.
//!
//! Buffers are time-major, `[t][b][·]`. Sequences of different lengths share a batch: at a step
//! `t ≥ len[b]` the state of row b is carried unchanged, so a forward pass ends on the state of
//! the last real token and a reverse pass starts from zeros at it, whatever the padding.

use crate::activation;
use crate::linalg::{Mat, add_bias, add_column_sums, matmul, sigmoid};

/// Weights of one LSTM direction.
#[derive(Debug, Clone, PartialEq)]
pub struct LstmWeights {
    /// Input weights, 4H × In.
    pub w_ih: Mat,
    /// Recurrent weights, 4H × H.
    pub w_hh: Mat,
    /// Gate bias, 1 × 4H.
    pub bias: Mat,
}

impl LstmWeights {
    /// Fresh weights, uniform in ±1/√H as in PyTorch.
    pub fn init(input: usize, hidden: usize, rng: &mut impl rand::Rng) -> Self {
        let s = 1.0 / (hidden as f32).sqrt();
        LstmWeights {
            w_ih: Mat::uniform(4 * hidden, input, s, rng),
            w_hh: Mat::uniform(4 * hidden, hidden, s, rng),
            bias: Mat::uniform(1, 4 * hidden, s, rng),
        }
    }

    /// Zero weights of the same shape (a gradient buffer).
    pub fn zeros_like(&self) -> Self {
        LstmWeights {
            w_ih: Mat::zeros(self.w_ih.rows, self.w_ih.cols),
            w_hh: Mat::zeros(self.w_hh.rows, self.w_hh.cols),
            bias: Mat::zeros(1, self.bias.cols),
        }
    }

    /// Hidden size H.
    pub fn hidden(&self) -> usize {
        self.w_hh.cols
    }

    /// The matrices, in checkpoint order.
    pub fn mats(&self) -> [&Mat; 3] {
        [&self.w_ih, &self.w_hh, &self.bias]
    }

    /// The matrices, mutably, in checkpoint order.
    pub fn mats_mut(&mut self) -> [&mut Mat; 3] {
        [&mut self.w_ih, &mut self.w_hh, &mut self.bias]
    }
}

/// What the backward pass needs from the forward pass.
#[derive(Debug, Clone)]
pub struct LstmCache {
    steps: usize,
    batch: usize,
    reverse: bool,
    lens: Vec<usize>,
    x: Vec<f32>,
    gates: Vec<f32>,
    c: Vec<f32>,
    h_prev: Vec<f32>,
    c_prev: Vec<f32>,
}

/// Output of a forward pass: every step's hidden state and the final state.
pub struct LstmOutput {
    /// `[t][b][H]` hidden states (carried through padding).
    pub hidden: Vec<f32>,
    /// `[b][H]` state after the last processed step.
    pub last: Vec<f32>,
    /// Saved activations for [`lstm_backward`].
    pub cache: LstmCache,
}

fn active(lens: &[usize], t: usize, b: usize) -> bool {
    t < lens[b]
}

/// Runs one direction over `x` (`[t][b][In]`, `steps × batch` rows); `reverse` runs t = T−1..0.
pub fn lstm_forward(
    w: &LstmWeights,
    x: &[f32],
    steps: usize,
    batch: usize,
    lens: &[usize],
    reverse: bool,
) -> LstmOutput {
    let h = w.hidden();
    let g4 = 4 * h;
    let input = w.w_ih.cols;
    let rows = steps * batch;
    let mut gates = vec![0.0; rows * g4];
    matmul(
        &mut gates,
        x,
        &w.w_ih.data,
        rows,
        input,
        g4,
        false,
        true,
        false,
    );
    add_bias(&mut gates, &w.bias.data);
    let mut hidden = vec![0.0; rows * h];
    let mut c_all = vec![0.0; rows * h];
    let mut h_prev_all = vec![0.0; rows * h];
    let mut c_prev_all = vec![0.0; rows * h];
    let mut h_state = vec![0.0; batch * h];
    let mut c_state = vec![0.0; batch * h];
    for s in 0..steps {
        let t = if reverse { steps - 1 - s } else { s };
        let span = t * batch * h..(t + 1) * batch * h;
        h_prev_all[span.clone()].copy_from_slice(&h_state);
        c_prev_all[span.clone()].copy_from_slice(&c_state);
        let g = &mut gates[t * batch * g4..(t + 1) * batch * g4];
        matmul(g, &h_state, &w.w_hh.data, batch, h, g4, false, true, true);
        for b in 0..batch {
            let row = &mut g[b * g4..(b + 1) * g4];
            let hs = &mut h_state[b * h..(b + 1) * h];
            let cs = &mut c_state[b * h..(b + 1) * h];
            if active(lens, t, b) {
                for j in 0..h {
                    let i = sigmoid(row[j]);
                    let f = sigmoid(row[h + j]);
                    let gg = row[2 * h + j].tanh();
                    let o = sigmoid(row[3 * h + j]);
                    row[j] = i;
                    row[h + j] = f;
                    row[2 * h + j] = gg;
                    row[3 * h + j] = o;
                    cs[j] = f * cs[j] + i * gg;
                    hs[j] = o * cs[j].tanh();
                }
            }
        }
        hidden[span.clone()].copy_from_slice(&h_state);
        c_all[span].copy_from_slice(&c_state);
    }
    LstmOutput {
        hidden,
        last: h_state,
        cache: LstmCache {
            steps,
            batch,
            reverse,
            lens: lens.to_vec(),
            x: x.to_vec(),
            gates,
            c: c_all,
            h_prev: h_prev_all,
            c_prev: c_prev_all,
        },
    }
}

/// One inference step of the cell for one row: pre-activations `gates` (`[4H]`, input and
/// recurrent parts summed) advance `h` and `c` (`[H]` each), with the vectorisable activations.
#[inline(always)]
pub fn lstm_cell(gates: &[f32], h: &mut [f32], c: &mut [f32]) {
    let hd = h.len();
    let (gi, rest) = gates.split_at(hd);
    let (gf, rest) = rest.split_at(hd);
    let (gg, go) = rest.split_at(hd);
    let cells = h.iter_mut().zip(c.iter_mut());
    for ((((h, c), &gi), &gf), (&gg, &go)) in cells.zip(gi).zip(gf).zip(gg.iter().zip(go)) {
        let (i, f) = (activation::sigmoid(gi), activation::sigmoid(gf));
        let (g, o) = (activation::tanh(gg), activation::sigmoid(go));
        *c = f * *c + i * g;
        *h = o * activation::tanh(*c);
    }
}

/// Backpropagates `d_hidden` (`[t][b][H]`) and `d_last` (`[b][H]`) through one direction,
/// adding weight gradients to `grad` and returning the input gradient (`[t][b][In]`).
pub fn lstm_backward(
    w: &LstmWeights,
    cache: &LstmCache,
    d_hidden: &[f32],
    d_last: &[f32],
    grad: &mut LstmWeights,
) -> Vec<f32> {
    let h = w.hidden();
    let g4 = 4 * h;
    let input = w.w_ih.cols;
    let (steps, batch) = (cache.steps, cache.batch);
    let rows = steps * batch;
    let mut d_gates = vec![0.0; rows * g4];
    let mut dh = d_last.to_vec();
    let mut dc = vec![0.0; batch * h];
    let mut dh_rec = vec![0.0; batch * h];
    for s in (0..steps).rev() {
        let t = if cache.reverse { steps - 1 - s } else { s };
        let base = t * batch * h;
        for (v, d) in dh.iter_mut().zip(&d_hidden[base..base + batch * h]) {
            *v += d;
        }
        let dg = &mut d_gates[t * batch * g4..(t + 1) * batch * g4];
        for b in 0..batch {
            if !active(&cache.lens, t, b) {
                continue;
            }
            let gate = &cache.gates[(t * batch + b) * g4..(t * batch + b + 1) * g4];
            let o_base = base + b * h;
            for j in 0..h {
                let (i, f, gg, o) = (gate[j], gate[h + j], gate[2 * h + j], gate[3 * h + j]);
                let tc = cache.c[o_base + j].tanh();
                let dhj = dh[b * h + j];
                let dcj = dc[b * h + j] + dhj * o * (1.0 - tc * tc);
                let row = &mut dg[b * g4..(b + 1) * g4];
                row[j] = dcj * gg * i * (1.0 - i);
                row[h + j] = dcj * cache.c_prev[o_base + j] * f * (1.0 - f);
                row[2 * h + j] = dcj * i * (1.0 - gg * gg);
                row[3 * h + j] = dhj * tc * o * (1.0 - o);
                dc[b * h + j] = dcj * f;
            }
        }
        matmul(
            &mut dh_rec,
            dg,
            &w.w_hh.data,
            batch,
            g4,
            h,
            false,
            false,
            false,
        );
        for b in 0..batch {
            if active(&cache.lens, t, b) {
                dh[b * h..(b + 1) * h].copy_from_slice(&dh_rec[b * h..(b + 1) * h]);
            }
        }
    }
    // Weight gradients as one GEMM each over all steps (the reference's main speed trick).
    matmul(
        &mut grad.w_hh.data,
        &d_gates,
        &cache.h_prev,
        g4,
        rows,
        h,
        true,
        false,
        true,
    );
    matmul(
        &mut grad.w_ih.data,
        &d_gates,
        &cache.x,
        g4,
        rows,
        input,
        true,
        false,
        true,
    );
    add_column_sums(&mut grad.bias.data, &d_gates);
    let mut dx = vec![0.0; rows * input];
    matmul(
        &mut dx,
        &d_gates,
        &w.w_ih.data,
        rows,
        g4,
        input,
        false,
        false,
        false,
    );
    dx
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gradcheck::check_gradient;
    use rand::SeedableRng;

    /// Loss = Σ hidden·u + Σ last·v, for fixed random u, v.
    fn loss(
        w: &LstmWeights,
        x: &[f32],
        lens: &[usize],
        reverse: bool,
        u: &[f32],
        v: &[f32],
    ) -> f64 {
        let out = lstm_forward(w, x, 4, 3, lens, reverse);
        let a: f64 = out
            .hidden
            .iter()
            .zip(u)
            .map(|(p, q)| f64::from(p * q))
            .sum();
        a + out
            .last
            .iter()
            .zip(v)
            .map(|(p, q)| f64::from(p * q))
            .sum::<f64>()
    }

    #[test]
    fn lstm_gradients_match_finite_differences_in_both_directions() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (steps, batch, input, hidden) = (4, 3, 5, 6);
        let lens = [4, 2, 3];
        let x = Mat::uniform(steps * batch, input, 1.0, &mut rng).data;
        let u = Mat::uniform(steps * batch, hidden, 1.0, &mut rng).data;
        let v = Mat::uniform(batch, hidden, 1.0, &mut rng).data;
        for reverse in [false, true] {
            let w = LstmWeights::init(input, hidden, &mut rng);
            let out = lstm_forward(&w, &x, steps, batch, &lens, reverse);
            let mut grad = w.zeros_like();
            let dx = lstm_backward(&w, &out.cache, &u, &v, &mut grad);
            for (idx, name) in ["w_ih", "w_hh", "bias"].iter().enumerate() {
                let analytic = grad.mats()[idx].data.clone();
                check_gradient(name, &analytic, &mut |i, delta| {
                    let mut w2 = w.clone();
                    w2.mats_mut()[idx].data[i] += delta;
                    loss(&w2, &x, &lens, reverse, &u, &v)
                });
            }
            check_gradient("x", &dx, &mut |i, delta| {
                let mut x2 = x.clone();
                x2[i] += delta;
                loss(&w, &x2, &lens, reverse, &u, &v)
            });
        }
    }

    #[test]
    fn padding_does_not_change_the_final_state() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let w = LstmWeights::init(2, 3, &mut rng);
        let x = Mat::uniform(5, 2, 1.0, &mut rng).data;
        for reverse in [false, true] {
            let short = lstm_forward(&w, &x[..6], 3, 1, &[3], reverse);
            let long = lstm_forward(&w, &x, 5, 1, &[3], reverse);
            for (a, b) in short.last.iter().zip(&long.last) {
                assert!((a - b).abs() < 1e-6);
            }
        }
    }
}
