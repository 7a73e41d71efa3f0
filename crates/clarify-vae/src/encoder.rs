//! The encoder q(z | x): production embeddings → stacked bidirectional LSTM → (μ, log σ²) from
//! the final forward and reverse states of the top layer.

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
    let mut summary = vec![0.0; batch.size * 2 * h];
    for b in 0..batch.size {
        summary[b * 2 * h..b * 2 * h + h].copy_from_slice(&last.0[b * h..(b + 1) * h]);
        summary[b * 2 * h + h..(b + 1) * 2 * h].copy_from_slice(&last.1[b * h..(b + 1) * h]);
    }
    let d = w.mu.0.rows;
    let mut mu = vec![0.0; batch.size * d];
    let mut logvar = vec![0.0; batch.size * d];
    matmul(
        &mut mu,
        &summary,
        &w.mu.0.data,
        batch.size,
        2 * h,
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
        2 * h,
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
    matmul(
        &mut grad.mu.0.data,
        d_mu,
        &cache.summary,
        d,
        bsz,
        2 * h,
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
        2 * h,
        true,
        false,
        true,
    );
    add_column_sums(&mut grad.logvar.1.data, d_logvar);
    let mut d_summary = vec![0.0; bsz * 2 * h];
    matmul(
        &mut d_summary,
        d_mu,
        &w.mu.0.data,
        bsz,
        d,
        2 * h,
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
        2 * h,
        false,
        false,
        true,
    );
    let mut d_last_f = vec![0.0; bsz * h];
    let mut d_last_r = vec![0.0; bsz * h];
    for b in 0..bsz {
        d_last_f[b * h..(b + 1) * h].copy_from_slice(&d_summary[b * 2 * h..b * 2 * h + h]);
        d_last_r[b * h..(b + 1) * h].copy_from_slice(&d_summary[b * 2 * h + h..(b + 1) * 2 * h]);
    }
    let mut d_hid_f = vec![0.0; rows * h];
    let mut d_hid_r = vec![0.0; rows * h];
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
