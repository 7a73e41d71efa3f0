//! Gradient planner timing on generated Panda tasks, one benchmark per template family.
//!
//! Each family's benchmark plans the same fixed set of generated tasks (`panda:SEED` scenes with
//! a TeLoGraF template grounded on random goals and obstacles), so its time is the mean over a
//! mixed bag of easy and hard tasks. Run with `cargo bench -p clarify-plan --bench gradient`.

use std::collections::BTreeMap;
use std::time::Duration;

use clarify_logic::Spec;
use clarify_logic::templates::{Family, TemplateConfig, ground_stl, sample_stl, stl_slots};
use clarify_plan::gradient::GradientPlanner;
use clarify_plan::planner::{PlanOptions, Planner};
use clarify_scene::Scene;
use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// Tasks per family in one benchmark iteration.
const TASKS: u64 = 4;

fn task(family: Family, seed: u64) -> (Scene, Spec) {
    let scene = clarify_scene::panda::generate(seed).expect("panda scene generates");
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let formula = sample_stl(family, &TemplateConfig::panda(), &mut rng).expect("template samples");
    let (goal_slots, obstacle_slots) = stl_slots(&formula);
    let mut goals = scene.goal_ids();
    let mut obstacles = scene.obstacle_ids();
    goals.shuffle(&mut rng);
    obstacles.shuffle(&mut rng);
    let map: BTreeMap<String, String> = goal_slots
        .iter()
        .zip(goals)
        .chain(obstacle_slots.iter().zip(obstacles))
        .map(|(s, id)| (s.clone(), id.to_string()))
        .collect();
    let spec = Spec::Stl(ground_stl(&formula, &map));
    (scene, spec)
}

fn families(c: &mut Criterion) {
    let planner = GradientPlanner::default();
    let options = PlanOptions::default();
    let mut group = c.benchmark_group("gradient_plan");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    for family in Family::ALL {
        let tasks: Vec<(Scene, Spec)> = (0..TASKS).map(|s| task(family, s)).collect();
        group.bench_function(family.name(), |b| {
            b.iter(|| {
                tasks
                    .iter()
                    .filter(|(scene, spec)| planner.plan(scene, spec, &options).is_ok())
                    .count()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, families);
criterion_main!(benches);
