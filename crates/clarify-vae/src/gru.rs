//! A GRU layer (PyTorch formulation, gate order r, z, n) with hand-written BPTT:
//! r = σ(W_ir x + b_ir + W_hr h + b_hr), z = σ(…), n = tanh(W_in x + b_in + r ⊙ (W_hn h + b_hn)),
//! h' = (1 − z) ⊙ n + z ⊙ h.

use crate::activation;
use crate::linalg::{Mat, add_bias, add_column_sums, matmul, sigmoid};

/// Weights of one GRU layer.
#[derive(Debug, Clone, PartialEq)]
pub struct GruWeights {
    /// Input weights, 3H × In.
    pub w_ih: Mat,
    /// Recurrent weights, 3H × H.
    pub w_hh: Mat,
    /// Input bias, 1 × 3H.
    pub b_ih: Mat,
    /// Recurrent bias, 1 × 3H (separate because the n gate scales it by r).
    pub b_hh: Mat,
}

impl GruWeights {
    /// Fresh weights, uniform in ±1/√H as in PyTorch.
    pub fn init(input: usize, hidden: usize, rng: &mut impl rand::Rng) -> Self {
        let s = 1.0 / (hidden as f32).sqrt();
        GruWeights {
            w_ih: Mat::uniform(3 * hidden, input, s, rng),
            w_hh: Mat::uniform(3 * hidden, hidden, s, rng),
            b_ih: Mat::uniform(1, 3 * hidden, s, rng),
            b_hh: Mat::uniform(1, 3 * hidden, s, rng),
        }
    }

    /// Zero weights of the same shape (a gradient buffer).
    pub fn zeros_like(&self) -> Self {
        GruWeights {
            w_ih: Mat::zeros(self.w_ih.rows, self.w_ih.cols),
            w_hh: Mat::zeros(self.w_hh.rows, self.w_hh.cols),
            b_ih: Mat::zeros(1, self.b_ih.cols),
            b_hh: Mat::zeros(1, self.b_hh.cols),
        }
    }

    /// Hidden size H.
    pub fn hidden(&self) -> usize {
        self.w_hh.cols
    }

    /// The matrices, in checkpoint order.
    pub fn mats(&self) -> [&Mat; 4] {
        [&self.w_ih, &self.w_hh, &self.b_ih, &self.b_hh]
    }

    /// The matrices, mutably, in checkpoint order.
    pub fn mats_mut(&mut self) -> [&mut Mat; 4] {
        [
            &mut self.w_ih,
            &mut self.w_hh,
            &mut self.b_ih,
            &mut self.b_hh,
        ]
    }
}

/// What the backward pass needs from the forward pass.
#[derive(Debug, Clone)]
pub struct GruCache {
    steps: usize,
    batch: usize,
    x: Vec<f32>,
    /// r, z, n activations per step, `[t][b][3H]`.
    gates: Vec<f32>,
    /// W_hn h + b_hn per step, `[t][b][H]`.
    gh_n: Vec<f32>,
    h_prev: Vec<f32>,
}

/// One GRU step for a batch: updates `h` (`[b][H]`) in place from `gx` = W_ih x + b_ih
/// (`[b][3H]`); `gh` is scratch (`[b][3H]`). Returns nothing; the caller saves what it needs.
fn gru_cell(w: &GruWeights, gx: &mut [f32], gh: &mut [f32], h: &mut [f32], batch: usize) {
    let hd = w.hidden();
    let g3 = 3 * hd;
    matmul(gh, h, &w.w_hh.data, batch, hd, g3, false, true, false);
    add_bias(gh, &w.b_hh.data);
    for b in 0..batch {
        let x = &mut gx[b * g3..(b + 1) * g3];
        let r_ = &gh[b * g3..(b + 1) * g3];
        let hs = &mut h[b * hd..(b + 1) * hd];
        for j in 0..hd {
            let r = sigmoid(x[j] + r_[j]);
            let z = sigmoid(x[hd + j] + r_[hd + j]);
            let n = (x[2 * hd + j] + r * r_[2 * hd + j]).tanh();
            x[j] = r;
            x[hd + j] = z;
            x[2 * hd + j] = n;
            hs[j] = (1.0 - z) * n + z * hs[j];
        }
    }
}

/// Output of a forward pass over a whole sequence.
pub struct GruOutput {
    /// `[t][b][H]` hidden states.
    pub hidden: Vec<f32>,
    /// Saved activations for [`gru_backward`].
    pub cache: GruCache,
}

