//! Training the tiny configuration from scratch: the loss must fall and reconstruction rise.

use clarify_vae::train::reconstruction;
use clarify_vae::{ModelConfig, TrainOptions, Vae, VaeDomain, corpus, train};

#[test]
fn tiny_model_learns_city_formulas_in_a_few_hundred_steps() {
    let domain = VaeDomain::City;
    let data = corpus::derivations(domain, 1500, 1).unwrap();
    let heldout = corpus::derivations(domain, 200, 2).unwrap();
    let mut vae = Vae::new(ModelConfig::tiny(domain.max_len()), domain.grammar(), 1);
    let before = reconstruction(&vae, &heldout);
    let opts = TrainOptions {
        steps: 300,
        batch: 32,
        lr: 3e-3,
        eval_every: 100,
        eval_size: 200,
        free_bits: 2.0,
        ..TrainOptions::default()
    };
    let report = train(&mut vae, &data, &heldout, &opts);
    let first = &report.curve[0];
    let last = report.curve.last().unwrap();
    eprintln!("{report:?}");
    assert!(
        last.recon < 0.6 * first.recon,
        "recon {} -> {}",
        first.recon,
        last.recon
    );
    let after = reconstruction(&vae, &heldout);
    assert!(
        after.token_exact > before.token_exact + 0.2,
        "token-exact {} -> {}",
        before.token_exact,
        after.token_exact
    );
}
