//! Exact robustness throughput on the mstlo RV'26 synthetic signal: a 20,000-sample linear chirp
//! sampled at 1 Hz, from 0.01 Hz to 0.0001 Hz (scipy `chirp(t, 0.01, t[-1], 0.0001)`), for the
//! four formulas of that benchmark. Run: `cargo bench -p clarify-logic --bench stl_chirp`.
//! Throughput is reported in samples per second ("elements/s").

use std::f64::consts::PI;
use std::hint::black_box;

use clarify_logic::stl::{EvalOptions, Trace, parse, robustness_trace, satisfaction_trace};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

/// Number of samples of the chirp.
const SAMPLES: usize = 20_000;

/// The four formulas of the mstlo / RTAMT comparison.
const FORMULAS: [(&str, &str); 4] = [
    ("boolean", "(x<0.5) & (x>-0.5)"),
    ("response", "G[0,1000]((x>0.5) -> F[0,100](x<0))"),
    ("until", "(x<0.5) U[0,1000] (x<0)"),
    ("always", "G[0,1000](x>0)"),
];

/// `cos(2π (f0 t + (f1 − f0) t² / (2 t1)))`, scipy's linear chirp.
fn chirp() -> Trace {
    let (f0, f1) = (0.01, 0.0001);
    let t1 = (SAMPLES - 1) as f64;
    let times: Vec<f64> = (0..SAMPLES).map(|k| k as f64).collect();
    let x = times
        .iter()
        .map(|t| (2.0 * PI * (f0 * t + (f1 - f0) * t * t / (2.0 * t1))).cos())
        .collect();
    Trace::new(times, vec![("x".into(), x)]).expect("the chirp is a valid trace")
}

fn bench(c: &mut Criterion) {
    let trace = chirp();
    let opts = EvalOptions::default();
    let mut group = c.benchmark_group("stl_chirp_20k");
    group.throughput(Throughput::Elements(SAMPLES as u64));
    for (name, src) in FORMULAS {
        let f = parse(src).expect("benchmark formulas parse");
        group.bench_function(format!("robustness/{name}"), |b| {
            b.iter(|| robustness_trace(black_box(&f), black_box(&trace), &opts))
        });
        group.bench_function(format!("boolean/{name}"), |b| {
            b.iter(|| satisfaction_trace(black_box(&f), black_box(&trace), &opts))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