/// Runs the layer over `x` (`[t][b][In]`) from initial state `h0` (`[b][H]`).
pub fn gru_forward(w: &GruWeights, x: &[f32], steps: usize, batch: usize, h0: &[f32]) -> GruOutput {
    let hd = w.hidden();
    let g3 = 3 * hd;
    let input = w.w_ih.cols;
    let rows = steps * batch;
    let mut gates = vec![0.0; rows * g3];
    matmul(
        &mut gates,
        x,
        &w.w_ih.data,
        rows,
        input,
        g3,
        false,
        true,
        false,
    );
    add_bias(&mut gates, &w.b_ih.data);
    let mut hidden = vec![0.0; rows * hd];
    let mut h_prev = vec![0.0; rows * hd];
    let mut gh_n = vec![0.0; rows * hd];
    let mut gh = vec![0.0; batch * g3];
    let mut h = h0.to_vec();
    for t in 0..steps {
        let span = t * batch * hd..(t + 1) * batch * hd;
        h_prev[span.clone()].copy_from_slice(&h);
        gru_cell(
            w,
            &mut gates[t * batch * g3..(t + 1) * batch * g3],
            &mut gh,
            &mut h,
            batch,
        );
        for b in 0..batch {
            gh_n[t * batch * hd + b * hd..t * batch * hd + (b + 1) * hd]
                .copy_from_slice(&gh[b * g3 + 2 * hd..(b + 1) * g3]);
        }
        hidden[span].copy_from_slice(&h);
    }
    GruOutput {
        hidden,
        cache: GruCache {
            steps,
            batch,
            x: x.to_vec(),
            gates,
            gh_n,
            h_prev,
        },
    }
}

/// One inference step: `h` (`[b][H]`) advances on input `x` (`[b][In]`).
pub fn gru_step(w: &GruWeights, x: &[f32], h: &mut [f32], batch: usize) {
    let g3 = 3 * w.hidden();
    let mut gx = vec![0.0; batch * g3];
    matmul(
        &mut gx,
        x,
        &w.w_ih.data,
        batch,
        w.w_ih.cols,
        g3,
        false,
        true,
        false,
    );
    add_bias(&mut gx, &w.b_ih.data);
    let mut gh = vec![0.0; batch * g3];
    gru_cell(w, &mut gx, &mut gh, h, batch);
}

/// One inference step for `batch` rows with the vectorisable activations: `h` (`[b][H]`)
/// advances from `gx` = W_ih x + b_ih (`[b][3H]`); `gh` is scratch (`[b][3H]`).
pub fn gru_cell_fast(w: &GruWeights, gx: &[f32], gh: &mut [f32], h: &mut [f32], batch: usize) {
    let hd = w.hidden();
    let g3 = 3 * hd;
    matmul(gh, h, &w.w_hh.data, batch, hd, g3, false, true, false);
    activation::vectorised(
        #[inline(always)]
        || gru_gates(&w.b_hh.data, gx, gh, h, batch),
    );
}

/// The gate loop of [`gru_cell_fast`]: `h` advances from the input and recurrent parts.
#[inline(always)]
fn gru_gates(b_hh: &[f32], gx: &[f32], gh: &[f32], h: &mut [f32], batch: usize) {
    let hd = b_hh.len() / 3;
    let g3 = 3 * hd;
    let (br, rest) = b_hh.split_at(hd);
    let (bz, bn) = rest.split_at(hd);
    for ((x, r_), hs) in gx
        .chunks_exact(g3)
        .zip(gh.chunks_exact(g3))
        .zip(h.chunks_exact_mut(hd))
        .take(batch)
    {
        let (xr, rest) = x.split_at(hd);
        let (xz, xn) = rest.split_at(hd);
        let (hr, rest) = r_.split_at(hd);
        let (hz, hn) = rest.split_at(hd);
        let gates = xr.iter().zip(hr).zip(br).zip(xz.iter().zip(hz).zip(bz));
        let cand = xn.iter().zip(hn).zip(bn);
        for ((hs, (((xr, hr), br), ((xz, hz), bz))), ((xn, hn), bn)) in
            hs.iter_mut().zip(gates).zip(cand)
        {
            // The same association as `gru_cell`: the recurrent bias joins W_hh h first.
            let r = activation::sigmoid(xr + (hr + br));
            let z = activation::sigmoid(xz + (hz + bz));
            let n = activation::tanh(xn + r * (hn + bn));
            *hs = (1.0 - z) * n + z * *hs;
        }
    }
}

