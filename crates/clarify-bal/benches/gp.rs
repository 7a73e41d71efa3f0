//! Criterion benchmarks of the Bayesian core.
//!
//! * `gp_fit/<kernel>/<n>`: hyperparameter fit (default config: 1 default + 4 seeded screened
//!   starts, L-BFGS from the best) on the synthetic 16-d data that `bench/botorch/compare.py`
//!   also gives to BoTorch. Targets: ≤ 5 ms at n = 50, ≤ 100 ms at n = 200.
//! * `round_overhead`: one round of the loop without language-model calls and planning: fit on
//!   30 observations, a pool of 512 decoded latent samples (fake codec), re-encoding,
//!   acquisition over the pool and the entropy over 10 candidates. Target: ≤ 50 ms median.
//!
//! `cargo bench -p clarify-bal --bench gp`

use std::time::Duration;

use clarify_bal::acquisition::{best_by_mean, choose_challenger, posterior_entropy};
use clarify_bal::fakes::{FakeLanguage, HashCodec};
use clarify_bal::gp::{GaussianProcess, GpConfig, KernelKind, Observation};
use clarify_bal::pool::{PoolConfig, build_pool};
use clarify_bal::{EpisodeConfig, LatentCodec, synthetic};
use clarify_logic::Spec;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn observations(n: usize) -> Vec<Observation> {
    let d = synthetic::dataset(n, 16, synthetic::train_seed(n), 0.05);
    d.x.into_iter()
        .zip(d.y)
        .map(|(point, value)| Observation {
            point,
            value,
            noise_var: 0.0,
        })
        .collect()
}

fn gp_fit(c: &mut Criterion) {
    let mut group = c.benchmark_group("gp_fit");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4));
    for kernel in [KernelKind::Matern52, KernelKind::Rbf] {
        for n in [10, 50, 100, 200] {
            let obs = observations(n);
            let config = GpConfig {
                kernel,
                ..GpConfig::default()
            };
            group.bench_with_input(
                BenchmarkId::new(format!("{kernel:?}"), n),
                &obs,
                |b, obs| {
                    b.iter(|| GaussianProcess::fit(obs, &config).map(|g| g.report().objective))
                },
            );
        }
    }
    group.finish();
}

fn round_overhead(c: &mut Criterion) {
    let codec = HashCodec { dim: 16 };
    let language = FakeLanguage::new(vec![], vec![]);
    let config = EpisodeConfig::default();
    // Ten candidates with noisy priors and twenty answer observations.
    let candidates: Vec<(Spec, Vec<f64>)> = {
        let points: Vec<Vec<f64>> = (0..10).map(|i| vec![0.1 * i as f64; 16]).collect();
        let specs = codec.decode(&points).unwrap_or_default();
        specs
            .into_iter()
            .flatten()
            .map(|s| {
                let z = codec
                    .encode(std::slice::from_ref(&s))
                    .unwrap_or_default()
                    .remove(0);
                (s, z)
            })
            .collect()
    };
    let mut obs: Vec<Observation> = candidates
        .iter()
        .enumerate()
        .map(|(i, (_, z))| Observation {
            point: z.clone(),
            value: 0.1 * i as f64,
            noise_var: config.prior_noise_var,
        })
        .collect();
    obs.extend(observations(20).into_iter().map(|o| Observation {
        noise_var: config.answer_noise_var,
        value: (o.value + 1.5) / 3.0,
        ..o
    }));
    let pool_config = PoolConfig {
        prior_samples: 256,
        local_samples: 256,
        local_radius: 0.5,
    };
    let mut group = c.benchmark_group("round_overhead");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(5));
    group.bench_function("fit30_pool512_acquisition_entropy", |b| {
        b.iter(|| {
            let gp = GaussianProcess::fit(&obs, &config.gp).ok()?;
            let cand_points: Vec<Vec<f64>> = candidates.iter().map(|(_, z)| z.clone()).collect();
            let preds = gp.predict(&cand_points).ok()?;
            let best = best_by_mean(&preds)?;
            let mut rng = ChaCha8Rng::seed_from_u64(3);
            let pool = build_pool(
                &candidates,
                &cand_points[best],
                &codec,
                &language,
                &pool_config,
                &mut rng,
            )
            .ok()?;
            let points: Vec<Vec<f64>> = pool.entries.iter().map(|e| e.point.clone()).collect();
            let pool_preds = gp.predict(&points).ok()?;
            let noise = gp.observation_noise(config.answer_noise_var);
            let choice = choose_challenger(&pool_preds, noise, config.lambda, |i| i == best)?;
            let cov = gp.joint_covariance(&cand_points).ok()?;
            Some((
                choice.alpha,
                posterior_entropy(&cov, cand_points.len()),
                pool.entries.len(),
            ))
        })
    });
    group.finish();
}

criterion_group!(benches, gp_fit, round_overhead);
criterion_main!(benches);
