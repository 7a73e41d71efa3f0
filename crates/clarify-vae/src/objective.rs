//! The training objective: the ELBO with a KL weight β and free bits, its gradient by hand, and
//! data parallelism by splitting the batch across threads.
//!
//! loss = (1/B) Σ_b Σ_t −log p(x_bt | x_<t, z_b) + β Σ_j max(λ, (1/B) Σ_b KL_bj),
//! KL_bj = ½ (μ² + σ² − 1 − log σ²) (Kingma et al. 2016 free bits: the batch average per
//! dimension is floored, so a dimension below λ gets no KL gradient).

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

use crate::decoder::{ReconStats, decoder_backward, decoder_forward, masked_nll};
use crate::encoder::{Batch, EncoderCache, Posterior, encoder_backward, encoder_forward};
use crate::model::{Tables, Weights};

/// Settings of one objective evaluation.
#[derive(Debug, Clone, Copy)]
pub struct ObjectiveSettings {
    /// KL weight β (warm-up ramps it from 0 to its final value).
    pub beta: f32,
    /// Free-bits floor λ in nats per latent dimension.
    pub free_bits: f32,
    /// Seed of the reparameterisation noise ε.
    pub seed: u64,
    /// Threads the batch is split across.
    pub threads: usize,
}

/// What one objective evaluation measured.
#[derive(Debug, Clone, Default)]
pub struct StepStats {
    /// The loss that was differentiated.
    pub loss: f64,
    /// Reconstruction NLL per formula.
    pub recon: f64,
    /// Σ_j of the batch-averaged KL per dimension (unfloored).
    pub kl: f64,
    /// Share of teacher-forced steps whose masked argmax is the target.
    pub token_accuracy: f64,
}

/// KL(N(μ, σ²) ‖ N(0, 1)) of one latent coordinate, in nats.
pub(crate) fn kl_term(mu: f32, logvar: f32) -> f32 {
    0.5 * (mu * mu + logvar.exp() - 1.0 - logvar)
}

struct Encoded {
    batch: Batch,
    posterior: Posterior,
    cache: EncoderCache,
}

