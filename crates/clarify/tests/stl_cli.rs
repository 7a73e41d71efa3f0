//! The `clarify stl` command-line contract (DESIGN §9): outputs, options and exit statuses.

use predicates::prelude::*;
use serde_json::Value;

mod common;
use common::{clarify, json_of};

const RAMP: &str = "tests/data/ramp.csv";

fn json(args: &[&str]) -> Value {
    json_of(&[args, &["--json"]].concat())
}

#[test]
fn check_prints_the_canonical_form() {
    clarify()
        .args([
            "stl",
            "check",
            "--formula",
            "always[0:10](x>1 implies eventually[0,3] y<2)",
        ])
        .assert()
        .success()
        .stdout("G[0,10] ((x > 1.0) -> (F[0,3] (y < 2.0)))\n");
}

#[test]
fn check_of_a_bad_formula_exits_2_naming_the_column() {
    clarify()
        .args(["stl", "check", "--formula", "G[0,2] (x > )"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("column 13").and(predicate::str::contains("expected")));
}

#[test]
fn robustness_of_the_readme_command_is_the_window_minimum() {
    clarify()
        .args([
            "stl",
            "robustness",
            "--formula",
            "G[0,2] (x > 0)",
            "--signal",
            RAMP,
        ])
        .assert()
        .success()
        .stdout(
            predicate::str::contains("robustness 0.5")
                .and(predicate::str::contains("satisfied true")),
        );
}

#[test]
fn json_output_has_robustness_satisfied_and_the_trace_with_infinities_as_strings() {
    let v = json(&[
        "stl",
        "robustness",
        "--formula",
        "X (x > 0)",
        "--signal",
        RAMP,
        "--trace",
    ]);
    assert_eq!(v["robustness"], 2.0);
    assert_eq!(v["satisfied"], true);
    let trace = v["trace"].as_array().unwrap();
    assert_eq!(trace.len(), 4);
    assert_eq!(trace[2], serde_json::json!([2.0, -1.0]));
    assert_eq!(trace[3], serde_json::json!([3.0, "inf"]));
    assert!(v.get("eval_ms").is_none());
}

#[test]
fn at_until_end_and_next_options_change_the_result() {
    let at = json(&[
        "stl",
        "robustness",
        "--formula",
        "x > 0",
        "--signal",
        RAMP,
        "--at",
        "2",
    ]);
    assert_eq!(at["robustness"], 0.5);
    let strong = json(&[
        "stl",
        "robustness",
        "--formula",
        "X x > 0",
        "--signal",
        RAMP,
        "--at",
        "3",
        "--next",
        "strong",
    ]);
    assert_eq!(strong["robustness"], "-inf");
    assert_eq!(strong["satisfied"], false);
    // x = 1, 2, 0.5, -1: ψ = x < 0 first holds at t = 3, exactly where φ = x > 0 fails, so
    // only the strict reading (φ before the witness) credits that witness.
    let g = "x > 0 U[0,3] x < 0";
    assert_eq!(
        json(&["stl", "robustness", "--formula", g, "--signal", RAMP])["robustness"],
        -0.5
    );
    assert_eq!(
        json(&[
            "stl",
            "robustness",
            "--formula",
            g,
            "--signal",
            RAMP,
            "--until",
            "strict"
        ])["robustness"],
        0.5
    );
    clarify()
        .args([
            "stl",
            "robustness",
            "--formula",
            "F[0,5] x > 0",
            "--signal",
            RAMP,
            "--end",
            "strict",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("horizon").or(predicate::str::contains("looks 5")));
}

#[test]
fn timing_adds_eval_ms() {
    let v = json(&[
        "stl",
        "robustness",
        "--formula",
        "F x > 1",
        "--signal",
        RAMP,
        "--timing",
    ]);
    assert!(v["eval_ms"].as_f64().unwrap() >= 0.0);
}

#[test]
fn propositions_read_their_column_on_an_irregular_trace() {
    let v = json(&[
        "stl",
        "robustness",
        "--formula",
        "F[1,2] reach(cube)",
        "--signal",
        "tests/data/props.csv",
    ]);
    assert_eq!(v["robustness"], 0.25);
}

#[test]
fn bad_input_exits_2_with_the_place_named() {
    let cases: [(&[&str], &str); 5] = [
        (&["--formula", "G (x >", "--signal", RAMP], "column"),
        (&["--formula", "G (z > 0)", "--signal", RAMP], "`z`"),
        (
            &["--formula", "x > 0", "--signal", "tests/data/bad_time.csv"],
            "line 4",
        ),
        (
            &["--formula", "x > 0", "--signal", "tests/data/bad_cell.csv"],
            "line 3, column 2",
        ),
        (
            &["--formula", "x > 0", "--signal", RAMP, "--at", "0.5"],
            "not a sample time",
        ),
    ];
    for (args, needle) in cases {
        clarify()
            .arg("stl")
            .arg("robustness")
            .args(args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(needle));
    }
    clarify()
        .args([
            "stl",
            "robustness",
            "--formula",
            "x > 0",
            "--signal",
            "tests/data/missing.csv",
        ])
        .assert()
        .code(2);
}
