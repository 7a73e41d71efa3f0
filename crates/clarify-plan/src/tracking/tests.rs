//! Closed-loop checks: tracking on open floor, the deadlock case, and seeded runs in the sites.

use std::collections::BTreeMap;
use std::time::Duration;

use clarify_logic::Spec;
use clarify_logic::stl::Formula;
use clarify_scene::{Domain, Geometry, Scene, SceneObject};

use super::mpc::{Mpc, MpcConfig};
use super::unicycle::{Input, State};
use super::*;
use crate::milp::MilpPlanner;
use crate::planner::{PlanOptions, Planner};

fn open_floor(objects: Vec<SceneObject>) -> Scene {
    Scene {
        name: "open".into(),
        domain: Domain::School,
        bounds: [[-2.0, -5.0, 0.0], [12.0, 5.0, 0.0]],
        start: [0.0, 0.0, 0.0],
        dt: 1.0,
        horizon_steps: 20,
        objects,
        graph: None,
    }
}

fn block(id: &str, cx: f64, cy: f64, half: f64) -> SceneObject {
    SceneObject {
        id: id.into(),
        name: id.into(),
        kind: "hazard".into(),
        attributes: BTreeMap::new(),
        geometry: Geometry::Box {
            center: [cx, cy, 0.0],
            half_extents: [half, half, 0.5],
        },
    }
}

fn goal(id: &str, cx: f64, cy: f64) -> SceneObject {
    SceneObject {
        id: id.into(),
        name: id.into(),
        kind: "room".into(),
        attributes: BTreeMap::new(),
        geometry: Geometry::Polygon {
            vertices: vec![
                [cx - 0.5, cy - 0.5],
                [cx + 0.5, cy - 0.5],
                [cx + 0.5, cy + 0.5],
                [cx - 0.5, cy + 0.5],
            ],
        },
    }
}

/// A straight line from (0, 0) to (8, 0) in 10 s.
fn straight_plan() -> MetricTrajectory {
    MetricTrajectory {
        times: (0..=10).map(f64::from).collect(),
        positions: (0..=10).map(|k| [0.8 * f64::from(k), 0.0, 0.0]).collect(),
        configurations: vec![],
    }
}

fn reach_goal() -> Spec {
    Spec::Stl(Formula::eventually(0.0, 20.0, Formula::prop("at", "goal")))
}

#[test]
fn a_straight_plan_on_open_floor_is_tracked_closely() {
    let scene = open_floor(vec![goal("goal", 8.0, 0.0)]);
    let run = execute(
        &scene,
        &reach_goal(),
        &straight_plan(),
        &ExecuteOptions::default(),
    )
    .expect("runs");
    assert_eq!(run.report.collisions, 0);
    assert!(run.report.tracking_error_mean < 0.2, "{:?}", run.report);
    assert!(run.report.final_error < 0.1, "{:?}", run.report);
    assert!(run.report.satisfied, "{:?}", run.report);
}

#[test]
fn a_plain_cbf_deadlocks_in_front_of_an_obstacle_and_circulation_gets_past() {
    // The plan runs straight through a 1 m block: the textbook CBF deadlock.
    let scene = open_floor(vec![goal("goal", 8.0, 0.0), block("block", 4.0, 0.0, 0.5)]);
    let mut plain = ExecuteOptions::default();
    plain.cbf.circulation_gain = 0.0;
    let stuck = execute(&scene, &reach_goal(), &straight_plan(), &plain).expect("runs");
    assert_eq!(stuck.report.collisions, 0, "{:?}", stuck.report);
    assert!(
        stuck.report.final_error > 2.0,
        "plain CBF should stall: {:?}",
        stuck.report
    );
    let run = execute(
        &scene,
        &reach_goal(),
        &straight_plan(),
        &ExecuteOptions::default(),
    )
    .expect("runs");
    assert_eq!(run.report.collisions, 0, "{:?}", run.report);
    assert!(run.report.min_clearance > 0.0);
    assert!(run.report.circulation_steps > 0);
    assert!(
        run.report.final_error < 0.2,
        "circulation should pass: {:?}",
        run.report
    );
    assert!(run.report.satisfied, "{:?}", run.report);
}

#[test]
fn a_milp_plan_around_a_zone_executes_without_collision_under_noise() {
    let scene = open_floor(vec![goal("goal", 8.0, 0.0), block("block", 4.0, 0.0, 1.0)]);
    let spec = Spec::Stl(Formula::and(vec![
        Formula::eventually(0.0, 18.0, Formula::prop("at", "goal")),
        Formula::always(0.0, 20.0, Formula::prop("avoid", "block")),
    ]));
    let options = PlanOptions {
        margin: 0.1,
        time_limit: Duration::from_secs(10),
        ..PlanOptions::default()
    };
    let plan = MilpPlanner::new()
        .plan(&scene, &spec, &options)
        .expect("feasible");
    let Trajectory::Metric(waypoints) = &plan.trajectory else {
        panic!("metric plan expected");
    };
    for seed in 0..5 {
        let run = execute(&scene, &spec, waypoints, &ExecuteOptions::noisy(seed)).expect("runs");
        assert_eq!(run.report.collisions, 0, "seed {seed}: {:?}", run.report);
        assert!(
            run.report.min_clearance > 0.0,
            "seed {seed}: {:?}",
            run.report
        );
    }
}

