//! Latent refinement: the encoder's mean μ is an amortised guess, and the decoder can often
//! reproduce a derivation from a nearby point that μ misses (the amortisation gap). A few
//! Adam steps on the MAP objective −log p(x | z) + ½‖z‖², from z = μ, close much of it.
//!
//! Greedy decoding reproduces x exactly when every teacher-forced target has the largest
//! masked probability, so lowering the teacher-forced NLL is lowering the reconstruction
//! error directly; the ½‖z‖² prior term keeps z where the prior (and the GP) has mass.

use crate::decoder::{decoder_backward, decoder_forward, masked_nll};
use crate::encoder::Batch;
use crate::model::{Tables, Weights};

/// How many steps and how large: the defaults the codec uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineSettings {
    /// Adam steps on z (0 keeps μ).
    pub steps: usize,
    /// Adam step size in latent units.
    pub lr: f32,
}

impl Default for RefineSettings {
    fn default() -> Self {
        RefineSettings {
            steps: 30,
            lr: 0.05,
        }
    }
}

/// Refines the latent points `z` (`[b][d]`, μ on entry) of `seqs` in place, on the calling
/// thread; returns each row's final teacher-forced NLL.
pub fn refine_latents(
    w: &Weights,
    tables: &Tables,
    seqs: &[&[usize]],
    z: &mut [f32],
    settings: RefineSettings,
) -> Vec<f64> {
    let batch = Batch::new(seqs, tables.pad);
    let d = w.mu.0.rows;
    let (b1, b2, eps) = (0.9_f32, 0.999_f32, 1e-8_f32);
    let mut m = vec![0.0_f32; z.len()];
    let mut v = vec![0.0_f32; z.len()];
    // The best point each row has seen, so a step that overshoots is never kept.
    let mut best = z.to_vec();
    let mut best_loss = vec![f64::INFINITY; batch.size];
    let mut scratch = w.zeros_like();
    for step in 0..=settings.steps {
        let (logits, cache) = decoder_forward(w, &batch, z);
        let mut d_logits = vec![0.0; logits.len()];
        let _ = masked_nll(tables, &batch, &logits, 1.0, &mut d_logits);
        let losses = row_nll(tables, &batch, &logits);
        for (b, &nll) in losses.iter().enumerate() {
            let row = &z[b * d..(b + 1) * d];
            let loss = nll + 0.5 * row.iter().map(|&x| f64::from(x * x)).sum::<f64>();
            if loss < best_loss[b] {
                best_loss[b] = loss;
                best[b * d..(b + 1) * d].copy_from_slice(row);
            }
        }
        if step == settings.steps {
            break;
        }
        let dz = decoder_backward(w, &batch, z, &cache, &d_logits, &mut scratch);
        let t = (step + 1) as i32;
        let (c1, c2) = (1.0 - b1.powi(t), 1.0 - b2.powi(t));
        for i in 0..z.len() {
            let g = dz[i] + z[i];
            m[i] = b1 * m[i] + (1.0 - b1) * g;
            v[i] = b2 * v[i] + (1.0 - b2) * g * g;
            z[i] -= settings.lr * (m[i] / c1) / ((v[i] / c2).sqrt() + eps);
        }
    }
    z.copy_from_slice(&best);
    best_loss
}

/// Teacher-forced masked NLL of each row.
fn row_nll(tables: &Tables, batch: &Batch, logits: &[f32]) -> Vec<f64> {
    let v = tables.vocab;
    let mut out = vec![0.0; batch.size];
    for t in 0..batch.steps {
        for (b, nll) in out.iter_mut().enumerate() {
            if t >= batch.lens[b] {
                continue;
            }
            let r = t * batch.size + b;
            let target = batch.tokens[r];
            let (lo, hi) = tables.lhs_range[target];
            let row = &logits[r * v + lo..r * v + hi];
            let max = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let lse = max + row.iter().map(|&x| (x - max).exp()).sum::<f32>().ln();
            *nll += f64::from(lse - row[target - lo]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encoder::encoder_forward;
    use crate::model::ModelConfig;
    use clarify_logic::grammar::Grammar;

    #[test]
    fn refinement_lowers_each_rows_map_loss_and_never_raises_it() {
        let grammar = Grammar::ltl_city();
        let tables = Tables::new(&grammar);
        let w = Weights::init(&ModelConfig::tiny(40), tables.vocab, 4);
        let seqs = crate::corpus::derivations(crate::VaeDomain::City, 6, 2).unwrap();
        let refs: Vec<&[usize]> = seqs.iter().map(Vec::as_slice).collect();
        let (post, _) = encoder_forward(&w, &Batch::new(&refs, tables.pad));
        let run = |steps| {
            let mut z = post.mu.clone();
            let loss = refine_latents(
                &w,
                &tables,
                &refs,
                &mut z,
                RefineSettings { steps, lr: 0.05 },
            );
            (z, loss)
        };
        let (z0, start) = run(0);
        assert_eq!(z0, post.mu, "no steps keep μ");
        let (z, end) = run(25);
        for (b, (s, e)) in start.iter().zip(&end).enumerate() {
            assert!(e < s, "row {b}: {s} → {e}");
        }
        // The returned loss is the loss of the returned point.
        let (_, again) = {
            let mut z1 = z.clone();
            let loss = refine_latents(
                &w,
                &tables,
                &refs,
                &mut z1,
                RefineSettings { steps: 0, lr: 0.05 },
            );
            (z1, loss)
        };
        for (a, b) in again.iter().zip(&end) {
            assert!((a - b).abs() < 1e-6 * (1.0 + b.abs()), "{a} vs {b}");
        }
    }
}
