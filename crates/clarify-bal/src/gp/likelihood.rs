//! The negative log marginal likelihood of the GP (plus optional hyperpriors, i.e. MAP-II) and
//! its analytic gradient ½ tr((K⁻¹ − ααᵀ) ∂K/∂θ) in log-parameters.
//!
//! Parameter vector θ = [ln ℓ_1 … ln ℓ_d, ln s², ln σ²_floor, c]: ARD lengthscales, output
//! scale, the learned noise floor and the constant mean, all in standardised units.

use super::kernel::KernelKind;
use crate::linalg::Cholesky;

/// A LogNormal(loc, scale) hyperprior on a positive parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogNormal {
    /// Mean of the logarithm.
    pub loc: f64,
    /// Standard deviation of the logarithm.
    pub scale: f64,
}

impl LogNormal {
    /// −ln p(v) for v = e^θ, up to a constant, and its derivative in θ.
    fn penalty(&self, theta: f64) -> (f64, f64) {
        let z = (theta - self.loc) / self.scale;
        (theta + 0.5 * z * z, 1.0 + z / self.scale)
    }
}

/// Hyperpriors resolved for one dimension d.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct ResolvedPriors {
    pub lengthscale: Option<LogNormal>,
    pub outputscale: Option<LogNormal>,
    pub noise: Option<LogNormal>,
}

/// Training data in standardised units, ready for repeated likelihood evaluations.
pub(crate) struct MarginalLikelihood<'a> {
    /// Normalised inputs, n × d row-major.
    pub x: &'a [f64],
    pub n: usize,
    pub d: usize,
    /// Standardised targets.
    pub y: &'a [f64],
    /// Known per-observation noise variance in standardised units (added to the floor).
    pub extra_noise: &'a [f64],
    pub kernel: KernelKind,
    pub priors: ResolvedPriors,
}

/// The parts of a factorised covariance needed for prediction.
pub(crate) struct Factorised {
    pub chol: Cholesky,
    pub alpha: Vec<f64>,
    pub scaled_x: Vec<f64>,
}