#[test]
fn an_ltl_spec_is_refused() {
    let scene = open_floor(vec![]);
    let spec = Spec::Ltl(clarify_logic::ltl::Ltl::True);
    let err =
        execute(&scene, &spec, &straight_plan(), &ExecuteOptions::default()).expect_err("ltl");
    assert!(matches!(err, TrackingError::Spec(_)));
}

/// One seeded site task: a random free start within 9 m of a random place, reach the place
/// within 25 s and avoid a random keep-out zone (the robot keeps out of every wall and
/// keep-out zone anyway). Starts are drawn near the goal so each MILP stays small.
fn site_task(scene: &Scene, seed: u64) -> (Scene, Spec) {
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let goals = scene.goal_ids();
    let zones = scene.obstacle_ids();
    let walls = keep_out_set(scene, &Formula::True).expect("keep-out set");
    let [lo, hi] = scene.bounds;
    loop {
        let g = goals[rng.gen_range(0..goals.len())];
        let z = zones[rng.gen_range(0..zones.len())];
        let centre = match &scene.object(g).expect("goal exists").geometry {
            Geometry::Polygon { vertices } => {
                let n = vertices.len() as f64;
                [
                    vertices.iter().map(|v| v[0]).sum::<f64>() / n,
                    vertices.iter().map(|v| v[1]).sum::<f64>() / n,
                ]
            }
            Geometry::Box { center, .. } | Geometry::Sphere { center, .. } => {
                [center[0], center[1]]
            }
            Geometry::Node { position, .. } => *position,
        };
        let p = [rng.gen_range(lo[0]..hi[0]), rng.gen_range(lo[1]..hi[1])];
        let near = (p[0] - centre[0]).hypot(p[1] - centre[1]) < 9.0;
        let free = walls.iter().all(|o| o.distance(p).0 > 0.8);
        if near && free {
            let mut task_scene = scene.clone();
            task_scene.start = [p[0], p[1], 0.0];
            let spec = Spec::Stl(Formula::and(vec![
                Formula::eventually(0.0, 25.0, Formula::prop("at", g)),
                Formula::always(0.0, 25.0, Formula::prop("avoid", z)),
            ]));
            return (task_scene, spec);
        }
    }
}

/// Site totals over seeded runs.
#[derive(Debug, Default)]
struct SiteTotals {
    executed: usize,
    not_planned: usize,
    collisions: usize,
    unsatisfied: usize,
    min_clearance: f64,
    tracking_error_mean: f64,
    tracking_error_max: f64,
    /// Wall time of every planning call in ms, planned or not, sorted.
    plan_ms: Vec<f64>,
    execute_s: f64,
}

impl SiteTotals {
    /// The `q`-quantile of the planning times (nearest rank).
    fn plan_quantile(&self, q: f64) -> f64 {
        let n = self.plan_ms.len();
        if n == 0 {
            return f64::NAN;
        }
        self.plan_ms[((q * n as f64).ceil() as usize).clamp(1, n) - 1]
    }

    fn summary(&self, name: &str) -> String {
        format!(
            "{name}: planned {}/{} | plan ms median {:.0} p90 {:.0} max {:.0} | collisions {} \
             | min clearance {:.3} m | tracking error mean {:.3} m max {:.3} m | executed path \
             violates spec in {} | execution {:.1} s total",
            self.executed,
            self.executed + self.not_planned,
            self.plan_quantile(0.5),
            self.plan_quantile(0.9),
            self.plan_quantile(1.0),
            self.collisions,
            self.min_clearance,
            self.tracking_error_mean,
            self.tracking_error_max,
            self.unsatisfied,
            self.execute_s,
        )
    }
}

/// Plans and executes `runs` seeded tasks in `scene` (noisy actuation, perturbed heading).
fn site_runs(scene: &Scene, runs: u64, time_limit: Duration) -> SiteTotals {
    let options = PlanOptions {
        margin: 0.1,
        time_limit,
        ..PlanOptions::default()
    };
    let mut totals = SiteTotals {
        min_clearance: f64::INFINITY,
        ..SiteTotals::default()
    };
    let mut error_sum = 0.0;
    for seed in 0..runs {
        let (task_scene, spec) = site_task(scene, seed);
        let started = std::time::Instant::now();
        let planned = MilpPlanner::new().plan(&task_scene, &spec, &options);
        totals.plan_ms.push(started.elapsed().as_secs_f64() * 1e3);
        let Ok(plan) = planned else {
            totals.not_planned += 1;
            continue;
        };
        let Trajectory::Metric(waypoints) = &plan.trajectory else {
            panic!("metric plan expected");
        };
        let run =
            execute(&task_scene, &spec, waypoints, &ExecuteOptions::noisy(seed)).expect("runs");
        totals.executed += 1;
        totals.collisions += run.report.collisions;
        totals.unsatisfied += usize::from(!run.report.satisfied);
        totals.min_clearance = totals.min_clearance.min(run.report.min_clearance);
        error_sum += run.report.tracking_error_mean;
        totals.tracking_error_max = totals.tracking_error_max.max(run.report.tracking_error_max);
        totals.execute_s += run.report.wall_ms / 1e3;
    }
    totals.tracking_error_mean = error_sum / totals.executed.max(1) as f64;
    totals.plan_ms.sort_by(f64::total_cmp);
    totals
}

