//! Query selection (paper eq. 3): α(z) = I(y; u | z, D_t) + λ μ(z) with the closed-form
//! information gain of a Gaussian observation, I = ½ ln(1 + σ²(z)/σ_n²), enumerated over the
//! discrete pool (as BoTorch's `optimize_acqf_discrete` does); the current best
//! φ_best = argmax μ over the candidates; and the posterior differential entropy used by the
//! auto-stop test.

use crate::gp::Prediction;
use crate::linalg::Cholesky;

/// I(y; u | z) for an observation with noise variance `noise` of a point with posterior
/// variance `variance`.
pub fn information_gain(variance: f64, noise: f64) -> f64 {
    0.5 * (1.0 + variance.max(0.0) / noise.max(f64::MIN_POSITIVE)).ln()
}

/// α(z) of eq. 3.
pub fn acquisition(prediction: &Prediction, noise: f64, lambda: f64) -> f64 {
    information_gain(prediction.variance, noise) + lambda * prediction.mean
}

/// The chosen query point and its scores.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Challenger {
    /// Index into the pool.
    pub index: usize,
    /// α at the point.
    pub alpha: f64,
    /// Its information gain.
    pub information_gain: f64,
}

/// argmax α over the pool, skipping the entries `excluded` marks (the current best itself);
/// the first of equal maxima wins, so the choice is deterministic.
pub fn choose_challenger(
    predictions: &[Prediction],
    noise: f64,
    lambda: f64,
    excluded: impl Fn(usize) -> bool,
) -> Option<Challenger> {
    let mut best: Option<Challenger> = None;
    for (index, p) in predictions.iter().enumerate() {
        if excluded(index) {
            continue;
        }
        let alpha = acquisition(p, noise, lambda);
        if best.is_none_or(|b| alpha > b.alpha) {
            best = Some(Challenger {
                index,
                alpha,
                information_gain: information_gain(p.variance, noise),
            });
        }
    }
    best
}

/// argmax μ (the first of equal maxima).
pub fn best_by_mean(predictions: &[Prediction]) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, p) in predictions.iter().enumerate() {
        if best.is_none_or(|(_, m)| p.mean > m) {
            best = Some((i, p.mean));
        }
    }
    best.map(|(i, _)| i)
}

/// Differential entropy ½ log det(2πe Σ) of a joint Gaussian with covariance `cov` (m × m).
/// A numerically singular Σ (near-duplicate points) gets the factorisation's jitter.
pub fn posterior_entropy(cov: &[f64], m: usize) -> f64 {
    if m == 0 {
        return 0.0;
    }
    let log_det = match Cholesky::new_with_jitter(m, cov) {
        Ok(c) => c.log_det(),
        Err(_) => return f64::NEG_INFINITY,
    };
    0.5 * (m as f64 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln() + log_det)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::{GaussianProcess, Hyperparameters, InputScaling, KernelKind, Observation};

    fn p(mean: f64, variance: f64) -> Prediction {
        Prediction { mean, variance }
    }

    #[test]
    fn with_lambda_zero_the_highest_variance_point_is_chosen() {
        let preds = [p(0.9, 0.01), p(0.1, 0.5), p(0.5, 0.2)];
        let c = choose_challenger(&preds, 0.01, 0.0, |_| false).unwrap();
        assert_eq!(c.index, 1);
        assert!((c.alpha - 0.5 * (1.0f64 + 50.0).ln()).abs() < 1e-12);
    }

    #[test]
    fn a_large_lambda_prefers_high_utility() {
        let preds = [p(0.9, 0.01), p(0.1, 0.5)];
        assert_eq!(
            choose_challenger(&preds, 0.01, 10.0, |_| false)
                .unwrap()
                .index,
            0
        );
    }

    #[test]
    fn excluded_points_are_never_chosen() {
        let preds = [p(0.1, 0.9), p(0.1, 0.2)];
        assert_eq!(
            choose_challenger(&preds, 0.01, 0.0, |i| i == 0)
                .unwrap()
                .index,
            1
        );
        assert!(choose_challenger(&preds, 0.01, 0.0, |_| true).is_none());
    }

    #[test]
    fn on_a_fitted_gp_lambda_zero_picks_the_point_far_from_the_data() {
        let obs: Vec<Observation> = [0.0, 0.1, 0.2]
            .iter()
            .map(|x| Observation {
                point: vec![*x],
                value: *x,
                noise_var: 0.0,
            })
            .collect();
        let h = Hyperparameters {
            lengthscales: vec![0.3],
            outputscale: 1.0,
            noise_floor: 1e-4,
            mean: 0.0,
        };
        let gp = GaussianProcess::with_hyperparameters(
            &obs,
            KernelKind::Matern52,
            InputScaling::Identity,
            &h,
        )
        .unwrap();
        let pool = vec![vec![0.05], vec![0.15], vec![2.0], vec![0.3]];
        let preds = gp.predict(&pool).unwrap();
        let c = choose_challenger(&preds, gp.observation_noise(0.0), 0.0, |_| false).unwrap();
        assert_eq!(c.index, 2);
    }

    #[test]
    fn entropy_of_independent_gaussians_adds_up() {
        let cov = [2.0, 0.0, 0.0, 0.5];
        let want = 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E * 2.0).ln()
            + 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E * 0.5).ln();
        assert!((posterior_entropy(&cov, 2) - want).abs() < 1e-12);
    }

    #[test]
    fn entropy_decreases_as_informative_observations_arrive() {
        let h = Hyperparameters {
            lengthscales: vec![0.5, 0.5],
            outputscale: 1.0,
            noise_floor: 1e-3,
            mean: 0.0,
        };
        let pool: Vec<Vec<f64>> = (0..6)
            .map(|i| vec![i as f64 * 0.3, 1.0 - i as f64 * 0.2])
            .collect();
        let mut obs = vec![Observation {
            point: vec![5.0, 5.0],
            value: 0.5,
            noise_var: 0.0,
        }];
        let mut last = f64::INFINITY;
        for (i, z) in pool.iter().enumerate() {
            obs.push(Observation {
                point: z.clone(),
                value: 0.1 * i as f64,
                noise_var: 0.0025,
            });
            let gp = GaussianProcess::with_hyperparameters(
                &obs,
                KernelKind::Matern52,
                InputScaling::Identity,
                &h,
            )
            .unwrap();
            let e = posterior_entropy(&gp.joint_covariance(&pool).unwrap(), pool.len());
            assert!(e < last, "round {i}: {e} !< {last}");
            last = e;
        }
    }
}
