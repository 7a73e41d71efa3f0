//! `clarify demo`: one full clarification episode with the embedded defaults (DESIGN §9).

use std::path::PathBuf;

use serde_json::json;

use crate::failure::{CmdResult, bad_input, internal};
use crate::output::print_json;

/// Arguments of `clarify demo`.
#[derive(clap::Args)]
pub struct DemoArgs {
    /// Domain: panda, city, school or factory.
    #[arg(long, default_value = "panda")]
    domain: String,
    /// Seed of the task and of every random choice.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Question budget B.
    #[arg(long, default_value_t = 10)]
    budget: usize,
    /// Print one JSON object instead of the dialogue.
    #[arg(long)]
    json: bool,
    /// Where to write the SVG of the scene with the final trajectory.
    #[arg(long, default_value = "clarify-demo.svg")]
    svg: PathBuf,
}

/// Runs `clarify demo`.
pub fn run(args: DemoArgs) -> CmdResult {
    let domain = clarify_bench::bench::parse_domain(&args.domain).map_err(bad_input)?;
    let report = clarify_bench::demo::run_demo(domain, args.seed, args.budget).map_err(internal)?;
    std::fs::write(&args.svg, &report.svg)
        .map_err(|e| bad_input(anyhow::anyhow!("cannot write {}: {e}", args.svg.display())))?;
    if args.json {
        print_json(&json!({
            "domain": report.domain,
            "seed": report.seed,
            "instruction": report.instruction,
            "spec": report.spec,
            "truth": report.truth,
            "success": report.success,
            "rounds": report.rounds,
            "dialogue": report.dialogue,
        }));
        return Ok(());
    }
    println!("Domain {} (seed {})", report.domain, report.seed);
    println!("User: \"{}\"", report.instruction);
    for (t, round) in report.trace.iter().enumerate() {
        println!("\nRound {t}: I think you mean: {}", round.best_words);
        println!("  best: {}", round.best);
        println!("  plan: {}", round.plan);
        println!("  top candidates (posterior mean ± sd):");
        for (spec, mean, sd) in &round.top {
            println!("    {mean:.2} ± {sd:.2}  {spec}");
        }
        if let (Some(q), Some(a)) = (&round.question, &round.answer) {
            println!("  Robot: {q}");
            println!("  User:  {a}");
        }
    }
    println!("\nFinal specification: {}", report.spec);
    println!("Hidden intent:       {}", report.truth);
    println!("Plan: {}", report.plan);
    println!(
        "The plan {} the user's hidden intent after {} question(s).",
        if report.success {
            "SATISFIES"
        } else {
            "does NOT satisfy"
        },
        report.rounds
    );
    println!("Scene with trajectory written to {}", args.svg.display());
    Ok(())
}