/// Backpropagates `d_hidden` (`[t][b][H]`), adding weight gradients to `grad`; returns the
/// input gradient (`[t][b][In]`) and the initial-state gradient (`[b][H]`).
pub fn gru_backward(
    w: &GruWeights,
    cache: &GruCache,
    d_hidden: &[f32],
    grad: &mut GruWeights,
) -> (Vec<f32>, Vec<f32>) {
    let hd = w.hidden();
    let g3 = 3 * hd;
    let input = w.w_ih.cols;
    let (steps, batch) = (cache.steps, cache.batch);
    let rows = steps * batch;
    let mut d_gx = vec![0.0; rows * g3];
    let mut d_gh = vec![0.0; rows * g3];
    let mut dh = vec![0.0; batch * hd];
    let mut dh_rec = vec![0.0; batch * hd];
    for t in (0..steps).rev() {
        let base = t * batch * hd;
        for (v, d) in dh.iter_mut().zip(&d_hidden[base..base + batch * hd]) {
            *v += d;
        }
        for b in 0..batch {
            let g = &cache.gates[(t * batch + b) * g3..(t * batch + b + 1) * g3];
            let dgx = &mut d_gx[(t * batch + b) * g3..(t * batch + b + 1) * g3];
            let dgh = &mut d_gh[(t * batch + b) * g3..(t * batch + b + 1) * g3];
            for j in 0..hd {
                let (r, z, n) = (g[j], g[hd + j], g[2 * hd + j]);
                let i = base + b * hd + j;
                let d = dh[b * hd + j];
                let dn = d * (1.0 - z) * (1.0 - n * n);
                let dz = d * (cache.h_prev[i] - n) * z * (1.0 - z);
                let dr = dn * cache.gh_n[i] * r * (1.0 - r);
                dgx[j] = dr;
                dgx[hd + j] = dz;
                dgx[2 * hd + j] = dn;
                dgh[j] = dr;
                dgh[hd + j] = dz;
                dgh[2 * hd + j] = dn * r;
                dh[b * hd + j] = d * z;
            }
        }
        let dgh_t = &d_gh[t * batch * g3..(t + 1) * batch * g3];
        matmul(
            &mut dh_rec,
            dgh_t,
            &w.w_hh.data,
            batch,
            g3,
            hd,
            false,
            false,
            false,
        );
        dh.iter_mut().zip(&dh_rec).for_each(|(a, b)| *a += b);
    }
    matmul(
        &mut grad.w_hh.data,
        &d_gh,
        &cache.h_prev,
        g3,
        rows,
        hd,
        true,
        false,
        true,
    );
    add_column_sums(&mut grad.b_hh.data, &d_gh);
    matmul(
        &mut grad.w_ih.data,
        &d_gx,
        &cache.x,
        g3,
        rows,
        input,
        true,
        false,
        true,
    );
    add_column_sums(&mut grad.b_ih.data, &d_gx);
    let mut dx = vec![0.0; rows * input];
    matmul(
        &mut dx,
        &d_gx,
        &w.w_ih.data,
        rows,
        g3,
        input,
        false,
        false,
        false,
    );
    (dx, dh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gradcheck::check_gradient;
    use rand::SeedableRng;

    fn loss(w: &GruWeights, x: &[f32], h0: &[f32], u: &[f32]) -> f64 {
        let out = gru_forward(w, x, 4, 3, h0);
        out.hidden
            .iter()
            .zip(u)
            .map(|(p, q)| f64::from(p * q))
            .sum()
    }

    #[test]
    fn gru_gradients_match_finite_differences() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (steps, batch, input, hidden) = (4, 3, 5, 6);
        let w = GruWeights::init(input, hidden, &mut rng);
        let x = Mat::uniform(steps * batch, input, 1.0, &mut rng).data;
        let h0 = Mat::uniform(batch, hidden, 0.5, &mut rng).data;
        let u = Mat::uniform(steps * batch, hidden, 1.0, &mut rng).data;
        let out = gru_forward(&w, &x, steps, batch, &h0);
        let mut grad = w.zeros_like();
        let (dx, dh0) = gru_backward(&w, &out.cache, &u, &mut grad);
        for (idx, name) in ["w_ih", "w_hh", "b_ih", "b_hh"].iter().enumerate() {
            let analytic = grad.mats()[idx].data.clone();
            check_gradient(name, &analytic, &mut |i, delta| {
                let mut w2 = w.clone();
                w2.mats_mut()[idx].data[i] += delta;
                loss(&w2, &x, &h0, &u)
            });
        }
        check_gradient("x", &dx, &mut |i, delta| {
            let mut x2 = x.clone();
            x2[i] += delta;
            loss(&w, &x2, &h0, &u)
        });
        check_gradient("h0", &dh0, &mut |i, delta| {
            let mut h2 = h0.clone();
            h2[i] += delta;
            loss(&w, &x, &h2, &u)
        });
    }

    #[test]
    fn a_single_step_matches_the_sequence_pass() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let w = GruWeights::init(3, 4, &mut rng);
        let x = Mat::uniform(2, 3, 1.0, &mut rng).data;
        let h0 = vec![0.1; 8];
        let seq = gru_forward(&w, &x, 1, 2, &h0);
        let mut h = h0.clone();
        gru_step(&w, &x, &mut h, 2);
        assert_eq!(seq.hidden, h);
    }
}
