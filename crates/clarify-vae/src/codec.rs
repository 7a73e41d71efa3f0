//! The public face of the VAE: a trained model over one grammar, and the same model bound to one
//! scene's proposition list (what the Bayesian loop's `LatentCodec` wraps).

use std::sync::Arc;

use clarify_logic::Spec;
use clarify_logic::grammar::{Grammar, GrammarError, Rule, Vocabulary};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

use crate::corpus::VaeDomain;
use crate::decoder::Choice;
use crate::inference::{decode_batch, encode_means};
use crate::model::{ModelConfig, Tables, Weights};

/// Why the VAE could not do what was asked.
#[derive(Debug, thiserror::Error)]
pub enum VaeError {
    /// A specification does not fit the grammar or the scene vocabulary.
    #[error("specification {index}: {source}")]
    Grammar {
        /// Which input.
        index: usize,
        /// The grammar's reason.
        source: GrammarError,
    },
    /// A derivation is longer than the model's max_len.
    #[error(
        "specification {index} needs {len} productions but the model reads at most {max}; simplify it"
    )]
    TooLong {
        /// Which input.
        index: usize,
        /// Its derivation length.
        len: usize,
        /// The model's max_len.
        max: usize,
    },
    /// A latent point has the wrong dimension.
    #[error("latent point {index} has {got} coordinates, the model's latent space has {want}")]
    Dimension {
        /// Which point.
        index: usize,
        /// Its length.
        got: usize,
        /// The latent dimension.
        want: usize,
    },
    /// The scene's proposition list does not bind this grammar.
    #[error("scene vocabulary: {0}")]
    Vocabulary(GrammarError),
    /// A checkpoint file could not be read, written or trusted.
    #[error("checkpoint {place}: {reason}")]
    Checkpoint {
        /// The file or the built-in model's name.
        place: String,
        /// What is wrong and what to do.
        reason: String,
    },
}

/// A grammar VAE: configuration, grammar and weights.
#[derive(Debug, Clone)]
pub struct Vae {
    pub(crate) config: ModelConfig,
    pub(crate) grammar: Grammar,
    pub(crate) tables: Tables,
    pub(crate) weights: Weights,
}

impl Vae {
    /// A freshly initialised (untrained) model, seeded.
    pub fn new(config: ModelConfig, grammar: Grammar, seed: u64) -> Self {
        let tables = Tables::new(&grammar);
        let weights = Weights::init(&config, tables.vocab, seed);
        Vae {
            config,
            grammar,
            tables,
            weights,
        }
    }

    /// The shipped model of a fragment, embedded in the binary (trained by `clarify vae train`;
    /// `models/README.md` has the exact commands).
    pub fn builtin(domain: VaeDomain) -> Result<Self, VaeError> {
        let bytes: &[u8] = match domain {
            VaeDomain::Panda => include_bytes!("../../../models/panda.safetensors"),
            VaeDomain::Sites => include_bytes!("../../../models/sites.safetensors"),
            VaeDomain::City => include_bytes!("../../../models/city.safetensors"),
        };
        Vae::from_bytes(
            bytes,
            domain.grammar(),
            &format!("built-in {} model", domain.name()),
        )
    }

    /// Adds the pooled read-out (zero weights on the pooled states) to a model trained
    /// without it, so `--init` can continue an older checkpoint with the new encoder: the
    /// widened model encodes every derivation exactly as before.
    pub fn widen_to_pooled(&mut self) {
        self.weights.widen_to_pooled();
        self.config.pooled = true;
    }

    /// Widens the decoder to `hidden` units without changing the model's function (see
    /// [`Weights::widen_decoder`]); the new units' weights are drawn from `seed`.
    pub fn widen_decoder(&mut self, hidden: usize, seed: u64) {
        if hidden > self.config.decoder_hidden() {
            self.weights.widen_decoder(hidden, seed);
            self.config.dec_hidden = Some(hidden);
        }
    }

    /// The model's layer sizes.
    pub fn config(&self) -> &ModelConfig {
        &self.config
    }

    /// The grammar it reads and writes.
    pub fn grammar(&self) -> &Grammar {
        &self.grammar
    }

