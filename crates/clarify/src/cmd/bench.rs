//! `clarify bench`: domains × methods × template families × seeds, with the paper's metrics
//! (DESIGN §9); `clarify bench merge` combines shard folders.

use std::path::PathBuf;

use clarify_bench::bench::{BenchConfig, parse_domain, run_bench};
use clarify_bench::record::{Method, StopMode};
use clarify_bench::report::{markdown, summarise, write_report};
use clarify_bench::runner::merge;
use clarify_bench::shard::Shard;
use serde_json::{Value, json};

use crate::failure::{CmdResult, bad_input, internal};
use crate::output::{num, print_json};

/// Arguments of `clarify bench`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct BenchArgs {
    #[command(subcommand)]
    sub: Option<BenchSub>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(clap::Subcommand)]
enum BenchSub {
    /// Combine the result folders of several shards into one report.
    Merge {
        /// Shard result folders (each as written by `--out`).
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// The merged folder.
        #[arg(long)]
        out: PathBuf,
        /// Print the summary as one JSON object.
        #[arg(long)]
        json: bool,
    },
}

#[derive(clap::Args)]
struct RunArgs {
    /// Domain(s): panda, city, school, factory, a comma-separated list, or all.
    #[arg(long, default_value = "panda")]
    domain: String,
    /// Methods, comma-separated: bal, lm, lmp.
    #[arg(long, default_value = "bal,lm,lmp")]
    methods: String,
    /// Tasks per domain (cycling through the four template families).
    #[arg(long, default_value_t = 20)]
    episodes: usize,
    /// First task seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Question budget B.
    #[arg(long, default_value_t = 10)]
    budget: usize,
    /// Stopping: approval, auto, or both (the auto-stop ablation).
    #[arg(long, default_value = "approval")]
    stop: String,
    /// Language backend.
    #[arg(long, default_value = "offline")]
    language: String,
    /// Probability that the simulated user answers an aspect wrongly.
    #[arg(long, default_value_t = 0.0)]
    user_noise: f64,
    /// Results folder: records, journals, results.json, report.md, plots; a rerun resumes.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run only slice i of n (0-based), e.g. `--shard 0/4` in a job array.
    #[arg(long)]
    shard: Option<String>,
    /// Episodes run in parallel.
    #[arg(long, default_value_t = 2)]
    workers: usize,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Runs `clarify bench` or `clarify bench merge`.
pub fn run(args: BenchArgs) -> CmdResult {
    match args.sub {
        Some(BenchSub::Merge { inputs, out, json }) => {
            let records = merge(&inputs, &out).map_err(bad_input)?;
            let summaries = summarise(&records);
            write_report(&out, &summaries).map_err(internal)?;
            report(&summaries, json);
            Ok(())
        }
        None => run_benchmark(args.run),
    }
}

fn run_benchmark(a: RunArgs) -> CmdResult {
    if a.language != "offline" {
        return Err(bad_input(anyhow::anyhow!(
            "language backend '{}' is not available in the benchmark; use --language offline",
            a.language
        )));
    }
    let domains = if a.domain.trim() == "all" {
        vec!["panda", "city", "school", "factory"]
            .into_iter()
            .map(parse_domain)
            .collect::<Result<Vec<_>, _>>()
    } else {
        a.domain
            .split(',')
            .map(parse_domain)
            .collect::<Result<Vec<_>, _>>()
    }
    .map_err(bad_input)?;
    let methods = a
        .methods
        .split(',')
        .map(|m| m.parse::<Method>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(bad_input)?;
    let stops = if a.stop.trim() == "both" {
        vec![StopMode::Approval, StopMode::Auto]
    } else {
        vec![a.stop.parse::<StopMode>().map_err(bad_input)?]
    };
    let shard = match &a.shard {
        Some(s) => s.parse::<Shard>().map_err(bad_input)?,
        None => Shard::ALL,
    };
    if !(0.0..=1.0).contains(&a.user_noise) {
        return Err(bad_input(anyhow::anyhow!(
            "--user-noise must be in [0, 1], got {}",
            a.user_noise
        )));
    }
    let config = BenchConfig {
        domains,
        methods,
        stops,
        episodes: a.episodes,
        seed: a.seed,
        budget: a.budget,
        user_noise: a.user_noise,
        out: a.out.clone(),
        shard,
        workers: a.workers.max(1),
        progress: !a.json,
    };
    let (_, summaries) = run_bench(&config).map_err(internal)?;
    report(&summaries, a.json);
    if let Some(out) = &a.out
        && !a.json
    {
        println!(
            "Report written to {}/report.md (results.json, success.svg, pareto.svg beside it)",
            out.display()
        );
    }
    Ok(())
}

fn report(summaries: &[clarify_bench::report::DomainSummary], json_out: bool) {
    if !json_out {
        println!("{}", markdown(summaries));
        return;
    }
    let domain_obj = |d: &clarify_bench::report::DomainSummary| -> Value {
        let results: Vec<Value> = d
            .results
            .iter()
            .map(|s| {
                json!({
                    "method": s.method.to_string(),
                    "stop": s.stop.to_string(),
                    "episodes": s.episodes,
                    "success_rate": num(s.success_rate),
                    "success_se": num(s.success_se),
                    "rounds_mean": num(s.rounds_mean),
                    "rounds_se": num(s.rounds_se),
                    "time_mean_s": num(s.time_mean_s),
                    "overhead_ms_per_round": num(s.overhead_ms_per_round),
                })
            })
            .collect();
        json!({ "domain": d.domain, "results": results })
    };
    match summaries {
        [one] => print_json(&domain_obj(one)),
        many => print_json(&json!({ "domains": many.iter().map(domain_obj).collect::<Vec<_>>() })),
    }
}
