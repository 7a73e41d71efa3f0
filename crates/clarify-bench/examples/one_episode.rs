//! Runs one BAL episode on a generated task and prints its record (a development aid:
//! `cargo run --release -p clarify-bench --example one_episode -- panda 3`). Without shipped
//! models it falls back to an untrained small VAE, which still exercises every stage.

use std::sync::Arc;

use clarify_bench::episode::{EpisodeSettings, run_bal_with};
use clarify_bench::pipeline::{codec_with, shipped_vae, vae_domain};
use clarify_scene::Domain;
use clarify_scene::task::{always_feasible, generate};
use clarify_vae::{ModelConfig, Vae};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let domain = match args.get(1).map(String::as_str).unwrap_or("panda") {
        "city" => Domain::City,
        "school" => Domain::School,
        "factory" => Domain::Factory,
        _ => Domain::Panda,
    };
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let (task, _) = generate(domain, None, seed, &mut always_feasible)?;
    println!(
        "instruction: {}\ntruth: {}",
        task.instruction,
        task.spec_text()
    );
    let vae = match shipped_vae(vae_domain(domain)) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("no shipped VAE ({e}); using an untrained small one");
            let grammar = vae_domain(domain).grammar();
            Arc::new(Vae::new(ModelConfig::small(64), grammar, seed))
        }
    };
    let outcome = run_bal_with(
        &task,
        &EpisodeSettings::default(),
        None,
        codec_with(&task.scene, vae)?,
    )?;
    println!(
        "success: {}  rounds: {}  spec: {}  reason: {}",
        outcome.success, outcome.rounds, outcome.spec, outcome.reason
    );
    for ex in &outcome.dialogue {
        println!("  Q: {}\n  A: {}", ex.question, ex.answer);
    }
    println!("times: {:?}", outcome.times);
    Ok(())
}
