//! The latent utility model (paper §III-C, eq. 2): a Gaussian process over the grammar VAE's
//! latent space with a constant mean, standardised outputs, a Matérn-5/2 (or RBF) ARD kernel,
//! per-observation noise on top of a learned noise floor, and hyperparameters by maximum
//! marginal likelihood (with BoTorch-style hyperpriors by default) using bounded L-BFGS from a
//! few seeded starts.
//!
//! ```text
//!   kernel.rs      g(r²) and dg/d(r²) for Matérn-5/2 and RBF
//!   likelihood.rs  −ln p(y|θ) − ln p(θ) and its analytic gradient
//!   lbfgs.rs       projected L-BFGS in a box
//!   mod.rs         fitting (restarts, standardisation, input scaling) and the posterior
//! ```

pub mod kernel;
pub mod lbfgs;
pub mod likelihood;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use kernel::KernelKind;
pub use lbfgs::LbfgsSettings;
pub use likelihood::LogNormal;

use crate::linalg::{Cholesky, LinalgError};
use likelihood::{MarginalLikelihood, ResolvedPriors};

/// Why a GP could not be fitted or queried.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpError {
    /// No observations were given.
    #[error("the GP needs at least one observation to fit")]
    NoObservations,
    /// Points of different lengths were mixed.
    #[error(
        "observation {index} has dimension {found}, expected {expected} (all latent points must have the codec's dimension)"
    )]
    Dimension {
        /// Which observation or query point.
        index: usize,
        /// Its length.
        found: usize,
        /// The model's dimension.
        expected: usize,
    },
    /// A value or coordinate was NaN or infinite.
    #[error(
        "observation {index} has a non-finite value or coordinate; utilities and latents must be finite"
    )]
    NonFinite {
        /// Which observation.
        index: usize,
    },
    /// No start of the hyperparameter search gave a factorisable covariance.
    #[error(
        "GP fit failed: the covariance was indefinite at every start (check the latent points for NaNs or huge values)"
    )]
    NoStartFactorised,
    /// The covariance could not be factorised.
    #[error("GP covariance could not be factorised: {0}")]
    Linalg(#[from] LinalgError),
}

/// One noisy utility observation y ≈ u(z) + ε, ε ~ N(0, noise floor + `noise_var`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// The latent point z.
    pub point: Vec<f64>,
    /// The observed utility y.
    pub value: f64,
    /// Known extra noise variance of this observation, in utility units² (language-model priors
    /// are noisier than answer-derived utilities).
    pub noise_var: f64,
}

/// How latent inputs are mapped before the kernel sees them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputScaling {
    /// Use the inputs as they are.
    Identity,
    /// Map `[lower, upper]` in every coordinate to `[0, 1]` (e.g. ±3 for a N(0, I) latent).
    Box {
        /// Lower end of the box.
        lower: f64,
        /// Upper end of the box.
        upper: f64,
    },
    /// Map each coordinate's range in the training data to `[0, 1]` (BoTorch's `Normalize`).
    DataRange,
}

/// The lengthscale hyperprior.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LengthscalePrior {
    /// Pure maximum likelihood for the lengthscales.
    None,
    /// LogNormal(√2 + ½ ln d, √3), BoTorch's current default (Hvarfner et al. 2024).
    DimensionScaled,
    /// A fixed LogNormal(loc, scale).
    LogNormal {
        /// Mean of ln ℓ.
        loc: f64,
        /// Standard deviation of ln ℓ.
        scale: f64,
    },
}

/// Settings of the utility model and its fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GpConfig {
    /// Covariance family.
    pub kernel: KernelKind,
    /// Input mapping before the kernel.
    pub input_scaling: InputScaling,
    /// Lengthscale hyperprior.
    pub lengthscale_prior: LengthscalePrior,
    /// LogNormal(loc, scale) prior on the noise floor (standardised units), if any;
    /// BoTorch's default is LogNormal(−4, 1).
    pub noise_prior: Option<(f64, f64)>,
    /// Bounds on each lengthscale (in scaled input units).
    pub lengthscale_bounds: (f64, f64),
    /// Bounds on the output scale (standardised units).
    pub outputscale_bounds: (f64, f64),
    /// Bounds on the learned noise floor (standardised units).
    pub noise_floor_bounds: (f64, f64),
    /// Seeded random starts screened in addition to the default (and warm) start.
    pub restarts: usize,
    /// How many of the best-screened starts are optimised with L-BFGS.
    pub optimized_starts: usize,
    /// L-BFGS settings for each optimised start.
    pub lbfgs: LbfgsSettings,
    /// Seed of the random starts.
    pub seed: u64,
}

