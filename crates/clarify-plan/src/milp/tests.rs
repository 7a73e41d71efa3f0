//! Hand-made specs with known answers; every plan comes back through `Plan::verified`.

use std::collections::BTreeMap;
use std::time::Duration;

use clarify_logic::Spec;
use clarify_logic::stl::{CmpOp, Expr, Formula, Predicate};
use clarify_scene::{Domain, Geometry, Scene, SceneObject};

use super::*;
use crate::planner::{PlanError, PlanOptions, Planner, Trajectory, verify};

fn square(id: &str, kind: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> SceneObject {
    SceneObject {
        id: id.into(),
        name: id.into(),
        kind: kind.into(),
        attributes: BTreeMap::new(),
        geometry: Geometry::Polygon {
            vertices: vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
        },
    }
}

/// A 10 m × 10 m floor: goal rooms `a` (top left) and `b` (top right), a pillar in the middle.
fn floor() -> Scene {
    Scene {
        name: "floor".into(),
        domain: Domain::School,
        bounds: [[0.0, 0.0, 0.0], [10.0, 10.0, 0.0]],
        start: [1.0, 1.0, 0.0],
        dt: 1.0,
        horizon_steps: 30,
        objects: vec![
            square("a", "room", 0.5, 7.5, 2.5, 9.5),
            square("b", "room", 7.5, 7.5, 9.5, 9.5),
            square("pillar", "people_zone", 3.0, 3.0, 6.0, 6.0),
        ],
        graph: None,
    }
}

fn at(id: &str) -> Formula {
    Formula::prop("at", id)
}

fn plan(spec: Formula) -> Result<crate::planner::Plan, PlanError> {
    let options = PlanOptions {
        margin: 0.05,
        time_limit: Duration::from_secs(20),
        ..PlanOptions::default()
    };
    MilpPlanner::new().plan(&floor(), &Spec::Stl(spec), &options)
}

fn positions(p: &crate::planner::Plan) -> Vec<[f64; 3]> {
    match &p.trajectory {
        Trajectory::Metric(m) => m.positions.clone(),
        Trajectory::Graph(_) => panic!("milp returned a graph path"),
    }
}

fn inside(p: [f64; 3], x0: f64, y0: f64, x1: f64, y1: f64) -> bool {
    p[0] >= x0 && p[0] <= x1 && p[1] >= y0 && p[1] <= y1
}

#[test]
fn a_reachable_goal_is_planned_and_verified() {
    let spec = Formula::eventually(0.0, 15.0, at("b"));
    let p = plan(spec.clone()).expect("b is 11.3 m away, 12 m of travel fit in 15 s");
    assert!(p.robustness >= 0.05 - 1e-6, "robustness {}", p.robustness);
    let r = verify(&floor(), &Spec::Stl(spec), &p.trajectory).expect("verifies");
    assert_eq!(r, p.robustness);
    assert!(positions(&p).iter().any(|q| inside(*q, 7.5, 7.5, 9.5, 9.5)));
}

#[test]
fn an_unreachable_goal_is_infeasible() {
    // 0.8 m/s for 5 s covers 4 m; room b is more than 9 m away.
    let err = plan(Formula::eventually(0.0, 5.0, at("b"))).expect_err("too far");
    assert!(matches!(err, PlanError::Infeasible { .. }), "{err}");
}

#[test]
fn reach_avoid_keeps_the_disc_out_of_the_zone() {
    let spec = Formula::and(vec![
        Formula::eventually(0.0, 20.0, at("b")),
        Formula::always(0.0, 30.0, Formula::prop("avoid", "pillar")),
    ]);
    let p = plan(spec).expect("feasible around the pillar");
    for q in positions(&p) {
        let inflated = inside(
            q,
            3.0 - GO2_RADIUS,
            3.0 - GO2_RADIUS,
            6.0 + GO2_RADIUS,
            6.0 + GO2_RADIUS,
        );
        assert!(!inflated, "sample {q:?} puts the 0.40 m disc in the pillar");
    }
    let avoid = Spec::Stl(Formula::always(0.0, 30.0, Formula::prop("avoid", "pillar")));
    let r = verify(&floor(), &avoid, &p.trajectory).expect("verifies");
    assert!(r >= GO2_RADIUS, "avoid robustness includes the disc: {r}");
}

#[test]
fn a_sequence_visits_a_before_b() {
    let spec = Formula::eventually(
        0.0,
        30.0,
        Formula::and(vec![at("a"), Formula::eventually(0.0, 30.0, at("b"))]),
    );
    let p = plan(spec).expect("a then b fits in 30 s");
    let pos = positions(&p);
    let first_a = pos
        .iter()
        .position(|q| inside(*q, 0.5, 7.5, 2.5, 9.5))
        .expect("visits a");
    assert!(
        pos[first_a..]
            .iter()
            .any(|q| inside(*q, 7.5, 7.5, 9.5, 9.5)),
        "b after a"
    );
}

#[test]
fn until_holds_the_invariant_up_to_the_switch() {
    // Stay in the bottom half (y ≤ 5) until reaching b is impossible (b is at y ≥ 7.5), so
    // ask for the left strip instead: x ≤ 3 until a is reached.
    let left = Formula::Pred(Predicate {
        lhs: Expr::Var("x".into()),
        op: CmpOp::Le,
        rhs: Expr::Num(3.0),
    });
    let spec = Formula::until(0.0, 20.0, left, at("a"));
    let p = plan(spec).expect("a is straight up the left strip");
    let pos = positions(&p);
    let reach = pos
        .iter()
        .position(|q| inside(*q, 0.5, 7.5, 2.5, 9.5))
        .expect("reaches a");
    assert!(pos[..=reach].iter().all(|q| q[0] <= 3.0 + 1e-9));
}

#[test]
fn an_until_that_contradicts_its_goal_is_infeasible() {
    let low = Formula::Pred(Predicate {
        lhs: Expr::Var("y".into()),
        op: CmpOp::Le,
        rhs: Expr::Num(5.0),
    });
    let err = plan(Formula::until(0.0, 20.0, low, at("b"))).expect_err("b lies above y = 5");
    assert!(matches!(err, PlanError::Infeasible { .. }), "{err}");
}

#[test]
fn asking_for_the_best_margin_does_not_lower_robustness() {
    let spec = Formula::eventually(0.0, 20.0, at("a"));
    let first = plan(spec.clone()).expect("feasible");
    let options = PlanOptions {
        margin: 0.05,
        best_margin: true,
        time_limit: Duration::from_secs(20),
        ..PlanOptions::default()
    };
    let best = MilpPlanner::new()
        .plan(&floor(), &Spec::Stl(spec), &options)
        .expect("feasible");
    assert!(best.robustness >= first.robustness - 1e-9);
    // The room is 2 m wide, so the best depth is 1 m; bisection gets within its tolerance.
    assert!(best.robustness > 0.9, "best margin {}", best.robustness);
}

#[test]
fn an_unknown_object_is_a_bad_spec() {
    let err = plan(Formula::eventually(0.0, 5.0, at("ghost"))).expect_err("no ghost");
    assert!(
        matches!(err, PlanError::BadSpec(ref m) if m.contains("ghost")),
        "{err}"
    );
}

#[test]
fn a_nonlinear_predicate_is_unsupported() {
    let xy = Formula::Pred(Predicate {
        lhs: Expr::Mul(
            Box::new(Expr::Var("x".into())),
            Box::new(Expr::Var("y".into())),
        ),
        op: CmpOp::Ge,
        rhs: Expr::Num(1.0),
    });
    let err = plan(xy).expect_err("x·y is not linear");
    assert!(matches!(err, PlanError::Unsupported(_)), "{err}");
}

#[test]
fn a_negated_eventually_forbids_the_room() {
    let spec = Formula::and(vec![
        Formula::not(Formula::eventually(0.0, 30.0, at("a"))),
        Formula::eventually(0.0, 30.0, at("b")),
    ]);
    let p = plan(spec).expect("b without a");
    assert!(
        positions(&p)
            .iter()
            .all(|q| !inside(*q, 0.5, 7.5, 2.5, 9.5))
    );
}

#[test]
fn the_stlpy_reach_avoid_benchmark_solves_at_t10() {
    let (scene, spec, config) = super::benchmark::stlpy_reach_avoid(10);
    let options = PlanOptions {
        margin: 0.1,
        ..PlanOptions::default()
    };
    let p = MilpPlanner::with_config(config)
        .plan(&scene, &Spec::Stl(spec), &options)
        .expect("stlpy's benchmark is feasible at T = 10");
    assert!(p.robustness >= 0.1 - 1e-6);
}

#[cfg(feature = "microlp")]
#[test]
fn the_pure_rust_back_end_plans_the_same_reach() {
    let mut config = MilpConfig::for_scene(&floor());
    config.backend = Backend::Microlp;
    config.objective = Objective::Feasibility;
    let p = MilpPlanner::with_config(config)
        .plan(
            &floor(),
            &Spec::Stl(Formula::eventually(0.0, 15.0, at("b"))),
            &PlanOptions::default(),
        )
        .expect("microlp solves it");
    assert!(p.robustness >= 0.0);
}

#[test]
fn site_at_propositions_ground_to_regions_inside_the_named_place() {
    use crate::milp::geometry::{Approx, region_of};
    for name in ["school", "factory"] {
        let scene = clarify_scene::load(name).expect("site loads");
        for id in scene.goal_ids() {
            let object = scene.object(id).expect("goal exists");
            let region = region_of(&object.geometry, 2, Approx::Inner).expect("region");
            let prop = clarify_logic::stl::Prop {
                name: "at".into(),
                args: vec![id.to_string()],
            };
            let [lo, hi] = scene.bounds;
            let mut inside = 0;
            for i in 0..=60 {
                for j in 0..=60 {
                    let p = [
                        lo[0] + (hi[0] - lo[0]) * f64::from(i) / 60.0,
                        lo[1] + (hi[1] - lo[1]) * f64::from(j) / 60.0,
                        0.0,
                    ];
                    let depth = region
                        .pieces
                        .iter()
                        .map(|q| q.depth(p))
                        .fold(f64::NEG_INFINITY, f64::max);
                    let exact = scene.proposition_robustness(&prop, p).expect("at(X)");
                    // Where the MILP counts at(X) as true (depth ≥ margin ≥ 0), the exact
                    // robustness is at least that depth: a MILP margin is a real margin.
                    assert!(
                        depth < 0.0 || exact >= depth - 1e-9,
                        "{name} at({id}) at {p:?}"
                    );
                    inside += usize::from(exact > 0.0 && depth < 0.0);
                }
            }
            // The inner approximation is exact for the sites' polygons: nothing inside the
            // place falls outside the MILP's region by more than the grid can show.
            assert_eq!(inside, 0, "{name}: at({id}) misses points inside the place");
        }
    }
}

/// The floor with a wall across it (gap on the right): a route to room `a` must go round it.
fn walled_floor() -> Scene {
    let mut scene = floor();
    scene.objects = vec![
        square("a", "room", 0.5, 7.5, 2.5, 9.5),
        square("wall", "wall", 0.0, 5.0, 8.5, 5.5),
    ];
    scene
}

#[test]
fn the_lazy_round_budget_is_a_work_limit_not_a_clock() {
    let scene = walled_floor();
    let config = MilpConfig {
        route_guide: false,
        ..MilpConfig::for_scene(&scene)
    };
    let planner = MilpPlanner::with_config(config);
    let spec = Spec::Stl(Formula::eventually(0.0, 30.0, at("a")));
    let options = |rounds| PlanOptions {
        time_limit: Duration::from_secs(30),
        max_iterations: rounds,
        ..PlanOptions::default()
    };
    let free = planner
        .plan(&scene, &spec, &options(None))
        .expect("the gap is 1.5 m wide");
    let used = free.stats.iterations;
    assert!(
        used >= 2,
        "the first solve ignores the wall, so a second round adds it"
    );
    let err = planner
        .plan(&scene, &spec, &options(Some(used as usize - 1)))
        .expect_err("one round short of what the spec needs");
    assert!(err.to_string().contains("lazy rounds"), "{err}");
    let enough = planner
        .plan(&scene, &spec, &options(Some(used as usize)))
        .expect("exactly the rounds it needs");
    assert_eq!(positions(&enough), positions(&free));
}

#[test]
fn a_site_plan_says_no_clock_ended_its_guide_and_repeats_exactly() {
    // The truth of a stored school benchmark task whose guide relaxation took seconds
    // when it was solved to optimality (two until windows and a stay); its first incumbent
    // comes long before the cap.
    let scene = clarify_scene::load("school").expect("school loads");
    let text = "((!at(office_priya_nair)) U[0,63] at(chemistry_lab)) \
                & ((!at(office_priya_nair)) U[0,63] at(restrooms)) \
                & (F[0,63] (G[0,4] at(office_priya_nair)))";
    let spec = Spec::Stl(clarify_logic::stl::parse(text).expect("spec parses"));
    let options = PlanOptions {
        time_limit: Duration::from_secs(20),
        ..PlanOptions::default()
    };
    let planner = MilpPlanner::new();
    let first = planner.plan(&scene, &spec, &options).expect("plannable");
    let counters = &first.stats.counters;
    assert_eq!(counters.get("route_guided"), Some(&1.0), "{counters:?}");
    assert_eq!(
        counters.get("relaxation_time_limited"),
        Some(&0.0),
        "{counters:?}"
    );
    let again = planner.plan(&scene, &spec, &options).expect("plannable");
    assert_eq!(positions(&again), positions(&first));
}
