//! `clarify task generate` against the command-line contract (DESIGN §9).

use serde_json::Value;

mod common;
use common::{clarify, parse_json, stdout_of};

fn generate(args: &[&str]) -> (Value, Vec<u8>) {
    let stdout = stdout_of(&[&["task", "generate", "--json"], args].concat());
    (parse_json(&stdout), stdout)
}

#[test]
fn the_json_has_every_contract_field_for_every_domain() {
    for domain in ["panda", "city", "school", "factory"] {
        let (v, _) = generate(&["--domain", domain, "--seed", "7"]);
        assert_eq!(v["domain"], domain);
        assert_eq!(v["seed"], 7);
        for key in ["family", "scene", "spec", "instruction", "hidden"] {
            assert!(v.get(key).is_some(), "{domain}: missing {key}");
        }
        assert!(v["scene"]["objects"].is_array());
        assert!(!v["instruction"].as_str().unwrap_or("").is_empty());
        assert!(!v["hidden"].as_array().expect("hidden list").is_empty());
    }
}

#[test]
fn the_same_seed_prints_the_same_bytes() {
    let (_, a) = generate(&["--domain", "panda", "--family", "multi", "--seed", "11"]);
    let (_, b) = generate(&["--domain", "panda", "--family", "multi", "--seed", "11"]);
    assert_eq!(a, b);
    let (_, c) = generate(&["--domain", "panda", "--family", "multi", "--seed", "12"]);
    assert_ne!(a, c);
}

#[test]
fn the_family_flag_is_honoured_and_the_spec_parses() {
    for family in ["single", "multi", "sequential", "partial"] {
        let (v, _) = generate(&["--domain", "factory", "--family", family, "--seed", "3"]);
        assert_eq!(v["family"], family);
        let spec = v["spec"].as_str().expect("spec text");
        clarify_logic::stl::parse(spec).expect("φ* parses");
    }
    let (v, _) = generate(&["--domain", "city", "--family", "sequential", "--seed", "3"]);
    clarify_logic::ltl::parse(v["spec"].as_str().expect("spec")).expect("LTL φ* parses");
}

#[test]
fn bad_domain_or_family_exits_with_status_two() {
    for args in [
        vec!["--domain", "mars", "--seed", "1"],
        vec!["--domain", "panda", "--family", "zigzag", "--seed", "1"],
    ] {
        let out = clarify()
            .args(["task", "generate"])
            .args(&args)
            .output()
            .expect("runs");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
    }
}

#[test]
fn a_reader_that_goes_away_ends_the_command_without_a_panic() {
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("clarify"))
        .args([
            "task", "generate", "--domain", "panda", "--seed", "0", "--json",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Close the read end before the command writes: its write meets a closed pipe.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
}
