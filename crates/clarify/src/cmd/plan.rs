//! `clarify plan`: plan a verified trajectory for a spec in a scene (DESIGN §9), print it as text
//! or one JSON object, optionally draw it as SVG and, in the Go2 sites, simulate its execution.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clarify_logic::Spec;
use clarify_plan::planner::{
    AutoPlanner, GraphPath, MetricTrajectory, Plan, PlanError, PlanOptions, Planner, PlannerKind,
    Trajectory, draw,
};
use clarify_plan::tracking::{self, ExecuteOptions, Execution};
use clarify_scene::{Domain, Scene};
use serde_json::{Value, json};

use crate::failure::{CmdResult, bad_input, internal};
use crate::output::{num, print_json};

/// Arguments of `clarify plan`.
#[derive(clap::Args)]
pub struct PlanArgs {
    /// Built-in scene name (panda, panda:SEED, city:MAP, school, factory) or a scene JSON file.
    #[arg(long)]
    scene: String,
    /// The specification: STL in the Panda and Go2 scenes, LTL over landmark ids in the City.
    #[arg(long)]
    spec: String,
    /// Which planner: auto (by domain), gradient (Panda), milp (Go2 sites), automaton (City).
    #[arg(long, default_value = "auto")]
    planner: String,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Draw the plan in the scene to this SVG file (Panda: top and side views of the TCP path).
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Seed for the planner's random choices.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Time limit in seconds.
    #[arg(long, default_value_t = 30.0)]
    time_limit: f64,
    /// Robustness margin the planner aims for.
    #[arg(long, default_value_t = 0.01)]
    margin: f64,
    /// Go2 sites: simulate tracking the plan (MPC + CBF-QP safety filter) and report it.
    #[arg(long)]
    execute: bool,
}

/// Runs `clarify plan`.
pub fn run(args: PlanArgs) -> CmdResult {
    let scene = clarify_scene::load(&args.scene).map_err(bad_input)?;
    let spec = parse_spec(&scene, &args.spec)?;
    let kind: PlannerKind = args
        .planner
        .parse()
        .map_err(|e: String| bad_input(anyhow::anyhow!("--planner: {e}")))?;
    if !(args.time_limit.is_finite() && args.time_limit > 0.0) {
        return Err(bad_input(anyhow::anyhow!(
            "--time-limit {} must be a positive number of seconds",
            args.time_limit
        )));
    }
    let options = PlanOptions {
        seed: args.seed,
        time_limit: Duration::from_secs_f64(args.time_limit),
        margin: args.margin,
        ..PlanOptions::default()
    };
    let planner = AutoPlanner::new(kind);
    let started = Instant::now();
    let outcome = planner.plan(&scene, &spec, &options);
    let elapsed_ms = started.elapsed().as_secs_f64() * 1e3;
    let plan = match outcome {
        Ok(plan) => Some(plan),
        Err(PlanError::Unsupported(why)) => {
            return Err(bad_input(anyhow::anyhow!(
                "--planner {}: {why}",
                kind.name()
            )));
        }
        Err(PlanError::BadSpec(why)) => {
            return Err(bad_input(anyhow::anyhow!("--spec: {why}")));
        }
        Err(PlanError::Solver(why)) => return Err(internal(anyhow::anyhow!("planner: {why}"))),
        Err(e @ (PlanError::Infeasible { .. } | PlanError::TimedOut { .. })) => {
            report_failure(&args, (kind, &scene, &spec), &e, elapsed_ms);
            None
        }
    };
    let Some(plan) = plan else {
        return Ok(());
    };
    let execution = if args.execute {
        Some(execute(&scene, &spec, &plan)?)
    } else {
        None
    };
    if let Some(path) = &args.svg {
        let drawing = draw::svg(
            &scene,
            Some(&plan),
            execution.as_ref().map(|e| &e.trajectory),
        );
        write_svg(path, &drawing)?;
    }
    if args.json {
        print_json(&plan_json(&plan, execution.as_ref()));
    } else {
        print_text(&plan, execution.as_ref());
    }
    Ok(())
}

/// Parses the spec in the scene's logic: LTL in the City, STL elsewhere.
fn parse_spec(scene: &Scene, text: &str) -> Result<Spec, crate::failure::Failure> {
    if scene.domain == Domain::City {
        clarify_logic::ltl::parse(text)
            .map(Spec::Ltl)
            .map_err(|e| bad_input(anyhow::anyhow!("--spec (LTL): {e}")))
    } else {
        clarify_logic::stl::parse(text)
            .map(Spec::Stl)
            .map_err(|e| bad_input(anyhow::anyhow!("--spec (STL): {e}")))
    }
}

fn execute(scene: &Scene, spec: &Spec, plan: &Plan) -> Result<Execution, crate::failure::Failure> {
    if !scene.domain.is_site() {
        return Err(bad_input(anyhow::anyhow!(
            "--execute simulates the Go2 in the school and factory sites; scene `{}` is a {} scene",
            scene.name,
            scene.domain.name()
        )));
    }
    let Trajectory::Metric(traj) = &plan.trajectory else {
        return Err(internal(anyhow::anyhow!(
            "the {} planner returned a graph path for a site scene",
            plan.planner
        )));
    };
    tracking::execute(scene, spec, traj, &ExecuteOptions::default()).map_err(internal)
}

