//! Deterministic synthetic regression data for the GP benchmarks, reproducible bit for bit in
//! Python (`bench/botorch/compare.py` ports this generator), so BoTorch and this crate are
//! timed and scored on exactly the same points.

/// SplitMix64: tiny, portable, and identical in any language with 64-bit integers.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal by Box–Muller (one value per two uniforms).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The test function: eight active coordinates out of d ≥ 8, the rest irrelevant (ARD should
/// find that), amplitude about 1 on [−2, 2]^d.
pub fn test_function(x: &[f64]) -> f64 {
    (2.0 * x[0]).sin() + 0.5 * (1.5 * x[1]).cos() + 0.3 * x[2] * x[3] + 0.2 * x[4] * x[4]
        - 0.4 * x[5]
        + 0.25 * (x[6] + x[7]).sin()
}

/// A regression data set: inputs uniform on [−2, 2]^d and targets f(x) + noise.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Input points.
    pub x: Vec<Vec<f64>>,
    /// Targets.
    pub y: Vec<f64>,
}

/// Draws `n` points in dimension `dim` (≥ 8) with Gaussian noise of standard deviation
/// `noise_sd`: for each point, `dim` uniforms for x, then two uniforms for the noise.
pub fn dataset(n: usize, dim: usize, seed: u64, noise_sd: f64) -> Dataset {
    assert!(
        dim >= 8,
        "the synthetic test function uses eight coordinates"
    );
    let mut rng = SplitMix64::new(seed);
    let mut x = Vec::with_capacity(n);
    let mut y = Vec::with_capacity(n);
    for _ in 0..n {
        let p: Vec<f64> = (0..dim).map(|_| 4.0 * rng.uniform() - 2.0).collect();
        let eps = rng.normal();
        y.push(test_function(&p) + noise_sd * eps);
        x.push(p);
    }
    Dataset { x, y }
}

/// Seed of the training set of size n used by the benchmarks and the BoTorch script.
pub fn train_seed(n: usize) -> u64 {
    1000 + n as u64
}

/// Seed of the noise-free test set used to score RMSE.
pub const TEST_SEED: u64 = 7;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_its_reference_sequence() {
        // First outputs of SplitMix64 seeded with 0 (Vigna's reference implementation).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn normals_have_unit_variance_roughly() {
        let mut r = SplitMix64::new(3);
        let v: Vec<f64> = (0..20000).map(|_| r.normal()).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
    }

    #[test]
    fn the_python_port_draws_the_same_targets() {
        // Printed by bench/botorch/compare.py ("data check"); both sides must agree.
        let want = [0.9591681572796977, -1.1611590965089396, 0.0563127624092539];
        let got = dataset(3, 16, train_seed(3), 0.05).y;
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-12, "{g} vs {w}");
        }
    }

    #[test]
    fn datasets_are_reproducible_and_in_range() {
        let a = dataset(20, 16, 5, 0.05);
        assert_eq!(a, dataset(20, 16, 5, 0.05));
        assert!(a.x.iter().flatten().all(|v| (-2.0..2.0).contains(v)));
    }
}
