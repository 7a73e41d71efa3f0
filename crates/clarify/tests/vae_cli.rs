//! `clarify vae train` / `clarify vae eval` against the command-line contract (DESIGN §9).

use predicates::str::contains;

mod common;
use common::{clarify, json_of};

#[test]
fn train_then_eval_a_tiny_city_model_reports_the_contract_fields() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("city.safetensors");
    let out = clarify()
        .args([
            "vae", "train", "--domain", "city", "--config", "tiny", "--steps", "40",
        ])
        .args([
            "--corpus",
            "400",
            "--heldout",
            "50",
            "--eval-every",
            "20",
            "--json",
            "--out",
        ])
        .arg(&model)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let train: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(train["domain"], "city");
    assert!(model.exists());
    assert!(model.with_extension("svg").exists());

    let out = clarify()
        .args([
            "vae", "eval", "--domain", "city", "--n", "60", "--json", "--model",
        ])
        .arg(&model)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let eval: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(eval["n"], 60);
    assert_eq!(eval["validity"], 1.0);
    let exact = eval["token_exact"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&exact));
    // Every formula not reconstructed exactly has exactly one first error.
    let first: f64 = eval["first_error"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["share"].as_f64().unwrap())
        .sum();
    let formula_exact = eval["formula_exact"].as_f64().unwrap();
    let refined = eval["refined_token_exact"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&refined), "{refined}");
    let kl = eval["kl_per_dim"].as_array().unwrap();
    assert_eq!(kl.len(), 16);
    assert!(kl.iter().all(|k| k.as_f64().unwrap() >= 0.0), "{kl:?}");
    assert!(
        (first + formula_exact - 1.0).abs() < 1e-9,
        "first errors {first} + exact {formula_exact}"
    );

    // The same checkpoint against another domain's grammar is refused with a clear message.
    clarify()
        .args(["vae", "eval", "--domain", "panda", "--n", "5", "--model"])
        .arg(&model)
        .assert()
        .code(2)
        .stderr(contains("grammar"));
}

#[test]
fn an_unknown_domain_is_bad_input() {
    clarify()
        .args(["vae", "eval", "--domain", "mars"])
        .assert()
        .code(2)
        .stderr(contains("--domain"));
}

#[test]
fn continuing_a_final_state_checkpoint_adds_the_pooled_read_out() {
    continue_the_shipped_city_model("small");
}

#[test]
fn continuing_a_small_checkpoint_with_the_wide_configuration_widens_its_decoder() {
    continue_the_shipped_city_model("wide");
}

/// Continues the shipped city model under `config` at a vanishing learning rate and checks
/// that the widened model reconstructs exactly as before.
fn continue_the_shipped_city_model(config_name: &str) {
    // The shipped city model predates the pooled read-out; `--init` widens it at zero weight,
    // so the continued model starts from the same reconstructions.
    let shipped =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/city.safetensors");
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("city.safetensors");
    let path = |p: &std::path::Path| p.to_str().expect("a UTF-8 temporary path").to_string();
    let (shipped_arg, model_arg) = (path(&shipped), path(&model));
    json_of(&[
        "vae",
        "train",
        "--domain",
        "city",
        "--config",
        config_name,
        "--steps",
        "2",
        "--corpus",
        "200",
        "--heldout",
        "100",
        "--eval-every",
        "1",
        "--lr",
        "1e-9",
        "--warmup",
        "0",
        "--free-bits",
        "6",
        "--json",
        "--init",
        &shipped_arg,
        "--out",
        &model_arg,
    ]);
    let bytes = std::fs::read(&model).unwrap();
    let meta = clarify_vae::checkpoint::metadata(&bytes).unwrap();
    let config: serde_json::Value = serde_json::from_str(&meta["config"]).unwrap();
    assert_eq!(config["pooled"], true, "{config}");
    if config_name == "wide" {
        assert_eq!(config["dec_hidden"], 256, "{config}");
    }
    let eval = |model: &str| {
        let v = json_of(&[
            "vae", "eval", "--domain", "city", "--n", "100", "--json", "--model", model,
        ]);
        v["token_exact"].as_f64().unwrap()
    };
    // A vanishing learning rate leaves the widened model where the shipped one was.
    let (before, after) = (eval(&shipped_arg), eval(&model_arg));
    assert!((before - after).abs() < 1e-9, "{before} vs {after}");
}