impl MarginalLikelihood<'_> {
    /// Number of hyperparameters, d + 3.
    #[cfg(test)]
    pub fn n_params(&self) -> usize {
        self.d + 3
    }

    /// Inputs divided by the lengthscales.
    fn scaled_inputs(&self, theta: &[f64]) -> Vec<f64> {
        let inv: Vec<f64> = theta[..self.d].iter().map(|t| (-t).exp()).collect();
        let mut xs = self.x.to_vec();
        for row in xs.chunks_exact_mut(self.d) {
            for (v, s) in row.iter_mut().zip(&inv) {
                *v *= s;
            }
        }
        xs
    }

    /// The covariance matrix and, when asked, dg/d(r²) for every pair below the diagonal.
    fn covariance(&self, theta: &[f64], xs: &[f64], slopes: Option<&mut Vec<f64>>) -> Vec<f64> {
        let (n, d) = (self.n, self.d);
        let s2 = theta[d].exp();
        let floor = theta[d + 1].exp();
        let mut k = vec![0.0; n * n];
        let mut slopes = slopes;
        if let Some(s) = slopes.as_deref_mut() {
            s.clear();
            s.resize(n * n, 0.0);
        }
        for i in 0..n {
            let xi = &xs[i * d..(i + 1) * d];
            for j in 0..i {
                let xj = &xs[j * d..(j + 1) * d];
                let r2: f64 = xi.iter().zip(xj).map(|(a, b)| (a - b) * (a - b)).sum();
                let v = if let Some(s) = slopes.as_deref_mut() {
                    let (g, dg) = self.kernel.correlation_and_slope(r2);
                    s[i * n + j] = dg;
                    g
                } else {
                    self.kernel.correlation(r2)
                };
                k[i * n + j] = s2 * v;
                k[j * n + i] = s2 * v;
            }
            k[i * n + i] = s2 + floor + self.extra_noise[i];
        }
        k
    }

    fn prior_penalty(&self, theta: &[f64], grad: Option<&mut [f64]>) -> f64 {
        let d = self.d;
        let mut total = 0.0;
        let mut grad = grad;
        let mut add = |idx: usize, prior: &Option<LogNormal>, grad: &mut Option<&mut [f64]>| {
            if let Some(p) = prior {
                let (v, dv) = p.penalty(theta[idx]);
                total += v;
                if let Some(g) = grad.as_deref_mut() {
                    g[idx] += dv;
                }
            }
        };
        for k in 0..d {
            add(k, &self.priors.lengthscale, &mut grad);
        }
        add(d, &self.priors.outputscale, &mut grad);
        add(d + 1, &self.priors.noise, &mut grad);
        total
    }

    /// Factorises K(θ) and solves for α = K⁻¹(y − c); `None` if K is not positive definite.
    pub fn factorise(&self, theta: &[f64]) -> Option<Factorised> {
        let xs = self.scaled_inputs(theta);
        let k = self.covariance(theta, &xs, None);
        let chol = Cholesky::new_with_jitter(self.n, &k).ok()?;
        let c = theta[self.d + 2];
        let r: Vec<f64> = self.y.iter().map(|v| v - c).collect();
        let alpha = chol.solve(&r);
        Some(Factorised {
            chol,
            alpha,
            scaled_x: xs,
        })
    }

    /// The objective −ln p(y | θ) − ln p(θ) (constants of the priors dropped).
    pub fn value(&self, theta: &[f64]) -> Option<f64> {
        let f = self.factorise(theta)?;
        Some(self.data_term(theta, &f) + self.prior_penalty(theta, None))
    }

    fn data_term(&self, theta: &[f64], f: &Factorised) -> f64 {
        let c = theta[self.d + 2];
        let fit: f64 = self.y.iter().zip(&f.alpha).map(|(y, a)| (y - c) * a).sum();
        0.5 * fit + 0.5 * f.chol.log_det() + 0.5 * self.n as f64 * (2.0 * std::f64::consts::PI).ln()
    }

    /// The objective and its gradient in θ.
    pub fn value_and_gradient(&self, theta: &[f64], grad: &mut [f64]) -> Option<f64> {
        let (n, d) = (self.n, self.d);
        let xs = self.scaled_inputs(theta);
        let mut slopes = Vec::new();
        let k = self.covariance(theta, &xs, Some(&mut slopes));
        let chol = Cholesky::new_with_jitter(n, &k).ok()?;
        let c = theta[d + 2];
        let r: Vec<f64> = self.y.iter().map(|v| v - c).collect();
        let alpha = chol.solve(&r);
        let f = Factorised {
            chol,
            alpha,
            scaled_x: Vec::new(),
        };
        let value = self.data_term(theta, &f);
        let kinv = f.chol.inverse();
        let alpha = &f.alpha;
        let s2 = theta[d].exp();
        let floor = theta[d + 1].exp();
        grad.iter_mut().for_each(|g| *g = 0.0);
        let (ls_grad, rest) = grad.split_at_mut(d);
        for i in 0..n {
            let xi = &xs[i * d..(i + 1) * d];
            for j in 0..i {
                let w = kinv[i * n + j] - alpha[i] * alpha[j];
                // Off-diagonal pairs appear twice in the trace, which cancels the ½.
                rest[0] += w * k[i * n + j];
                let coef = -2.0 * w * s2 * slopes[i * n + j];
                let xj = &xs[j * d..(j + 1) * d];
                for ((g, a), b) in ls_grad.iter_mut().zip(xi).zip(xj) {
                    let u = a - b;
                    *g += coef * u * u;
                }
            }
            let w = kinv[i * n + i] - alpha[i] * alpha[i];
            rest[0] += 0.5 * w * s2;
            rest[1] += 0.5 * w * floor;
        }
        rest[2] = -alpha.iter().sum::<f64>();
        Some(value + self.prior_penalty(theta, Some(grad)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(n: usize, d: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..n * d)
            .map(|k| ((k * 7919 % 101) as f64) / 101.0)
            .collect();
        let y: Vec<f64> = (0..n)
            .map(|i| (3.0 * x[i * d]).sin() + 0.3 * x[i * d + d - 1])
            .collect();
        let extra: Vec<f64> = (0..n)
            .map(|i| if i % 3 == 0 { 0.05 } else { 0.0 })
            .collect();
        (x, y, extra)
    }

    fn check_gradient(kernel: KernelKind, priors: ResolvedPriors) {
        let (n, d) = (9, 3);
        let (x, y, extra) = data(n, d);
        let ml = MarginalLikelihood {
            x: &x,
            n,
            d,
            y: &y,
            extra_noise: &extra,
            kernel,
            priors,
        };
        let theta = vec![-0.7, 0.2, -1.1, 0.3, -3.0, 0.15];
        let mut grad = vec![0.0; ml.n_params()];
        let v = ml.value_and_gradient(&theta, &mut grad).unwrap();
        assert!((v - ml.value(&theta).unwrap()).abs() < 1e-10);
        for p in 0..theta.len() {
            let h = 1e-5;
            let mut up = theta.clone();
            up[p] += h;
            let mut down = theta.clone();
            down[p] -= h;
            let fd = (ml.value(&up).unwrap() - ml.value(&down).unwrap()) / (2.0 * h);
            assert!(
                (fd - grad[p]).abs() < 1e-6 * (1.0 + fd.abs()),
                "{kernel:?} parameter {p}: finite difference {fd}, analytic {}",
                grad[p]
            );
        }
    }

    #[test]
    fn matern_gradient_matches_finite_differences() {
        check_gradient(KernelKind::Matern52, ResolvedPriors::default());
    }

    #[test]
    fn rbf_gradient_matches_finite_differences() {
        check_gradient(KernelKind::Rbf, ResolvedPriors::default());
    }

    #[test]
    fn gradient_with_hyperpriors_matches_finite_differences() {
        let p = LogNormal {
            loc: 0.5,
            scale: 1.2,
        };
        check_gradient(
            KernelKind::Matern52,
            ResolvedPriors {
                lengthscale: Some(p),
                outputscale: Some(p),
                noise: Some(LogNormal {
                    loc: -4.0,
                    scale: 1.0,
                }),
            },
        );
    }

    #[test]
    fn value_is_the_gaussian_log_density_for_one_point() {
        // n = 1: −ln N(y; c, s² + σ²) in closed form.
        let x = vec![0.3];
        let y = vec![1.2];
        let extra = vec![0.1];
        let ml = MarginalLikelihood {
            x: &x,
            n: 1,
            d: 1,
            y: &y,
            extra_noise: &extra,
            kernel: KernelKind::Matern52,
            priors: ResolvedPriors::default(),
        };
        let (s2, floor, c) = (1.5f64, 0.2f64, 0.4f64);
        let theta = vec![0.0, s2.ln(), floor.ln(), c];
        let var = s2 + floor + 0.1;
        let want = 0.5 * (1.2 - c) * (1.2 - c) / var
            + 0.5 * var.ln()
            + 0.5 * (2.0 * std::f64::consts::PI).ln();
        assert!((ml.value(&theta).unwrap() - want).abs() < 1e-12);
    }
}