fn write_svg(path: &Path, drawing: &str) -> CmdResult {
    std::fs::write(path, drawing).map_err(|e| {
        bad_input(anyhow::anyhow!(
            "cannot write --svg {}: {e}",
            path.display()
        ))
    })
}

/// Prints an infeasible or timed-out outcome: not an error of the command, a result.
fn report_failure(
    args: &PlanArgs,
    (kind, scene, spec): (PlannerKind, &Scene, &Spec),
    e: &PlanError,
    elapsed_ms: f64,
) {
    let (status, best) = match e {
        PlanError::Infeasible {
            best_robustness, ..
        } => ("infeasible", best_robustness.unwrap_or(f64::NEG_INFINITY)),
        _ => ("timed_out", f64::NEG_INFINITY),
    };
    let planner = match kind {
        PlannerKind::Auto => PlannerKind::select(scene, spec),
        k => k,
    };
    if let Some(path) = &args.svg {
        // A drawing of the scene alone still helps to see why nothing was found.
        let _ = std::fs::write(path, draw::svg(scene, None, None));
    }
    if args.json {
        print_json(&json!({
            "feasible": false,
            "robustness": num(best),
            "planner": planner.name(),
            "time_ms": num(elapsed_ms),
            "trajectory": [],
            "status": status,
            "reason": e.to_string(),
        }));
    } else {
        println!("feasible: no ({status})");
        println!("reason: {e}");
    }
}

fn plan_json(plan: &Plan, execution: Option<&Execution>) -> Value {
    let mut out = json!({
        "feasible": true,
        "robustness": num(plan.robustness),
        "planner": plan.planner,
        "time_ms": num(plan.wall_time.as_secs_f64() * 1e3),
        "trajectory": trajectory_json(&plan.trajectory),
        "stats": {
            "status": plan.stats.status,
            "iterations": plan.stats.iterations,
            "starts": plan.stats.starts,
            "objective": plan.stats.objective.map_or(Value::Null, num),
            "counters": plan.stats.counters.iter().map(|(k, v)| (k.clone(), num(*v))).collect::<serde_json::Map<_, _>>(),
        },
    });
    if let Trajectory::Graph(path) = &plan.trajectory {
        out["cycle_start"] = path.cycle_start.map_or(Value::Null, |c| json!(c));
        out["length_m"] = num(path.length);
    }
    if let Some(run) = execution {
        out["execution"] = serde_json::to_value(&run.report).unwrap_or(Value::Null);
    }
    out
}

fn trajectory_json(trajectory: &Trajectory) -> Value {
    match trajectory {
        Trajectory::Metric(m) => Value::Array(metric_samples(m)),
        Trajectory::Graph(g) => Value::Array(graph_steps(g)),
    }
}

fn metric_samples(m: &MetricTrajectory) -> Vec<Value> {
    (0..m.times.len())
        .map(|i| {
            let p = m.positions[i];
            let mut sample =
                json!({"t": num(m.times[i]), "x": num(p[0]), "y": num(p[1]), "z": num(p[2])});
            if let Some(q) = m.configurations.get(i) {
                sample["q"] = Value::Array(q.iter().map(|v| num(*v)).collect());
            }
            sample
        })
        .collect()
}

fn graph_steps(g: &GraphPath) -> Vec<Value> {
    g.names
        .iter()
        .zip(&g.word)
        .map(|(name, letter)| json!({"node": name, "labels": letter}))
        .collect()
}

fn print_text(plan: &Plan, execution: Option<&Execution>) {
    println!(
        "feasible: yes   robustness: {:.4}   planner: {}   time: {:.1} ms",
        plan.robustness,
        plan.planner,
        plan.wall_time.as_secs_f64() * 1e3
    );
    match &plan.trajectory {
        Trajectory::Metric(m) => {
            let (first, last) = (m.positions[0], m.positions[m.positions.len() - 1]);
            println!(
                "trajectory: {} samples over {:.2} s, from ({:.3}, {:.3}, {:.3}) to ({:.3}, {:.3}, {:.3})",
                m.times.len(),
                m.times[m.times.len() - 1],
                first[0],
                first[1],
                first[2],
                last[0],
                last[1],
                last[2]
            );
        }
        Trajectory::Graph(g) => {
            println!("path ({:.0} m): {}", g.length, g.names.join(" → "));
            if let Some(c) = g.cycle_start {
                println!("then repeat from step {c}: {}", g.names[c..].join(" → "));
            }
        }
    }
    if let Some(run) = execution {
        let r = &run.report;
        println!(
            "execution: collisions {}   min clearance {:.3} m   tracking error mean {:.3} m   spec {} (robustness {:.4})",
            r.collisions,
            r.min_clearance,
            r.tracking_error_mean,
            if r.satisfied { "satisfied" } else { "violated" },
            r.robustness
        );
    }
}
