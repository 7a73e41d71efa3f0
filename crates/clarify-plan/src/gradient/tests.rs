//! Hand-made Panda tasks with known answers.

use std::collections::BTreeMap;

use clarify_logic::stl::Formula;
use clarify_scene::{Geometry, SceneObject};

use super::*;
use crate::planner::verify;

fn cube(id: &str, center: [f64; 3], half: f64, kind: &str) -> SceneObject {
    SceneObject {
        id: id.into(),
        name: id.replace('_', " "),
        kind: kind.into(),
        attributes: BTreeMap::new(),
        geometry: Geometry::Box {
            center,
            half_extents: [half; 3],
        },
    }
}

fn table_scene(obstacle_center: [f64; 3]) -> Scene {
    Scene {
        name: "panda:test".into(),
        domain: Domain::Panda,
        bounds: [[0.0, -0.75, 0.62], [0.9, 0.75, 1.22]],
        start: [0.307, 0.0, 1.087],
        dt: 0.05,
        horizon_steps: 64,
        objects: vec![
            cube("red_cube", [0.5, 0.2, 0.66], 0.04, "object"),
            cube("blue_cube", [0.45, -0.25, 0.66], 0.04, "object"),
            cube("far_cube", [1.6, 0.0, 0.66], 0.04, "object"),
            SceneObject {
                id: "grey_ball".into(),
                name: "grey ball".into(),
                kind: "obstacle".into(),
                attributes: BTreeMap::new(),
                geometry: Geometry::Sphere {
                    center: obstacle_center,
                    radius: 0.07,
                },
            },
        ],
        graph: None,
    }
}

fn reach(id: &str) -> Formula {
    Formula::prop("reach", id)
}

fn plan(scene: &Scene, formula: Formula) -> Result<Plan, PlanError> {
    GradientPlanner::default().plan(scene, &Spec::Stl(formula), &PlanOptions::default())
}

fn assert_verified(scene: &Scene, formula: Formula) -> Plan {
    let spec = Spec::Stl(formula);
    let plan = GradientPlanner::default()
        .plan(scene, &spec, &PlanOptions::default())
        .unwrap_or_else(|e| panic!("expected a plan: {e}"));
    assert!(
        plan.robustness >= PlanOptions::default().margin,
        "{}",
        plan.robustness
    );
    let again = verify(scene, &spec, &plan.trajectory).expect("verifies");
    assert_eq!(again, plan.robustness);
    let Trajectory::Metric(traj) = &plan.trajectory else {
        panic!("metric trajectory expected");
    };
    assert_eq!(traj.times.len(), 65);
    for q in &traj.configurations {
        for (j, v) in q.iter().enumerate() {
            assert!(*v >= crate::kinematics::Q_MIN[j] && *v <= crate::kinematics::Q_MAX[j]);
        }
    }
    for w in traj.configurations.windows(2) {
        for j in 0..DOF {
            assert!((w[1][j] - w[0][j]).abs() / 0.05 <= QD_MAX[j] + 1e-9);
        }
    }
    plan
}

#[test]
fn a_reachable_goal_in_the_second_half_is_planned_and_verified() {
    let scene = table_scene([0.3, -0.5, 1.0]);
    assert_verified(&scene, Formula::eventually(1.6, 3.2, reach("red_cube")));
}

#[test]
fn a_goal_out_of_reach_is_reported_infeasible() {
    let scene = table_scene([0.3, -0.5, 1.0]);
    let err = plan(&scene, Formula::eventually(0.0, 3.2, reach("far_cube"))).expect_err("too far");
    assert!(matches!(err, PlanError::Infeasible { .. }), "{err}");
}

#[test]
fn reach_avoid_keeps_the_tcp_out_of_an_obstacle_on_the_way() {
    let scene = table_scene([0.42, 0.1, 0.85]);
    let formula = Formula::and(vec![
        Formula::eventually(0.0, 3.2, reach("red_cube")),
        Formula::always(0.0, 3.2, Formula::prop("avoid", "grey_ball")),
    ]);
    let plan = assert_verified(&scene, formula);
    assert!(plan.stats.counters["min_obstacle_clearance_m"] >= 0.0);
}

#[test]
fn a_sequence_visits_the_goals_in_order() {
    let scene = table_scene([0.3, -0.5, 1.0]);
    let formula = Formula::eventually(
        0.0,
        3.2,
        Formula::and(vec![
            reach("red_cube"),
            Formula::eventually(0.0, 3.2, reach("blue_cube")),
        ]),
    );
    assert_verified(&scene, formula);
}

#[test]
fn an_until_holds_off_one_goal_until_the_other_is_reached() {
    let scene = table_scene([0.3, -0.5, 1.0]);
    let formula = Formula::and(vec![
        Formula::until(
            0.0,
            3.2,
            Formula::not(reach("blue_cube")),
            reach("red_cube"),
        ),
        Formula::eventually(0.0, 3.2, reach("blue_cube")),
    ]);
    assert_verified(&scene, formula);
}

