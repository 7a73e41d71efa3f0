//! Latent refinement: the encoder's mean μ is an amortised guess, and the decoder can often
//! reproduce a derivation from a nearby point that μ misses (the amortisation gap). Adam steps
//! on the teacher-forced −log p(x | z), from z = μ, look for such a point.
//!
//! Greedy decoding reproduces x exactly when every teacher-forced target has the largest
//! masked probability, so each row keeps the point with the most such targets (ties to the
//! lower NLL), never one worse than μ. That makes the result a lower bound on what the
//! decoder can reproduce from *some* latent point, which tells encoder limits from decoder ones.

use crate::decoder::{decoder_backward, decoder_forward, masked_nll, step_fit};
use crate::encoder::Batch;
use crate::model::{Tables, Weights};

/// How many steps and how large.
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

/// How well the decoder reproduces one derivation from a latent point, teacher-forced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowFit {
    /// Steps whose masked argmax is the target (all of them: greedy decoding is exact).
    pub correct: usize,
    /// Masked negative log-likelihood of the derivation.
    pub nll: f64,
}

impl RowFit {
    fn better_than(&self, other: &RowFit) -> bool {
        self.correct > other.correct || (self.correct == other.correct && self.nll < other.nll)
    }
}

/// Refines the latent points `z` (`[b][d]`, μ on entry) of `seqs` in place, on the calling
/// thread; returns each row's fit at the point it keeps.
pub fn refine_latents(
    w: &Weights,
    tables: &Tables,
    seqs: &[&[usize]],
    z: &mut [f32],
    settings: RefineSettings,
) -> Vec<RowFit> {
    let batch = Batch::new(seqs, tables.pad);
    let d = w.mu.0.rows;
    let (b1, b2, eps) = (0.9_f32, 0.999_f32, 1e-8_f32);
    let mut m = vec![0.0_f32; z.len()];
    let mut v = vec![0.0_f32; z.len()];
    let mut best = z.to_vec();
    let mut best_fit: Vec<Option<RowFit>> = vec![None; batch.size];
    let mut scratch = w.zeros_like();
    for step in 0..=settings.steps {
        let (logits, cache) = decoder_forward(w, &batch, z);
        for (b, fit) in row_fits(tables, &batch, &logits).into_iter().enumerate() {
            if best_fit[b].is_none_or(|old| fit.better_than(&old)) {
                best_fit[b] = Some(fit);
                best[b * d..(b + 1) * d].copy_from_slice(&z[b * d..(b + 1) * d]);
            }
        }
        if step == settings.steps {
            break;
        }
        let mut d_logits = vec![0.0; logits.len()];
        let _ = masked_nll(tables, &batch, &logits, 1.0, &mut d_logits);
        let dz = decoder_backward(w, &batch, z, &cache, &d_logits, &mut scratch);
        let t = (step + 1) as i32;
        let (c1, c2) = (1.0 - b1.powi(t), 1.0 - b2.powi(t));
        for i in 0..z.len() {
            let g = dz[i];
            m[i] = b1 * m[i] + (1.0 - b1) * g;
            v[i] = b2 * v[i] + (1.0 - b2) * g * g;
            z[i] -= settings.lr * (m[i] / c1) / ((v[i] / c2).sqrt() + eps);
        }
    }
    z.copy_from_slice(&best);
    best_fit
        .into_iter()
        .map(|f| {
            f.unwrap_or(RowFit {
                correct: 0,
                nll: 0.0,
            })
        })
        .collect()
}

/// Teacher-forced fit of each row.
fn row_fits(tables: &Tables, batch: &Batch, logits: &[f32]) -> Vec<RowFit> {
    let mut out = vec![
        RowFit {
            correct: 0,
            nll: 0.0
        };
        batch.size
    ];
    for t in 0..batch.steps {
        for (b, fit) in out.iter_mut().enumerate() {
            if t < batch.lens[b] {
                let step = step_fit(tables, batch, logits, t * batch.size + b);
                fit.nll += f64::from(step.nll);
                fit.correct += usize::from(step.correct);
            }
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
    fn refinement_never_fits_a_row_worse_than_mu_and_reports_the_point_it_keeps() {
        let grammar = Grammar::ltl_city();
        let tables = Tables::new(&grammar);
        let w = Weights::init(&ModelConfig::tiny(40), tables.vocab, 4);
        let seqs = crate::corpus::derivations(crate::VaeDomain::City, 6, 2).unwrap();
        let refs: Vec<&[usize]> = seqs.iter().map(Vec::as_slice).collect();
        let (post, _) = encoder_forward(&w, &Batch::new(&refs, tables.pad));
        let run = |z: &[f32], steps| {
            let mut z = z.to_vec();
            let fit = refine_latents(
                &w,
                &tables,
                &refs,
                &mut z,
                RefineSettings { steps, lr: 0.05 },
            );
            (z, fit)
        };
        let (z0, start) = run(&post.mu, 0);
        assert_eq!(z0, post.mu, "no steps keep μ");
        let (z, end) = run(&post.mu, 25);
        for (b, (s, e)) in start.iter().zip(&end).enumerate() {
            assert!(!s.better_than(e), "row {b}: {s:?} → {e:?}");
        }
        assert!(
            start.iter().zip(&end).any(|(s, e)| e.better_than(s)),
            "an untrained decoder always has a better point near μ"
        );
        let (_, again) = run(&z, 0);
        for (a, b) in again.iter().zip(&end) {
            assert_eq!(a.correct, b.correct);
            assert!(
                (a.nll - b.nll).abs() < 1e-6 * (1.0 + b.nll.abs()),
                "{a:?} vs {b:?}"
            );
        }
    }
}
