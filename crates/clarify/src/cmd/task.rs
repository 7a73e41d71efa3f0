//! `clarify task generate`: one benchmark task — scene, ground truth φ*, the ambiguous
//! instruction a low-initiative user would give, and what that instruction hides.

use clarify_logic::templates::Family;
use clarify_scene::Domain;
use clarify_scene::task::{self, Task};
use serde_json::json;

use crate::failure::{CmdResult, bad_input, internal};
use crate::output::print_json;

/// Arguments of `clarify task`.
#[derive(clap::Subcommand)]
pub enum TaskCommand {
    /// Generate one task (deterministic per domain, family and seed).
    Generate(GenerateArgs),
}

/// Arguments of `clarify task generate`.
#[derive(clap::Args)]
pub struct GenerateArgs {
    /// Domain: panda, city, school or factory.
    #[arg(long)]
    domain: String,
    /// Template family: single, multi, sequential or partial (default: TeLoGraF's 1:3:2:4 mix).
    #[arg(long)]
    family: Option<String>,
    /// Seed.
    #[arg(long)]
    seed: u64,
    /// Apply the benchmark's planner feasibility filter: the task `clarify bench` runs for this
    /// domain, family and seed (it may move to a derived seed when the scene admits none).
    #[arg(long)]
    feasible: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `clarify task`.
pub fn run(args: TaskCommand) -> CmdResult {
    match args {
        TaskCommand::Generate(a) => generate(a),
    }
}

fn generate(args: GenerateArgs) -> CmdResult {
    let domain: Domain = args
        .domain
        .parse()
        .map_err(|e: String| bad_input(anyhow::anyhow!("--domain: {e}")))?;
    let family: Option<Family> = args
        .family
        .as_deref()
        .map(str::parse)
        .transpose()
        .map_err(|e| bad_input(anyhow::anyhow!("--family: {e}")))?;
    let task = if args.feasible {
        clarify_bench::bench::feasible_task(domain, family, args.seed).map_err(internal)?
    } else {
        task::generate(domain, family, args.seed, &mut task::always_feasible)
            .map_err(|e| match e {
                task::TaskError::Scene(_) | task::TaskError::Exhausted { .. } => internal(e),
                task::TaskError::Template(_) => bad_input(e),
            })?
            .0
    };
    if args.json {
        print_json(&task_json(&task).map_err(internal)?);
    } else {
        print_text(&task);
    }
    Ok(())
}

fn task_json(task: &Task) -> anyhow::Result<serde_json::Value> {
    Ok(json!({
        "domain": serde_json::to_value(task.domain)?,
        "family": task.family.name(),
        "seed": task.seed,
        "scene": serde_json::to_value(&task.scene)?,
        "spec": task.spec_text(),
        "instruction": task.instruction,
        "hidden": task.hidden.iter().map(ToString::to_string).collect::<Vec<_>>(),
    }))
}

fn print_text(task: &Task) {
    println!(
        "{} task, family {}, seed {}, scene {}",
        task.domain.name(),
        task.family,
        task.seed,
        task.scene.name
    );
    println!("instruction: {}", task.instruction);
    println!("truth φ*:    {}", task.spec_text());
    let kinds: Vec<&str> = task.ambiguity.iter().map(|k| k.name()).collect();
    println!("ambiguity:   {}", kinds.join(", "));
    for h in &task.hidden {
        println!("  hidden: {h}");
    }
}
