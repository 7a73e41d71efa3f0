//! Batched encoding to latent means μ without training caches.
//!
//! Rows are sorted by decreasing length, so at every step (in either direction) the rows with a
//! real token form a prefix and only that prefix enters the recurrent GEMM. The first layer's
//! input projection W_ih e(token) + b depends on the token alone, so it is a (V × 4H) table.

use crate::activation;
use crate::linalg::{add_bias, matmul};
use crate::lstm::{LstmWeights, lstm_cell};
use crate::model::Weights;

/// Where a layer's input pre-activations W_ih x + b come from.
enum LayerInput<'a> {
    /// Layer 0: a row per production, looked up by each row's token.
    Table {
        /// `[V][4H]` pre-activations per production.
        table: Vec<f32>,
        /// The derivations, longest first.
        seqs: &'a [&'a [usize]],
    },
    /// Deeper layers: one GEMM over every step of the layer below, `[t][b][4H]`.
    Dense(Vec<f32>),
}

impl LayerInput<'_> {
    fn row(&self, t: usize, b: usize, batch: usize, g4: usize) -> &[f32] {
        match self {
            LayerInput::Table { table, seqs } => {
                let tok = seqs[b][t];
                &table[tok * g4..(tok + 1) * g4]
            }
            LayerInput::Dense(gates) => {
                let r = t * batch + b;
                &gates[r * g4..(r + 1) * g4]
            }
        }
    }
}

/// One direction of one layer over the batch: the final states (`[b][H]`); when `keep`, every
/// step's states (`[t][b][H]`, carried through padding as in `lstm_forward`); when `pool`, each
/// row's sum of states over its real steps (`[b][H]`, the pooled read-out's numerator).
fn run_direction(
    w: &LstmWeights,
    input: &LayerInput<'_>,
    active: &[usize],
    batch: usize,
    reverse: bool,
    keep: bool,
    pool: bool,
) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    let h = w.hidden();
    let g4 = 4 * h;
    let steps = active.len();
    let mut hs = vec![0.0; batch * h];
    let mut cs = vec![0.0; batch * h];
    let mut gates = vec![0.0; batch * g4];
    let mut hidden = if keep {
        vec![0.0; steps * batch * h]
    } else {
        Vec::new()
    };
    let mut sums = if pool {
        vec![0.0; batch * h]
    } else {
        Vec::new()
    };
    for s in 0..steps {
        let t = if reverse { steps - 1 - s } else { s };
        let m = active[t];
        for (b, row) in gates.chunks_exact_mut(g4).take(m).enumerate() {
            row.copy_from_slice(input.row(t, b, batch, g4));
        }
        matmul(
            &mut gates[..m * g4],
            &hs[..m * h],
            &w.w_hh.data,
            m,
            h,
            g4,
            false,
            true,
            true,
        );
        activation::vectorised(
            #[inline(always)]
            || {
                let rows = gates.chunks_exact(g4).zip(hs.chunks_exact_mut(h));
                for ((g, hb), cb) in rows.zip(cs.chunks_exact_mut(h)).take(m) {
                    lstm_cell(g, hb, cb);
                }
            },
        );
        if keep {
            hidden[t * batch * h..(t + 1) * batch * h].copy_from_slice(&hs);
        }
        if pool {
            // Only the first m rows have a real token at step t.
            sums[..m * h]
                .iter_mut()
                .zip(&hs[..m * h])
                .for_each(|(a, x)| *a += x);
        }
    }
    (hs, hidden, sums)
}

/// Input pre-activations of layer 0 for every production: `enc_embed · W_ihᵀ + b`, `[V][4H]`.
fn token_table(w: &Weights, lstm: &LstmWeights) -> Vec<f32> {
    let (v, e) = (w.enc_embed.rows, w.enc_embed.cols);
    let g4 = lstm.w_ih.rows;
    let mut table = vec![0.0; v * g4];
    matmul(
        &mut table,
        &w.enc_embed.data,
        &lstm.w_ih.data,
        v,
        e,
        g4,
        false,
        true,
        false,
    );
    add_bias(&mut table, &lstm.bias.data);
    table
}