impl Default for GpConfig {
    fn default() -> Self {
        GpConfig {
            kernel: KernelKind::Matern52,
            input_scaling: InputScaling::DataRange,
            lengthscale_prior: LengthscalePrior::DimensionScaled,
            noise_prior: Some((-4.0, 1.0)),
            lengthscale_bounds: (0.025, 100.0),
            outputscale_bounds: (0.01, 100.0),
            noise_floor_bounds: (1e-6, 2.0),
            restarts: 4,
            optimized_starts: 1,
            lbfgs: LbfgsSettings::default(),
            seed: 0,
        }
    }
}

impl Serialize for LbfgsSettings {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        (self.memory, self.max_iters, self.grad_tol, self.f_tol).serialize(s)
    }
}

impl<'de> Deserialize<'de> for LbfgsSettings {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let (memory, max_iters, grad_tol, f_tol) = <(usize, usize, f64, f64)>::deserialize(d)?;
        Ok(LbfgsSettings {
            memory,
            max_iters,
            grad_tol,
            f_tol,
        })
    }
}

/// Fitted hyperparameters, in standardised output and scaled input units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hyperparameters {
    /// ARD lengthscales ℓ_k.
    pub lengthscales: Vec<f64>,
    /// Output scale s² (prior variance of the standardised utility).
    pub outputscale: f64,
    /// Learned noise floor σ²_floor.
    pub noise_floor: f64,
    /// Constant mean c.
    pub mean: f64,
}

impl Hyperparameters {
    fn to_theta(&self) -> Vec<f64> {
        let mut t: Vec<f64> = self.lengthscales.iter().map(|v| v.ln()).collect();
        t.push(self.outputscale.ln());
        t.push(self.noise_floor.ln());
        t.push(self.mean);
        t
    }

    fn from_theta(theta: &[f64]) -> Self {
        let d = theta.len() - 3;
        Hyperparameters {
            lengthscales: theta[..d].iter().map(|t| t.exp()).collect(),
            outputscale: theta[d].exp(),
            noise_floor: theta[d + 1].exp(),
            mean: theta[d + 2],
        }
    }
}

/// What the fit did, for the journal and benchmarks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Objective (negative log marginal likelihood plus hyperprior terms) at the optimum.
    pub objective: f64,
    /// Starts optimised with L-BFGS.
    pub starts_optimized: usize,
    /// Objective evaluations over all starts.
    pub evaluations: usize,
    /// L-BFGS iterations over all starts.
    pub iterations: usize,
    /// Jitter added to the diagonal of the final covariance.
    pub jitter: f64,
}

/// A fitted GP posterior.
#[derive(Debug, Clone)]
pub struct GaussianProcess {
    kernel: KernelKind,
    dim: usize,
    shift: Vec<f64>,
    inv_span: Vec<f64>,
    y_mean: f64,
    y_std: f64,
    hyper: Hyperparameters,
    scaled_x: Vec<f64>,
    chol: Cholesky,
    alpha: Vec<f64>,
    report: FitReport,
}

/// Posterior mean and variance of the latent utility at one point, in utility units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// μ(z).
    pub mean: f64,
    /// σ²(z), noise-free.
    pub variance: f64,
}

struct Prepared {
    x: Vec<f64>,
    y: Vec<f64>,
    extra: Vec<f64>,
    shift: Vec<f64>,
    inv_span: Vec<f64>,
    y_mean: f64,
    y_std: f64,
    dim: usize,
}

