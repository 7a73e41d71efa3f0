//! Fast batched inference: encoding to latent means and masked decoding of many points at
//! once, on one thread each (the `Vae` methods split a batch across both cores).
//!
//! These compute the same functions as the training-time passes (`encoder_forward`,
//! `decode_masked`), which stay as the by-definition reference: the tests check the two agree
//! (means to 1e-5, decoded derivations token for token). The speed comes from skipping the
//! backward caches, tables for the first layers' input projections, GEMMs over only the live
//! rows, logits over only the top non-terminal's productions, and vectorisable activations.

mod decode;
mod encode;

pub use decode::decode_batch;
pub use encode::encode_means;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decoder::{Choice, decode_masked};
    use crate::encoder::{Batch, encoder_forward};
    use crate::model::{ModelConfig, Weights};
    use clarify_logic::grammar::Grammar;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn deep_tiny(max_len: usize) -> ModelConfig {
        ModelConfig {
            enc_layers: 2,
            dec_layers: 2,
            ..ModelConfig::tiny(max_len)
        }
    }

    fn random_points(n: usize, d: usize, seed: u64) -> Vec<f32> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n * d).map(|_| rng.gen_range(-3.0..3.0)).collect()
    }

    #[test]
    fn batched_means_match_the_training_encoder_one_derivation_at_a_time() {
        let unpooled = ModelConfig {
            pooled: false,
            ..ModelConfig::tiny(40)
        };
        for config in [ModelConfig::tiny(40), deep_tiny(40), unpooled] {
            let grammar = Grammar::ltl_city();
            let w = Weights::init(&config, grammar.len(), 3);
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let seqs: Vec<Vec<usize>> = (0..30)
                .map(|_| {
                    let len = rng.gen_range(1..40);
                    (0..len).map(|_| rng.gen_range(0..grammar.len())).collect()
                })
                .collect();
            let refs: Vec<&[usize]> = seqs.iter().map(Vec::as_slice).collect();
            let fast = encode_means(&w, &refs);
            let d = config.latent;
            for (i, s) in refs.iter().enumerate() {
                let (post, _) = encoder_forward(&w, &Batch::new(&[s], grammar.pad()));
                for (a, b) in fast[i * d..(i + 1) * d].iter().zip(&post.mu) {
                    assert!((a - b).abs() < 1e-5, "row {i}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn batched_decoding_matches_the_reference_decoder_greedy_and_sampled() {
        for grammar in [Grammar::stl_panda(), Grammar::ltl_city()] {
            let wide = ModelConfig {
                dec_hidden: Some(40),
                ..deep_tiny(30)
            };
            for config in [ModelConfig::tiny(30), deep_tiny(30), wide] {
                let w = Weights::init(&config, grammar.len(), 8);
                let d = config.latent;
                let z = random_points(60, d, 9);
                for (i, zi) in z.chunks_exact(d).enumerate() {
                    let want = decode_masked::<ChaCha8Rng>(&w, &grammar, zi, 30, 4, Choice::Argmax);
                    let got = decode_batch::<ChaCha8Rng>(&w, &grammar, zi, 30, 4, Choice::Argmax);
                    assert_eq!(got, want, "point {i}");
                }
                let greedy = decode_batch::<ChaCha8Rng>(&w, &grammar, &z, 30, 4, Choice::Argmax);
                let one_by_one: Vec<Vec<usize>> = z
                    .chunks_exact(d)
                    .flat_map(|zi| {
                        decode_masked::<ChaCha8Rng>(&w, &grammar, zi, 30, 4, Choice::Argmax)
                    })
                    .collect();
                assert_eq!(greedy, one_by_one);
                let mut r1 = ChaCha8Rng::seed_from_u64(4);
                let mut r2 = ChaCha8Rng::seed_from_u64(4);
                let want = decode_masked(&w, &grammar, &z, 30, 4, Choice::Gumbel(&mut r1));
                let got = decode_batch(&w, &grammar, &z, 30, 4, Choice::Gumbel(&mut r2));
                assert_eq!(got, want);
            }
        }
    }
}
