//! Training: Adam on the ELBO with linear KL warm-up and free bits, length-bucketed batches,
//! periodic held-out evaluation, and the checkpoint with the best held-out token-exact
//! reconstruction.

use std::time::Instant;

use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use crate::adam::Adam;
use crate::codec::Vae;
use crate::objective::{ObjectiveSettings, elbo_gradient};

/// Training hyperparameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainOptions {
    /// Optimiser steps.
    pub steps: usize,
    /// Formulas per step.
    pub batch: usize,
    /// Adam learning rate (at the first step).
    pub lr: f32,
    /// Learning rate at the last step of the schedule, reached by cosine decay from `lr`;
    /// `None` keeps `lr` constant. A decay lets a long continued run settle instead of
    /// oscillating around the optimum (held-out reconstruction jumps by ±5 points at 2e-3).
    #[serde(default)]
    pub lr_final: Option<f32>,
    /// Final KL weight β.
    pub beta: f32,
    /// Share of the steps over which β ramps linearly from 0 (Sønderby et al. 2016).
    pub warmup: f32,
    /// Free-bits floor λ per latent dimension, in nats.
    pub free_bits: f32,
    /// Evaluate on the held-out set every this many steps (and at the end).
    pub eval_every: usize,
    /// Held-out formulas used by each evaluation.
    pub eval_size: usize,
    /// Threads the batch is split across.
    pub threads: usize,
    /// Seed of initialisation, shuffling and noise.
    pub seed: u64,
    /// Draw a progress bar on stderr.
    pub progress: bool,
    /// Stop after this many seconds of wall time (the best checkpoint so far is kept).
    pub max_seconds: Option<f64>,
    /// Stop after this step although the schedule (warm-up) is laid out over `steps`; replays
    /// a run that a time limit stopped, step for step.
    pub stop_step: Option<usize>,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            steps: 2000,
            batch: 64,
            lr: 2e-3,
            lr_final: None,
            beta: 1.0,
            warmup: 0.15,
            free_bits: 0.1,
            eval_every: 250,
            eval_size: 512,
            threads: 2,
            seed: 1,
            progress: false,
            max_seconds: None,
            stop_step: None,
        }
    }
}

/// One point of the learning curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Optimiser step.
    pub step: usize,
    /// Training loss (moving average since the previous point).
    pub loss: f64,
    /// Reconstruction NLL per formula (moving average).
    pub recon: f64,
    /// Σ_j KL_j (moving average).
    pub kl: f64,
    /// KL weight β at this step.
    pub beta: f64,
    /// Held-out token-exact reconstruction, where evaluated.
    pub heldout_token_exact: Option<f64>,
    /// Held-out share of formulas reconstructed exactly, where evaluated.
    pub heldout_formula_exact: Option<f64>,
}

/// What a training run produced.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainReport {
    /// The learning curve, one point per evaluation interval.
    pub curve: Vec<CurvePoint>,
    /// Step of the kept checkpoint.
    pub best_step: usize,
    /// Its held-out token-exact reconstruction.
    pub best_token_exact: f64,
    /// Its held-out formula-exact reconstruction.
    pub best_formula_exact: f64,
    /// Wall-clock seconds of training.
    pub wall_s: f64,
    /// Mean wall-clock seconds per step.
    pub step_s: f64,
}

/// Reconstruction of held-out derivations through z = μ and greedy masked decoding.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Reconstruction {
    /// Mean over formulas of the share of positions whose token is reproduced exactly
    /// (positions up to the longer of the two derivations).
    pub token_exact: f64,
    /// Share of formulas reproduced exactly.
    pub formula_exact: f64,
}

/// Measures greedy reconstruction on `seqs`.
pub fn reconstruction(vae: &Vae, seqs: &[Vec<usize>]) -> Reconstruction {
    reconstruction_of(seqs, &greedy_reconstructions(vae, seqs))
}

/// Each of `seqs` encoded to z = μ and decoded back greedily (empty where decoding failed).
pub fn greedy_reconstructions(vae: &Vae, seqs: &[Vec<usize>]) -> Vec<Vec<usize>> {
    if seqs.is_empty() {
        return Vec::new();
    }
    let mu = vae.encode_tokens(seqs);
    vae.decode_tokens(&mu, vae.grammar().spec().slots)
        .unwrap_or_default()
}

