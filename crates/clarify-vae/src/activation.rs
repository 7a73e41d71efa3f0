//! Branch-free f32 `exp`, `sigmoid` and `tanh` for the inference kernels.
//!
//! libm's `expf`/`tanhf` are opaque calls, so a gate loop that uses them runs one element at a
//! time and spends most of its time there. These are Cephes' polynomials with Cody–Waite range
//! reduction, written without branches or calls so the compiler vectorises the gate loops. They
//! are within a few ulp of libm (the tests bound it); training keeps libm's versions.

/// 1.5 · 2²³: adding and subtracting it rounds an f32 of magnitude below 2²² to an integer.
const ROUND: f32 = 12_582_912.0;
const LOG2E: f32 = std::f32::consts::LOG2_E;
const LN2_HI: f32 = 0.693_359_4;
const LN2_LO: f32 = -2.121_944_4e-4;

/// e^x, exact to a few ulp for x in [−87, 88] (inputs outside are clamped).
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    let x = x.clamp(-87.0, 88.0);
    // x = n ln 2 + r with n an integer and |r| ≤ ln 2 / 2.
    let shifted = x * LOG2E + ROUND;
    let n = shifted - ROUND;
    let r = x - n * LN2_HI - n * LN2_LO;
    let p = 1.987_569_1e-4;
    let p = p * r + 1.398_199_9e-3;
    let p = p * r + 8.333_452e-3;
    let p = p * r + 4.166_579_6e-2;
    let p = p * r + 1.666_666_5e-1;
    let p = p * r + 0.5;
    let y = p * r * r + r + 1.0;
    // The low bits of `shifted` hold n; move n + 127 into the exponent field to get 2^n.
    let scale = (shifted.to_bits().wrapping_sub(ROUND.to_bits()))
        .wrapping_add(127)
        .wrapping_shl(23);
    y * f32::from_bits(scale)
}

/// The logistic function 1 / (1 + e^−x).
#[inline(always)]
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + exp(-x))
}

/// tanh x: an odd polynomial near zero (where 1 − e^−2|x| would cancel), the exponential
/// form elsewhere; both are computed and one is selected, so there is no branch.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    let a = x.abs();
    let z = x * x;
    let p = -5.704_988_7e-3;
    let p = p * z + 2.063_908_8e-2;
    let p = p * z - 5.373_971_6e-2;
    let p = p * z + 1.333_144_2e-1;
    let p = p * z - 3.333_328e-1;
    let small = p * z * x + x;
    let e = exp(-2.0 * a);
    let large = ((1.0 - e) / (1.0 + e)).copysign(x);
    if a < 0.625 { small } else { large }
}

/// Runs `f` compiled for the widest vector unit the CPU has (AVX-512F, else AVX2, else the
/// baseline), so the activation loops inlined into it use 16- or 8-wide registers. Every path
/// does the same IEEE operations lane by lane (no fused multiply-add), so results are identical.
#[inline(always)]
pub fn vectorised<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            return unsafe { with_avx512(f) };
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { with_avx2(f) };
        }
    }
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn with_avx512<R>(f: impl FnOnce() -> R) -> R {
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn with_avx2<R>(f: impl FnOnce() -> R) -> R {
    f()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> impl Iterator<Item = f32> {
        (-200_000..=200_000).map(|i| i as f32 * 1e-4)
    }

    #[test]
    fn exp_is_within_a_few_ulp_of_libm() {
        for x in grid().map(|x| x * 4.0) {
            let (got, want) = (exp(x), x.exp());
            assert!(
                (got - want).abs() <= 4.0 * f32::EPSILON * want,
                "{x}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn sigmoid_and_tanh_are_within_a_few_ulp_of_libm() {
        for x in grid() {
            let want = 1.0 / (1.0 + (-x).exp());
            assert!(
                (sigmoid(x) - want).abs() <= 4.0 * f32::EPSILON * want.max(1e-30),
                "sigmoid {x}"
            );
            let want = x.tanh();
            assert!(
                (tanh(x) - want).abs() <= 4.0 * f32::EPSILON * want.abs().max(1e-30),
                "tanh {x}: {} vs {want}",
                tanh(x)
            );
        }
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(50.0), 1.0);
        assert_eq!(tanh(-50.0), -1.0);
        assert!(sigmoid(-200.0) >= 0.0 && sigmoid(200.0) == 1.0);
    }
}
