//! The decoder p(x | z): a GRU stack that reads [embedding of the previous production, z] and
//! emits production logits, masked to the productions of the non-terminal being expanded.

use clarify_logic::grammar::{Grammar, NonTerminal};
use rand::Rng;

use crate::encoder::Batch;
use crate::gru::{GruCache, gru_backward, gru_forward, gru_step};
use crate::linalg::{add_bias, add_column_sums, matmul};
use crate::model::{Tables, Weights};

/// Saved activations of a teacher-forced decoder pass.
pub struct DecoderCache {
    init: Vec<f32>,
    layers: Vec<GruCache>,
    top: Vec<f32>,
}

/// Teacher-forced decoding statistics of a batch.
#[derive(Debug, Clone, Copy, Default)]
pub struct ReconStats {
    /// Σ over rows and real steps of the masked negative log-likelihood.
    pub nll: f64,
    /// Real steps whose masked argmax equals the target.
    pub correct: usize,
    /// Real steps.
    pub tokens: usize,
}

/// `[t][b][E+d]` decoder inputs: the previous production (start token at t = 0) and z.
fn decoder_inputs(w: &Weights, batch: &Batch, z: &[f32], d: usize) -> Vec<f32> {
    let e = w.dec_embed.cols;
    let start = w.dec_embed.rows - 1;
    let width = e + d;
    let mut x = vec![0.0; batch.steps * batch.size * width];
    for t in 0..batch.steps {
        for b in 0..batch.size {
            let prev = if t == 0 {
                start
            } else {
                batch.tokens[(t - 1) * batch.size + b]
            };
            let row = &mut x[(t * batch.size + b) * width..(t * batch.size + b + 1) * width];
            row[..e].copy_from_slice(&w.dec_embed.data[prev * e..(prev + 1) * e]);
            row[e..].copy_from_slice(&z[b * d..(b + 1) * d]);
        }
    }
    x
}

/// Initial states of every decoder layer, tanh(W z + b), `[b][layers·H]`.
pub(crate) fn initial_states(w: &Weights, z: &[f32], rows: usize) -> Vec<f32> {
    let (m, d) = (w.dec_init.0.rows, w.dec_init.0.cols);
    let mut init = vec![0.0; rows * m];
    matmul(
        &mut init,
        z,
        &w.dec_init.0.data,
        rows,
        d,
        m,
        false,
        true,
        false,
    );
    add_bias(&mut init, &w.dec_init.1.data);
    init.iter_mut().for_each(|v| *v = v.tanh());
    init
}

pub(crate) fn layer_state(
    init: &[f32],
    rows: usize,
    layers: usize,
    h: usize,
    l: usize,
) -> Vec<f32> {
    let mut s = vec![0.0; rows * h];
    for b in 0..rows {
        s[b * h..(b + 1) * h]
            .copy_from_slice(&init[b * layers * h + l * h..b * layers * h + (l + 1) * h]);
    }
    s
}

/// Runs the decoder with teacher forcing; returns logits (`[t][b][V]`) and the cache.
pub fn decoder_forward(w: &Weights, batch: &Batch, z: &[f32]) -> (Vec<f32>, DecoderCache) {
    let d = w.dec_init.0.cols;
    let rows = batch.steps * batch.size;
    let layers = w.dec.len();
    let h = w.dec[0].hidden();
    let init = initial_states(w, z, batch.size);
    let mut x = decoder_inputs(w, batch, z, d);
    let mut caches = Vec::with_capacity(layers);
    for (l, g) in w.dec.iter().enumerate() {
        let h0 = layer_state(&init, batch.size, layers, h, l);
        let out = gru_forward(g, &x, batch.steps, batch.size, &h0);
        x = out.hidden;
        caches.push(out.cache);
    }
    let v = w.out.0.rows;
    let mut logits = vec![0.0; rows * v];
    matmul(
        &mut logits,
        &x,
        &w.out.0.data,
        rows,
        h,
        v,
        false,
        true,
        false,
    );
    add_bias(&mut logits, &w.out.1.data);
    (
        logits,
        DecoderCache {
            init,
            layers: caches,
            top: x,
        },
    )
}

/// One real step's fit under the mask of its target's left-hand side.
pub(crate) struct StepFit {
    /// Log-sum-exp of the masked logits.
    pub lse: f32,
    /// −log p(target).
    pub nll: f32,
    /// Whether the masked argmax is the target.
    pub correct: bool,
}

