//! Central finite differences against hand-written gradients (tests only).

/// Checks `analytic[i]` against (L(+ε) − L(−ε)) / 2ε for a sample of indices, where
/// `loss(i, δ)` evaluates the loss with parameter i shifted by δ.
pub fn check_gradient(name: &str, analytic: &[f32], loss: &mut dyn FnMut(usize, f32) -> f64) {
    let eps = 1e-2_f32;
    let stride = (analytic.len() / 40).max(1);
    for i in (0..analytic.len()).step_by(stride) {
        let numeric = (loss(i, eps) - loss(i, -eps)) / (2.0 * f64::from(eps));
        let a = f64::from(analytic[i]);
        let err = (a - numeric).abs() / (a.abs() + numeric.abs()).max(1e-2);
        assert!(
            err < 2e-2,
            "{name}[{i}]: analytic {a} vs numeric {numeric} (relative error {err})"
        );
    }
}
