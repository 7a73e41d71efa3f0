//! The City product search (issue target: median ≤ 5 ms): every shipped Lang2LTL map × every
//! Lang2LTL pattern family with 1, 3 and 5 landmarks. One benchmark per family and size; each
//! iteration plans on the next map in turn (an infeasible task counts with the time it takes to
//! prove it), so a sample's mean covers all maps. Translations
//! are cached (one lifted formula serves every grounding), as in the planner's normal use.
//!
//! Run: `cargo bench -p clarify-plan --bench product -- --measurement-time 2 --warm-up-time 1`.

use clarify_logic::Spec;
use clarify_logic::ltl::patterns::Pattern;
use clarify_plan::automaton::AutomatonPlanner;
use clarify_plan::planner::{PlanOptions, Planner};
use clarify_scene::Scene;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

/// `n` landmarks spread over the map's landmark list, as `at(X)` propositions.
fn landmarks(scene: &Scene, n: usize) -> Vec<String> {
    let ids = scene.goal_ids();
    (0..n)
        .map(|i| format!("at({})", ids[i * ids.len() / n]))
        .collect()
}

fn product_search(c: &mut Criterion) {
    let maps: Vec<Scene> = clarify_scene::city::map_names()
        .into_iter()
        .map(|m| clarify_scene::load(&format!("city:{m}")).expect("shipped map loads"))
        .collect();
    let planner = AutomatonPlanner::new();
    let options = PlanOptions::default();
    let mut group = c.benchmark_group("product_search");
    for pattern in Pattern::ALL {
        for n in [1, 3, 5] {
            let tasks: Vec<(&Scene, Spec)> = maps
                .iter()
                .map(|scene| (scene, Spec::Ltl(pattern.over(&landmarks(scene, n)))))
                .collect();
            let mut next = 0;
            group.bench_function(BenchmarkId::new(pattern.name(), n), |b| {
                b.iter(|| {
                    let (scene, spec) = &tasks[next % tasks.len()];
                    next += 1;
                    planner.plan(scene, spec, &options)
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, product_search);
criterion_main!(benches);
