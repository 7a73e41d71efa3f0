//! The query pool Z_t = Z_{C_t} ∪ S_t (paper §III-D): the encoded candidates plus latent samples
//! drawn from the prior N(0, I) and around the current best, decoded, grounded in the scene,
//! deduplicated by canonical formula and re-encoded, so the challenger may be a formula that no
//! candidate proposed.

use std::collections::HashSet;
use std::time::Instant;

use clarify_logic::Spec;
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::error::BalError;
use crate::traits::{LanguageModule, LatentCodec};

/// The canonical text of a specification, used to deduplicate and to compare formulas.
pub fn canonical_formula(spec: &Spec) -> String {
    match spec {
        Spec::Stl(f) => format!("{f}"),
        Spec::Ltl(f) => format!("{f}"),
    }
}

/// How S_t is drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoolConfig {
    /// Samples from the latent prior N(0, I).
    pub prior_samples: usize,
    /// Samples from N(z_best, radius² I).
    pub local_samples: usize,
    /// Standard deviation of the local samples around the current best.
    pub local_radius: f64,
}

impl Default for PoolConfig {
    fn default() -> Self {
        PoolConfig {
            // 384 decodes keep a round's codec work near 25 ms on two cores; beyond that
            // the answers already rule out almost every extra sample.
            prior_samples: 192,
            local_samples: 192,
            local_radius: 0.5,
        }
    }
}

/// Where a pool point came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    /// The language module's candidate with this index.
    Candidate(usize),
    /// Decoded from a latent-prior sample.
    PriorSample,
    /// Decoded from a sample around the current best.
    LocalSample,
}

/// One point of the pool with the formula it stands for.
#[derive(Debug, Clone, PartialEq)]
pub struct PoolEntry {
    /// The (grounded) specification.
    pub spec: Spec,
    /// Its canonical formula.
    pub formula: String,
    /// Its latent encoding.
    pub point: Vec<f64>,
    /// Where it came from.
    pub origin: Origin,
}

/// Counts for the journal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct PoolStats {
    /// Latent samples drawn.
    pub sampled: usize,
    /// Samples that decoded to a formula.
    pub decoded: usize,
    /// Decoded formulas the scene grounds.
    pub grounded: usize,
    /// Grounded formulas new to the pool (not a candidate, not a repeat).
    pub novel: usize,
}

/// The pool and how long its parts took.
#[derive(Debug, Clone)]
pub struct CandidatePool {
    /// Candidates first (in order), then novel samples.
    pub entries: Vec<PoolEntry>,
    /// Counts of the sampling.
    pub stats: PoolStats,
    /// Milliseconds spent in the codec (decode + re-encode).
    pub vae_ms: f64,
    /// Milliseconds spent grounding in the language module.
    pub language_ms: f64,
}

/// Checks a codec answer: one vector of the codec's dimension per requested specification.
pub(crate) fn checked_points(
    points: Vec<Vec<f64>>,
    requested: usize,
    dim: usize,
) -> Result<Vec<Vec<f64>>, BalError> {
    if points.len() != requested || points.iter().any(|p| p.len() != dim) {
        let found = match points.iter().find(|p| p.len() != dim) {
            Some(p) => format!("a vector of length {}", p.len()),
            None => format!("{} vectors", points.len()),
        };
        return Err(BalError::CodecShape {
            requested,
            found,
            dim,
        });
    }
    Ok(points)
}

/// Builds Z_t from the encoded candidates and fresh samples around `best_point`.
pub fn build_pool<L: LanguageModule + ?Sized, C: LatentCodec + ?Sized>(
    candidates: &[(Spec, Vec<f64>)],
    best_point: &[f64],
    codec: &C,
    language: &L,
    config: &PoolConfig,
    rng: &mut impl Rng,
) -> Result<CandidatePool, BalError> {
    let dim = codec.dim();
    let mut entries: Vec<PoolEntry> = Vec::with_capacity(candidates.len() + 64);
    let mut seen: HashSet<String> = HashSet::new();
    for (i, (spec, point)) in candidates.iter().enumerate() {
        let formula = canonical_formula(spec);
        seen.insert(formula.clone());
        entries.push(PoolEntry {
            spec: spec.clone(),
            formula,
            point: point.clone(),
            origin: Origin::Candidate(i),
        });
    }
    let mut samples: Vec<Vec<f64>> =
        Vec::with_capacity(config.prior_samples + config.local_samples);
    let mut origins = Vec::with_capacity(samples.capacity());
    for _ in 0..config.prior_samples {
        samples.push(
            (0..dim)
                .map(|_| rng.sample::<f64, _>(StandardNormal))
                .collect(),
        );
        origins.push(Origin::PriorSample);
    }
    for _ in 0..config.local_samples {
        samples.push(
            best_point
                .iter()
                .map(|c| c + config.local_radius * rng.sample::<f64, _>(StandardNormal))
                .collect(),
        );
        origins.push(Origin::LocalSample);
    }
    let mut stats = PoolStats {
        sampled: samples.len(),
        ..PoolStats::default()
    };
    let t = Instant::now();
    let decoded = codec.decode(&samples).map_err(|source| BalError::Codec {
        stage: "decode",
        source,
    })?;
    let mut vae_ms = t.elapsed().as_secs_f64() * 1e3;
    if decoded.len() != samples.len() {
        return Err(BalError::CodecShape {
            requested: samples.len(),
            found: format!("{} decoded formulas", decoded.len()),
            dim,
        });
    }
    let t = Instant::now();
    let mut novel: Vec<(Spec, String, Origin)> = Vec::new();
    for (spec, origin) in decoded.into_iter().zip(origins) {
        let Some(spec) = spec else { continue };
        stats.decoded += 1;
        let Some(grounded) = language.ground(&spec) else {
            continue;
        };
        stats.grounded += 1;
        let formula = canonical_formula(&grounded);
        if seen.insert(formula.clone()) {
            novel.push((grounded, formula, origin));
        }
    }
    let language_ms = t.elapsed().as_secs_f64() * 1e3;
    stats.novel = novel.len();
    if !novel.is_empty() {
        let t = Instant::now();
        let specs: Vec<Spec> = novel.iter().map(|(s, _, _)| s.clone()).collect();
        let points = codec.encode(&specs).map_err(|source| BalError::Codec {
            stage: "encode",
            source,
        })?;
        let points = checked_points(points, specs.len(), dim)?;
        vae_ms += t.elapsed().as_secs_f64() * 1e3;
        for ((spec, formula, origin), point) in novel.into_iter().zip(points) {
            entries.push(PoolEntry {
                spec,
                formula,
                point,
                origin,
            });
        }
    }
    Ok(CandidatePool {
        entries,
        stats,
        vae_ms,
        language_ms,
    })
}
