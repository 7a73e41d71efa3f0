//! Stationary kernels on the ARD-scaled Euclidean distance r² = Σ_k (Δ_k / ℓ_k)², as in GPyTorch.

use serde::{Deserialize, Serialize};

/// The covariance family of the utility model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum KernelKind {
    /// Matérn ν = 5/2: twice differentiable sample paths (the default).
    #[default]
    Matern52,
    /// Squared exponential (RBF): infinitely smooth sample paths.
    Rbf,
}

const SQRT5: f64 = 2.236_067_977_499_79;

impl KernelKind {
    /// The unit-variance correlation g(r²).
    pub fn correlation(self, r2: f64) -> f64 {
        match self {
            KernelKind::Matern52 => {
                let r = r2.max(0.0).sqrt();
                (1.0 + SQRT5 * r + 5.0 / 3.0 * r2) * (-SQRT5 * r).exp()
            }
            KernelKind::Rbf => (-0.5 * r2).exp(),
        }
    }

    /// g(r²) and its derivative dg/d(r²), which the marginal-likelihood gradient needs.
    pub fn correlation_and_slope(self, r2: f64) -> (f64, f64) {
        match self {
            KernelKind::Matern52 => {
                let r = r2.max(0.0).sqrt();
                let e = (-SQRT5 * r).exp();
                let g = (1.0 + SQRT5 * r + 5.0 / 3.0 * r2) * e;
                // d/d(r²) of (1 + √5 r + 5r²/3) e^{−√5 r} = −(5/6)(1 + √5 r) e^{−√5 r}.
                (g, -5.0 / 6.0 * (1.0 + SQRT5 * r) * e)
            }
            KernelKind::Rbf => {
                let g = (-0.5 * r2).exp();
                (g, -0.5 * g)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn correlation_is_one_at_zero_distance_and_decays() {
        for k in [KernelKind::Matern52, KernelKind::Rbf] {
            assert!((k.correlation(0.0) - 1.0).abs() < 1e-15);
            assert!(k.correlation(1.0) < 1.0);
            assert!(k.correlation(4.0) < k.correlation(1.0));
        }
    }

    #[test]
    fn slope_matches_a_finite_difference() {
        for k in [KernelKind::Matern52, KernelKind::Rbf] {
            for r2 in [0.01, 0.3, 1.7, 6.0] {
                let h = 1e-6;
                let fd = (k.correlation(r2 + h) - k.correlation(r2 - h)) / (2.0 * h);
                let (_, slope) = k.correlation_and_slope(r2);
                assert!((fd - slope).abs() < 1e-7, "{k:?} at {r2}: {fd} vs {slope}");
            }
        }
    }

    #[test]
    fn matern_matches_its_textbook_form() {
        let r: f64 = 0.8;
        let want = (1.0 + 5f64.sqrt() * r + 5.0 * r * r / 3.0) * (-(5f64.sqrt()) * r).exp();
        assert!((KernelKind::Matern52.correlation(r * r) - want).abs() < 1e-15);
    }
}
