//! Batched masked decoding (Kusner et al. 2017) without per-step allocations.
//!
//! Each step runs one recurrent GEMM over the rows still decoding (rows leave as their stacks
//! empty), then groups the rows by the non-terminal on top of their stack and computes only
//! that non-terminal's logits: one GEMM per group against its contiguous slice of the output
//! projection. The first layer's input W_ih [e(prev), z] + b splits into a per-production
//! table and a per-row latent term computed once.

use clarify_logic::grammar::{Grammar, NonTerminal};
use rand::Rng;

use crate::decoder::{Choice, initial_states, layer_state};
use crate::gru::gru_cell_fast;
use crate::linalg::{Mat, add_bias, matmul};
use crate::model::Weights;

/// The first decoder layer's input weights split by input: production embedding and latent.
struct FirstLayerInput {
    /// `[V+1][3H]`: W_ih[:, :E] e(token) for every production and the start token.
    per_token: Vec<f32>,
    /// `[n][3H]`: W_ih[:, E:] z + b_ih for every row.
    per_row: Vec<f32>,
}

/// Columns `lo..hi` of a row-major matrix, as a new matrix.
fn columns(m: &Mat, lo: usize, hi: usize) -> Mat {
    let mut data = Vec::with_capacity(m.rows * (hi - lo));
    for row in m.data.chunks_exact(m.cols) {
        data.extend_from_slice(&row[lo..hi]);
    }
    Mat {
        rows: m.rows,
        cols: hi - lo,
        data,
    }
}

impl FirstLayerInput {
    fn new(w: &Weights, z: &[f32], n: usize) -> Self {
        let g = &w.dec[0];
        let (e, d, g3) = (w.dec_embed.cols, w.dec_init.0.cols, g.w_ih.rows);
        let (w_e, w_z) = (columns(&g.w_ih, 0, e), columns(&g.w_ih, e, e + d));
        let tokens = w.dec_embed.rows;
        let mut per_token = vec![0.0; tokens * g3];
        let embed = &w.dec_embed.data;
        matmul(
            &mut per_token,
            embed,
            &w_e.data,
            tokens,
            e,
            g3,
            false,
            true,
            false,
        );
        let mut per_row = vec![0.0; n * g3];
        matmul(&mut per_row, z, &w_z.data, n, d, g3, false, true, false);
        add_bias(&mut per_row, &g.b_ih.data);
        FirstLayerInput { per_token, per_row }
    }

    /// Writes the input pre-activations of row `row` after production `prev` into `out`.
    fn fill(&self, out: &mut [f32], prev: usize, row: usize) {
        let g3 = out.len();
        let a = &self.per_token[prev * g3..(prev + 1) * g3];
        let b = &self.per_row[row * g3..(row + 1) * g3];
        for ((o, a), b) in out.iter_mut().zip(a).zip(b) {
            *o = a + b;
        }
    }
}

/// Per-production facts the mask needs, looked up once instead of at every step.
struct TokenFacts {
    /// Fewest productions a derivation needs once the token is applied (itself included).
    min_completion: Vec<usize>,
    /// Whether the token is a slot at or beyond the scene's proposition count.
    banned: Vec<bool>,
}

impl TokenFacts {
    fn new(grammar: &Grammar, slots: usize) -> Self {
        TokenFacts {
            min_completion: (0..grammar.len())
                .map(|t| grammar.min_completion(t))
                .collect(),
            banned: (0..grammar.len())
                .map(|t| crate::codec::slot_beyond(grammar, t, slots))
                .collect(),
        }
    }
}

/// The decoding state of one batch: recurrent states and the grammar stacks of live rows.
struct Rows {
    /// Original indices of the rows still decoding, in increasing order.
    alive: Vec<usize>,
    /// `[layer][alive][H]` hidden states.
    states: Vec<Vec<f32>>,
    /// Non-terminals left to expand, per original row (top last).
    stacks: Vec<Vec<NonTerminal>>,
    /// Fewest productions still needed to empty each stack.
    pending: Vec<usize>,
    /// The previous production of each row (the start token before the first).
    prev: Vec<usize>,
    /// The derivation so far of each row.
    out: Vec<Vec<usize>>,
}

impl Rows {
    /// Drops the rows whose stacks emptied, keeping the order (so Gumbel draws stay in order).
    fn retire_finished(&mut self, h: usize) {
        let mut kept = 0;
        for j in 0..self.alive.len() {
            let row = self.alive[j];
            if self.stacks[row].is_empty() {
                continue;
            }
            if kept != j {
                self.alive[kept] = row;
                for s in &mut self.states {
                    s.copy_within(j * h..(j + 1) * h, kept * h);
                }
            }
            kept += 1;
        }
        self.alive.truncate(kept);
    }
}

