//! The grammar VAE's configuration and weights: a BiLSTM encoder over production embeddings,
//! a 16-d Gaussian latent, and an autoregressive GRU decoder over productions.

use clarify_logic::grammar::Grammar;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::gru::GruWeights;
use crate::linalg::Mat;
use crate::lstm::LstmWeights;

/// Layer sizes of the VAE.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelConfig {
    /// Production embedding width E.
    pub embed: usize,
    /// Hidden width H of every recurrent layer.
    pub hidden: usize,
    /// Bidirectional LSTM layers in the encoder.
    pub enc_layers: usize,
    /// GRU layers in the decoder.
    pub dec_layers: usize,
    /// Latent dimension d.
    pub latent: usize,
    /// Longest derivation (productions) the model reads or writes.
    pub max_len: usize,
    /// Whether μ and log σ² also read the mean of the top encoder layer's states over the
    /// derivation, beside its final states: a bound in the middle of a long derivation then
    /// reaches the latent without surviving every later step. Checkpoints written before
    /// this option read as `false`.
    #[serde(default)]
    pub pooled: bool,
}

impl ModelConfig {
    /// The paper's layer sizes: 2-layer BiLSTM, 2-layer GRU, hidden 256, d = 16 (with our
    /// pooled read-out; set `pooled: false` for the paper's final-state one).
    pub fn paper(max_len: usize) -> Self {
        ModelConfig {
            embed: 64,
            hidden: 256,
            enc_layers: 2,
            dec_layers: 2,
            latent: 16,
            max_len,
            pooled: true,
        }
    }

    /// The CPU configuration the shipped models use: 1 + 1 layers, hidden 128, pooled read-out
    /// (the sites and city checkpoints predate it and say `pooled: false`).
    pub fn small(max_len: usize) -> Self {
        ModelConfig {
            embed: 64,
            hidden: 128,
            enc_layers: 1,
            dec_layers: 1,
            latent: 16,
            max_len,
            pooled: true,
        }
    }

    /// A tiny configuration for tests: hidden 32.
    pub fn tiny(max_len: usize) -> Self {
        ModelConfig {
            embed: 16,
            hidden: 32,
            enc_layers: 1,
            dec_layers: 1,
            latent: 16,
            max_len,
            pooled: true,
        }
    }

    /// A named configuration: `paper`, `small` or `tiny`.
    pub fn named(name: &str, max_len: usize) -> Option<Self> {
        match name {
            "paper" => Some(Self::paper(max_len)),
            "small" => Some(Self::small(max_len)),
            "tiny" => Some(Self::tiny(max_len)),
            _ => None,
        }
    }
}

/// Per-token grammar facts the model needs: the mask range of each token's left-hand side.
#[derive(Debug, Clone)]
pub struct Tables {
    /// Number of productions V.
    pub vocab: usize,
    /// The padding token.
    pub pad: usize,
    /// For each token, the contiguous token range of its left-hand side's productions.
    pub lhs_range: Vec<(usize, usize)>,
}

impl Tables {
    /// Builds the tables of a grammar.
    pub fn new(grammar: &Grammar) -> Self {
        let lhs_range = grammar
            .productions()
            .iter()
            .map(|p| {
                let r = grammar.allowed(p.lhs);
                (r.start, r.end)
            })
            .collect();
        Tables {
            vocab: grammar.len(),
            pad: grammar.pad(),
            lhs_range,
        }
    }
}

/// All trainable weights; also the shape of gradients and Adam moments.
#[derive(Debug, Clone, PartialEq)]
pub struct Weights {
    /// Encoder production embedding, V × E.
    pub enc_embed: Mat,
    /// Encoder layers, (forward, reverse) each.
    pub enc: Vec<(LstmWeights, LstmWeights)>,
    /// Latent mean head, d × 2H (d × 4H with the pooled read-out), and its bias.
    pub mu: (Mat, Mat),
    /// Latent log-variance head, shaped as the mean head, and its bias.
    pub logvar: (Mat, Mat),
    /// Decoder embedding of the previous production, (V + 1) × E (row V is the start token).
    pub dec_embed: Mat,
    /// Latent to initial decoder states, (layers·H) × d, and its bias.
    pub dec_init: (Mat, Mat),
    /// Decoder layers; the first reads [embedding, z].
    pub dec: Vec<GruWeights>,
    /// Output projection to production logits, V × H, and its bias.
    pub out: (Mat, Mat),
}

impl Weights {
    /// Fresh weights for a grammar of `vocab` productions, seeded.
    pub fn init(config: &ModelConfig, vocab: usize, seed: u64) -> Self {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let (e, h, d) = (config.embed, config.hidden, config.latent);
        let read = if config.pooled { 4 * h } else { 2 * h };
        let head = 1.0 / (read as f32).sqrt();
        let enc = (0..config.enc_layers)
            .map(|l| {
                let input = if l == 0 { e } else { 2 * h };
                (
                    LstmWeights::init(input, h, &mut rng),
                    LstmWeights::init(input, h, &mut rng),
                )
            })
            .collect();
        let dec = (0..config.dec_layers)
            .map(|l| GruWeights::init(if l == 0 { e + d } else { h }, h, &mut rng))
            .collect();
        Weights {
            enc_embed: Mat::uniform(vocab, e, 0.5, &mut rng),
            enc,
            mu: (Mat::uniform(d, read, head, &mut rng), Mat::zeros(1, d)),
            logvar: (Mat::uniform(d, read, head, &mut rng), Mat::zeros(1, d)),
            dec_embed: Mat::uniform(vocab + 1, e, 0.5, &mut rng),
            dec_init: (
                Mat::uniform(config.dec_layers * h, d, 1.0 / (d as f32).sqrt(), &mut rng),
                Mat::zeros(1, config.dec_layers * h),
            ),
            dec,
            out: (
                Mat::uniform(vocab, h, 1.0 / (h as f32).sqrt(), &mut rng),
                Mat::zeros(1, vocab),
            ),
        }
    }

