//! Fits the GP on the synthetic benchmark data and prints fit time and test RMSE as JSON lines,
//! one per (kernel, n); `bench/botorch/compare.py` runs BoTorch on the same data and prints both.
//!
//! `cargo run --release -p clarify-bal --example gp_compare [-- REPEATS]`

use std::time::Instant;

use clarify_bal::gp::{GaussianProcess, GpConfig, KernelKind, Observation};
use clarify_bal::synthetic;

/// CPU time of this process in ms, the honest measure on a loaded machine where wall time
/// mostly counts waiting for a core.
fn cpu_ms() -> Option<f64> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime only writes the timespec we pass.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    (rc == 0).then(|| ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 / 1e6)
}

fn main() {
    let repeats: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let dim = 16;
    let noise = 0.05;
    let test = synthetic::dataset(500, dim, synthetic::TEST_SEED, 0.0);
    for kernel in [KernelKind::Rbf, KernelKind::Matern52] {
        for n in [10, 50, 100, 200] {
            let train = synthetic::dataset(n, dim, synthetic::train_seed(n), noise);
            let obs: Vec<Observation> = train
                .x
                .iter()
                .zip(&train.y)
                .map(|(x, y)| Observation {
                    point: x.clone(),
                    value: *y,
                    noise_var: 0.0,
                })
                .collect();
            let mut config = GpConfig {
                kernel,
                ..GpConfig::default()
            };
            let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<usize>().ok());
            if let Some(v) = env("GP_ITERS") {
                config.lbfgs.max_iters = v;
            }
            if let Some(v) = env("GP_RESTARTS") {
                config.restarts = v;
            }
            if let Some(v) = std::env::var("GP_FTOL")
                .ok()
                .and_then(|v| v.parse::<f64>().ok())
            {
                config.lbfgs.f_tol = v;
            }
            if let Some(v) = env("GP_OPTIMIZED") {
                config.optimized_starts = v;
            }
            let mut times = Vec::new();
            let mut cpu_times = Vec::new();
            let mut gp = None;
            for _ in 0..repeats {
                let cpu0 = cpu_ms();
                let t = Instant::now();
                let fitted = match GaussianProcess::fit(&obs, &config) {
                    Ok(g) => g,
                    Err(e) => {
                        eprintln!("fit failed at n = {n}: {e}");
                        std::process::exit(1);
                    }
                };
                times.push(t.elapsed().as_secs_f64() * 1e3);
                if let (Some(a), Some(b)) = (cpu0, cpu_ms()) {
                    cpu_times.push(b - a);
                }
                gp = Some(fitted);
            }
            times.sort_by(f64::total_cmp);
            cpu_times.sort_by(f64::total_cmp);
            let cpu_median = cpu_times
                .get(cpu_times.len() / 2)
                .copied()
                .unwrap_or(f64::NAN);
            let Some(gp) = gp else { return };
            let t = Instant::now();
            let pred = match gp.predict(&test.x) {
                Ok(p) => p,
                Err(e) => {
                    eprintln!("predict failed: {e}");
                    std::process::exit(1);
                }
            };
            let predict_ms = t.elapsed().as_secs_f64() * 1e3;
            let rmse = (pred
                .iter()
                .zip(&test.y)
                .map(|(p, y)| (p.mean - y).powi(2))
                .sum::<f64>()
                / test.y.len() as f64)
                .sqrt();
            println!(
                "{{\"impl\": \"clarify\", \"kernel\": \"{kernel:?}\", \"n\": {n}, \"fit_ms_median\": {:.3}, \"fit_ms_min\": {:.3}, \"fit_cpu_ms_median\": {cpu_median:.3}, \"predict_500_ms\": {predict_ms:.3}, \"rmse\": {rmse:.4}, \"noise_sd\": {:.4}, \"evals\": {}, \"iters\": {}}}",
                times[times.len() / 2],
                times[0],
                gp.observation_noise(0.0).sqrt(),
                gp.report().evaluations,
                gp.report().iterations
            );
        }
    }
}
