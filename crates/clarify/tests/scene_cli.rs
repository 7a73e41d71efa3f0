//! `clarify scene show` against the command-line contract (DESIGN §9).

use serde_json::Value;

mod common;
use common::{clarify, json_of};

fn show_json(scene: &str) -> Value {
    json_of(&["scene", "show", "--scene", scene, "--json"])
}

#[test]
fn panda_json_lists_fourteen_objects_with_reach_and_avoid() {
    let v = show_json("panda:3");
    assert_eq!(v["name"], "panda:3");
    assert_eq!(v["domain"], "panda");
    let objects = v["objects"].as_array().expect("objects");
    assert_eq!(objects.len(), 14);
    for o in objects {
        for key in ["id", "name", "kind", "attributes"] {
            assert!(o.get(key).is_some(), "object lacks {key}");
        }
    }
    let props: Vec<&str> = v["propositions"]
        .as_array()
        .expect("propositions")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert_eq!(props.len(), 28);
    assert!(props.iter().any(|p| p.starts_with("reach(")));
    assert!(props.iter().any(|p| p.starts_with("avoid(")));
}

#[test]
fn city_propositions_are_shown_as_at_and_carry_the_odbl_notice() {
    let v = show_json("city:boston");
    let props = v["propositions"].as_array().expect("propositions");
    assert!(!props.is_empty() && props.len() <= 40);
    assert!(
        props
            .iter()
            .all(|p| p.as_str().is_some_and(|s| s.starts_with("at(")))
    );
    assert!(
        v["attribution"]
            .as_str()
            .is_some_and(|s| s.contains("OpenStreetMap"))
    );
    let text = clarify()
        .args(["scene", "show", "--scene", "city:boston"])
        .output()
        .expect("runs");
    assert!(String::from_utf8_lossy(&text.stdout).contains("ODbL"));
}

#[test]
fn sites_show_at_and_avoid_propositions() {
    for name in ["school", "factory"] {
        let v = show_json(name);
        let props: Vec<&str> = v["propositions"]
            .as_array()
            .expect("propositions")
            .iter()
            .filter_map(Value::as_str)
            .collect();
        assert!(props.iter().any(|p| p.starts_with("at(")), "{name}");
        assert!(props.iter().any(|p| p.starts_with("avoid(")), "{name}");
        assert!(props.iter().all(|p| !p.starts_with("reach(")), "{name}");
    }
}

#[test]
fn svg_is_written_for_every_domain() {
    let dir = tempfile::tempdir().expect("tempdir");
    for name in ["panda", "city:auckland", "school", "factory"] {
        let path = dir.path().join(format!("{}.svg", name.replace(':', "_")));
        clarify()
            .args(["scene", "show", "--scene", name, "--svg"])
            .arg(&path)
            .assert()
            .success();
        let svg = std::fs::read_to_string(&path).expect("svg written");
        assert!(svg.starts_with("<svg") && svg.contains("</svg>"), "{name}");
    }
}

#[test]
fn a_scene_file_round_trips_through_task_generate_output() {
    let out = clarify()
        .args([
            "task", "generate", "--domain", "school", "--seed", "4", "--json",
        ])
        .output()
        .expect("runs");
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).expect("json");
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("scene.json");
    std::fs::write(&path, v["scene"].to_string()).expect("write");
    let shown = show_json(path.to_str().expect("utf-8 path"));
    assert_eq!(shown["name"], "school");
}

#[test]
fn unknown_scenes_and_bad_files_exit_with_status_two_naming_the_problem() {
    let out = clarify()
        .args(["scene", "show", "--scene", "moonbase"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("moonbase"));

    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("broken.json");
    std::fs::write(
        &path,
        r#"{"name": "x", "domain": "panda", "bounds": [[0,0,0],[1,1,1]], "start": [0,0,0],
            "dt": 0.05, "horizon_steps": 64, "objects": [], "graph": null, "colour": "red"}"#,
    )
    .expect("write");
    let out = clarify()
        .args(["scene", "show", "--scene"])
        .arg(&path)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("broken.json") && err.contains("colour"),
        "{err}"
    );
}