/// The fit of the target at row `r` (`[t][b]` order) of a batch's logits.
pub(crate) fn step_fit(tables: &Tables, batch: &Batch, logits: &[f32], r: usize) -> StepFit {
    let v = tables.vocab;
    let target = batch.tokens[r];
    let (lo, hi) = tables.lhs_range[target];
    let row = &logits[r * v + lo..r * v + hi];
    let (arg, max) =
        row.iter().enumerate().fold(
            (0, f32::NEG_INFINITY),
            |acc, (i, &x)| if x > acc.1 { (i, x) } else { acc },
        );
    let sum: f32 = row.iter().map(|&x| (x - max).exp()).sum();
    let lse = max + sum.ln();
    StepFit {
        lse,
        nll: lse - row[target - lo],
        correct: arg + lo == target,
    }
}

/// Masked NLL of the targets (mask = productions of the target's left-hand side). Writes
/// d(loss)/d(logits) scaled by `scale` into `d_logits` and returns the statistics.
pub fn masked_nll(
    tables: &Tables,
    batch: &Batch,
    logits: &[f32],
    scale: f32,
    d_logits: &mut [f32],
) -> ReconStats {
    let v = tables.vocab;
    let mut stats = ReconStats::default();
    for t in 0..batch.steps {
        for b in 0..batch.size {
            if t >= batch.lens[b] {
                continue;
            }
            let r = t * batch.size + b;
            let target = batch.tokens[r];
            let fit = step_fit(tables, batch, logits, r);
            stats.nll += f64::from(fit.nll);
            stats.tokens += 1;
            stats.correct += usize::from(fit.correct);
            let (lo, hi) = tables.lhs_range[target];
            let row = &logits[r * v + lo..r * v + hi];
            let drow = &mut d_logits[r * v + lo..r * v + hi];
            for (i, (g, &x)) in drow.iter_mut().zip(row).enumerate() {
                let p = (x - fit.lse).exp();
                *g = scale * (p - if i + lo == target { 1.0 } else { 0.0 });
            }
        }
    }
    stats
}

/// Backpropagates d(loss)/d(logits) into `grad`; returns d(loss)/dz (`[b][d]`).
pub fn decoder_backward(
    w: &Weights,
    batch: &Batch,
    z: &[f32],
    cache: &DecoderCache,
    d_logits: &[f32],
    grad: &mut Weights,
) -> Vec<f32> {
    let rows = batch.steps * batch.size;
    let (v, h) = (w.out.0.rows, w.out.0.cols);
    let d = w.dec_init.0.cols;
    let layers = w.dec.len();
    matmul(
        &mut grad.out.0.data,
        d_logits,
        &cache.top,
        v,
        rows,
        h,
        true,
        false,
        true,
    );
    add_column_sums(&mut grad.out.1.data, d_logits);
    let mut dx = vec![0.0; rows * h];
    matmul(
        &mut dx,
        d_logits,
        &w.out.0.data,
        rows,
        v,
        h,
        false,
        false,
        false,
    );
    let mut d_init = vec![0.0; batch.size * layers * h];
    for l in (0..layers).rev() {
        let (dxl, dh0) = gru_backward(&w.dec[l], &cache.layers[l], &dx, &mut grad.dec[l]);
        for b in 0..batch.size {
            d_init[b * layers * h + l * h..b * layers * h + (l + 1) * h]
                .copy_from_slice(&dh0[b * h..(b + 1) * h]);
        }
        dx = dxl;
    }
    let e = w.dec_embed.cols;
    let start = w.dec_embed.rows - 1;
    let mut dz = vec![0.0; batch.size * d];
    for t in 0..batch.steps {
        for b in 0..batch.size {
            let r = t * batch.size + b;
            let row = &dx[r * (e + d)..(r + 1) * (e + d)];
            let prev = if t == 0 {
                start
            } else {
                batch.tokens[(t - 1) * batch.size + b]
            };
            let g = &mut grad.dec_embed.data[prev * e..(prev + 1) * e];
            g.iter_mut().zip(&row[..e]).for_each(|(a, x)| *a += x);
            dz[b * d..(b + 1) * d]
                .iter_mut()
                .zip(&row[e..])
                .for_each(|(a, x)| *a += x);
        }
    }
    // Through tanh of the initial states into dec_init and z.
    let m = layers * h;
    d_init
        .iter_mut()
        .zip(&cache.init)
        .for_each(|(g, s)| *g *= 1.0 - s * s);
    matmul(
        &mut grad.dec_init.0.data,
        &d_init,
        z,
        m,
        batch.size,
        d,
        true,
        false,
        true,
    );
    add_column_sums(&mut grad.dec_init.1.data, &d_init);
    matmul(
        &mut dz,
        &d_init,
        &w.dec_init.0.data,
        batch.size,
        m,
        d,
        false,
        false,
        true,
    );
    dz
}

/// How the decoder picks a production among those the mask allows.
pub enum Choice<'a, R: Rng> {
    /// The most likely production (reconstruction).
    Argmax,
    /// Gumbel-max sampling from the masked softmax (exploration).
    Gumbel(&'a mut R),
}

