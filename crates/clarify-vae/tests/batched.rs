//! The fast batched encoder and decoder behind `Vae` agree with the reference passes, run one
//! point at a time, for every shipped model.

use clarify_vae::decoder::{Choice, decode_masked, decoder_forward};
use clarify_vae::encoder::{Batch, encoder_forward};
use clarify_vae::{Vae, VaeDomain, corpus};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn batched_decoding_of_200_prior_points_equals_one_at_a_time_reference_decoding() {
    for domain in VaeDomain::ALL {
        let vae = Vae::builtin(domain).unwrap();
        let points = vae.prior_points(200, 17);
        // A scene with fewer propositions than slots exercises the slot mask as well.
        for slots in [vae.grammar().spec().slots, 3] {
            let batched = vae.decode_tokens(&points, slots).unwrap();
            for (i, p) in points.iter().enumerate() {
                let z: Vec<f32> = p.iter().map(|&x| x as f32).collect();
                let reference = decode_masked::<ChaCha8Rng>(
                    vae.weights(),
                    vae.grammar(),
                    &z,
                    vae.config().max_len,
                    slots,
                    Choice::Argmax,
                );
                assert_eq!(batched[i], reference[0], "{} point {i}", domain.name());
            }
        }
    }
}

#[test]
fn batched_means_of_200_formulas_equal_one_at_a_time_reference_encoding() {
    for domain in VaeDomain::ALL {
        let vae = Vae::builtin(domain).unwrap();
        let seqs = corpus::derivations(domain, 200, 23).unwrap();
        let batched = vae.encode_tokens(&seqs);
        let pad = vae.grammar().pad();
        for (i, s) in seqs.iter().enumerate() {
            let (post, _) = encoder_forward(vae.weights(), &Batch::new(&[s.as_slice()], pad));
            for (a, b) in batched[i].iter().zip(&post.mu) {
                let tol = 1e-5 * (1.0 + b.abs() as f64);
                assert!(
                    (a - f64::from(*b)).abs() < tol,
                    "{} formula {i}",
                    domain.name()
                );
            }
        }
    }
}

#[test]
fn gumbel_sampling_draws_the_same_derivations_as_the_reference_decoder() {
    for domain in VaeDomain::ALL {
        let vae = Vae::builtin(domain).unwrap();
        let points = vae.prior_points(200, 5);
        let slots = vae.grammar().spec().slots;
        let got = vae.sample_tokens(&points, slots, 11).unwrap();
        // `sample_tokens` splits the batch into two halves, half i drawing from seed ^ (i << 40).
        let mut want = Vec::new();
        for (i, half) in points.chunks(points.len().div_ceil(2)).enumerate() {
            let z: Vec<f32> = half.iter().flatten().map(|&x| x as f32).collect();
            let mut rng = ChaCha8Rng::seed_from_u64(11 ^ ((i as u64) << 40));
            want.extend(decode_masked(
                vae.weights(),
                vae.grammar(),
                &z,
                vae.config().max_len,
                slots,
                Choice::Gumbel(&mut rng),
            ));
        }
        assert_eq!(got, want, "{}", domain.name());
    }
}

#[test]
fn widening_a_final_state_model_to_the_pooled_read_out_keeps_its_encoding() {
    let vae = Vae::builtin(VaeDomain::City).unwrap();
    let seqs = corpus::derivations(VaeDomain::City, 50, 29).unwrap();
    let mut wide = vae.clone();
    wide.widen_to_pooled();
    assert!(wide.config().pooled);
    let h = vae.config().hidden;
    assert_eq!(wide.weights().mu.0.cols, 4 * h);
    let (before, after) = (vae.encode_tokens(&seqs), wide.encode_tokens(&seqs));
    for (a, b) in before.iter().zip(&after) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-6, "{x} vs {y}");
        }
    }
    // Widening twice changes nothing more.
    let mut again = wide.clone();
    again.widen_to_pooled();
    assert_eq!(again.weights(), wide.weights());
}

#[test]
fn widening_the_decoder_keeps_every_decoded_point_and_its_teacher_forced_logits() {
    let vae = Vae::builtin(VaeDomain::Panda).unwrap();
    let mut wide = vae.clone();
    wide.widen_decoder(256, 3);
    assert_eq!(wide.config().decoder_hidden(), 256);
    assert_eq!(wide.weights().dec[0].hidden(), 256);
    let points = vae.prior_points(100, 13);
    let slots = vae.grammar().spec().slots;
    assert_eq!(
        vae.decode_tokens(&points, slots).unwrap(),
        wide.decode_tokens(&points, slots).unwrap()
    );
    let seqs = corpus::derivations(VaeDomain::Panda, 20, 31).unwrap();
    let refs: Vec<&[usize]> = seqs.iter().map(Vec::as_slice).collect();
    let batch = Batch::new(&refs, vae.grammar().pad());
    let (post, _) = encoder_forward(vae.weights(), &batch);
    let (before, _) = decoder_forward(vae.weights(), &batch, &post.mu);
    let (after, _) = decoder_forward(wide.weights(), &batch, &post.mu);
    for (x, y) in before.iter().zip(&after) {
        assert!((x - y).abs() < 1e-4 * (1.0 + x.abs()), "{x} vs {y}");
    }
    // Widening to the same width or narrower changes nothing.
    let mut again = wide.clone();
    again.widen_decoder(128, 5);
    assert_eq!(again.weights(), wide.weights());
}
