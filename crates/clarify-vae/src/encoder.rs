//! The encoder q(z | x): production embeddings → stacked bidirectional LSTM → (μ, log σ²) from
//! the final forward and reverse states of the top layer and, with the pooled read-out, the
//! mean of its states over each derivation's real steps.

use crate::linalg::{add_bias, add_column_sums, matmul};
use crate::lstm::{LstmCache, lstm_backward, lstm_forward};
use crate::model::Weights;

/// A batch of derivations, time-major, padded with the pad token to the longest one.
#[derive(Debug, Clone)]
pub struct Batch {
    /// Steps T (the longest derivation in the batch).
    pub steps: usize,
    /// Rows B.
    pub size: usize,
    /// Real length of each row.
    pub lens: Vec<usize>,
    /// `[t][b]` tokens.
    pub tokens: Vec<usize>,
}

impl Batch {
    /// Packs derivations (each at least one token) into a padded batch.
    pub fn new(seqs: &[&[usize]], pad: usize) -> Self {
        let steps = seqs.iter().map(|s| s.len()).max().unwrap_or(0).max(1);
        let size = seqs.len();
        let mut tokens = vec![pad; steps * size];
        for (b, s) in seqs.iter().enumerate() {
            for (t, &tok) in s.iter().enumerate() {
                tokens[t * size + b] = tok;
            }
        }
        Batch {
            steps,
            size,
            lens: seqs.iter().map(|s| s.len()).collect(),
            tokens,
        }
    }
}

/// Saved activations of an encoder pass.
pub struct EncoderCache {
    layers: Vec<(LstmCache, LstmCache)>,
    summary: Vec<f32>,
}

/// Latent means and log-variances for a batch, `[b][d]` each.
pub struct Posterior {
    /// Means μ.
    pub mu: Vec<f32>,
    /// Log-variances log σ².
    pub logvar: Vec<f32>,
}

/// Runs the encoder; returns the posterior and the cache for [`encoder_backward`].
pub fn encoder_forward(w: &Weights, batch: &Batch) -> (Posterior, EncoderCache) {
    let e = w.enc_embed.cols;
    let rows = batch.steps * batch.size;
    let mut x = vec![0.0; rows * e];
    for (r, &tok) in batch.tokens.iter().enumerate() {
        x[r * e..(r + 1) * e].copy_from_slice(&w.enc_embed.data[tok * e..(tok + 1) * e]);
    }
    let mut layers = Vec::with_capacity(w.enc.len());
    let mut last = (Vec::new(), Vec::new());
    for (fwd, rev) in &w.enc {
        let h = fwd.hidden();
        let f = lstm_forward(fwd, &x, batch.steps, batch.size, &batch.lens, false);
        let r = lstm_forward(rev, &x, batch.steps, batch.size, &batch.lens, true);
        x = vec![0.0; rows * 2 * h];
        for row in 0..rows {
            x[row * 2 * h..row * 2 * h + h].copy_from_slice(&f.hidden[row * h..(row + 1) * h]);
            x[row * 2 * h + h..(row + 1) * 2 * h]
                .copy_from_slice(&r.hidden[row * h..(row + 1) * h]);
        }
        last = (f.last, r.last);
        layers.push((f.cache, r.cache));
    }
    let h = w.enc.first().map_or(0, |l| l.0.hidden());
    let read = w.mu.0.cols;
    let mut summary = vec![0.0; batch.size * read];
    for (b, row) in summary.chunks_exact_mut(read).enumerate() {
        row[..h].copy_from_slice(&last.0[b * h..(b + 1) * h]);
        row[h..2 * h].copy_from_slice(&last.1[b * h..(b + 1) * h]);
        if read == 4 * h {
            // `x` is now the top layer's [forward, reverse] states, `[t][b][2H]`.
            let len = batch.lens[b].max(1);
            let pool = &mut row[2 * h..];
            for t in 0..len.min(batch.steps) {
                let r = t * batch.size + b;
                pool.iter_mut()
                    .zip(&x[r * 2 * h..(r + 1) * 2 * h])
                    .for_each(|(p, v)| *p += v);
            }
            pool.iter_mut().for_each(|p| *p /= len as f32);
        }
    }
    let d = w.mu.0.rows;
    let mut mu = vec![0.0; batch.size * d];
    let mut logvar = vec![0.0; batch.size * d];
    matmul(
        &mut mu,
        &summary,
        &w.mu.0.data,
        batch.size,
        read,
        d,
        false,
        true,
        false,
    );
    add_bias(&mut mu, &w.mu.1.data);
    matmul(
        &mut logvar,
        &summary,
        &w.logvar.0.data,
        batch.size,
        read,
        d,
        false,
        true,
        false,
    );
    add_bias(&mut logvar, &w.logvar.1.data);
    (Posterior { mu, logvar }, EncoderCache { layers, summary })
}