/// Masked decoding with a stack of non-terminals (Kusner et al. 2017): every output is a
/// complete derivation of `grammar` of at most `max_len` productions, because a production is
/// allowed only if the derivation can still be completed in the steps left. Slots at or beyond
/// `slots` are masked out too, so every output grounds in a scene with that many propositions.
pub fn decode_masked<R: Rng>(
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
    let (e, v) = (w.dec_embed.cols, w.out.0.rows);
    let init = initial_states(w, z, n);
    let mut states: Vec<Vec<f32>> = (0..layers)
        .map(|l| layer_state(&init, n, layers, h, l))
        .collect();
    let mut stacks: Vec<Vec<NonTerminal>> = vec![vec![grammar.start()]; n];
    let mut pending: Vec<usize> = vec![grammar.min_len(grammar.start()); n];
    let mut prev = vec![w.dec_embed.rows - 1; n];
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
    // Rows still decoding; the batch is compacted as derivations finish.
    let mut alive: Vec<usize> = (0..n).collect();
    for t in 0..max_len {
        let still: Vec<usize> = (0..alive.len())
            .filter(|&i| !stacks[alive[i]].is_empty())
            .collect();
        if still.is_empty() {
            break;
        }
        if still.len() < alive.len() {
            for s in &mut states {
                let mut packed = vec![0.0; still.len() * h];
                for (j, &i) in still.iter().enumerate() {
                    packed[j * h..(j + 1) * h].copy_from_slice(&s[i * h..(i + 1) * h]);
                }
                *s = packed;
            }
            alive = still.iter().map(|&i| alive[i]).collect();
        }
        let m = alive.len();
        let mut x = vec![0.0; m * (e + d)];
        for (j, &row) in alive.iter().enumerate() {
            let p = prev[row];
            x[j * (e + d)..j * (e + d) + e].copy_from_slice(&w.dec_embed.data[p * e..(p + 1) * e]);
            x[j * (e + d) + e..(j + 1) * (e + d)].copy_from_slice(&z[row * d..(row + 1) * d]);
        }
        for (l, g) in w.dec.iter().enumerate() {
            gru_step(g, &x, &mut states[l], m);
            x.clone_from(&states[l]);
        }
        let mut logits = vec![0.0; m * v];
        matmul(&mut logits, &x, &w.out.0.data, m, h, v, false, true, false);
        add_bias(&mut logits, &w.out.1.data);
        for (j, &row) in alive.iter().enumerate() {
            let Some(nt) = stacks[row].pop() else {
                continue;
            };
            let rest = pending[row] - grammar.min_len(nt);
            let budget = max_len - t;
            let mut best = (usize::MAX, f32::NEG_INFINITY);
            for tok in grammar.allowed(nt) {
                if grammar.min_completion(tok) + rest > budget
                    || crate::codec::slot_beyond(grammar, tok, slots)
                {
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
            // The budget rule keeps at least one production feasible; fall back to the
            // cheapest one defensively so decoding always terminates.
            let tok = if best.0 == usize::MAX {
                grammar
                    .allowed(nt)
                    .min_by_key(|&t| grammar.min_completion(t))
                    .unwrap_or(grammar.pad())
            } else {
                best.0
            };
            out[row].push(tok);
            prev[row] = tok;
            let rhs = &grammar.productions()[tok].rhs;
            pending[row] = rest + grammar.min_completion(tok) - 1;
            stacks[row].extend(rhs.iter().rev());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelConfig;
    use clarify_logic::grammar::{Logic, Rule, Vocabulary};
    use rand::SeedableRng;

    #[test]
    fn every_decoded_point_is_a_complete_derivation_within_the_length_and_slot_limits() {
        for grammar in [Grammar::stl_panda(), Grammar::ltl_city()] {
            let config = ModelConfig::tiny(12);
            let w = Weights::init(&config, grammar.len(), 4);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
            let z: Vec<f32> = (0..40 * config.latent)
                .map(|_| rng.gen_range(-3.0..3.0))
                .collect();
            let vocab = Vocabulary::synthetic(grammar.logic(), 5);
            let greedy =
                decode_masked::<rand_chacha::ChaCha8Rng>(&w, &grammar, &z, 12, 5, Choice::Argmax);
            let sampled = decode_masked(&w, &grammar, &z, 12, 5, Choice::Gumbel(&mut rng));
            for tokens in greedy.iter().chain(&sampled) {
                assert!(tokens.len() <= 12);
                assert!(grammar.decode(tokens, &vocab).is_ok(), "{tokens:?}");
                for &t in tokens {
                    assert!(!matches!(grammar.productions()[t].rule, Rule::Slot(k) if k >= 5));
                }
            }
            assert_eq!(grammar.logic() == Logic::Stl, grammar.spec().steps > 0);
        }
    }
}