/// The loss and its gradient for a batch of derivations.
pub fn elbo_gradient(
    w: &Weights,
    tables: &Tables,
    seqs: &[&[usize]],
    settings: ObjectiveSettings,
) -> (Weights, StepStats) {
    let total = seqs.len().max(1);
    let d = w.mu.0.rows;
    let chunk = seqs.len().div_ceil(settings.threads.max(1)).max(1);
    let shards: Vec<&[&[usize]]> = seqs.chunks(chunk).collect();
    let encoded: Vec<Encoded> = run_parallel(&shards, |s: &&[&[usize]]| {
        let batch = Batch::new(s, tables.pad);
        let (posterior, cache) = encoder_forward(w, &batch);
        Encoded {
            batch,
            posterior,
            cache,
        }
    });
    // Free bits need the whole batch's KL per dimension before the floor.
    let mut kl_dim = vec![0.0_f64; d];
    for e in &encoded {
        for (i, (&m, &l)) in e.posterior.mu.iter().zip(&e.posterior.logvar).enumerate() {
            kl_dim[i % d] += f64::from(kl_term(m, l));
        }
    }
    kl_dim.iter_mut().for_each(|k| *k /= total as f64);
    let active: Vec<f32> = kl_dim
        .iter()
        .map(|&k| {
            if k > f64::from(settings.free_bits) {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    // Noise for the whole batch up front, so the result does not depend on the split.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(settings.seed);
    let eps: Vec<f32> = (0..total * d)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();
    let mut offset = 0;
    let mut jobs = Vec::with_capacity(encoded.len());
    for e in encoded {
        let n = e.batch.size * d;
        jobs.push((e, &eps[offset..offset + n]));
        offset += n;
    }
    let results = run_parallel_owned(jobs, |(e, eps)| {
        shard_backward(w, tables, e, eps, &active, settings.beta, total)
    });
    let mut grad = w.zeros_like();
    let mut recon = ReconStats::default();
    for (g, r) in results {
        grad.add_assign(&g);
        recon.nll += r.nll;
        recon.correct += r.correct;
        recon.tokens += r.tokens;
    }
    let kl: f64 = kl_dim.iter().sum();
    let floored: f64 = kl_dim
        .iter()
        .map(|&k| k.max(f64::from(settings.free_bits)))
        .sum();
    let recon_per = recon.nll / total as f64;
    (
        grad,
        StepStats {
            loss: recon_per + f64::from(settings.beta) * floored,
            recon: recon_per,
            kl,
            token_accuracy: recon.correct as f64 / recon.tokens.max(1) as f64,
        },
    )
}

fn shard_backward(
    w: &Weights,
    tables: &Tables,
    e: Encoded,
    eps: &[f32],
    active: &[f32],
    beta: f32,
    total: usize,
) -> (Weights, ReconStats) {
    let d = active.len();
    let scale = 1.0 / total as f32;
    let (mu, lv) = (&e.posterior.mu, &e.posterior.logvar);
    let z: Vec<f32> = (0..mu.len())
        .map(|i| mu[i] + (0.5 * lv[i]).exp() * eps[i])
        .collect();
    let mut grad = w.zeros_like();
    let (logits, cache) = decoder_forward(w, &e.batch, &z);
    let mut d_logits = vec![0.0; logits.len()];
    let stats = masked_nll(tables, &e.batch, &logits, scale, &mut d_logits);
    let dz = decoder_backward(w, &e.batch, &z, &cache, &d_logits, &mut grad);
    let mut d_mu = vec![0.0; mu.len()];
    let mut d_lv = vec![0.0; mu.len()];
    for i in 0..mu.len() {
        let on = beta * active[i % d] * scale;
        let sigma = (0.5 * lv[i]).exp();
        d_mu[i] = dz[i] + on * mu[i];
        d_lv[i] = dz[i] * eps[i] * 0.5 * sigma + on * 0.5 * (lv[i].exp() - 1.0);
    }
    encoder_backward(w, &e.batch, &e.cache, &d_mu, &d_lv, &mut grad);
    (grad, stats)
}

/// Maps `f` over `items` on one scoped thread each (the first on the calling thread).
pub fn run_parallel<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    if items.len() <= 1 {
        return items.iter().map(&f).collect();
    }
    std::thread::scope(|s| {
        let handles: Vec<_> = items[1..].iter().map(|it| s.spawn(|| f(it))).collect();
        let mut out = vec![f(&items[0])];
        out.extend(handles.into_iter().map(|h| match h.join() {
            Ok(r) => r,
            Err(panic) => std::panic::resume_unwind(panic),
        }));
        out
    })
}

fn run_parallel_owned<T: Send, R: Send>(items: Vec<T>, f: impl Fn(T) -> R + Sync) -> Vec<R> {
    if items.len() <= 1 {
        return items.into_iter().map(&f).collect();
    }
    std::thread::scope(|s| {
        let mut iter = items.into_iter();
        let first = iter.next();
        let handles: Vec<_> = iter.map(|it| s.spawn(|| f(it))).collect();
        let mut out: Vec<R> = first.map(&f).into_iter().collect();
        out.extend(handles.into_iter().map(|h| match h.join() {
            Ok(r) => r,
            Err(panic) => std::panic::resume_unwind(panic),
        }));
        out
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gradcheck::check_gradient;
    use crate::model::ModelConfig;
    use clarify_logic::grammar::Grammar;

    #[test]
    fn whole_objective_gradient_matches_finite_differences() {
        for pooled in [false, true] {
            objective_gradient_matches_finite_differences(pooled);
        }
    }

    fn objective_gradient_matches_finite_differences(pooled: bool) {
        let grammar = Grammar::ltl_city();
        let tables = Tables::new(&grammar);
        let mut config = ModelConfig::tiny(12);
        config.hidden = 6;
        config.embed = 4;
        config.latent = 3;
        config.enc_layers = 2;
        config.dec_layers = 2;
        config.pooled = pooled;
        // The pooled case also gives the decoder its own width.
        config.dec_hidden = pooled.then_some(5);
        let w = Weights::init(&config, tables.vocab, 5);
        let s0 = grammar
            .allowed(clarify_logic::grammar::NonTerminal::Phi)
            .start;
        let seqs: Vec<Vec<usize>> = vec![
            vec![s0, s0 + 12, s0 + 13],
            vec![s0 + 12],
            vec![s0 + 2, s0 + 14],
        ];
        let refs: Vec<&[usize]> = seqs.iter().map(Vec::as_slice).collect();
        let settings = ObjectiveSettings {
            beta: 0.7,
            free_bits: 0.0,
            seed: 9,
            threads: 2,
        };
        let (grad, _) = elbo_gradient(&w, &tables, &refs, settings);
        let names: Vec<String> = w.named().into_iter().map(|(n, _)| n).collect();
        let analytic: Vec<Vec<f32>> = grad
            .named()
            .into_iter()
            .map(|(_, m)| m.data.clone())
            .collect();
        for (k, name) in names.iter().enumerate() {
            check_gradient(name, &analytic[k], &mut |i, delta| {
                let mut w2 = w.clone();
                w2.mats_mut()[k].data[i] += delta;
                elbo_gradient(&w2, &tables, &refs, settings).1.loss
            });
        }
    }

    #[test]
    fn splitting_the_batch_across_threads_gives_the_same_gradient() {
        let grammar = Grammar::ltl_city();
        let tables = Tables::new(&grammar);
        let w = Weights::init(&ModelConfig::tiny(12), tables.vocab, 1);
        let s0 = grammar
            .allowed(clarify_logic::grammar::NonTerminal::Phi)
            .start;
        let seqs: Vec<Vec<usize>> = vec![vec![s0 + 12]; 4];
        let refs: Vec<&[usize]> = seqs.iter().map(Vec::as_slice).collect();
        let run = |threads| {
            let s = ObjectiveSettings {
                beta: 0.0,
                free_bits: 0.1,
                seed: 3,
                threads,
            };
            elbo_gradient(&w, &tables, &refs, s)
        };
        let (g1, s1) = run(1);
        let (g2, s2) = run(2);
        assert!((s1.recon - s2.recon).abs() < 1e-4);
        for ((_, a), (_, b)) in g1.named().iter().zip(g2.named().iter()) {
            for (x, y) in a.data.iter().zip(&b.data) {
                assert!((x - y).abs() < 1e-5);
            }
        }
    }
}
