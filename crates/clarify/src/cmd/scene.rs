//! `clarify scene show`: list a scene's objects and propositions, optionally draw it as SVG.

use std::path::PathBuf;

use clarify_scene::{Domain, Scene, city, draw};
use serde_json::{Value, json};

use crate::failure::{CmdResult, bad_input, internal};
use crate::output::print_json;

/// Arguments of `clarify scene`.
#[derive(clap::Subcommand)]
pub enum SceneCommand {
    /// Show a built-in scene (panda, panda:SEED, city:MAP, school, factory) or a scene file.
    Show(ShowArgs),
}

/// Arguments of `clarify scene show`.
#[derive(clap::Args)]
pub struct ShowArgs {
    /// Built-in scene name or path to a scene JSON file.
    #[arg(long)]
    scene: String,
    /// Write a drawing of the scene (top view, city map or floor plan) to this SVG file.
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `clarify scene`.
pub fn run(args: SceneCommand) -> CmdResult {
    match args {
        SceneCommand::Show(a) => show(a),
    }
}

fn show(args: ShowArgs) -> CmdResult {
    let scene = clarify_scene::load(&args.scene).map_err(bad_input)?;
    if let Some(path) = &args.svg {
        std::fs::write(path, draw::svg(&scene)).map_err(|e| {
            bad_input(anyhow::anyhow!(
                "cannot write --svg {}: {e}",
                path.display()
            ))
        })?;
    }
    if args.json {
        print_json(&scene_json(&scene).map_err(internal)?);
    } else {
        print_text(&scene);
    }
    Ok(())
}

/// The propositions as the CLI shows them: City landmark ids as `at(ID)`.
fn shown_propositions(scene: &Scene) -> Vec<String> {
    let props = scene.propositions();
    if scene.domain == Domain::City {
        props.into_iter().map(|p| format!("at({p})")).collect()
    } else {
        props
    }
}

fn scene_json(scene: &Scene) -> anyhow::Result<Value> {
    let objects: Vec<Value> = scene
        .objects
        .iter()
        .map(|o| {
            json!({
                "id": o.id,
                "name": o.name,
                "kind": o.kind,
                "attributes": o.attributes,
            })
        })
        .collect();
    let mut out = json!({
        "name": scene.name,
        "domain": serde_json::to_value(scene.domain)?,
        "objects": objects,
        "propositions": shown_propositions(scene),
    });
    if scene.domain == Domain::City {
        out["attribution"] = Value::String(city::ATTRIBUTION.to_string());
    }
    Ok(out)
}

fn print_text(scene: &Scene) {
    println!(
        "{} ({}): {} objects, dt {} s, horizon {} steps",
        scene.name,
        scene.domain.name(),
        scene.objects.len(),
        scene.dt,
        scene.horizon_steps
    );
    for o in &scene.objects {
        let induced = scene.induced_names(o);
        let induced = if scene.domain == Domain::City {
            vec![format!("at({})", o.id)]
        } else {
            induced
        };
        println!(
            "  {:32} {:12} {:36} {}",
            o.id,
            o.kind,
            o.name,
            induced.join(" ")
        );
    }
    if let Some(graph) = &scene.graph {
        let moves = graph.edges.iter().filter(|(a, b, _)| a != b).count();
        println!(
            "graph: {} nodes, {} edges (+ a stay self-loop on every node), start `{}`",
            graph.nodes.len(),
            moves,
            graph.nodes[graph.start]
        );
    }
    println!("propositions: {}", shown_propositions(scene).join(" "));
    if scene.domain == Domain::City {
        println!("{}", city::ATTRIBUTION);
    }
}
