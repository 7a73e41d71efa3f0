//! Speed of the grammar VAE: encode + decode of 512 formulas with each shipped model (the
//! target is ≤ 100 ms on 2 cores) and with a widened decoder, and one single-thread training
//! step (batch 64) of the small and paper configurations.

use clarify_vae::model::Tables;
use clarify_vae::objective::{ObjectiveSettings, elbo_gradient};
use clarify_vae::{ModelConfig, Vae, VaeDomain, corpus};
use criterion::{Criterion, criterion_group, criterion_main};

fn encode_decode_512(c: &mut Criterion) {
    let mut group = c.benchmark_group("encode+decode 512 points");
    group.sample_size(20);
    for domain in VaeDomain::ALL {
        let vae = match Vae::builtin(domain) {
            Ok(v) => v,
            Err(e) => panic!("built-in {} model: {e}", domain.name()),
        };
        let seqs = match corpus::derivations(domain, 512, 99) {
            Ok(s) => s,
            Err(e) => panic!("corpus: {e}"),
        };
        let slots = vae.grammar().spec().slots;
        let mu = vae.encode_tokens(&seqs);
        group.bench_function(domain.name(), |b| {
            b.iter(|| {
                let mu = vae.encode_tokens(&seqs);
                vae.decode_tokens(&mu, slots).map(|d| d.len())
            })
        });
        // The two halves on their own: a Bayesian-loop round decodes a whole pool but
        // encodes only the novel formulas.
        group.bench_function(format!("{} encode only", domain.name()), |b| {
            b.iter(|| vae.encode_tokens(&seqs).len())
        });
        group.bench_function(format!("{} decode only", domain.name()), |b| {
            b.iter(|| vae.decode_tokens(&mu, slots).map(|d| d.len()))
        });
    }
    // What the `wide` configuration costs: the shipped panda model with its decoder widened to
    // 256 units (the same function, the wide model's arithmetic).
    let mut vae = match Vae::builtin(VaeDomain::Panda) {
        Ok(v) => v,
        Err(e) => panic!("built-in panda model: {e}"),
    };
    vae.widen_decoder(256, 1);
    let seqs = match corpus::derivations(VaeDomain::Panda, 512, 99) {
        Ok(s) => s,
        Err(e) => panic!("corpus: {e}"),
    };
    let slots = vae.grammar().spec().slots;
    group.bench_function("panda, decoder widened to 256", |b| {
        b.iter(|| {
            let mu = vae.encode_tokens(&seqs);
            vae.decode_tokens(&mu, slots).map(|d| d.len())
        })
    });
    group.finish();
}

fn training_step(c: &mut Criterion) {
    let domain = VaeDomain::Panda;
    let seqs = match corpus::derivations(domain, 64, 5) {
        Ok(s) => s,
        Err(e) => panic!("corpus: {e}"),
    };
    // Length 40 as in the reference measurement: truncation keeps the batch shape fixed.
    let seqs: Vec<Vec<usize>> = seqs
        .into_iter()
        .map(|s| s.into_iter().take(40).collect())
        .collect();
    let refs: Vec<&[usize]> = seqs.iter().map(Vec::as_slice).collect();
    let mut group = c.benchmark_group("train_step_b64_t40_1thread");
    group.sample_size(10);
    for name in ["small", "paper"] {
        let config =
            ModelConfig::named(name, domain.max_len()).unwrap_or_else(|| ModelConfig::small(96));
        let vae = Vae::new(config, domain.grammar(), 1);
        let tables = Tables::new(vae.grammar());
        let settings = ObjectiveSettings {
            beta: 1.0,
            free_bits: 0.1,
            seed: 1,
            threads: 1,
        };
        group.bench_function(name, |b| {
            b.iter(|| {
                elbo_gradient(vae.weights(), &tables, &refs, settings)
                    .1
                    .loss
            })
        });
    }
    group.finish();
}

criterion_group!(benches, encode_decode_512, training_step);
criterion_main!(benches);
