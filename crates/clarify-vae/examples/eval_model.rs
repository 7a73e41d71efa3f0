//! Runs the same evaluation as `clarify vae eval` without building the whole CLI:
//! `cargo run --release -p clarify-vae --example eval_model -- DOMAIN MODEL N`.

use std::path::PathBuf;

use clarify_vae::VaeDomain;
use clarify_vae::pipeline::run_eval;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(domain) = args.get(1).and_then(|d| VaeDomain::from_domain(d)) else {
        eprintln!("usage: eval_model DOMAIN MODEL N");
        std::process::exit(2);
    };
    let model = args.get(2).map(PathBuf::from);
    let n = args.get(3).and_then(|n| n.parse().ok()).unwrap_or(200);
    match run_eval(domain, model.as_deref(), n, 1) {
        Ok(r) => println!("{}", serde_json::to_string(&r).unwrap_or_default()),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
