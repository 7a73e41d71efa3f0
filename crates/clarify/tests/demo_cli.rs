//! The README's first command and the benchmark harness, end to end through the binary.

use serde_json::Value;

mod common;
use common::{clarify, parse_json, stdout_of};

#[test]
fn demo_json_follows_the_command_line_contract() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("demo.svg");
    let out = clarify()
        .args([
            "demo", "--domain", "panda", "--seed", "1", "--json", "--svg",
        ])
        .arg(&svg)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "domain",
        "seed",
        "instruction",
        "spec",
        "truth",
        "success",
        "rounds",
        "dialogue",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["domain"], "panda");
    assert_eq!(v["seed"], 1);
    assert!(v["dialogue"].as_array().unwrap().len() == v["rounds"].as_u64().unwrap() as usize);
    let drawing = std::fs::read_to_string(&svg).unwrap();
    assert!(drawing.contains("<svg"));
}

#[test]
fn demo_is_deterministic_for_a_seed() {
    let run = || {
        let out = clarify()
            .args([
                "demo",
                "--domain",
                "city",
                "--seed",
                "2",
                "--json",
                "--svg",
                "/dev/null",
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        out.stdout
    };
    assert_eq!(run(), run());
}

#[test]
fn demo_rejects_an_unknown_domain_with_exit_2() {
    let out = clarify()
        .args(["demo", "--domain", "mars"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown domain"));
}

#[test]
fn a_small_bench_reports_every_domain_and_method() {
    let dir = tempfile::tempdir().unwrap();
    let out = clarify()
        .args([
            "bench",
            "--domain",
            "all",
            "--episodes",
            "1",
            "--budget",
            "2",
            "--methods",
            "bal,lm,lmp",
            "--json",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let domains = v["domains"].as_array().unwrap();
    assert_eq!(domains.len(), 4);
    for d in domains {
        let results = d["results"].as_array().unwrap();
        assert_eq!(results.len(), 3, "{d}");
        for r in results {
            for key in [
                "method",
                "episodes",
                "success_rate",
                "success_se",
                "rounds_mean",
                "rounds_se",
                "time_mean_s",
                "overhead_ms_per_round",
            ] {
                assert!(r.get(key).is_some(), "missing {key} in {r}");
            }
            assert_eq!(r["episodes"], 1);
        }
    }
    for f in ["results.json", "report.md", "success.svg", "pareto.svg"] {
        assert!(dir.path().join(f).exists(), "{f}");
    }
    assert_eq!(
        std::fs::read_dir(dir.path().join("episodes"))
            .unwrap()
            .count(),
        12
    );
}

#[test]
fn bench_merge_combines_shards() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let m = tempfile::tempdir().unwrap();
    for (shard, dir) in [("0/2", &a), ("1/2", &b)] {
        let out = clarify()
            .args([
                "bench",
                "--domain",
                "panda",
                "--episodes",
                "2",
                "--methods",
                "bal",
                "--json",
                "--shard",
                shard,
                "--out",
            ])
            .arg(dir.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let out = clarify()
        .args(["bench", "merge", "--json", "--out"])
        .arg(m.path())
        .arg(a.path())
        .arg(b.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["results"][0]["episodes"], 2);
}

#[test]
fn bench_rejects_a_bad_shard_with_exit_2() {
    let out = clarify()
        .args(["bench", "--shard", "3/2"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_rerun_reuses_the_task_the_first_run_stored() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().expect("a UTF-8 temporary path");
    let run = || {
        stdout_of(&[
            "bench",
            "--domain",
            "panda",
            "--episodes",
            "1",
            "--budget",
            "2",
            "--methods",
            "lm",
            "--json",
            "--out",
            out,
        ])
    };
    run();
    let task_file = dir.path().join("tasks").join("panda-single-0.json");
    let mut task: Value = parse_json(&std::fs::read(&task_file).unwrap());
    // Mark the stored task, drop the record, and run again: the new record must come from the
    // marked file, not from a fresh generation.
    task["seed"] = 424_242.into();
    std::fs::write(&task_file, task.to_string()).unwrap();
    let record = dir
        .path()
        .join("episodes")
        .join("panda-single-0-lm-approval.json");
    std::fs::remove_file(&record).unwrap();
    run();
    let rec: Value = parse_json(&std::fs::read(&record).unwrap());
    assert_eq!(rec["seed"], 424_242);
}
