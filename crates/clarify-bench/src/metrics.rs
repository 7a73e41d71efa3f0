//! Summary statistics as the paper reports them: mean ± standard error over episodes.

use serde::{Deserialize, Serialize};

/// A sample mean with its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanSe {
    /// Sample mean (0 for an empty sample).
    pub mean: f64,
    /// Standard error of the mean, s/√n with the unbiased s (0 when n < 2).
    pub se: f64,
    /// Sample size.
    pub n: usize,
}

impl MeanSe {
    /// Mean and standard error of `xs`.
    pub fn of(xs: &[f64]) -> Self {
        let n = xs.len();
        if n == 0 {
            return MeanSe {
                mean: 0.0,
                se: 0.0,
                n,
            };
        }
        let mean = xs.iter().sum::<f64>() / n as f64;
        let se = if n < 2 {
            0.0
        } else {
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            (var / n as f64).sqrt()
        };
        MeanSe { mean, se, n }
    }

    /// "mean±se" with `digits` decimals, scaled by `scale` (100 for percentages).
    pub fn format(&self, scale: f64, digits: usize) -> String {
        format!(
            "{:.*}±{:.*}",
            digits,
            self.mean * scale,
            digits,
            self.se * scale
        )
    }
}

/// The median of `xs` (0 for an empty sample).
pub fn median(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return 0.0;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len().is_multiple_of(2) {
        (v[m - 1] + v[m]) / 2.0
    } else {
        v[m]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_error_matches_hand_computation() {
        let m = MeanSe::of(&[1.0, 0.0, 1.0, 0.0]);
        assert_eq!(m.mean, 0.5);
        // s² = 1/3, se = sqrt(1/12)
        assert!((m.se - (1.0f64 / 12.0).sqrt()).abs() < 1e-12);
        assert_eq!(m.format(100.0, 1), "50.0±28.9");
    }

    #[test]
    fn empty_and_single_samples_have_zero_error() {
        assert_eq!(MeanSe::of(&[]).se, 0.0);
        assert_eq!(MeanSe::of(&[3.0]).mean, 3.0);
        assert_eq!(MeanSe::of(&[3.0]).se, 0.0);
    }

    #[test]
    fn median_of_even_and_odd_samples() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
    }
}
