//! `clarify lang propose`: the language module's first role on its own — the candidate
//! specifications for an instruction in a scene, with their priors, best first (DESIGN §9).

use clarify_scene::task::spec_text;
use serde_json::{Value, json};

use crate::failure::{CmdResult, bad_input, internal};
use crate::output::{num, print_json};

/// Arguments of `clarify lang`.
#[derive(clap::Subcommand)]
pub enum LangCommand {
    /// Propose candidate specifications with prior utilities for an instruction.
    Propose(ProposeArgs),
}

/// Arguments of `clarify lang propose`.
#[derive(clap::Args)]
pub struct ProposeArgs {
    /// Built-in scene name (panda, panda:SEED, city:MAP, school, factory) or a scene JSON file.
    #[arg(long)]
    scene: String,
    /// The instruction, as a person would say it.
    #[arg(long)]
    instruction: String,
    /// `offline` (embedded default) or the name of an LLM backend from the configuration.
    #[arg(long, default_value = "offline")]
    language: String,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `clarify lang`.
pub fn run(args: LangCommand) -> CmdResult {
    match args {
        LangCommand::Propose(a) => propose(a),
    }
}

fn propose(args: ProposeArgs) -> CmdResult {
    let scene = clarify_scene::load(&args.scene).map_err(bad_input)?;
    if args.instruction.trim().is_empty() {
        return Err(bad_input(anyhow::anyhow!(
            "--instruction is empty; say what the robot should do"
        )));
    }
    let mut lang = clarify_lang::language_for(&scene, &args.language).map_err(|e| match e {
        clarify_lang::LangError::Config(_) => bad_input(e),
        other => internal(other),
    })?;
    let candidates = lang
        .propose(&args.instruction)
        .map_err(|e| bad_input(anyhow::anyhow!("{e}")))?;
    if args.json {
        let list: Vec<Value> = candidates
            .iter()
            .map(|c| json!({"spec": spec_text(&c.spec), "prior": num(c.prior)}))
            .collect();
        print_json(&json!({ "candidates": list }));
    } else {
        for c in &candidates {
            println!("{:.3}  {}", c.prior, spec_text(&c.spec));
        }
    }
    Ok(())
}