/// Scores `decoded` against the original `seqs`, pairwise.
pub fn reconstruction_of(seqs: &[Vec<usize>], decoded: &[Vec<usize>]) -> Reconstruction {
    if seqs.is_empty() {
        return Reconstruction {
            token_exact: 0.0,
            formula_exact: 0.0,
        };
    }
    let (mut tok, mut exact) = (0.0, 0usize);
    for (want, got) in seqs.iter().zip(decoded) {
        let n = want.len().max(got.len()).max(1);
        let same = want.iter().zip(got).filter(|(a, b)| a == b).count();
        tok += same as f64 / n as f64;
        exact += usize::from(want == got);
    }
    Reconstruction {
        token_exact: tok / seqs.len() as f64,
        formula_exact: exact as f64 / seqs.len() as f64,
    }
}

/// Batches of similar length (padding costs time): shuffle, sort windows of 32 batches by
/// length, cut, shuffle the batches.
fn bucketed_batches(
    n: usize,
    batch: usize,
    lens: &[usize],
    rng: &mut impl rand::Rng,
) -> Vec<Vec<usize>> {
    let mut idx: Vec<usize> = (0..n).collect();
    idx.shuffle(rng);
    let mut batches = Vec::new();
    for window in idx.chunks(batch * 32) {
        let mut w = window.to_vec();
        w.sort_by_key(|&i| lens[i]);
        batches.extend(
            w.chunks(batch)
                .filter(|c| c.len() == batch)
                .map(<[usize]>::to_vec),
        );
    }
    batches.shuffle(rng);
    batches
}

/// Trains `vae` in place on `train`, evaluating on `heldout`; `vae` ends as the best checkpoint.
pub fn train(
    vae: &mut Vae,
    train: &[Vec<usize>],
    heldout: &[Vec<usize>],
    opts: &TrainOptions,
) -> TrainReport {
    train_with(vae, train, heldout, opts, &mut |_, _| {})
}

