//! `clarify vae`: train and evaluate the grammar VAE (DESIGN §9). All work is in
//! `clarify_vae::pipeline`; this module parses arguments and prints.

use std::path::PathBuf;

use clarify_vae::pipeline::{TrainJob, run_eval, run_training};
use clarify_vae::{TrainOptions, VaeDomain, VaeError};
use serde_json::json;

use crate::failure::{CmdResult, Failure, bad_input, internal};
use crate::output::{num, print_json};

/// Arguments of `clarify vae`.
#[derive(clap::Subcommand)]
pub enum VaeCommand {
    /// Train a grammar VAE on template specifications of a domain and save the best checkpoint.
    Train(TrainArgs),
    /// Evaluate a model: validity of prior samples, held-out reconstruction, latent vs TED.
    Eval(EvalArgs),
}

/// Arguments of `clarify vae train`.
#[derive(clap::Args)]
pub struct TrainArgs {
    /// Domain: panda, school, factory (one STL-sites model) or city.
    #[arg(long)]
    domain: String,
    /// Model size: small (shipped), wide (small with a 256-unit decoder), paper (2+2 layers,
    /// hidden 256) or tiny (tests).
    #[arg(long, default_value = "small")]
    config: String,
    /// Checkpoint to write (default models/<fragment>.safetensors); the learning curve goes
    /// next to it as .svg and .curve.json.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Optimiser steps.
    #[arg(long, default_value_t = 3000)]
    steps: usize,
    /// Training formulas drawn from the template families.
    #[arg(long, default_value_t = 100_000)]
    corpus: usize,
    /// Held-out formulas (evaluated every --eval-every steps on up to 512 of them).
    #[arg(long, default_value_t = 1000)]
    heldout: usize,
    /// Formulas per step.
    #[arg(long, default_value_t = 64)]
    batch: usize,
    /// Adam learning rate.
    #[arg(long, default_value_t = 2e-3)]
    lr: f32,
    /// Learning rate at the last step: cosine decay from --lr over --steps (default: constant).
    #[arg(long)]
    lr_final: Option<f32>,
    /// Final KL weight β.
    #[arg(long, default_value_t = 1.0)]
    beta: f32,
    /// Share of the steps over which β ramps up from 0.
    #[arg(long, default_value_t = 0.15)]
    warmup: f32,
    /// Free bits per latent dimension, in nats.
    #[arg(long, default_value_t = 3.0)]
    free_bits: f32,
    /// Evaluate on the held-out set every this many steps.
    #[arg(long, default_value_t = 250)]
    eval_every: usize,
    /// Threads the batch is split across.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Stop after this many minutes, keeping the best checkpoint so far.
    #[arg(long)]
    minutes: Option<f64>,
    /// Stop after this step (the schedule still spans --steps): replays a time-limited run.
    #[arg(long)]
    stop_step: Option<usize>,
    /// Seed of corpus, initialisation and noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Continue from this checkpoint (same domain and configuration) instead of from scratch.
    #[arg(long)]
    init: Option<PathBuf>,
    /// Print the result as one JSON object.
    #[arg(long)]
    json: bool,
}

/// Arguments of `clarify vae eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    /// Domain: panda, school, factory or city.
    #[arg(long)]
    domain: String,
    /// Checkpoint to evaluate (default: the built-in model).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Prior samples decoded, and held-out formulas reconstructed.
    #[arg(long, default_value_t = 1000)]
    n: usize,
    /// Seed of the prior samples and of the held-out corpus.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print the result as one JSON object.
    #[arg(long)]
    json: bool,
}

/// Runs `clarify vae`.
pub fn run(args: VaeCommand) -> CmdResult {
    match args {
        VaeCommand::Train(a) => train(a),
        VaeCommand::Eval(a) => eval(a),
    }
}

fn domain(name: &str) -> Result<VaeDomain, Failure> {
    VaeDomain::from_domain(name).ok_or_else(|| {
        bad_input(anyhow::anyhow!(
            "--domain `{name}` is not a domain; use panda, school, factory or city"
        ))
    })
}

fn classify(e: VaeError) -> Failure {
    match e {
        VaeError::Checkpoint { ref place, .. }
            if place == "serialise" || place == "learning curve" =>
        {
            internal(e)
        }
        other => bad_input(other),
    }
}