/// Backpropagates the gradients of μ and log σ² (`[b][d]`) into `grad`.
pub fn encoder_backward(
    w: &Weights,
    batch: &Batch,
    cache: &EncoderCache,
    d_mu: &[f32],
    d_logvar: &[f32],
    grad: &mut Weights,
) {
    let bsz = batch.size;
    let rows = batch.steps * bsz;
    let d = w.mu.0.rows;
    let h = w.enc.first().map_or(0, |l| l.0.hidden());
    let read = w.mu.0.cols;
    matmul(
        &mut grad.mu.0.data,
        d_mu,
        &cache.summary,
        d,
        bsz,
        read,
        true,
        false,
        true,
    );
    add_column_sums(&mut grad.mu.1.data, d_mu);
    matmul(
        &mut grad.logvar.0.data,
        d_logvar,
        &cache.summary,
        d,
        bsz,
        read,
        true,
        false,
        true,
    );
    add_column_sums(&mut grad.logvar.1.data, d_logvar);
    let mut d_summary = vec![0.0; bsz * read];
    matmul(
        &mut d_summary,
        d_mu,
        &w.mu.0.data,
        bsz,
        d,
        read,
        false,
        false,
        false,
    );
    matmul(
        &mut d_summary,
        d_logvar,
        &w.logvar.0.data,
        bsz,
        d,
        read,
        false,
        false,
        true,
    );
    let mut d_last_f = vec![0.0; bsz * h];
    let mut d_last_r = vec![0.0; bsz * h];
    let mut d_hid_f = vec![0.0; rows * h];
    let mut d_hid_r = vec![0.0; rows * h];
    for (b, row) in d_summary.chunks_exact(read).enumerate() {
        d_last_f[b * h..(b + 1) * h].copy_from_slice(&row[..h]);
        d_last_r[b * h..(b + 1) * h].copy_from_slice(&row[h..2 * h]);
        if read == 4 * h {
            // The mean spreads its gradient evenly over the real steps.
            let len = batch.lens[b].max(1);
            let scale = 1.0 / len as f32;
            for t in 0..len.min(batch.steps) {
                let r = t * bsz + b;
                d_hid_f[r * h..(r + 1) * h]
                    .iter_mut()
                    .zip(&row[2 * h..3 * h])
                    .for_each(|(g, v)| *g += v * scale);
                d_hid_r[r * h..(r + 1) * h]
                    .iter_mut()
                    .zip(&row[3 * h..])
                    .for_each(|(g, v)| *g += v * scale);
            }
        }
    }
    let mut dx = Vec::new();
    for l in (0..w.enc.len()).rev() {
        let (fw, rw) = &w.enc[l];
        let (fc, rc) = &cache.layers[l];
        let (gf, gr) = &mut grad.enc[l];
        let dxf = lstm_backward(fw, fc, &d_hid_f, &d_last_f, gf);
        let dxr = lstm_backward(rw, rc, &d_hid_r, &d_last_r, gr);
        dx = dxf;
        dx.iter_mut().zip(&dxr).for_each(|(a, b)| *a += b);
        if l > 0 {
            for row in 0..rows {
                d_hid_f[row * h..(row + 1) * h].copy_from_slice(&dx[row * 2 * h..row * 2 * h + h]);
                d_hid_r[row * h..(row + 1) * h]
                    .copy_from_slice(&dx[row * 2 * h + h..(row + 1) * 2 * h]);
            }
            d_last_f.iter_mut().for_each(|v| *v = 0.0);
            d_last_r.iter_mut().for_each(|v| *v = 0.0);
        }
    }
    let e = w.enc_embed.cols;
    for (r, &tok) in batch.tokens.iter().enumerate() {
        let g = &mut grad.enc_embed.data[tok * e..(tok + 1) * e];
        g.iter_mut()
            .zip(&dx[r * e..(r + 1) * e])
            .for_each(|(a, b)| *a += b);
    }
}
