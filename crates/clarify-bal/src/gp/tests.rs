//! The GP against closed forms and on synthetic data.

use super::*;
use crate::synthetic;

fn obs(point: Vec<f64>, value: f64, noise_var: f64) -> Observation {
    Observation {
        point,
        value,
        noise_var,
    }
}

fn hyper(d: usize, ls: f64, s2: f64, floor: f64, mean: f64) -> Hyperparameters {
    Hyperparameters {
        lengthscales: vec![ls; d],
        outputscale: s2,
        noise_floor: floor,
        mean,
    }
}

#[test]
fn single_observation_posterior_matches_the_closed_form() {
    let (s2, floor, extra, c) = (1.3, 0.05, 0.1, 0.4);
    let y = 0.8;
    let data = [obs(vec![0.2, -0.1], y, extra)];
    let h = hyper(2, 0.7, s2, floor, c);
    for kernel in [KernelKind::Matern52, KernelKind::Rbf] {
        let gp = GaussianProcess::with_hyperparameters(&data, kernel, InputScaling::Identity, &h)
            .unwrap();
        let z = vec![0.5, 0.3];
        let r2 = ((0.5f64 - 0.2) / 0.7).powi(2) + ((0.3f64 + 0.1) / 0.7).powi(2);
        let k = s2 * kernel.correlation(r2);
        // One observation: y_mean = y and y_std = 1, so the prior mean is y + c.
        let m = y + c;
        let want_mean = m + k * (y - m) / (s2 + floor + extra);
        let want_var = s2 - k * k / (s2 + floor + extra);
        let p = gp.predict(&[z]).unwrap()[0];
        assert!((p.mean - want_mean).abs() < 1e-12, "{kernel:?}");
        assert!((p.variance - want_var).abs() < 1e-12, "{kernel:?}");
    }
}

#[test]
fn noise_free_gp_interpolates_its_observations() {
    let data: Vec<Observation> = (0..6)
        .map(|i| {
            let t = i as f64 / 5.0;
            obs(vec![t, 1.0 - t * t], (3.0 * t).sin(), 0.0)
        })
        .collect();
    let h = hyper(2, 0.4, 1.0, 1e-12, 0.0);
    let gp = GaussianProcess::with_hyperparameters(
        &data,
        KernelKind::Matern52,
        InputScaling::Identity,
        &h,
    )
    .unwrap();
    let points: Vec<Vec<f64>> = data.iter().map(|o| o.point.clone()).collect();
    for (p, o) in gp.predict(&points).unwrap().iter().zip(&data) {
        assert!((p.mean - o.value).abs() < 1e-5, "{} vs {}", p.mean, o.value);
        assert!(p.variance < 1e-6);
    }
}

#[test]
fn joint_covariance_is_symmetric_with_the_predictive_variances_on_its_diagonal() {
    let d = synthetic::dataset(15, 8, 1, 0.05);
    let data: Vec<Observation> =
        d.x.iter()
            .zip(&d.y)
            .map(|(x, y)| obs(x.clone(), *y, 0.0))
            .collect();
    let gp = GaussianProcess::fit(&data, &GpConfig::default()).unwrap();
    let q = synthetic::dataset(5, 8, 2, 0.0).x;
    let cov = gp.joint_covariance(&q).unwrap();
    let pred = gp.predict(&q).unwrap();
    for a in 0..5 {
        assert!((cov[a * 5 + a] - pred[a].variance).abs() < 1e-10);
        for b in 0..5 {
            assert_eq!(cov[a * 5 + b], cov[b * 5 + a]);
        }
    }
}

#[test]
fn noisier_observations_leave_more_posterior_variance() {
    let data = [obs(vec![-1.0], 0.5, 0.2), obs(vec![1.0], 0.5, 0.001)];
    let h = hyper(1, 0.3, 1.0, 1e-4, 0.0);
    let gp = GaussianProcess::with_hyperparameters(
        &data,
        KernelKind::Matern52,
        InputScaling::Identity,
        &h,
    )
    .unwrap();
    let p = gp.predict(&[vec![-1.0], vec![1.0]]).unwrap();
    assert!(p[0].variance > 10.0 * p[1].variance, "{p:?}");
}

