//! The `clarify` command line: argument parsing, dispatch and printing only; every algorithm
//! lives in the library crates (DESIGN §2, §9).

mod cmd;
mod failure;
mod output;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Clarify: ask the one question that teaches most, then plan a verified trajectory.
#[derive(Parser)]
#[command(name = "clarify", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one full clarification episode with the embedded defaults.
    Demo(cmd::demo::DemoArgs),
    /// Clarify an instruction in a dialogue in this terminal.
    Ask(cmd::ask::AskArgs),
    /// Serve the web UI and its JSON API.
    Serve(cmd::serve::ServeArgs),
    /// Signal Temporal Logic: check formulas and compute robustness.
    #[command(subcommand)]
    Stl(cmd::stl::StlCommand),
    /// Linear Temporal Logic: check formulas, build automata, test words.
    #[command(subcommand)]
    Ltl(cmd::ltl::LtlCommand),
    /// Scenes: show built-in or file scenes.
    #[command(subcommand)]
    Scene(cmd::scene::SceneCommand),
    /// Benchmark tasks: generate ambiguous tasks with hidden ground truth.
    #[command(subcommand)]
    Task(cmd::task::TaskCommand),
    /// Language modules: inspect candidate proposals.
    #[command(subcommand)]
    Lang(cmd::lang::LangCommand),
    /// Plan a trajectory that satisfies a specification.
    Plan(cmd::plan::PlanArgs),
    /// Grammar VAE: train and evaluate the latent space over specifications.
    #[command(subcommand)]
    Vae(cmd::vae::VaeCommand),
    /// Run the benchmark: domains × methods × template families × seeds.
    Bench(cmd::bench::BenchArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Piped into `head` and the like, a command should end quietly when the reader goes away,
    // as other unix tools do, not panic in `println!`. The server keeps Rust's default (its
    // socket writes report a closed peer as an error instead).
    if !matches!(cli.command, Command::Serve(_)) {
        quiet_on_closed_pipe();
    }
    let result = match cli.command {
        Command::Demo(a) => cmd::demo::run(a),
        Command::Ask(a) => cmd::ask::run(a),
        Command::Serve(a) => cmd::serve::run(a),
        Command::Stl(c) => cmd::stl::run(c),
        Command::Ltl(c) => cmd::ltl::run(c),
        Command::Scene(c) => cmd::scene::run(c),
        Command::Task(c) => cmd::task::run(c),
        Command::Lang(c) => cmd::lang::run(c),
        Command::Plan(a) => cmd::plan::run(a),
        Command::Vae(c) => cmd::vae::run(c),
        Command::Bench(a) => cmd::bench::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => failure.report(),
    }
}

/// Restores the default SIGPIPE action (terminate) that the Rust runtime replaces with
/// "ignore", so a write to a closed pipe ends the process instead of panicking.
#[cfg(unix)]
fn quiet_on_closed_pipe() {
    // SAFETY: called once at start-up, before any thread is spawned; SIG_DFL is a valid
    // disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn quiet_on_closed_pipe() {}