#[test]
fn an_unknown_object_is_a_bad_spec() {
    let scene = table_scene([0.3, -0.5, 1.0]);
    let err = plan(&scene, Formula::eventually(0.0, 3.2, reach("ghost"))).expect_err("unknown");
    assert!(matches!(err, PlanError::BadSpec(_)), "{err}");
}

#[test]
fn the_start_configuration_puts_the_tcp_at_the_scene_start() {
    let kin = PandaKinematics::default();
    let q = start_configuration(&kin, [0.4, 0.1, 1.0]).expect("reachable start");
    let p = kin.tcp(&q);
    assert!((p[0] - 0.4).abs() + (p[1] - 0.1).abs() + (p[2] - 1.0).abs() < 1e-3);
}

#[test]
fn equal_seeds_give_equal_plans() {
    let scene = table_scene([0.3, -0.5, 1.0]);
    let f = Formula::eventually(1.0, 3.2, reach("blue_cube"));
    let a = plan(&scene, f.clone()).expect("plan");
    let b = plan(&scene, f).expect("plan");
    assert_eq!(a.trajectory, b.trajectory);
}

/// Generated tasks as the benchmark draws them: a `panda:SEED` scene and a TeLoGraF template
/// grounded on distinct random goals and obstacles of that scene.
pub(crate) fn generated_task(family: clarify_logic::templates::Family, seed: u64) -> (Scene, Spec) {
    use clarify_logic::templates::{TemplateConfig, ground_stl, sample_stl, stl_slots};
    use rand::seq::SliceRandom;
    let scene = clarify_scene::panda::generate(seed).expect("panda scene generates");
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let formula = sample_stl(family, &TemplateConfig::panda(), &mut rng).expect("template samples");
    let (goal_slots, obstacle_slots) = stl_slots(&formula);
    let mut goals: Vec<&str> = scene.goal_ids();
    let mut obstacles: Vec<&str> = scene.obstacle_ids();
    goals.shuffle(&mut rng);
    obstacles.shuffle(&mut rng);
    let map = goal_slots
        .iter()
        .zip(goals)
        .chain(obstacle_slots.iter().zip(obstacles))
        .map(|(s, id)| (s.clone(), id.to_string()))
        .collect();
    let spec = Spec::Stl(ground_stl(&formula, &map));
    (scene, spec)
}

/// Solve rate and time per family on generated tasks; run with
/// `cargo test --release -p clarify-plan generated_tasks -- --ignored --nocapture`.
#[test]
#[ignore = "measurement: about a minute in release"]
fn generated_tasks_are_mostly_solved() {
    use clarify_logic::templates::Family;
    let n: u64 = std::env::var("CLARIFY_TASKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40);
    let mut total = (0, 0);
    let families: Vec<Family> = match std::env::var("CLARIFY_FAMILIES") {
        Ok(v) => v.split(',').filter_map(|f| f.parse().ok()).collect(),
        Err(_) => Family::ALL.to_vec(),
    };
    for family in families {
        let mut times = Vec::new();
        let mut solved = 0;
        for seed in 0..n {
            let (scene, spec) = generated_task(family, seed);
            let t = Instant::now();
            let result =
                GradientPlanner::new(env_config()).plan(&scene, &spec, &PlanOptions::default());
            times.push(t.elapsed().as_secs_f64());
            match result {
                Ok(_) => solved += 1,
                Err(e) => eprintln!("{family:?} seed {seed}: {e}"),
            }
        }
        times.sort_by(f64::total_cmp);
        println!(
            "{:<10} solved {solved}/{n}  median {:.3} s  p90 {:.3} s  max {:.3} s",
            family.name(),
            times[times.len() / 2],
            times[times.len() * 9 / 10],
            times[times.len() - 1]
        );
        total.0 += solved;
        total.1 += n;
    }
    assert!(
        total.0 as f64 >= 0.95 * total.1 as f64,
        "solved {}/{}",
        total.0,
        total.1
    );
}

/// The default configuration, with overrides from `CLARIFY_TAU`, `CLARIFY_LR`, `CLARIFY_ITERS`
/// and `CLARIFY_STARTS` for tuning runs.
fn env_config() -> GradientConfig {
    let get = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    let mut c = GradientConfig::default();
    if let Some(v) = get("CLARIFY_TAU") {
        c.tau = v;
    }
    if let Some(v) = get("CLARIFY_LR") {
        c.learning_rate = v;
    }
    if let Some(v) = get("CLARIFY_ITERS") {
        c.iterations = v as usize;
    }
    if let Some(v) = get("CLARIFY_STARTS") {
        c.starts = v as usize;
    }
    if let Some(v) = get("CLARIFY_VEL") {
        c.velocity_fraction = v;
    }
    if let Some(v) = get("CLARIFY_DOWN") {
        c.weights.down = v;
    }
    if let Some(v) = get("CLARIFY_EXTRA") {
        c.target_extra = v;
    }
    c
}