    /// Adds the pooled read-out to weights trained without it, with zero weights on the
    /// pooled states, so the model computes exactly what it did and training can start
    /// using the new inputs from there. Does nothing when the read-out is already pooled.
    pub fn widen_to_pooled(&mut self) {
        let h = self.enc.first().map_or(0, |l| l.0.hidden());
        for head in [&mut self.mu.0, &mut self.logvar.0] {
            if head.cols != 2 * h {
                continue;
            }
            let mut wide = Mat::zeros(head.rows, 4 * h);
            for (new, old) in wide
                .data
                .chunks_exact_mut(4 * h)
                .zip(head.data.chunks_exact(2 * h))
            {
                new[..2 * h].copy_from_slice(old);
            }
            *head = wide;
        }
    }

    /// Zero weights of the same shapes.
    pub fn zeros_like(&self) -> Self {
        let mut z = self.clone();
        z.mats_mut().into_iter().for_each(Mat::clear);
        z
    }

    /// Every matrix with its checkpoint name (PyTorch-style), in a fixed order.
    pub fn named(&self) -> Vec<(String, &Mat)> {
        let mut out: Vec<(String, &Mat)> = vec![("enc.embed".into(), &self.enc_embed)];
        for (l, (f, r)) in self.enc.iter().enumerate() {
            for (suffix, w) in [("", f), ("_reverse", r)] {
                let [ih, hh, b] = w.mats();
                out.push((format!("enc.weight_ih_l{l}{suffix}"), ih));
                out.push((format!("enc.weight_hh_l{l}{suffix}"), hh));
                out.push((format!("enc.bias_l{l}{suffix}"), b));
            }
        }
        out.push(("enc.mu.weight".into(), &self.mu.0));
        out.push(("enc.mu.bias".into(), &self.mu.1));
        out.push(("enc.logvar.weight".into(), &self.logvar.0));
        out.push(("enc.logvar.bias".into(), &self.logvar.1));
        out.push(("dec.embed".into(), &self.dec_embed));
        out.push(("dec.init.weight".into(), &self.dec_init.0));
        out.push(("dec.init.bias".into(), &self.dec_init.1));
        for (l, g) in self.dec.iter().enumerate() {
            let [ih, hh, bi, bh] = g.mats();
            out.push((format!("dec.weight_ih_l{l}"), ih));
            out.push((format!("dec.weight_hh_l{l}"), hh));
            out.push((format!("dec.bias_ih_l{l}"), bi));
            out.push((format!("dec.bias_hh_l{l}"), bh));
        }
        out.push(("dec.out.weight".into(), &self.out.0));
        out.push(("dec.out.bias".into(), &self.out.1));
        out
    }

    /// Every matrix, mutably, in the order of [`Weights::named`].
    pub fn mats_mut(&mut self) -> Vec<&mut Mat> {
        let mut out: Vec<&mut Mat> = vec![&mut self.enc_embed];
        for (f, r) in &mut self.enc {
            out.extend(f.mats_mut());
            out.extend(r.mats_mut());
        }
        out.extend([
            &mut self.mu.0,
            &mut self.mu.1,
            &mut self.logvar.0,
            &mut self.logvar.1,
            &mut self.dec_embed,
            &mut self.dec_init.0,
            &mut self.dec_init.1,
        ]);
        for g in &mut self.dec {
            out.extend(g.mats_mut());
        }
        out.extend([&mut self.out.0, &mut self.out.1]);
        out
    }

    /// Number of trainable scalars.
    pub fn parameter_count(&self) -> usize {
        self.named().iter().map(|(_, m)| m.data.len()).sum()
    }

    /// Adds `other` into `self`, matrix by matrix (summing the gradients of batch shards).
    pub fn add_assign(&mut self, other: &Weights) {
        let theirs: Vec<&Mat> = other.named().into_iter().map(|(_, m)| m).collect();
        for (mine, theirs) in self.mats_mut().into_iter().zip(theirs) {
            mine.data
                .iter_mut()
                .zip(&theirs.data)
                .for_each(|(a, b)| *a += b);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_and_mutable_views_list_the_same_matrices() {
        let mut w = Weights::init(&ModelConfig::paper(40), 50, 1);
        let shapes: Vec<(usize, usize)> = w.named().iter().map(|(_, m)| (m.rows, m.cols)).collect();
        let shapes_mut: Vec<(usize, usize)> =
            w.mats_mut().iter().map(|m| (m.rows, m.cols)).collect();
        assert_eq!(shapes, shapes_mut);
        let names: std::collections::BTreeSet<String> =
            w.named().into_iter().map(|(n, _)| n).collect();
        assert_eq!(names.len(), shapes.len());
    }
}
