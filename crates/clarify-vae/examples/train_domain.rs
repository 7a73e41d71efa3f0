//! Runs the same training job as `clarify vae train` without building the whole CLI:
//! `cargo run --release -p clarify-vae --example train_domain -- DOMAIN CONFIG STEPS MINUTES
//! FREE_BITS THREADS OUT [INIT WARMUP SEED]`.

use std::path::PathBuf;

use clarify_vae::pipeline::{TrainJob, run_training};
use clarify_vae::{TrainOptions, VaeDomain};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or_else(|| default.to_string());
    let Some(domain) = VaeDomain::from_domain(&arg(1, "city")) else {
        eprintln!("unknown domain `{}`", arg(1, ""));
        std::process::exit(2);
    };
    let parse = |i: usize, default: &str| -> f64 { arg(i, default).parse().unwrap_or(0.0) };
    let job = TrainJob {
        domain,
        config: arg(2, "small"),
        corpus: 100_000,
        heldout: 1000,
        options: TrainOptions {
            steps: parse(3, "3000") as usize,
            max_seconds: Some(parse(4, "10") * 60.0),
            free_bits: parse(5, "3") as f32,
            threads: parse(6, "1") as usize,
            progress: true,
            warmup: parse(9, "0.15") as f32,
            seed: parse(10, "1") as u64,
            ..TrainOptions::default()
        },
        init: args
            .get(8)
            .filter(|p| !p.is_empty() && p.as_str() != "-")
            .map(PathBuf::from),
    };
    let out = PathBuf::from(arg(7, "model.safetensors"));
    match run_training(&job, &out, &args.join(" ")) {
        Ok(o) => println!("{}", serde_json::to_string(&o).unwrap_or_default()),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