    /// Latent dimension d.
    pub fn dim(&self) -> usize {
        self.config.latent
    }

    /// The weights (for training and checkpoints).
    pub fn weights(&self) -> &Weights {
        &self.weights
    }

    /// Latent means μ of derivations, one row of `dim()` per derivation: one batched pass per
    /// core, the derivations dealt to the two by length so both get a similar load.
    pub fn encode_tokens(&self, seqs: &[Vec<usize>]) -> Vec<Vec<f64>> {
        let mut order: Vec<usize> = (0..seqs.len()).collect();
        order.sort_by_key(|&i| seqs[i].len());
        let mut parts: Vec<Vec<usize>> = vec![Vec::new(), Vec::new()];
        for (k, &i) in order.iter().enumerate() {
            parts[k % 2].push(i);
        }
        parts.retain(|p| !p.is_empty());
        let means = crate::objective::run_parallel(&parts, |idx: &Vec<usize>| {
            let refs: Vec<&[usize]> = idx.iter().map(|&i| seqs[i].as_slice()).collect();
            encode_means(&self.weights, &refs)
        });
        let d = self.dim();
        let mut out = vec![Vec::new(); seqs.len()];
        for (idx, mu) in parts.iter().zip(means) {
            for (&i, row) in idx.iter().zip(mu.chunks_exact(d)) {
                out[i] = row.iter().map(|&x| f64::from(x)).collect();
            }
        }
        out
    }

    /// Greedy masked decoding of latent points into derivations that use only slots below
    /// `slots` (so each grounds in a scene with that many propositions).
    pub fn decode_tokens(
        &self,
        points: &[Vec<f64>],
        slots: usize,
    ) -> Result<Vec<Vec<usize>>, VaeError> {
        self.decode_with(points, slots, None)
    }

    /// Gumbel-max sampling of derivations around latent points (exploration), seeded.
    pub fn sample_tokens(
        &self,
        points: &[Vec<f64>],
        slots: usize,
        seed: u64,
    ) -> Result<Vec<Vec<usize>>, VaeError> {
        self.decode_with(points, slots, Some(seed))
    }

    /// `n` points from the latent prior N(0, I), seeded.
    pub fn prior_points(&self, n: usize, seed: u64) -> Vec<Vec<f64>> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                (0..self.dim())
                    .map(|_| StandardNormal.sample(&mut rng))
                    .collect()
            })
            .collect()
    }

    fn decode_with(
        &self,
        points: &[Vec<f64>],
        slots: usize,
        seed: Option<u64>,
    ) -> Result<Vec<Vec<usize>>, VaeError> {
        let d = self.dim();
        let mut z = Vec::with_capacity(points.len() * d);
        for (index, p) in points.iter().enumerate() {
            if p.len() != d {
                return Err(VaeError::Dimension {
                    index,
                    got: p.len(),
                    want: d,
                });
            }
            z.extend(p.iter().map(|&x| x as f32));
        }
        let limit = slots.min(self.grammar.spec().slots);
        let chunk = points.len().div_ceil(2).max(1);
        let parts: Vec<(usize, &[f32])> = z.chunks(chunk * d).enumerate().collect();
        let decoded = crate::objective::run_parallel(&parts, |(i, zs)| {
            let max_len = self.config.max_len;
            match seed {
                None => decode_batch::<rand_chacha::ChaCha8Rng>(
                    &self.weights,
                    &self.grammar,
                    zs,
                    max_len,
                    limit,
                    Choice::Argmax,
                ),
                Some(s) => {
                    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s ^ (*i as u64) << 40);
                    decode_batch(
                        &self.weights,
                        &self.grammar,
                        zs,
                        max_len,
                        limit,
                        Choice::Gumbel(&mut rng),
                    )
                }
            }
        });
        Ok(decoded.into_iter().flatten().collect())
    }
}

/// A latent point and the specification it decodes to (`None` if it does not ground).
pub type LatentSample = (Vec<f64>, Option<Spec>);

/// A VAE bound to one scene's ordered proposition list (`Scene::propositions()`): encodes and
/// decodes grounded specifications. Cheap to clone (the model is shared).
#[derive(Debug, Clone)]
pub struct SceneCodec {
    vae: Arc<Vae>,
    vocab: Vocabulary,
}