/// `[t][b][4H]` input pre-activations of a deeper layer from the layer below's `x` (`[t][b][In]`).
fn dense_input(lstm: &LstmWeights, x: &[f32], rows: usize) -> Vec<f32> {
    let g4 = lstm.w_ih.rows;
    let mut gates = vec![0.0; rows * g4];
    matmul(
        &mut gates,
        x,
        &lstm.w_ih.data,
        rows,
        lstm.w_ih.cols,
        g4,
        false,
        true,
        false,
    );
    add_bias(&mut gates, &lstm.bias.data);
    gates
}

/// The read-out of derivations sorted longest first, `[b][read]`: the top layer's [forward
/// final, reverse final] states, then (pooled read-out) the mean of its [forward, reverse]
/// states over each derivation's real steps.
fn summary(w: &Weights, seqs: &[&[usize]]) -> Vec<f32> {
    let batch = seqs.len();
    let steps = seqs.first().map_or(0, |s| s.len());
    // Rows with a real token at step t: a prefix, because the rows are sorted by length.
    let active: Vec<usize> = (0..steps)
        .map(|t| seqs.partition_point(|s| s.len() > t))
        .collect();
    let h = w.enc.first().map_or(0, |l| l.0.hidden());
    let read = w.mu.0.cols;
    let pooled = read == 4 * h;
    let mut inputs: Option<(LayerInput<'_>, LayerInput<'_>)> = None;
    let mut last = (vec![0.0; batch * h], vec![0.0; batch * h]);
    let mut sums = (Vec::new(), Vec::new());
    for (l, (fwd, rev)) in w.enc.iter().enumerate() {
        let deeper = l + 1 < w.enc.len();
        let pool = pooled && !deeper;
        let (fi, ri) = match inputs.take() {
            Some(pair) => pair,
            None => (
                LayerInput::Table {
                    table: token_table(w, fwd),
                    seqs,
                },
                LayerInput::Table {
                    table: token_table(w, rev),
                    seqs,
                },
            ),
        };
        let (lf, hf, sf) = run_direction(fwd, &fi, &active, batch, false, deeper, pool);
        let (lr, hr, sr) = run_direction(rev, &ri, &active, batch, true, deeper, pool);
        if deeper {
            let rows = steps * batch;
            let mut x = vec![0.0; rows * 2 * h];
            for (row, out) in x.chunks_exact_mut(2 * h).enumerate() {
                out[..h].copy_from_slice(&hf[row * h..(row + 1) * h]);
                out[h..].copy_from_slice(&hr[row * h..(row + 1) * h]);
            }
            let (nf, nr) = &w.enc[l + 1];
            inputs = Some((
                LayerInput::Dense(dense_input(nf, &x, rows)),
                LayerInput::Dense(dense_input(nr, &x, rows)),
            ));
        }
        sums = (sf, sr);
        last = (lf, lr);
    }
    let mut out = vec![0.0; batch * read];
    for (b, row) in out.chunks_exact_mut(read).enumerate() {
        row[..h].copy_from_slice(&last.0[b * h..(b + 1) * h]);
        row[h..2 * h].copy_from_slice(&last.1[b * h..(b + 1) * h]);
        if pooled {
            let len = seqs[b].len().max(1) as f32;
            let (pf, pr) = row[2 * h..].split_at_mut(h);
            for (p, x) in pf.iter_mut().zip(&sums.0[b * h..(b + 1) * h]) {
                *p = x / len;
            }
            for (p, x) in pr.iter_mut().zip(&sums.1[b * h..(b + 1) * h]) {
                *p = x / len;
            }
        }
    }
    out
}

/// Latent means μ of derivations, `[b][d]` in input order, on the calling thread; the same
/// function as `encoder_forward(..).mu` with the vectorisable activations.
pub fn encode_means(w: &Weights, seqs: &[&[usize]]) -> Vec<f32> {
    let n = seqs.len();
    let d = w.mu.0.rows;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(seqs[i].len()));
    let sorted: Vec<&[usize]> = order.iter().map(|&i| seqs[i]).collect();
    let summary = summary(w, &sorted);
    let mut mu = vec![0.0; n * d];
    matmul(
        &mut mu,
        &summary,
        &w.mu.0.data,
        n,
        w.mu.0.cols,
        d,
        false,
        true,
        false,
    );
    add_bias(&mut mu, &w.mu.1.data);
    let mut out = vec![0.0; n * d];
    for (j, &i) in order.iter().enumerate() {
        out[i * d..(i + 1) * d].copy_from_slice(&mu[j * d..(j + 1) * d]);
    }
    out
}
