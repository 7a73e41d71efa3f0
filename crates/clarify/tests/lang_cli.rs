//! `clarify lang propose` against the command-line contract (DESIGN §9).

use serde_json::Value;

mod common;
use common::{clarify, json_of};

fn propose(scene: &str, instruction: &str) -> Value {
    json_of(&[
        "lang",
        "propose",
        "--scene",
        scene,
        "--instruction",
        instruction,
        "--json",
    ])
}

fn specs(v: &Value) -> Vec<(String, f64)> {
    v["candidates"]
        .as_array()
        .expect("candidates")
        .iter()
        .map(|c| {
            (
                c["spec"].as_str().expect("spec text").to_string(),
                c["prior"].as_f64().expect("numeric prior"),
            )
        })
        .collect()
}

#[test]
fn city_commands_written_by_people_give_sequence_and_avoidance_candidates() {
    let v = propose(
        "city:boston",
        "go to Panera Bread and then the supermarket, but never pass Citibank",
    );
    let c = specs(&v);
    assert!(!c.is_empty());
    let best = &c[0].0;
    assert!(best.contains("panera_bread"), "{best}");
    assert!(best.contains("!citibank"), "{best}");
    assert!(best.contains("F (panera_bread &"), "a sequence: {best}");
}

#[test]
fn panda_candidates_are_sorted_by_prior_in_the_unit_interval() {
    let v = propose("panda:3", "carefully touch the cube");
    let c = specs(&v);
    assert!(c.len() >= 2);
    assert!(c.windows(2).all(|w| w[0].1 >= w[1].1));
    assert!(
        c.iter()
            .all(|(s, p)| (0.0..=1.0).contains(p) && s.contains("reach("))
    );
}

#[test]
fn an_unknown_scene_is_bad_input() {
    let out = clarify()
        .args([
            "lang",
            "propose",
            "--scene",
            "nowhere:1",
            "--instruction",
            "go",
        ])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn an_unknown_language_backend_is_bad_input() {
    let out = clarify()
        .args([
            "lang",
            "propose",
            "--scene",
            "school",
            "--instruction",
            "go to the lab",
            "--language",
            "nope",
        ])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--language"));
}
