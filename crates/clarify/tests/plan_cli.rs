//! `clarify plan` against the command-line contract (DESIGN §9).

use predicates::prelude::*;

mod common;
use common::{clarify, parse_json};

/// The first goal object of the generated tabletop `panda:SEED`.
fn goal(seed: u64, k: usize) -> String {
    let scene = clarify_scene::panda::generate(seed).expect("scene generates");
    scene.goal_ids()[k].to_string()
}

#[test]
fn a_reachable_panda_goal_plans_with_the_gradient_planner_as_json() {
    let spec = format!("F[0,3] reach({})", goal(1, 0));
    let out = clarify()
        .args(["plan", "--scene", "panda:1", "--spec", &spec, "--json"])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = parse_json(&out.stdout);
    assert_eq!(v["feasible"], true);
    assert_eq!(v["planner"], "gradient");
    assert!(v["robustness"].as_f64().expect("finite robustness") >= 0.0);
    assert!(v["time_ms"].as_f64().expect("time") > 0.0);
    let traj = v["trajectory"].as_array().expect("trajectory array");
    assert_eq!(traj.len(), 65);
    assert_eq!(traj[0]["q"].as_array().map(Vec::len), Some(7));
    assert!(
        traj[64]["t"]
            .as_f64()
            .is_some_and(|t| (t - 3.2).abs() < 1e-9)
    );
}

#[test]
fn text_output_and_svg_drawing_show_the_plan() {
    let dir = tempfile::tempdir().expect("temp dir");
    let svg = dir.path().join("plan.svg");
    let spec = format!("F[1,3] reach({}) & G avoid({})", goal(2, 1), {
        let scene = clarify_scene::panda::generate(2).expect("scene");
        scene.obstacle_ids()[0].to_string()
    });
    clarify()
        .args(["plan", "--scene", "panda:2", "--spec", &spec, "--svg"])
        .arg(&svg)
        .assert()
        .success()
        .stdout(predicate::str::contains("feasible: yes"));
    let drawing = std::fs::read_to_string(&svg).expect("svg written");
    assert!(drawing.starts_with("<svg") && drawing.contains("side view"));
}

#[test]
fn two_goals_at_once_are_reported_infeasible_not_as_an_error() {
    let spec = format!("F[0,3] (reach({}) & reach({}))", goal(3, 0), goal(3, 1));
    let out = clarify()
        .args([
            "plan",
            "--scene",
            "panda:3",
            "--spec",
            &spec,
            "--json",
            "--time-limit",
            "3",
        ])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = parse_json(&out.stdout);
    assert_eq!(v["feasible"], false);
    assert_eq!(v["trajectory"], serde_json::json!([]));
    assert!(v["reason"].as_str().is_some_and(|r| !r.is_empty()));
}

#[test]
fn an_unknown_object_is_bad_input() {
    clarify()
        .args([
            "plan",
            "--scene",
            "panda:1",
            "--spec",
            "F[0,3] reach(unicorn)",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("unicorn"));
}

#[test]
fn a_malformed_formula_is_bad_input_naming_the_spec() {
    clarify()
        .args(["plan", "--scene", "panda:1", "--spec", "F[0,3 reach(x)"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--spec"));
}

#[test]
fn an_unknown_planner_is_bad_input() {
    clarify()
        .args([
            "plan",
            "--scene",
            "panda:1",
            "--spec",
            "true",
            "--planner",
            "simplex",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("simplex"));
}

#[test]
fn the_gradient_planner_refuses_a_go2_site() {
    clarify()
        .args([
            "plan",
            "--scene",
            "school",
            "--spec",
            "true",
            "--planner",
            "gradient",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("Panda"));
}

#[test]
fn execute_is_refused_outside_the_go2_sites() {
    let spec = format!("F[0,3] reach({})", goal(1, 0));
    clarify()
        .args(["plan", "--scene", "panda:1", "--spec", &spec, "--execute"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--execute"));
}

#[test]
fn a_city_visit_plans_on_the_landmark_graph_with_infinite_robustness() {
    let scene = clarify_scene::load("city:boston").expect("city map loads");
    let spec = format!("F {}", scene.goal_ids()[0]);
    let out = clarify()
        .args(["plan", "--scene", "city:boston", "--spec", &spec, "--json"])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = parse_json(&out.stdout);
    assert_eq!(v["planner"], "automaton");
    assert_eq!(v["robustness"], "inf");
    assert!(!v["trajectory"].as_array().expect("path").is_empty());
}
