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
    /// Hidden width of the decoder's GRU layers when it differs from H: the decoder, not the
    /// encoder, is what limits exact reconstruction of the small models (see models/README).
    /// Checkpoints written before this option have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dec_hidden: Option<usize>,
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
            dec_hidden: None,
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
            dec_hidden: None,
        }
    }

    /// The small configuration with a decoder GRU of width 256: more decoder capacity for
    /// exact reconstruction at some cost in decoding speed.
    pub fn wide(max_len: usize) -> Self {
        ModelConfig {
            dec_hidden: Some(256),
            ..Self::small(max_len)
        }
    }

    /// Hidden width of the decoder's GRU layers.
    pub fn decoder_hidden(&self) -> usize {
        self.dec_hidden.unwrap_or(self.hidden)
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
            dec_hidden: None,
        }
    }

    /// A named configuration: `paper`, `small`, `wide` or `tiny`.
    pub fn named(name: &str, max_len: usize) -> Option<Self> {
        match name {
            "paper" => Some(Self::paper(max_len)),
            "small" => Some(Self::small(max_len)),
            "wide" => Some(Self::wide(max_len)),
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
        let hd = config.decoder_hidden();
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
            .map(|l| GruWeights::init(if l == 0 { e + d } else { hd }, hd, &mut rng))
            .collect();
        Weights {
            enc_embed: Mat::uniform(vocab, e, 0.5, &mut rng),
            enc,
            mu: (Mat::uniform(d, read, head, &mut rng), Mat::zeros(1, d)),
            logvar: (Mat::uniform(d, read, head, &mut rng), Mat::zeros(1, d)),
            dec_embed: Mat::uniform(vocab + 1, e, 0.5, &mut rng),
            dec_init: (
                Mat::uniform(config.dec_layers * hd, d, 1.0 / (d as f32).sqrt(), &mut rng),
                Mat::zeros(1, config.dec_layers * hd),
            ),
            dec,
            out: (
                Mat::uniform(vocab, hd, 1.0 / (hd as f32).sqrt(), &mut rng),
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

    /// Widens every decoder GRU layer to `hidden` units without changing what the model
    /// computes: the old units never read the new ones and the output reads them at zero
    /// weight, while the new units start from fresh seeded weights (all-zero new units would
    /// be a saddle point that training never leaves). Does nothing unless `hidden` is wider.
    pub fn widen_decoder(&mut self, hidden: usize, seed: u64) {
        let old = self.dec.first().map_or(0, GruWeights::hidden);
        if hidden <= old {
            return;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let layers = self.dec.len();
        for (l, g) in self.dec.iter_mut().enumerate() {
            let input = if l == 0 { g.w_ih.cols } else { hidden };
            let fresh = GruWeights::init(input, hidden, &mut rng);
            *g = GruWeights {
                w_ih: spread_rows(&g.w_ih, &fresh.w_ih, 3, old, hidden),
                w_hh: spread_rows(&g.w_hh, &fresh.w_hh, 3, old, hidden),
                b_ih: spread_cols(&g.b_ih, &fresh.b_ih, 3, old, hidden),
                b_hh: spread_cols(&g.b_hh, &fresh.b_hh, 3, old, hidden),
            };
        }
        let d = self.dec_init.0.cols;
        let fresh = Mat::uniform(layers * hidden, d, 1.0 / (d as f32).sqrt(), &mut rng);
        self.dec_init.0 = spread_rows(&self.dec_init.0, &fresh, layers, old, hidden);
        let zeros = Mat::zeros(1, layers * hidden);
        self.dec_init.1 = spread_cols(&self.dec_init.1, &zeros, layers, old, hidden);
        let zeros = Mat::zeros(self.out.0.rows, hidden);
        self.out.0 = spread_cols(&self.out.0, &zeros, 1, old, hidden);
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

/// `blocks` row blocks of `old` (each `old_h` rows) spread to blocks of `new_h` rows: the
/// old rows keep their entries (zero in any new columns), the added rows come from `fresh`,
/// which has the widened shape.
fn spread_rows(old: &Mat, fresh: &Mat, blocks: usize, old_h: usize, new_h: usize) -> Mat {
    let mut out = fresh.clone();
    for b in 0..blocks {
        for i in 0..old_h {
            let dst = &mut out.data[(b * new_h + i) * out.cols..(b * new_h + i + 1) * out.cols];
            let src = &old.data[(b * old_h + i) * old.cols..(b * old_h + i + 1) * old.cols];
            dst[..old.cols].copy_from_slice(src);
            dst[old.cols..].iter_mut().for_each(|x| *x = 0.0);
        }
    }
    out
}

/// `blocks` column blocks of `old` (each `old_h` wide) spread to blocks `new_h` wide: the old
/// columns keep their entries, the added ones come from `fresh`, which has the widened shape.
fn spread_cols(old: &Mat, fresh: &Mat, blocks: usize, old_h: usize, new_h: usize) -> Mat {
    let mut out = fresh.clone();
    for r in 0..old.rows {
        for b in 0..blocks {
            let dst = r * out.cols + b * new_h;
            let src = r * old.cols + b * old_h;
            out.data[dst..dst + old_h].copy_from_slice(&old.data[src..src + old_h]);
        }
    }
    out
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

    #[test]
    fn a_widened_decoder_has_the_shapes_of_a_fresh_wide_one_and_keeps_the_old_entries() {
        let mut config = ModelConfig::tiny(20);
        config.dec_layers = 2;
        let mut w = Weights::init(&config, 30, 4);
        let before = w.clone();
        w.widen_decoder(48, 9);
        let wide = Weights::init(
            &ModelConfig {
                dec_hidden: Some(48),
                ..config
            },
            30,
            4,
        );
        let shapes = |w: &Weights| -> Vec<(usize, usize)> {
            w.named().iter().map(|(_, m)| (m.rows, m.cols)).collect()
        };
        assert_eq!(shapes(&w), shapes(&wide));
        let (old, new) = (&before.dec[1].w_hh, &w.dec[1].w_hh);
        for gate in 0..3 {
            for i in 0..32 {
                let o = &old.data[(gate * 32 + i) * 32..(gate * 32 + i + 1) * 32];
                let n = &new.data[(gate * 48 + i) * 48..(gate * 48 + i + 1) * 48];
                assert_eq!(&n[..32], o);
                assert!(n[32..].iter().all(|&x| x == 0.0));
            }
        }
        assert!(
            w.out
                .0
                .data
                .chunks_exact(48)
                .all(|r| r[32..].iter().all(|&x| x == 0.0))
        );
        assert!(
            w.dec[0].w_ih.data[3 * 32 * w.dec[0].w_ih.cols..]
                .iter()
                .any(|&x| x != 0.0)
        );
    }
}
