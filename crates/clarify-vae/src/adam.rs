//! Adam with global-norm gradient clipping.

use crate::model::Weights;

/// Adam state (Kingma & Ba 2015) over every weight matrix.
#[derive(Debug, Clone)]
pub struct Adam {
    /// Learning rate.
    pub lr: f32,
    /// Largest global gradient norm applied; larger gradients are scaled down (RNNs spike).
    pub clip: f32,
    beta1: f32,
    beta2: f32,
    eps: f32,
    step: i32,
    m: Weights,
    v: Weights,
}

impl Adam {
    /// Fresh state for weights shaped like `w`.
    pub fn new(w: &Weights, lr: f32) -> Self {
        Adam {
            lr,
            clip: 5.0,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            step: 0,
            m: w.zeros_like(),
            v: w.zeros_like(),
        }
    }

    /// Applies one update from gradient `g`; returns the gradient norm before clipping.
    pub fn update(&mut self, w: &mut Weights, g: &Weights) -> f32 {
        let norm = g
            .named()
            .iter()
            .flat_map(|(_, m)| m.data.iter())
            .map(|x| f64::from(*x) * f64::from(*x))
            .sum::<f64>()
            .sqrt() as f32;
        let scale = if norm > self.clip {
            self.clip / norm
        } else {
            1.0
        };
        self.step += 1;
        let c1 = 1.0 - self.beta1.powi(self.step);
        let c2 = 1.0 - self.beta2.powi(self.step);
        let grads: Vec<&[f32]> = g
            .named()
            .into_iter()
            .map(|(_, m)| m.data.as_slice())
            .collect();
        let ms = self.m.mats_mut();
        let vs = self.v.mats_mut();
        for (((wm, gm), mm), vm) in w.mats_mut().into_iter().zip(grads).zip(ms).zip(vs) {
            let moments = mm.data.iter_mut().zip(vm.data.iter_mut());
            for ((wi, &g), (m, v)) in wm.data.iter_mut().zip(gm).zip(moments) {
                let gi = g * scale;
                *m = self.beta1 * *m + (1.0 - self.beta1) * gi;
                *v = self.beta2 * *v + (1.0 - self.beta2) * gi * gi;
                *wi -= self.lr * (*m / c1) / ((*v / c2).sqrt() + self.eps);
            }
        }
        norm
    }
}
