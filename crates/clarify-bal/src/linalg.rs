//! Dense f64 linear algebra for the Gaussian process: Cholesky factorisation with jitter retry,
//! triangular solves, the inverse from the factor and the log-determinant.
//!
//! Matrices are square, row-major `Vec<f64>`. Every inner loop is a dot product or an axpy over
//! two contiguous row segments, so it vectorises; on x86-64 the hot loops are compiled a second
//! time with AVX2 + FMA and picked at run time, because the default target only has SSE2 and the
//! GP fit is dominated by these O(n³) loops.

/// Why a factorisation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinalgError {
    /// The matrix stayed indefinite even with the largest jitter on its diagonal.
    #[error(
        "covariance matrix is not positive definite even with jitter {jitter:e} on the diagonal \
         (are the inputs finite? are there many exactly repeated points?)"
    )]
    NotPositiveDefinite {
        /// The last jitter tried.
        jitter: f64,
    },
}

/// A lower-triangular Cholesky factor `L` with `A + jitter·I = L Lᵀ`.
#[derive(Debug, Clone)]
pub struct Cholesky {
    n: usize,
    /// Row-major lower triangle; the strict upper triangle is zero.
    l: Vec<f64>,
    jitter: f64,
}

/// Dot product with sixteen independent accumulators, so that LLVM keeps four vector FMA chains
/// in flight (a single chain is latency-bound).
#[inline(always)]
fn dot_body(a: &[f64], b: &[f64]) -> f64 {
    const W: usize = 16;
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; W];
    let mut ca = a.chunks_exact(W);
    let mut cb = b.chunks_exact(W);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for k in 0..W {
            acc[k] = x[k].mul_add(y[k], acc[k]);
        }
    }
    let mut ra = ca.remainder().chunks_exact(4);
    let mut rb = cb.remainder().chunks_exact(4);
    for (x, y) in (&mut ra).zip(&mut rb) {
        for k in 0..4 {
            acc[k] = x[k].mul_add(y[k], acc[k]);
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.remainder().iter().zip(rb.remainder()) {
        tail += x * y;
    }
    let mut sum = [0.0f64; 4];
    for (k, v) in acc.iter().enumerate() {
        sum[k % 4] += v;
    }
    (sum[0] + sum[1]) + (sum[2] + sum[3]) + tail
}

/// `A = L Lᵀ` in place on a row-major copy (dot-product form, row by row).
#[inline(always)]
fn cholesky_body(n: usize, l: &mut [f64]) -> bool {
    for i in 0..n {
        for j in 0..=i {
            let (head, tail) = l.split_at_mut(i * n);
            let row_i = &tail[..n];
            let s = if j == i {
                row_i[i] - dot_body(&row_i[..i], &row_i[..i])
            } else {
                let row_j = &head[j * n..j * n + n];
                (row_i[j] - dot_body(&row_i[..j], &row_j[..j])) / row_j[j]
            };
            if j == i {
                if s <= 0.0 || !s.is_finite() {
                    return false;
                }
                tail[i] = s.sqrt();
            } else {
                tail[j] = s;
            }
        }
        for x in &mut l[i * n + i + 1..(i + 1) * n] {
            *x = 0.0;
        }
    }
    true
}

/// `(L Lᵀ)⁻¹` via `M = L⁻¹` kept transposed, so both passes read contiguous rows.
#[inline(always)]
fn inverse_body(n: usize, l: &[f64], out: &mut [f64]) {
    // mt[j][i] = M[i][j] for i ≥ j: row j of mt holds column j of M.
    let mut mt = vec![0.0; n * n];
    for j in 0..n {
        mt[j * n + j] = 1.0 / l[j * n + j];
        for i in j + 1..n {
            let s = dot_body(&l[i * n + j..i * n + i], &mt[j * n + j..j * n + i]);
            mt[j * n + i] = -s / l[i * n + i];
        }
    }
    for a in 0..n {
        for b in 0..=a {
            // (MᵀM)_ab = Σ_{k ≥ a} M_ka M_kb, because M is lower triangular and a ≥ b.
            let v = dot_body(&mt[a * n + a..(a + 1) * n], &mt[b * n + a..(b + 1) * n]);
            out[a * n + b] = v;
            out[b * n + a] = v;
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod wide {
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
        super::dot_body(a, b)
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn cholesky(n: usize, l: &mut [f64]) -> bool {
        super::cholesky_body(n, l)
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn inverse(n: usize, l: &[f64], out: &mut [f64]) {
        super::inverse_body(n, l, out)
    }
}

#[cfg(target_arch = "x86_64")]
fn has_avx2_fma() -> bool {
    use std::sync::OnceLock;
    static WIDE: OnceLock<bool> = OnceLock::new();
    *WIDE.get_or_init(|| is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"))
}

/// Dot product of two equally long slices (the shorter length is used).
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if has_avx2_fma() {
        // SAFETY: the CPU supports AVX2 and FMA (checked at run time just above).
        return unsafe { wide::dot(a, b) };
    }
    dot_body(a, b)
}

fn cholesky_in_place(n: usize, l: &mut [f64]) -> bool {
    #[cfg(target_arch = "x86_64")]
    if has_avx2_fma() {
        // SAFETY: the CPU supports AVX2 and FMA (checked at run time just above).
        return unsafe { wide::cholesky(n, l) };
    }
    cholesky_body(n, l)
}

impl Cholesky {
    /// Factorises the symmetric matrix `a` (row-major, n × n), adding a growing multiple of the
    /// mean diagonal when it is numerically indefinite (the usual fix for clustered points).
    pub fn new_with_jitter(n: usize, a: &[f64]) -> Result<Self, LinalgError> {
        assert_eq!(a.len(), n * n, "matrix buffer must be n × n");
        let mean_diag = if n == 0 {
            1.0
        } else {
            ((0..n).map(|i| a[i * n + i]).sum::<f64>() / n as f64)
                .abs()
                .max(f64::MIN_POSITIVE)
        };
        let mut jitter = 0.0;
        let mut l = a.to_vec();
        for attempt in 0..8 {
            if attempt > 0 {
                jitter = mean_diag * 1e-9 * 10f64.powi(attempt);
                l.copy_from_slice(a);
                for i in 0..n {
                    l[i * n + i] += jitter;
                }
            }
            if cholesky_in_place(n, &mut l) {
                return Ok(Cholesky { n, l, jitter });
            }
        }
        Err(LinalgError::NotPositiveDefinite { jitter })
    }

    /// Matrix size n.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The jitter that had to be added to the diagonal (0 when none was needed).
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// Row `i` of `L` up to and including the diagonal.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.l[i * self.n..i * self.n + i + 1]
    }

    /// `log det(L Lᵀ)`.
    pub fn log_det(&self) -> f64 {
        2.0 * (0..self.n)
            .map(|i| self.l[i * self.n + i].ln())
            .sum::<f64>()
    }

    /// Solves `L x = b` in place.
    pub fn solve_lower_in_place(&self, b: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            let s = dot(&self.l[i * n..i * n + i], &b[..i]);
            b[i] = (b[i] - s) / self.l[i * n + i];
        }
    }

    /// Solves `Lᵀ x = b` in place (column-oriented, so it reads rows of `L`).
    pub fn solve_upper_in_place(&self, b: &mut [f64]) {
        let n = self.n;
        for i in (0..n).rev() {
            let xi = b[i] / self.l[i * n + i];
            b[i] = xi;
            for (bk, lk) in b[..i].iter_mut().zip(&self.l[i * n..i * n + i]) {
                *bk -= lk * xi;
            }
        }
    }

    /// Solves `(L Lᵀ) x = b`.
    pub fn solve(&self, b: &[f64]) -> Vec<f64> {
        let mut x = b.to_vec();
        self.solve_lower_in_place(&mut x);
        self.solve_upper_in_place(&mut x);
        x
    }

    /// The full inverse `(L Lᵀ)⁻¹`, row-major.
    pub fn inverse(&self) -> Vec<f64> {
        let n = self.n;
        let mut out = vec![0.0; n * n];
        #[cfg(target_arch = "x86_64")]
        if has_avx2_fma() {
            // SAFETY: the CPU supports AVX2 and FMA (checked at run time just above).
            unsafe { wide::inverse(n, &self.l, &mut out) };
            return out;
        }
        inverse_body(n, &self.l, &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd(n: usize) -> Vec<f64> {
        // A = B Bᵀ + n I with a fixed, irregular B.
        let b: Vec<f64> = (0..n * n)
            .map(|k| ((k * 37 % 11) as f64 - 5.0) / 7.0)
            .collect();
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = (0..n).map(|k| b[i * n + k] * b[j * n + k]).sum::<f64>();
            }
            a[i * n + i] += n as f64;
        }
        a
    }

    #[test]
    fn factor_times_its_transpose_gives_back_the_matrix() {
        let n = 13;
        let a = spd(n);
        let c = Cholesky::new_with_jitter(n, &a).unwrap();
        assert_eq!(c.jitter(), 0.0);
        for i in 0..n {
            for j in 0..n {
                let v: f64 = (0..n)
                    .map(|k| {
                        let lik = if k <= i { c.row(i)[k] } else { 0.0 };
                        let ljk = if k <= j { c.row(j)[k] } else { 0.0 };
                        lik * ljk
                    })
                    .sum();
                assert!((v - a[i * n + j]).abs() < 1e-10);
            }
        }
    }

    #[test]
    fn inverse_and_solve_agree_with_the_identity() {
        for n in [1, 2, 5, 20, 21] {
            check_inverse(n);
        }
    }

    fn check_inverse(n: usize) {
        let a = spd(n);
        let c = Cholesky::new_with_jitter(n, &a).unwrap();
        let inv = c.inverse();
        for i in 0..n {
            for j in 0..n {
                let v: f64 = (0..n).map(|k| a[i * n + k] * inv[k * n + j]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((v - want).abs() < 1e-10, "({i},{j}) = {v}");
            }
        }
        let b: Vec<f64> = (0..n).map(|i| i as f64 - 3.0).collect();
        let x = c.solve(&b);
        for i in 0..n {
            let v: f64 = (0..n).map(|k| a[i * n + k] * x[k]).sum();
            assert!((v - b[i]).abs() < 1e-10);
        }
    }

    #[test]
    fn log_det_matches_the_product_of_a_diagonal() {
        let a = vec![2.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 5.0];
        let c = Cholesky::new_with_jitter(3, &a).unwrap();
        assert!((c.log_det() - 30f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn a_rank_deficient_matrix_is_factorised_with_jitter() {
        // Two identical points under a unit kernel: [[1,1],[1,1]] is singular.
        let a = vec![1.0, 1.0, 1.0, 1.0];
        let c = Cholesky::new_with_jitter(2, &a).unwrap();
        assert!(c.jitter() > 0.0);
    }

    #[test]
    fn an_indefinite_matrix_is_reported() {
        let a = vec![1.0, 3.0, 3.0, 1.0];
        assert!(Cholesky::new_with_jitter(2, &a).is_err());
    }

    #[test]
    fn dot_handles_lengths_that_are_not_multiples_of_eight() {
        let a: Vec<f64> = (0..19).map(f64::from).collect();
        let want: f64 = a.iter().map(|x| x * x).sum();
        assert_eq!(dot(&a, &a), want);
    }
}