fn train(a: TrainArgs) -> CmdResult {
    let domain = domain(&a.domain)?;
    if a.steps == 0 || a.batch == 0 || a.corpus == 0 || a.heldout == 0 {
        return Err(bad_input(anyhow::anyhow!(
            "--steps, --batch, --corpus and --heldout must be positive"
        )));
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("models/{}.safetensors", domain.name())));
    let command: Vec<String> = std::env::args().collect();
    let job = TrainJob {
        domain,
        config: a.config.clone(),
        corpus: a.corpus,
        heldout: a.heldout,
        options: TrainOptions {
            steps: a.steps,
            batch: a.batch,
            lr: a.lr,
            lr_final: a.lr_final,
            beta: a.beta,
            warmup: a.warmup,
            free_bits: a.free_bits,
            eval_every: a.eval_every,
            eval_size: 512,
            threads: a.threads.max(1),
            seed: a.seed,
            progress: !a.json,
            max_seconds: a.minutes.map(|m| m * 60.0),
            stop_step: a.stop_step,
        },
        init: a.init.clone(),
    };
    let outcome = run_training(&job, &out, &command.join(" ")).map_err(classify)?;
    let r = &outcome.report;
    if a.json {
        print_json(&json!({
            "domain": domain.name(),
            "config": a.config,
            "model": outcome.model.display().to_string(),
            "curve_svg": outcome.curve_svg.display().to_string(),
            "parameters": outcome.parameters,
            "best_step": r.best_step,
            "token_exact": num(r.best_token_exact),
            "formula_exact": num(r.best_formula_exact),
            "wall_s": num(r.wall_s),
            "step_s": num(r.step_s),
        }));
    } else {
        println!(
            "saved {} ({} parameters): best step {}, held-out token-exact {:.4}, formula-exact {:.4}, {:.0} s ({:.3} s/step); curve {}",
            outcome.model.display(),
            outcome.parameters,
            r.best_step,
            r.best_token_exact,
            r.best_formula_exact,
            r.wall_s,
            r.step_s,
            outcome.curve_svg.display()
        );
    }
    Ok(())
}

fn eval(a: EvalArgs) -> CmdResult {
    let domain = domain(&a.domain)?;
    if a.n == 0 {
        return Err(bad_input(anyhow::anyhow!("--n must be positive")));
    }
    let report = run_eval(domain, a.model.as_deref(), a.n, a.seed).map_err(classify)?;
    if a.json {
        print_json(&json!({
            "n": report.n,
            "validity": num(report.validity),
            "token_exact": num(report.token_exact),
            "formula_exact": num(report.formula_exact),
            "ted_spearman": num(report.ted_spearman),
            "pairs": report.pairs,
            "first_error": report.first_error.by_nonterminal.iter().map(|(nt, share)| json!({"nonterminal": nt, "share": num(*share)})).collect::<Vec<_>>(),
            "bound_offset_steps": report.first_error.bound_offset_steps.map(num),
            "refined_token_exact": num(report.refined_token_exact),
            "kl_per_dim": report.kl_per_dim.iter().map(|k| num(*k)).collect::<Vec<_>>(),
        }));
    } else {
        println!(
            "{}: n {}, validity {:.4}, token-exact {:.4}, formula-exact {:.4}, latent-vs-TED Spearman {:.3} over {} pairs",
            domain.name(),
            report.n,
            report.validity,
            report.token_exact,
            report.formula_exact,
            report.ted_spearman,
            report.pairs
        );
        let parts: Vec<String> = report
            .first_error
            .by_nonterminal
            .iter()
            .map(|(nt, share)| format!("{nt} {:.1}%", 100.0 * share))
            .collect();
        if !parts.is_empty() {
            let offset = report
                .first_error
                .bound_offset_steps
                .map(|o| format!(" (a wrong bound is off by {o:.1} steps on average)"))
                .unwrap_or_default();
            println!("  first error at: {}{offset}", parts.join(", "));
        }
        println!(
            "  token-exact from latents refined for the decoder: {:.4} (above μ's: what a \
             better encoder could add)",
            report.refined_token_exact
        );
        let kl: Vec<String> = report
            .kl_per_dim
            .iter()
            .map(|k| format!("{k:.1}"))
            .collect();
        println!(
            "  KL per latent dimension (nats): {} (total {:.1})",
            kl.join(" "),
            report.kl_per_dim.iter().sum::<f64>()
        );
    }
    Ok(())
}