fn prepare(obs: &[Observation], scaling: InputScaling) -> Result<Prepared, GpError> {
    let first = obs.first().ok_or(GpError::NoObservations)?;
    let dim = first.point.len();
    for (index, o) in obs.iter().enumerate() {
        if o.point.len() != dim {
            return Err(GpError::Dimension {
                index,
                found: o.point.len(),
                expected: dim,
            });
        }
        if !o.value.is_finite()
            || !o.noise_var.is_finite()
            || o.noise_var < 0.0
            || o.point.iter().any(|v| !v.is_finite())
        {
            return Err(GpError::NonFinite { index });
        }
    }
    let (shift, inv_span) = match scaling {
        InputScaling::Identity => (vec![0.0; dim], vec![1.0; dim]),
        InputScaling::Box { lower, upper } => {
            let span = (upper - lower).abs().max(1e-12);
            (vec![lower; dim], vec![1.0 / span; dim])
        }
        InputScaling::DataRange => {
            let mut lo = vec![f64::INFINITY; dim];
            let mut hi = vec![f64::NEG_INFINITY; dim];
            for o in obs {
                for k in 0..dim {
                    lo[k] = lo[k].min(o.point[k]);
                    hi[k] = hi[k].max(o.point[k]);
                }
            }
            let inv = lo
                .iter()
                .zip(&hi)
                .map(|(l, h)| if h - l > 1e-9 { 1.0 / (h - l) } else { 1.0 })
                .collect();
            (lo, inv)
        }
    };
    let n = obs.len() as f64;
    let y_mean = obs.iter().map(|o| o.value).sum::<f64>() / n;
    let var = obs.iter().map(|o| (o.value - y_mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    // A constant or single observation carries no scale: keep utility units.
    let y_std = if var.sqrt() > 1e-9 { var.sqrt() } else { 1.0 };
    let mut x = Vec::with_capacity(obs.len() * dim);
    for o in obs {
        x.extend(
            o.point
                .iter()
                .zip(&shift)
                .zip(&inv_span)
                .map(|((v, s), i)| (v - s) * i),
        );
    }
    Ok(Prepared {
        x,
        y: obs.iter().map(|o| (o.value - y_mean) / y_std).collect(),
        extra: obs.iter().map(|o| o.noise_var / (y_std * y_std)).collect(),
        shift,
        inv_span,
        y_mean,
        y_std,
        dim,
    })
}

fn resolve_priors(config: &GpConfig, dim: usize) -> ResolvedPriors {
    let lengthscale = match config.lengthscale_prior {
        LengthscalePrior::None => None,
        LengthscalePrior::DimensionScaled => Some(LogNormal {
            loc: std::f64::consts::SQRT_2 + 0.5 * (dim as f64).ln(),
            scale: 3f64.sqrt(),
        }),
        LengthscalePrior::LogNormal { loc, scale } => Some(LogNormal { loc, scale }),
    };
    ResolvedPriors {
        lengthscale,
        outputscale: None,
        noise: config
            .noise_prior
            .map(|(loc, scale)| LogNormal { loc, scale }),
    }
}

fn bounds(config: &GpConfig, dim: usize) -> (Vec<f64>, Vec<f64>) {
    let mut lo = vec![config.lengthscale_bounds.0.ln(); dim];
    let mut hi = vec![config.lengthscale_bounds.1.ln(); dim];
    lo.push(config.outputscale_bounds.0.ln());
    hi.push(config.outputscale_bounds.1.ln());
    lo.push(config.noise_floor_bounds.0.ln());
    hi.push(config.noise_floor_bounds.1.ln());
    // The mean lives in standardised units, so a few standard deviations is ample.
    lo.push(-5.0);
    hi.push(5.0);
    (lo, hi)
}

/// The starts: warm (if any), the default, then seeded random perturbations of the default.
fn starts(config: &GpConfig, dim: usize, warm: Option<&Hyperparameters>) -> Vec<Vec<f64>> {
    let (lo, hi) = bounds(config, dim);
    let ls0 = (0.2 * (dim as f64).sqrt()).ln();
    let mut default = vec![ls0; dim];
    default.extend([0.0, (1e-2f64).ln(), 0.0]);
    let mut out = Vec::new();
    if let Some(w) = warm.filter(|w| w.lengthscales.len() == dim) {
        out.push(w.to_theta());
    }
    out.push(default);
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    for _ in 0..config.restarts {
        let shift: f64 = rng.gen_range(-1.5..1.5);
        let mut t: Vec<f64> = (0..dim)
            .map(|_| ls0 + shift + rng.gen_range(-0.5..0.5))
            .collect();
        t.push(rng.gen_range(-1.2..1.2));
        t.push(rng.gen_range((1e-4f64).ln()..(1e-1f64).ln()));
        t.push(rng.gen_range(-0.5..0.5));
        out.push(t);
    }
    for t in &mut out {
        for ((v, l), h) in t.iter_mut().zip(&lo).zip(&hi) {
            *v = v.clamp(*l, *h);
        }
    }
    out
}

impl GaussianProcess {
    /// Fits the hyperparameters by maximising the (MAP) marginal likelihood, then conditions.
    pub fn fit(obs: &[Observation], config: &GpConfig) -> Result<Self, GpError> {
        Self::fit_warm(obs, config, None)
    }

    /// Like [`GaussianProcess::fit`], with the previous round's hyperparameters as an extra
    /// start (the episode loop refits after every answer).
    pub fn fit_warm(
        obs: &[Observation],
        config: &GpConfig,
        warm: Option<&Hyperparameters>,
    ) -> Result<Self, GpError> {
        let p = prepare(obs, config.input_scaling)?;
        let ml = MarginalLikelihood {
            x: &p.x,
            n: obs.len(),
            d: p.dim,
            y: &p.y,
            extra_noise: &p.extra,
            kernel: config.kernel,
            priors: resolve_priors(config, p.dim),
        };
        let (lo, hi) = bounds(config, p.dim);
        let mut evaluations = 0;
        let mut screened: Vec<(f64, Vec<f64>)> = starts(config, p.dim, warm)
            .into_iter()
            .map(|t| {
                evaluations += 1;
                (ml.value(&t).unwrap_or(f64::INFINITY), t)
            })
            .collect();
        // Stable sort keeps the warm/default start first among ties: deterministic.
        screened.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut starts_optimized = 0;
        let mut iterations = 0;
        for (_, t0) in screened.iter().take(config.optimized_starts.max(1)) {
            let run = lbfgs::minimize_in_box(
                |t, g| ml.value_and_gradient(t, g),
                t0,
                &lo,
                &hi,
                &config.lbfgs,
            );
            starts_optimized += 1;
            if let Some(r) = run {
                evaluations += r.evals;
                iterations += r.iters;
                if best.as_ref().is_none_or(|b| r.f < b.0) {
                    best = Some((r.f, r.x));
                }
            }
        }
        let (objective, theta) = best.ok_or(GpError::NoStartFactorised)?;
        let hyper = Hyperparameters::from_theta(&theta);
        let f = ml.factorise(&theta).ok_or(GpError::NoStartFactorised)?;
        Ok(GaussianProcess {
            kernel: config.kernel,
            dim: p.dim,
            shift: p.shift,
            inv_span: p.inv_span,
            y_mean: p.y_mean,
            y_std: p.y_std,
            report: FitReport {
                objective,
                starts_optimized,
                evaluations,
                iterations,
                jitter: f.chol.jitter(),
            },
            hyper,
            scaled_x: f.scaled_x,
            chol: f.chol,
            alpha: f.alpha,
        })
    }

    /// Conditions on `obs` with fixed hyperparameters (no optimisation).
    pub fn with_hyperparameters(
        obs: &[Observation],
        kernel: KernelKind,
        scaling: InputScaling,
        hyper: &Hyperparameters,
    ) -> Result<Self, GpError> {
        let p = prepare(obs, scaling)?;
        if hyper.lengthscales.len() != p.dim {
            return Err(GpError::Dimension {
                index: 0,
                found: hyper.lengthscales.len(),
                expected: p.dim,
            });
        }
        let ml = MarginalLikelihood {
            x: &p.x,
            n: obs.len(),
            d: p.dim,
            y: &p.y,
            extra_noise: &p.extra,
            kernel,
            priors: ResolvedPriors::default(),
        };
        let theta = hyper.to_theta();
        let f = ml.factorise(&theta).ok_or(GpError::NoStartFactorised)?;
        Ok(GaussianProcess {
            kernel,
            dim: p.dim,
            shift: p.shift,
            inv_span: p.inv_span,
            y_mean: p.y_mean,
            y_std: p.y_std,
            report: FitReport {
                objective: ml.value(&theta).unwrap_or(f64::NAN),
                starts_optimized: 0,
                evaluations: 1,
                iterations: 0,
                jitter: f.chol.jitter(),
            },
            hyper: hyper.clone(),
            scaled_x: f.scaled_x,
            chol: f.chol,
            alpha: f.alpha,
        })
    }

    /// The fitted hyperparameters.
    pub fn hyperparameters(&self) -> &Hyperparameters {
        &self.hyper
    }

    /// What the fit did.
    pub fn report(&self) -> &FitReport {
        &self.report
    }

    /// Latent dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of observations conditioned on.
    pub fn n_observations(&self) -> usize {
        self.alpha.len()
    }

    /// Noise variance, in utility units², of a new observation with known extra noise
    /// `extra_noise_var`: the learned floor plus the extra (σ_n² of eq. 3).
    pub fn observation_noise(&self, extra_noise_var: f64) -> f64 {
        self.hyper.noise_floor * self.y_std * self.y_std + extra_noise_var
    }

    fn scale_point(&self, z: &[f64], out: &mut Vec<f64>) -> Result<(), GpError> {
        if z.len() != self.dim {
            return Err(GpError::Dimension {
                index: 0,
                found: z.len(),
                expected: self.dim,
            });
        }
        out.clear();
        out.extend(
            z.iter()
                .zip(&self.shift)
                .zip(&self.inv_span)
                .zip(&self.hyper.lengthscales)
                .map(|(((v, s), i), l)| (v - s) * i / l),
        );
        Ok(())
    }

    /// Standardised cross-covariances k(z, x_i) for every training point.
    fn cross_covariance(&self, zs: &[f64], out: &mut Vec<f64>) {
        let d = self.dim;
        out.clear();
        out.extend(self.scaled_x.chunks_exact(d).map(|xi| {
            let r2: f64 = xi.iter().zip(zs).map(|(a, b)| (a - b) * (a - b)).sum();
            self.hyper.outputscale * self.kernel.correlation(r2)
        }));
    }

    /// Posterior mean and variance of u at each point (utility units).
    pub fn predict(&self, points: &[Vec<f64>]) -> Result<Vec<Prediction>, GpError> {
        let mut zs = Vec::with_capacity(self.dim);
        let mut k = Vec::with_capacity(self.alpha.len());
        let var_scale = self.y_std * self.y_std;
        points
            .iter()
            .enumerate()
            .map(|(index, z)| {
                self.scale_point(z, &mut zs).map_err(|e| match e {
                    GpError::Dimension {
                        found, expected, ..
                    } => GpError::Dimension {
                        index,
                        found,
                        expected,
                    },
                    other => other,
                })?;
                self.cross_covariance(&zs, &mut k);
                let mean_std = self.hyper.mean + crate::linalg::dot(&k, &self.alpha);
                self.chol.solve_lower_in_place(&mut k);
                let explained = crate::linalg::dot(&k, &k);
                let var_std = (self.hyper.outputscale - explained).max(0.0);
                Ok(Prediction {
                    mean: self.y_mean + self.y_std * mean_std,
                    variance: var_scale * var_std,
                })
            })
            .collect()
    }

    /// Joint posterior covariance of u at the points (utility units², row-major m × m).
    pub fn joint_covariance(&self, points: &[Vec<f64>]) -> Result<Vec<f64>, GpError> {
        let m = points.len();
        let n = self.alpha.len();
        let mut scaled = Vec::with_capacity(m);
        let mut v = Vec::with_capacity(m * n);
        let mut zs = Vec::new();
        let mut k = Vec::new();
        for z in points {
            self.scale_point(z, &mut zs)?;
            self.cross_covariance(&zs, &mut k);
            self.chol.solve_lower_in_place(&mut k);
            v.extend_from_slice(&k);
            scaled.push(zs.clone());
        }
        let var_scale = self.y_std * self.y_std;
        let mut out = vec![0.0; m * m];
        for a in 0..m {
            for b in 0..=a {
                let r2: f64 = scaled[a]
                    .iter()
                    .zip(&scaled[b])
                    .map(|(x, y)| (x - y) * (x - y))
                    .sum();
                let prior = self.hyper.outputscale * self.kernel.correlation(r2);
                let c = var_scale
                    * (prior - crate::linalg::dot(&v[a * n..(a + 1) * n], &v[b * n..(b + 1) * n]));
                out[a * m + b] = c;
                out[b * m + a] = c;
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests;
