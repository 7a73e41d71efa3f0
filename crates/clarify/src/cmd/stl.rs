//! `clarify stl`: check STL formulas and compute robustness over CSV signals (DESIGN §9).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clarify_logic::stl::{
    self, EndOfTrace, EvalError, EvalOptions, Expr, Formula, NextAtEnd, Trace, UntilSemantics,
};
use serde_json::{Value, json};

use crate::failure::{CmdResult, bad_input};
use crate::output::{num, print_json};

/// Arguments of `clarify stl`.
#[derive(clap::Subcommand)]
pub enum StlCommand {
    /// Parse a formula and print its canonical, fully parenthesised form.
    Check(CheckArgs),
    /// Robustness and Boolean verdict of a formula over a CSV signal file.
    Robustness(RobustnessArgs),
}

/// Arguments of `clarify stl check`.
#[derive(clap::Args)]
pub struct CheckArgs {
    /// The formula, e.g. `G[0,10] (x > 1 -> F[0,3] y < 2)`.
    #[arg(long)]
    formula: String,
    /// Print one JSON object: {"formula", "horizon", "signals", "props"}.
    #[arg(long)]
    json: bool,
}

/// Until convention (`--until`).
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum UntilArg {
    /// φ required up to and including the witness sample (Donzé–Maler).
    Closed,
    /// φ required strictly before the witness sample (RTAMT, LTL).
    Strict,
}

/// End-of-trace convention (`--end`).
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum EndArg {
    /// Windows are clipped to the trace.
    Truncate,
    /// The trace must cover the formula's horizon.
    Strict,
}

/// Next at the last sample (`--next`).
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum NextArg {
    /// `X φ` holds at the last sample (+∞).
    Weak,
    /// `X φ` fails at the last sample (−∞).
    Strong,
}

/// Arguments of `clarify stl robustness`.
#[derive(clap::Args)]
pub struct RobustnessArgs {
    /// The formula.
    #[arg(long)]
    formula: String,
    /// CSV file with header `time,<signal>,...`; a proposition reads the column of its name.
    #[arg(long)]
    signal: PathBuf,
    /// Evaluate at this sample time instead of the first one.
    #[arg(long)]
    at: Option<f64>,
    /// Also print the robustness at every sample.
    #[arg(long)]
    trace: bool,
    /// Until convention.
    #[arg(long, value_enum, default_value = "closed")]
    until: UntilArg,
    /// End-of-trace convention.
    #[arg(long, value_enum, default_value = "truncate")]
    end: EndArg,
    /// Value of next at the last sample.
    #[arg(long, value_enum, default_value = "weak")]
    next: NextArg,
    /// Also report the evaluation time in milliseconds (best of 5, file reading excluded).
    #[arg(long)]
    timing: bool,
    /// Print one JSON object: {"robustness", "satisfied", "trace"?, "eval_ms"?}.
    #[arg(long)]
    json: bool,
}

/// Runs `clarify stl`.
pub fn run(cmd: StlCommand) -> CmdResult {
    match cmd {
        StlCommand::Check(a) => check(a),
        StlCommand::Robustness(a) => robustness(a),
    }
}

fn parse_formula(src: &str) -> Result<Formula, crate::failure::Failure> {
    stl::parse(src).map_err(|e| bad_input(anyhow::anyhow!("in --formula: {e}")))
}

fn check(a: CheckArgs) -> CmdResult {
    let f = parse_formula(&a.formula)?;
    if a.json {
        let mut signals = Vec::new();
        f.visit(&mut |g| {
            if let Formula::Pred(p) = g {
                collect_vars(&p.lhs, &mut signals);
                collect_vars(&p.rhs, &mut signals);
            }
        });
        let props: Vec<String> = f.props().iter().map(|p| p.key()).collect();
        print_json(&json!({
            "formula": f.to_string(),
            "horizon": num(f.horizon()),
            "signals": signals,
            "props": props,
        }));
    } else {
        println!("{f}");
    }
    Ok(())
}

fn collect_vars(e: &Expr, out: &mut Vec<String>) {
    match e {
        Expr::Num(_) => {}
        Expr::Var(v) => {
            if !out.contains(v) {
                out.push(v.clone());
            }
        }
        Expr::Neg(a) => collect_vars(a, out),
        Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
            collect_vars(a, out);
            collect_vars(b, out);
        }
    }
}

/// What one evaluation computes: the value and verdict at the chosen time, and maybe the trace.
struct Evaluation {
    robustness: f64,
    satisfied: bool,
    trace: Option<Vec<f64>>,
}

fn evaluate(
    f: &Formula,
    tr: &Trace,
    at: Option<f64>,
    with_trace: bool,
    opts: &EvalOptions,
) -> Result<Evaluation, EvalError> {
    let t = at.unwrap_or(tr.times()[0]);
    Ok(Evaluation {
        robustness: stl::robustness_at(f, tr, t, opts)?,
        satisfied: stl::satisfied_at(f, tr, t, opts)?,
        trace: if with_trace {
            Some(stl::robustness_trace(f, tr, opts)?)
        } else {
            None
        },
    })
}

fn robustness(a: RobustnessArgs) -> CmdResult {
    let f = parse_formula(&a.formula)?;
    let text = std::fs::read_to_string(&a.signal)
        .with_context(|| format!("cannot read the signal file {}", a.signal.display()))
        .map_err(bad_input)?;
    let tr = Trace::from_csv_str(&text)
        .map_err(|e| bad_input(anyhow::anyhow!("in {}: {e}", a.signal.display())))?;
    let opts = EvalOptions {
        until: match a.until {
            UntilArg::Closed => UntilSemantics::Closed,
            UntilArg::Strict => UntilSemantics::Strict,
        },
        end: match a.end {
            EndArg::Truncate => EndOfTrace::Truncate,
            EndArg::Strict => EndOfTrace::Strict,
        },
        next: match a.next {
            NextArg::Weak => NextAtEnd::Weak,
            NextArg::Strong => NextAtEnd::Strong,
        },
    };
    let eval_error =
        |e: EvalError| bad_input(anyhow::anyhow!("evaluating on {}: {e}", a.signal.display()));
    let mut best_ms = f64::INFINITY;
    let runs = if a.timing { 5 } else { 1 };
    let mut result = None;
    for _ in 0..runs {
        let start = Instant::now();
        let r = evaluate(&f, &tr, a.at, a.trace, &opts).map_err(eval_error)?;
        best_ms = best_ms.min(start.elapsed().as_secs_f64() * 1e3);
        result = Some(r);
    }
    let Some(r) = result else {
        return Err(crate::failure::internal(anyhow::anyhow!(
            "no evaluation ran"
        )));
    };
    if a.json {
        let mut out = json!({"robustness": num(r.robustness), "satisfied": r.satisfied});
        if let Some(values) = &r.trace {
            out["trace"] = Value::Array(
                tr.times()
                    .iter()
                    .zip(values)
                    .map(|(t, v)| json!([num(*t), num(*v)]))
                    .collect(),
            );
        }
        if a.timing {
            out["eval_ms"] = num(best_ms);
        }
        print_json(&out);
    } else {
        println!("robustness {}", plain(r.robustness));
        println!("satisfied {}", r.satisfied);
        if let Some(values) = &r.trace {
            println!("trace");
            for (t, v) in tr.times().iter().zip(values) {
                println!("{} {}", plain(*t), plain(*v));
            }
        }
        if a.timing {
            println!("eval_ms {best_ms}");
        }
    }
    Ok(())
}

/// A number for the text output, with infinities as `inf`/`-inf` like the JSON.
fn plain(x: f64) -> String {
    if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{x}")
    }
}