impl SceneCodec {
    /// Binds `vae`'s slots to `propositions` in order (`reach(cube_1)`, … or `at(cafe_2)`, …).
    pub fn new(vae: Arc<Vae>, propositions: &[String]) -> Result<Self, VaeError> {
        let vocab =
            Vocabulary::new(vae.grammar.logic(), propositions).map_err(VaeError::Vocabulary)?;
        if vocab.len() > vae.grammar.spec().slots {
            return Err(VaeError::Vocabulary(GrammarError::SlotOutOfRange {
                grammar: vae.grammar.name().to_string(),
                prop: vocab
                    .key(vae.grammar.spec().slots)
                    .unwrap_or("?")
                    .to_string(),
                slot: vae.grammar.spec().slots,
                slots: vae.grammar.spec().slots,
            }));
        }
        Ok(SceneCodec { vae, vocab })
    }

    /// Binds a scene-free vocabulary of abstract slots (tests, evaluation).
    pub fn synthetic(vae: Arc<Vae>) -> Self {
        let n = vae.grammar.spec().slots;
        let vocab = Vocabulary::synthetic(vae.grammar.logic(), n);
        SceneCodec { vae, vocab }
    }

    /// The model.
    pub fn vae(&self) -> &Vae {
        &self.vae
    }

    /// The scene's vocabulary.
    pub fn vocabulary(&self) -> &Vocabulary {
        &self.vocab
    }

    /// Latent dimension d.
    pub fn dim(&self) -> usize {
        self.vae.dim()
    }

    /// The derivation of a specification in this scene.
    pub fn tokens(&self, spec: &Spec) -> Result<Vec<usize>, GrammarError> {
        self.vae.grammar.encode(spec, &self.vocab)
    }

    /// Latent means of specifications (paper §III-C: candidates enter the latent space).
    pub fn encode(&self, specs: &[Spec]) -> Result<Vec<Vec<f64>>, VaeError> {
        let mut seqs = Vec::with_capacity(specs.len());
        for (index, spec) in specs.iter().enumerate() {
            let t = self
                .tokens(spec)
                .map_err(|source| VaeError::Grammar { index, source })?;
            if t.len() > self.vae.config.max_len {
                return Err(VaeError::TooLong {
                    index,
                    len: t.len(),
                    max: self.vae.config.max_len,
                });
            }
            seqs.push(t);
        }
        Ok(self.vae.encode_tokens(&seqs))
    }

    /// Greedy decoding of latent points into specifications grounded in this scene; `None`
    /// only where a derivation fails to build (never for a well-formed model).
    pub fn decode(&self, points: &[Vec<f64>]) -> Result<Vec<Option<Spec>>, VaeError> {
        let toks = self.vae.decode_tokens(points, self.vocab.len())?;
        Ok(self.specs(&toks))
    }

    /// Gumbel-sampled specifications around latent points, seeded (exploration).
    pub fn sample_near(
        &self,
        points: &[Vec<f64>],
        seed: u64,
    ) -> Result<Vec<Option<Spec>>, VaeError> {
        let toks = self.vae.sample_tokens(points, self.vocab.len(), seed)?;
        Ok(self.specs(&toks))
    }

    /// `n` specifications decoded from the latent prior, with their latent points, seeded.
    pub fn sample_prior(&self, n: usize, seed: u64) -> Result<Vec<LatentSample>, VaeError> {
        let points = self.vae.prior_points(n, seed);
        let specs = self.decode(&points)?;
        Ok(points.into_iter().zip(specs).collect())
    }

    fn specs(&self, toks: &[Vec<usize>]) -> Vec<Option<Spec>> {
        toks.iter()
            .map(|t| self.vae.grammar.decode(t, &self.vocab).ok())
            .collect()
    }
}

/// Whether a token is a slot at or beyond `limit` (masked out when decoding for a scene).
pub(crate) fn slot_beyond(grammar: &Grammar, token: usize, limit: usize) -> bool {
    matches!(grammar.productions()[token].rule, Rule::Slot(k) if k >= limit)
}
