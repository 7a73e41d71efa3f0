//! `clarify ltl`: check LTL formulas, print their automata, and test words (DESIGN §9).

use clarify_logic::ltl::{
    self, Buchi, Dfa, DfaMode, FiniteWord, Lasso, Ltl, holds_on_finite, holds_on_lasso,
    parse_letters,
};
use serde_json::json;

use crate::failure::{CmdResult, Failure, bad_input, internal};
use crate::output::print_json;

/// Arguments of `clarify ltl`.
#[derive(clap::Subcommand)]
pub enum LtlCommand {
    /// Parse a formula (infix or Spot prefix notation) and print its canonical form.
    Check(CheckArgs),
    /// Print the automaton of a formula: Büchi (LTL) or DFA (LTLf).
    Automaton(AutomatonArgs),
    /// Decide whether a word satisfies a formula: a lasso prefix·cycle^ω under LTL, or a
    /// finite word under LTLf when no cycle is given.
    Accepts(AcceptsArgs),
}

/// Arguments of `clarify ltl check`.
#[derive(clap::Args)]
pub struct CheckArgs {
    /// The formula, e.g. `F cafe_2 & G !bank_1` or `& F a F b`.
    #[arg(long)]
    formula: String,
    /// Print one JSON object: {"formula", "prefix", "props"}.
    #[arg(long)]
    json: bool,
}

/// Output formats of `clarify ltl automaton`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Format {
    /// HOA v1 (Spot, Owl and other ω-automata tools read it).
    Hoa,
    /// Graphviz DOT.
    Dot,
    /// JSON.
    Json,
}

/// Which automaton `clarify ltl automaton` builds.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Kind {
    /// State-based Büchi automaton (infinite words).
    Buchi,
    /// Minimal DFA for finite words under LTLf.
    Dfa,
    /// Minimal DFA of the good prefixes (finished co-safe tasks) under LTL.
    GoodPrefix,
}

/// Arguments of `clarify ltl automaton`.
#[derive(clap::Args)]
pub struct AutomatonArgs {
    /// The formula.
    #[arg(long)]
    formula: String,
    /// Output format.
    #[arg(long, value_enum, default_value = "hoa")]
    format: Format,
    /// Automaton kind.
    #[arg(long, value_enum, default_value = "buchi")]
    kind: Kind,
}

/// Arguments of `clarify ltl accepts`.
#[derive(clap::Args)]
pub struct AcceptsArgs {
    /// The formula.
    #[arg(long)]
    formula: String,
    /// The word's prefix, letters in braces: `{a,b}{}{c}`.
    #[arg(long, default_value = "")]
    prefix: String,
    /// The repeated cycle of a lasso word; absent means the prefix is a finite word (LTLf).
    #[arg(long)]
    cycle: Option<String>,
    /// Decide with the automaton (Büchi, or DFA for finite words) instead of the direct
    /// semantics; both are exact.
    #[arg(long)]
    automaton: bool,
    /// Print one JSON object: {"accepted": b}.
    #[arg(long)]
    json: bool,
}

/// Runs `clarify ltl`.
pub fn run(args: LtlCommand) -> CmdResult {
    match args {
        LtlCommand::Check(a) => check(a),
        LtlCommand::Automaton(a) => automaton(a),
        LtlCommand::Accepts(a) => accepts(a),
    }
}

fn formula(text: &str) -> Result<Ltl, Failure> {
    ltl::parse(text).map_err(|e| bad_input(anyhow::anyhow!("--formula: {e}")))
}

fn check(args: CheckArgs) -> CmdResult {
    let f = formula(&args.formula)?;
    if args.json {
        print_json(&json!({
            "formula": f.to_string(),
            "prefix": f.to_prefix(),
            "props": f.props(),
        }));
    } else {
        println!("{f}");
    }
    Ok(())
}

fn automaton(args: AutomatonArgs) -> CmdResult {
    let f = formula(&args.formula)?;
    let name = f.to_string();
    let text = match args.kind {
        Kind::Buchi => {
            let ba = Buchi::from_ltl(&f).map_err(bad_input)?;
            match args.format {
                Format::Hoa => ba.to_hoa(&name),
                Format::Dot => ba.to_dot(&name),
                Format::Json => ba.to_json().to_string(),
            }
        }
        Kind::Dfa | Kind::GoodPrefix => {
            let mode = match args.kind {
                Kind::Dfa => DfaMode::Ltlf,
                _ => DfaMode::GoodPrefix,
            };
            let dfa = Dfa::new(&f, mode).map_err(bad_input)?;
            match args.format {
                Format::Hoa => dfa.to_hoa(&name),
                Format::Dot => dfa.to_dot(&name),
                Format::Json => dfa.to_json().to_string(),
            }
        }
    };
    print!("{text}");
    if !text.ends_with('\n') {
        println!();
    }
    Ok(())
}

fn accepts(args: AcceptsArgs) -> CmdResult {
    let f = formula(&args.formula)?;
    let prefix =
        parse_letters(&args.prefix).map_err(|e| bad_input(anyhow::anyhow!("--prefix: {e}")))?;
    let accepted = match &args.cycle {
        Some(cycle_text) => {
            let cycle = parse_letters(cycle_text)
                .map_err(|e| bad_input(anyhow::anyhow!("--cycle: {e}")))?;
            let word = Lasso::new(prefix, cycle)
                .map_err(|e| bad_input(anyhow::anyhow!("--cycle: {e}")))?;
            if args.automaton {
                Buchi::from_ltl(&f).map_err(internal)?.accepts(&word)
            } else {
                holds_on_lasso(&f, &word)
            }
        }
        None => {
            let word =
                FiniteWord::new(prefix).map_err(|e| bad_input(anyhow::anyhow!("--prefix: {e}")))?;
            if args.automaton {
                Dfa::new(&f, DfaMode::Ltlf)
                    .map_err(internal)?
                    .accepts(&word)
            } else {
                holds_on_finite(&f, &word)
            }
        }
    };
    if args.json {
        print_json(&json!({ "accepted": accepted }));
    } else {
        println!("{accepted}");
    }
    Ok(())
}