/// [`train`], calling `on_best(model, curve)` whenever a new best checkpoint is found (so a
/// long run can be saved as it goes).
pub fn train_with(
    vae: &mut Vae,
    train: &[Vec<usize>],
    heldout: &[Vec<usize>],
    opts: &TrainOptions,
    on_best: &mut dyn FnMut(&Vae, &[CurvePoint]),
) -> TrainReport {
    let start = Instant::now();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed);
    let lens: Vec<usize> = train.iter().map(Vec::len).collect();
    let mut adam = Adam::new(&vae.weights, opts.lr);
    let eval_set = &heldout[..heldout.len().min(opts.eval_size)];
    let bar = progress_bar(opts);
    let mut queue: Vec<Vec<usize>> = Vec::new();
    let mut curve = Vec::new();
    let (mut acc_loss, mut acc_recon, mut acc_kl, mut acc_n) = (0.0, 0.0, 0.0, 0usize);
    let mut best = (0usize, -1.0_f64, 0.0_f64, vae.weights.clone());
    let warm = (opts.warmup * opts.steps as f32).max(1.0);
    let mut done = 0;
    for step in 1..=opts.steps {
        done = step;
        let out_of_time = opts
            .max_seconds
            .is_some_and(|m| start.elapsed().as_secs_f64() > m);
        if queue.is_empty() {
            queue = bucketed_batches(
                train.len(),
                opts.batch.min(train.len()).max(1),
                &lens,
                &mut rng,
            );
        }
        let Some(ids) = queue.pop() else { break };
        let seqs: Vec<&[usize]> = ids.iter().map(|&i| train[i].as_slice()).collect();
        let beta = opts.beta * (step as f32 / warm).min(1.0);
        let settings = ObjectiveSettings {
            beta,
            free_bits: opts.free_bits,
            seed: opts.seed.wrapping_mul(1_000_003).wrapping_add(step as u64),
            threads: opts.threads,
        };
        let (grad, stats) = elbo_gradient(&vae.weights, &vae.tables, &seqs, settings);
        adam.lr = learning_rate(opts, step);
        adam.update(&mut vae.weights, &grad);
        acc_loss += stats.loss;
        acc_recon += stats.recon;
        acc_kl += stats.kl;
        acc_n += 1;
        bar.set_message(format!(
            "loss {:.2} recon {:.2} kl {:.1} acc {:.3}",
            stats.loss, stats.recon, stats.kl, stats.token_accuracy
        ));
        bar.inc(1);
        let evaluate = step % opts.eval_every.max(1) == 0 || step == opts.steps || out_of_time;
        if evaluate || step % 50 == 0 {
            let mut point = CurvePoint {
                step,
                loss: acc_loss / acc_n as f64,
                recon: acc_recon / acc_n as f64,
                kl: acc_kl / acc_n as f64,
                beta: f64::from(beta),
                heldout_token_exact: None,
                heldout_formula_exact: None,
            };
            (acc_loss, acc_recon, acc_kl, acc_n) = (0.0, 0.0, 0.0, 0);
            if evaluate {
                let r = reconstruction(vae, eval_set);
                point.heldout_token_exact = Some(r.token_exact);
                point.heldout_formula_exact = Some(r.formula_exact);
                let line = format!(
                    "step {step}: held-out token-exact {:.4}, formula-exact {:.4}, recon {:.2}, kl {:.1}, {:.0} s",
                    r.token_exact,
                    r.formula_exact,
                    point.recon,
                    point.kl,
                    start.elapsed().as_secs_f64()
                );
                // A hidden bar (stderr not a terminal, e.g. under nohup) swallows println.
                if opts.progress && bar.is_hidden() {
                    eprintln!("{line}");
                } else {
                    bar.println(line);
                }
                let improved = (step as f32 >= warm && r.token_exact > best.1) || best.1 < 0.0;
                curve.push(point);
                if improved {
                    best = (step, r.token_exact, r.formula_exact, vae.weights.clone());
                    on_best(vae, &curve);
                }
            } else {
                curve.push(point);
            }
        }
        if out_of_time {
            break;
        }
    }
    bar.finish_and_clear();
    let wall_s = start.elapsed().as_secs_f64();
    vae.weights = best.3;
    TrainReport {
        curve,
        best_step: best.0,
        best_token_exact: best.1.max(0.0),
        best_formula_exact: best.2,
        wall_s,
        step_s: wall_s / done.max(1) as f64,
    }
}

/// The learning rate of `step` (1-based) under the cosine schedule laid out over `opts.steps`.
fn learning_rate(opts: &TrainOptions, step: usize) -> f32 {
    let Some(last) = opts.lr_final else {
        return opts.lr;
    };
    let progress = (step.saturating_sub(1) as f32 / (opts.steps.max(2) - 1) as f32).min(1.0);
    last + 0.5 * (opts.lr - last) * (1.0 + (std::f32::consts::PI * progress).cos())
}

fn progress_bar(opts: &TrainOptions) -> indicatif::ProgressBar {
    if !opts.progress {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(opts.steps as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] {pos}/{len} (eta {eta}) {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_schedule_runs_from_lr_to_lr_final() {
        let opts = TrainOptions {
            steps: 101,
            lr: 1e-3,
            lr_final: Some(1e-4),
            ..TrainOptions::default()
        };
        assert!((learning_rate(&opts, 1) - 1e-3).abs() < 1e-9);
        assert!((learning_rate(&opts, 51) - 5.5e-4).abs() < 1e-7);
        assert!((learning_rate(&opts, 101) - 1e-4).abs() < 1e-9);
        // A replayed run stopped early and a run past the schedule stay in range.
        assert!((learning_rate(&opts, 500) - 1e-4).abs() < 1e-9);
        let rates: Vec<f32> = (1..=101).map(|s| learning_rate(&opts, s)).collect();
        assert!(rates.windows(2).all(|w| w[1] <= w[0]));
        let constant = TrainOptions {
            lr_final: None,
            ..opts
        };
        assert_eq!(learning_rate(&constant, 77), 1e-3);
    }
}
