//! Criterion benchmarks of the Bayesian core.
//!
//! * `gp_fit/<kernel>/<n>`: hyperparameter fit (default config: 1 default + 4 seeded screened
//!   starts, L-BFGS from the best) on the synthetic 16-d data that `bench/botorch/compare.py`
//!   also gives to BoTorch. Targets: ≤ 5 ms at n = 50, ≤ 100 ms at n = 200.
//! * `round_overhead`: one round of the loop without language-model calls and planning: fit on
//!   30 observations, a pool of 512 decoded latent samples (fake codec), re-encoding,
//!   acquisition over the pool and the entropy over 10 candidates. Target: ≤ 50 ms median.
//!
//! Every benchmark runs twice: `…/wall` with criterion's wall clock and `…/cpu` with the
//! process CPU-time clock, because on a machine shared by many builds wall time mostly counts
//! waiting for a core.
//!
//! `cargo bench -p clarify-bal --bench gp`

use std::time::Duration;

use clarify_bal::acquisition::{best_by_mean, choose_challenger, posterior_entropy};
use clarify_bal::fakes::{FakeLanguage, HashCodec};
use clarify_bal::gp::{GaussianProcess, GpConfig, KernelKind, Observation};
use clarify_bal::pool::{PoolConfig, build_pool};
use clarify_bal::{EpisodeConfig, LatentCodec, synthetic};
use clarify_logic::Spec;
use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Process CPU time (all threads), in nanoseconds.
struct CpuTime;

fn cpu_now_ns() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime only writes the timespec we pass.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e9 + ts.tv_nsec as f64
}

struct NanosFormatter;

impl ValueFormatter for NanosFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical < 1e3 {
            (1.0, "ns")
        } else if typical < 1e6 {
            (1e-3, "µs")
        } else if typical < 1e9 {
            (1e-6, "ms")
        } else {
            (1e-9, "s")
        };
        values.iter_mut().for_each(|v| *v *= factor);
        unit
    }

    fn scale_throughputs(
        &self,
        _typical: f64,
        _throughput: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        values.iter_mut().for_each(|v| *v = 1e9 / *v);
        "1/s (cpu)"
    }

    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for CpuTime {
    type Intermediate = f64;
    type Value = f64;

    fn start(&self) -> f64 {
        cpu_now_ns()
    }
    fn end(&self, start: f64) -> f64 {
        cpu_now_ns() - start
    }
    fn add(&self, a: &f64, b: &f64) -> f64 {
        a + b
    }
    fn zero(&self) -> f64 {
        0.0
    }
    fn to_f64(&self, value: &f64) -> f64 {
        *value
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NanosFormatter
    }
}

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

fn gp_fit<M: Measurement>(c: &mut Criterion<M>, clock: &str) {
    let mut group = c.benchmark_group(format!("gp_fit/{clock}"));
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

fn round_overhead<M: Measurement>(c: &mut Criterion<M>, clock: &str) {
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
    let mut group = c.benchmark_group(format!("round_overhead/{clock}"));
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

fn wall(c: &mut Criterion<WallTime>) {
    gp_fit(c, "wall");
    round_overhead(c, "wall");
}

fn cpu(c: &mut Criterion<CpuTime>) {
    gp_fit(c, "cpu");
    round_overhead(c, "cpu");
}

criterion_group!(wall_clock, wall);
criterion_group! {
    name = cpu_clock;
    config = Criterion::default().with_measurement(CpuTime);
    targets = cpu
}
criterion_main!(wall_clock, cpu_clock);