fn assert_site_is_safe(name: &str, runs: u64, time_limit: Duration) {
    let scene = clarify_scene::load(name).expect("built-in site loads");
    let totals = site_runs(&scene, runs, time_limit);
    eprintln!("{}", totals.summary(name));
    assert_eq!(totals.collisions, 0, "{totals:?}");
    // Route guidance plans every feasible task of this generator well inside the limit.
    assert!(
        totals.executed * 10 >= runs as usize * 9,
        "too few tasks planned: {totals:?}"
    );
}

#[test]
fn twenty_seeded_school_runs_never_collide() {
    assert_site_is_safe("school", 20, Duration::from_secs(5));
}

#[test]
fn twenty_seeded_factory_runs_never_collide() {
    assert_site_is_safe("factory", 20, Duration::from_secs(5));
}

/// The full acceptance run (route-guided planning keeps it to a few minutes per site):
/// `cargo test --release -p clarify-plan hundred -- --ignored --nocapture`.
#[test]
#[ignore]
fn a_hundred_seeded_school_runs_never_collide() {
    assert_site_is_safe("school", 100, Duration::from_secs(5));
}

/// See [`a_hundred_seeded_school_runs_never_collide`].
#[test]
#[ignore]
fn a_hundred_seeded_factory_runs_never_collide() {
    assert_site_is_safe("factory", 100, Duration::from_secs(5));
}

#[test]
fn the_tracker_turns_smoothly_towards_a_reference_behind_its_shoulder() {
    // The reference runs off 70° to the robot's left (a corridor turn after a door), so the
    // heading passes ±π. With the linearisation about wrapped headings the tracker answered
    // with ω = ±1 on alternate steps here and drove straight on (17 of 98 school runs stuck).
    let config = MpcConfig::default();
    let mut mpc = Mpc::new(config);
    let mut s = State {
        x: 0.0,
        y: 0.0,
        theta: 2.32,
    };
    let mut last = Input { v: 0.6, omega: 0.0 };
    let mut omegas = Vec::new();
    let reference = |t: f64| [-0.59 - 0.8 * t, -0.29];
    for k in 0..60 {
        let t = k as f64 * config.dt;
        let refs: Vec<[f64; 2]> = (1..=config.horizon)
            .map(|i| reference(t + i as f64 * config.dt))
            .collect();
        let u = mpc.control(s, last, &refs).expect("the QP solves");
        omegas.push(u.omega);
        s = s.step(u, config.dt);
        last = u;
    }
    let sign_changes = omegas[..10]
        .windows(2)
        .filter(|w| w[0] * w[1] < -0.25)
        .count();
    assert_eq!(sign_changes, 0, "turn rates {omegas:?}");
    assert!(omegas[..5].iter().all(|&w| w > 0.0), "{omegas:?}");
    let end = reference(6.0);
    let error = (s.x - end[0]).hypot(s.y - end[1]);
    assert!(
        error < 0.6,
        "{error} m behind after 6 s, turn rates {omegas:?}"
    );
}

#[test]
fn the_circulation_bias_leaves_a_turn_on_the_spot_alone() {
    use super::cbf::{CbfConfig, CbfFilter};
    use super::obstacles::{Obstacle, Shape};
    // A wall 0.3 m beyond the disc, half a radian off the heading; the tracker stands still
    // and turns (its look-ahead point then swings sideways, partly towards the wall).
    let wall = Obstacle {
        id: "wall".into(),
        shape: Shape::Disc {
            center: [1.2, 0.0],
            radius: 0.5,
        },
    };
    let mut filter = CbfFilter::new(CbfConfig::default());
    let s = State {
        x: 0.0,
        y: 0.0,
        theta: 0.5,
    };
    let turn = Input {
        v: 0.0,
        omega: -1.0,
    };
    let out = filter.filter(s, turn, std::slice::from_ref(&wall));
    assert!(!out.circulating, "{out:?}");
    assert!((out.input.omega + 1.0).abs() < 1e-3, "{out:?}");
    // Driving into it is what the bias is for.
    let drive = Input { v: 0.8, omega: 0.0 };
    assert!(filter.filter(s, drive, &[wall]).circulating);
}
