//! Projected L-BFGS for box-constrained minimisation, used for the GP hyperparameters.
//!
//! Bounds matter here: an unbounded line search on the marginal likelihood runs to extreme
//! lengthscales or a vanishing noise (a recurring BoTorch/GPyTorch complaint). The method keeps
//! the iterate in the box by projection, freezes the coordinates that sit on a bound with the
//! gradient pushing outward, and takes quasi-Newton steps in the rest with an Armijo
//! backtracking line search along the projected path.

use std::collections::VecDeque;

/// Settings of the optimiser.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LbfgsSettings {
    /// Number of curvature pairs kept.
    pub memory: usize,
    /// Maximum number of iterations.
    pub max_iters: usize,
    /// Stop when the projected gradient's largest entry is below this.
    pub grad_tol: f64,
    /// Stop when the relative decrease of the objective falls below this.
    pub f_tol: f64,
}

impl Default for LbfgsSettings {
    fn default() -> Self {
        LbfgsSettings {
            memory: 8,
            max_iters: 30,
            grad_tol: 1e-5,
            f_tol: 1e-7,
        }
    }
}

/// The outcome of one minimisation.
#[derive(Debug, Clone, PartialEq)]
pub struct LbfgsResult {
    /// The best point found.
    pub x: Vec<f64>,
    /// The objective there.
    pub f: f64,
    /// Iterations taken.
    pub iters: usize,
    /// Objective evaluations.
    pub evals: usize,
    /// Whether a tolerance (rather than the iteration cap) stopped it.
    pub converged: bool,
}

fn project(x: &mut [f64], lower: &[f64], upper: &[f64]) {
    for ((xi, lo), hi) in x.iter_mut().zip(lower).zip(upper) {
        *xi = xi.clamp(*lo, *hi);
    }
}