/// Logits of the productions of each live row's top non-terminal, written into `logits`
/// (`[alive][V]`, other entries untouched): one GEMM per non-terminal over its rows.
fn masked_logits(
    w: &Weights,
    grammar: &Grammar,
    rows: &Rows,
    top: &[f32],
    gathered: &mut Vec<f32>,
    logits: &mut [f32],
) {
    let (v, h) = (w.out.0.rows, w.out.0.cols);
    for nt in NonTerminal::ALL {
        let members: Vec<usize> = (0..rows.alive.len())
            .filter(|&j| rows.stacks[rows.alive[j]].last() == Some(&nt))
            .collect();
        let range = grammar.allowed(nt);
        let width = range.len();
        if members.is_empty() || width == 0 {
            continue;
        }
        gathered.clear();
        for &j in &members {
            gathered.extend_from_slice(&top[j * h..(j + 1) * h]);
        }
        let mut part = vec![0.0; members.len() * width];
        let weights = &w.out.0.data[range.start * h..range.end * h];
        let k = members.len();
        matmul(
            &mut part, gathered, weights, k, h, width, false, true, false,
        );
        add_bias(&mut part, &w.out.1.data[range.clone()]);
        for (&j, src) in members.iter().zip(part.chunks_exact(width)) {
            logits[j * v + range.start..j * v + range.end].copy_from_slice(src);
        }
    }
}

/// Masked decoding of the latent points `z` (`[n][d]`) on the calling thread: the same
/// function as [`crate::decoder::decode_masked`] (same mask, same budget rule, same order of
/// Gumbel draws), computed with the faster kernels.
pub fn decode_batch<R: Rng>(
    w: &Weights,
    grammar: &Grammar,
    z: &[f32],
    max_len: usize,
    slots: usize,
    mut choice: Choice<'_, R>,
) -> Vec<Vec<usize>> {
    let d = w.dec_init.0.cols;
    let n = z.len() / d;
    let layers = w.dec.len();
    let h = w.dec[0].hidden();
    let (v, g3) = (w.out.0.rows, 3 * h);
    let first = FirstLayerInput::new(w, z, n);
    let facts = TokenFacts::new(grammar, slots);
    let init = initial_states(w, z, n);
    let mut rows = Rows {
        alive: (0..n).collect(),
        states: (0..layers)
            .map(|l| layer_state(&init, n, layers, h, l))
            .collect(),
        stacks: vec![vec![grammar.start()]; n],
        pending: vec![grammar.min_len(grammar.start()); n],
        prev: vec![w.dec_embed.rows - 1; n],
        out: vec![Vec::new(); n],
    };
    let mut gx = vec![0.0; n * g3];
    let mut gh = vec![0.0; n * g3];
    let mut logits = vec![0.0; n * v];
    let mut gathered = Vec::with_capacity(n * h);
    for t in 0..max_len {
        let m = rows.alive.len();
        if m == 0 {
            break;
        }
        for (out, &row) in gx.chunks_exact_mut(g3).zip(&rows.alive) {
            first.fill(out, rows.prev[row], row);
        }
        for l in 0..layers {
            let g = &w.dec[l];
            if l > 0 {
                let (below, _) = rows.states.split_at(l);
                let x = &below[l - 1][..m * h];
                matmul(
                    &mut gx[..m * g3],
                    x,
                    &g.w_ih.data,
                    m,
                    h,
                    g3,
                    false,
                    true,
                    false,
                );
                add_bias(&mut gx[..m * g3], &g.b_ih.data);
            }
            gru_cell_fast(
                g,
                &gx[..m * g3],
                &mut gh[..m * g3],
                &mut rows.states[l][..m * h],
                m,
            );
        }
        let top = &rows.states[layers - 1];
        masked_logits(w, grammar, &rows, top, &mut gathered, &mut logits);
        for j in 0..m {
            let row = rows.alive[j];
            let Some(nt) = rows.stacks[row].pop() else {
                continue;
            };
            let rest = rows.pending[row] - grammar.min_len(nt);
            let budget = max_len - t;
            let mut best = (usize::MAX, f32::NEG_INFINITY);
            for tok in grammar.allowed(nt) {
                if facts.min_completion[tok] + rest > budget || facts.banned[tok] {
                    continue;
                }
                let mut score = logits[j * v + tok];
                if let Choice::Gumbel(rng) = &mut choice {
                    let u: f32 = rng.gen_range(f32::EPSILON..1.0);
                    score -= (-u.ln()).ln();
                }
                if score > best.1 || best.0 == usize::MAX {
                    best = (tok, score);
                }
            }
            // As in `decode_masked`: the budget rule keeps a production feasible; the cheapest
            // one is a defensive fallback so decoding always terminates.
            let tok = if best.0 == usize::MAX {
                grammar
                    .allowed(nt)
                    .min_by_key(|&t| facts.min_completion[t])
                    .unwrap_or(grammar.pad())
            } else {
                best.0
            };
            rows.out[row].push(tok);
            rows.prev[row] = tok;
            rows.pending[row] = rest + facts.min_completion[tok] - 1;
            rows.stacks[row].extend(grammar.productions()[tok].rhs.iter().rev());
        }
        rows.retire_finished(h);
    }
    rows.out
}
