//! Prints object counts per domain and the ambiguity-type mix of generated tasks.
//!
//! `cargo run --release -p clarify-scene --example task_mix -- [TASKS_PER_DOMAIN] [--show N]`

use std::collections::BTreeMap;

use clarify_scene::Domain;
use clarify_scene::task::{self, AmbiguityKind};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let per_domain: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(250);
    let show: usize = args
        .iter()
        .position(|a| a == "--show")
        .and_then(|i| args.get(i + 1))
        .and_then(|a| a.parse().ok())
        .unwrap_or(0);
    let mut mix: BTreeMap<AmbiguityKind, usize> = BTreeMap::new();
    let mut primary_sets: BTreeMap<String, usize> = BTreeMap::new();
    let mut families: BTreeMap<String, usize> = BTreeMap::new();
    let mut total = 0;
    for domain in [Domain::Panda, Domain::City, Domain::School, Domain::Factory] {
        let (tasks, stats) =
            task::generate_many(domain, None, 0, per_domain, &mut task::always_feasible)?;
        let (_, reach_stats) =
            task::generate_many(domain, None, 0, per_domain, &mut task::reachable_in_time)?;
        let scene = task::scene_for(domain, 0)?;
        println!(
            "{:8} objects {:3} goals {:3} obstacles {:3} propositions {:3} | tasks {} attempts {} unambiguous-rejected {:.3} | reachable_in_time rejects {:.3} of {} attempts",
            domain.name(),
            scene.objects.len(),
            scene.goal_ids().len(),
            scene.obstacle_ids().len(),
            scene.propositions().len(),
            tasks.len(),
            stats.attempts,
            stats.unambiguous_rate(),
            reach_stats.infeasible_rate(),
            reach_stats.attempts
        );
        for t in &tasks {
            total += 1;
            *families.entry(t.family.name().to_string()).or_insert(0) += 1;
            for k in &t.ambiguity {
                *mix.entry(*k).or_insert(0) += 1;
            }
            let set: Vec<&str> = t.ambiguity.iter().map(|k| k.name()).collect();
            *primary_sets.entry(set.join("+")).or_insert(0) += 1;
        }
        for t in tasks.iter().take(show) {
            println!(
                "  [{}] {}\n    φ* = {}",
                t.family,
                t.instruction,
                t.spec_text()
            );
            for h in &t.hidden {
                println!("    hidden: {h}");
            }
        }
    }
    let maps: Vec<String> = clarify_scene::city::map_names()
        .into_iter()
        .map(|m| {
            clarify_scene::city::load(m).map(|s| {
                let g = s.graph.as_ref().map_or(0, |g| g.nodes.len());
                format!("{m} {} ({g} nodes)", s.objects.len())
            })
        })
        .collect::<Result<_, _>>()?;
    println!("city maps (landmarks): {}", maps.join(", "));
    println!("tasks: {total}");
    for (k, n) in &mix {
        println!(
            "  {:12} {:4} ({:.1} %)",
            k.name(),
            n,
            100.0 * *n as f64 / total as f64
        );
    }
    for (s, n) in &primary_sets {
        println!("  {s:35} {n}");
    }
    println!("families: {families:?}");
    Ok(())
}
