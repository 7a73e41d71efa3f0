//! `clarify ask`: the clarification dialogue in a terminal, with line editing; every round is
//! journaled as it happens, so Ctrl-C (or a crash) leaves a journal that `--resume` continues.

use std::path::PathBuf;

use clarify_bench::interactive::{Interactive, InteractiveOptions, Status};
use rustyline::DefaultEditor;
use rustyline::error::ReadlineError;

use crate::failure::{CmdResult, bad_input, internal};

/// Arguments of `clarify ask`.
#[derive(clap::Args)]
pub struct AskArgs {
    /// Built-in scene name (`panda`, `panda:SEED`, `city:MAP`, `school`, `factory`) or a scene file.
    #[arg(long)]
    scene: String,
    /// What the robot should do, in your words (omit it with --resume).
    instruction: Option<String>,
    /// Language backend.
    #[arg(long, default_value = "offline")]
    language: String,
    /// Keep the episode in this journal file (JSON lines).
    #[arg(long)]
    journal: Option<PathBuf>,
    /// Continue the episode recorded in this journal file.
    #[arg(long)]
    resume: Option<PathBuf>,
    /// Question budget B.
    #[arg(long, default_value_t = 10)]
    budget: usize,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Show the formula next to the plain-words reading after every round.
    #[arg(long)]
    formula: bool,
}

enum Line {
    Text(String),
    Quit,
}

fn read(editor: &mut DefaultEditor, prompt: &str) -> Result<Line, crate::failure::Failure> {
    match editor.readline(prompt) {
        Ok(line) => {
            let _ = editor.add_history_entry(line.as_str());
            Ok(Line::Text(line))
        }
        Err(ReadlineError::Interrupted) | Err(ReadlineError::Eof) => Ok(Line::Quit),
        Err(e) => Err(internal(e)),
    }
}

/// Runs `clarify ask`.
pub fn run(args: AskArgs) -> CmdResult {
    let scene = clarify_scene::load(&args.scene).map_err(bad_input)?;
    let journal = args.journal.clone().or_else(|| args.resume.clone());
    let options = InteractiveOptions {
        language: args.language.clone(),
        seed: args.seed,
        budget: args.budget,
        journal,
        resume: args.resume.clone(),
    };
    let instruction = match (&args.instruction, &args.resume) {
        (Some(i), _) => i.clone(),
        (None, Some(_)) => String::new(),
        (None, None) => {
            return Err(bad_input(anyhow::anyhow!(
                "say what the robot should do, e.g. clarify ask --scene panda \"grab the cube, but mind the ball\""
            )));
        }
    };
    let mut episode = Interactive::start(scene, &instruction, options).map_err(bad_input)?;
    let mut editor = DefaultEditor::new().map_err(internal)?;
    println!("Instruction: {}", episode.instruction());
    loop {
        match episode.status() {
            Status::Approval => {
                print_round(&episode, args.formula);
                let Line::Text(reply) = read(&mut editor, "Approve this plan? [y/N] ")? else {
                    return quit(&args);
                };
                let yes = matches!(reply.trim().to_ascii_lowercase().as_str(), "y" | "yes");
                episode.decide(yes).map_err(internal)?;
            }
            Status::Asking(question) => {
                println!("\nRobot: {}", question.text);
                let Line::Text(reply) = read(&mut editor, "You: ")? else {
                    return quit(&args);
                };
                if reply.trim() == "?" {
                    print_round(&episode, true);
                    continue;
                }
                episode.answer(&reply).map_err(bad_input)?;
            }
            Status::Done => {
                println!("\n{}", episode.closing_line());
                return Ok(());
            }
        }
    }
}

fn print_round(episode: &Interactive, formula: bool) {
    if let Some((words, spec)) = episode.best_reading() {
        println!("\nI think you mean: {words}");
        if formula {
            println!("  formula: {spec}");
        }
    }
    println!("  plan: {}", episode.plan_line());
}

fn quit(args: &AskArgs) -> CmdResult {
    match args.journal.as_ref().or(args.resume.as_ref()) {
        Some(j) => eprintln!(
            "\nStopped; the episode is kept in {} (continue with --resume).",
            j.display()
        ),
        None => eprintln!("\nStopped."),
    }
    Ok(())
}