#[test]
fn fitting_recovers_the_function_and_the_noise_level_on_synthetic_data() {
    let noise = 0.05;
    let train = synthetic::dataset(120, 16, synthetic::train_seed(120), noise);
    let data: Vec<Observation> = train
        .x
        .iter()
        .zip(&train.y)
        .map(|(x, y)| obs(x.clone(), *y, 0.0))
        .collect();
    let gp = GaussianProcess::fit(&data, &GpConfig::default()).unwrap();
    let test = synthetic::dataset(200, 16, synthetic::TEST_SEED, 0.0);
    let pred = gp.predict(&test.x).unwrap();
    let mse = pred
        .iter()
        .zip(&test.y)
        .map(|(p, y)| (p.mean - y).powi(2))
        .sum::<f64>()
        / 200.0;
    let sd = {
        let m = test.y.iter().sum::<f64>() / 200.0;
        (test.y.iter().map(|y| (y - m).powi(2)).sum::<f64>() / 200.0).sqrt()
    };
    assert!(mse.sqrt() < 0.25 * sd, "rmse {} vs sd {sd}", mse.sqrt());
    let learned_noise_sd = gp.observation_noise(0.0).sqrt();
    assert!(
        (0.5 * noise..3.0 * noise).contains(&learned_noise_sd),
        "noise sd {learned_noise_sd}"
    );
}

#[test]
fn a_warm_start_never_ends_worse_than_the_start_itself() {
    let train = synthetic::dataset(30, 8, 4, 0.05);
    let data: Vec<Observation> = train
        .x
        .iter()
        .zip(&train.y)
        .map(|(x, y)| obs(x.clone(), *y, 0.0))
        .collect();
    let config = GpConfig::default();
    let cold = GaussianProcess::fit(&data, &config).unwrap();
    let warm = GaussianProcess::fit_warm(&data, &config, Some(cold.hyperparameters())).unwrap();
    assert!(warm.report().objective <= cold.report().objective + 1e-9);
}

#[test]
fn fitting_is_deterministic_for_a_seed() {
    let train = synthetic::dataset(25, 8, 9, 0.05);
    let data: Vec<Observation> = train
        .x
        .iter()
        .zip(&train.y)
        .map(|(x, y)| obs(x.clone(), *y, 0.0))
        .collect();
    let a = GaussianProcess::fit(&data, &GpConfig::default()).unwrap();
    let b = GaussianProcess::fit(&data, &GpConfig::default()).unwrap();
    assert_eq!(a.hyperparameters(), b.hyperparameters());
}

#[test]
fn mismatched_dimensions_and_non_finite_values_are_rejected() {
    let bad = [obs(vec![0.0, 1.0], 0.1, 0.0), obs(vec![0.0], 0.2, 0.0)];
    assert!(matches!(
        GaussianProcess::fit(&bad, &GpConfig::default()),
        Err(GpError::Dimension { index: 1, .. })
    ));
    let nan = [obs(vec![f64::NAN], 0.1, 0.0)];
    assert!(matches!(
        GaussianProcess::fit(&nan, &GpConfig::default()),
        Err(GpError::NonFinite { index: 0 })
    ));
    assert!(matches!(
        GaussianProcess::fit(&[], &GpConfig::default()),
        Err(GpError::NoObservations)
    ));
}

#[test]
fn repeated_points_are_handled() {
    let data: Vec<Observation> = (0..8)
        .map(|i| obs(vec![0.5, 0.5], 0.1 * i as f64, 0.0))
        .collect();
    let gp = GaussianProcess::fit(&data, &GpConfig::default()).unwrap();
    let p = gp.predict(&[vec![0.5, 0.5]]).unwrap()[0];
    assert!((p.mean - 0.35).abs() < 0.05, "{p:?}");
}