/// The gradient with the components zeroed that would push a coordinate out of its box.
fn projected_gradient(x: &[f64], g: &[f64], lower: &[f64], upper: &[f64]) -> Vec<f64> {
    (0..x.len())
        .map(|i| {
            if (x[i] <= lower[i] && g[i] > 0.0) || (x[i] >= upper[i] && g[i] < 0.0) {
                0.0
            } else {
                g[i]
            }
        })
        .collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The L-BFGS two-loop recursion: an approximation of `−H⁻¹ g` from the stored pairs.
fn two_loop(pg: &[f64], pairs: &VecDeque<(Vec<f64>, Vec<f64>, f64)>) -> Vec<f64> {
    let mut q = pg.to_vec();
    let mut alphas = Vec::with_capacity(pairs.len());
    for (s, y, rho) in pairs.iter().rev() {
        let a = rho * dot(s, &q);
        for (qi, yi) in q.iter_mut().zip(y) {
            *qi -= a * yi;
        }
        alphas.push(a);
    }
    let gamma = pairs
        .back()
        .map(|(s, y, _)| dot(s, y) / dot(y, y))
        .unwrap_or(1.0);
    for qi in &mut q {
        *qi *= gamma;
    }
    for ((s, y, rho), a) in pairs.iter().zip(alphas.iter().rev()) {
        let b = rho * dot(y, &q);
        for (qi, si) in q.iter_mut().zip(s) {
            *qi += (a - b) * si;
        }
    }
    q.iter().map(|v| -v).collect()
}

/// Minimises `f` over the box `[lower, upper]` from `x0`.
///
/// `f(x, grad)` returns the objective and writes its gradient, or `None` where it cannot be
/// evaluated (the line search then backs off, as from an infinite value).
pub fn minimize_in_box(
    mut f: impl FnMut(&[f64], &mut [f64]) -> Option<f64>,
    x0: &[f64],
    lower: &[f64],
    upper: &[f64],
    settings: &LbfgsSettings,
) -> Option<LbfgsResult> {
    let n = x0.len();
    let mut x = x0.to_vec();
    project(&mut x, lower, upper);
    let mut g = vec![0.0; n];
    let mut fx = f(&x, &mut g)?;
    let mut evals = 1;
    let mut pairs: VecDeque<(Vec<f64>, Vec<f64>, f64)> = VecDeque::new();
    let mut converged = false;
    let mut iters = 0;
    let mut g_new = vec![0.0; n];
    while iters < settings.max_iters {
        iters += 1;
        let pg = projected_gradient(&x, &g, lower, upper);
        if pg.iter().fold(0.0f64, |m, v| m.max(v.abs())) < settings.grad_tol {
            converged = true;
            break;
        }
        let mut d = two_loop(&pg, &pairs);
        for i in 0..n {
            if pg[i] == 0.0 {
                d[i] = 0.0;
            }
        }
        if dot(&d, &pg) >= 0.0 {
            // Not a descent direction (stale curvature after hitting a bound): restart.
            pairs.clear();
            d = pg.iter().map(|v| -v).collect();
        }
        let mut step = if pairs.is_empty() {
            (1.0 / pg.iter().map(|v| v * v).sum::<f64>().sqrt()).min(1.0)
        } else {
            1.0
        };
        let mut accepted = None;
        for _ in 0..30 {
            let mut trial: Vec<f64> = x.iter().zip(&d).map(|(xi, di)| xi + step * di).collect();
            project(&mut trial, lower, upper);
            let decrease: f64 = g
                .iter()
                .zip(trial.iter().zip(&x))
                .map(|(gi, (t, xi))| gi * (t - xi))
                .sum();
            evals += 1;
            if let Some(ft) = f(&trial, &mut g_new)
                && ft.is_finite()
                && ft <= fx + 1e-4 * decrease
            {
                accepted = Some((trial, ft));
                break;
            }
            step *= 0.5;
        }
        let Some((x_new, f_new)) = accepted else {
            if pairs.is_empty() {
                // Even a tiny steepest-descent step does not decrease f: a (local) minimum.
                converged = true;
                break;
            }
            pairs.clear();
            continue;
        };
        let s: Vec<f64> = x_new.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = g_new.iter().zip(&g).map(|(a, b)| a - b).collect();
        let sy = dot(&s, &y);
        if sy > 1e-12 * dot(&y, &y).sqrt() * dot(&s, &s).sqrt() && sy > 0.0 {
            pairs.push_back((s, y, 1.0 / sy));
            if pairs.len() > settings.memory {
                pairs.pop_front();
            }
        }
        let rel = (fx - f_new).abs() / fx.abs().max(f_new.abs()).max(1.0);
        x = x_new;
        fx = f_new;
        g.copy_from_slice(&g_new);
        if rel < settings.f_tol {
            converged = true;
            break;
        }
    }
    Some(LbfgsResult {
        x,
        f: fx,
        iters,
        evals,
        converged,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rosenbrock(x: &[f64], g: &mut [f64]) -> Option<f64> {
        let (a, b) = (x[0], x[1]);
        g[0] = -2.0 * (1.0 - a) - 400.0 * a * (b - a * a);
        g[1] = 200.0 * (b - a * a);
        Some((1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2))
    }

    #[test]
    fn finds_the_rosenbrock_minimum_inside_the_box() {
        let settings = LbfgsSettings {
            max_iters: 500,
            ..LbfgsSettings::default()
        };
        let r = minimize_in_box(
            rosenbrock,
            &[-1.2, 1.0],
            &[-5.0, -5.0],
            &[5.0, 5.0],
            &settings,
        )
        .unwrap();
        assert!(
            (r.x[0] - 1.0).abs() < 1e-4 && (r.x[1] - 1.0).abs() < 1e-4,
            "{r:?}"
        );
    }

    #[test]
    fn stops_on_the_bound_when_the_minimum_lies_outside() {
        // min (x − 3)² + (y + 1)² over [0, 2] × [0, 2] is at (2, 0).
        let f = |x: &[f64], g: &mut [f64]| {
            g[0] = 2.0 * (x[0] - 3.0);
            g[1] = 2.0 * (x[1] + 1.0);
            Some((x[0] - 3.0).powi(2) + (x[1] + 1.0).powi(2))
        };
        let r = minimize_in_box(
            f,
            &[1.0, 1.0],
            &[0.0, 0.0],
            &[2.0, 2.0],
            &LbfgsSettings::default(),
        )
        .unwrap();
        assert!((r.x[0] - 2.0).abs() < 1e-9 && r.x[1].abs() < 1e-9, "{r:?}");
        assert!(r.converged);
    }

    #[test]
    fn backs_off_from_points_where_the_objective_is_undefined() {
        // ln is undefined for x ≤ 0; min of x − ln x is at 1.
        let f = |x: &[f64], g: &mut [f64]| {
            if x[0] <= 0.0 {
                return None;
            }
            g[0] = 1.0 - 1.0 / x[0];
            Some(x[0] - x[0].ln())
        };
        let r = minimize_in_box(f, &[8.0], &[-10.0], &[10.0], &LbfgsSettings::default()).unwrap();
        assert!((r.x[0] - 1.0).abs() < 1e-4, "{r:?}");
    }
}
