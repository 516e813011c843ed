//! Adam (Kingma & Ba 2015), the optimiser of both networks in the paper (Sec. 2.3.2, 2.3.3):
//! m ← β1 m + (1 − β1) g, v ← β2 v + (1 − β2) g², θ ← θ − lr · m̂ / (√v̂ + ε) with the
//! bias-corrected m̂ = m / (1 − β1^t), v̂ = v / (1 − β2^t).

use serde::{Deserialize, Serialize};

/// Adam's hyper-parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdamConfig {
    pub lr: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
}

impl Default for AdamConfig {
    /// Kingma & Ba's defaults with the paper's classifier rate 0.01 (Sec. 2.3.3).
    fn default() -> Self {
        Self {
            lr: 0.01,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
        }
    }
}

/// Adam's state over a fixed number of parameters, which a step visits as a sequence of
/// (parameters, gradients) tensors in the same order every time.
#[derive(Debug, Clone, PartialEq)]
pub struct Adam {
    pub config: AdamConfig,
    t: u64,
    m: Vec<f64>,
    v: Vec<f64>,
}

impl Adam {
    /// A fresh optimiser for `num_params` parameters.
    pub fn new(config: AdamConfig, num_params: usize) -> Self {
        Self {
            config,
            t: 0,
            m: vec![0.0; num_params],
            v: vec![0.0; num_params],
        }
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.t
    }

    /// One step over the tensors given, in order; their lengths must add up to the number of
    /// parameters (anything beyond is ignored; a shorter total leaves the rest untouched).
    pub fn step<'a>(&mut self, tensors: impl IntoIterator<Item = (&'a mut [f64], &'a [f64])>) {
        self.t += 1;
        let c = self.config;
        let t = self.t.min(i32::MAX as u64) as i32;
        let lr_t = c.lr * (1.0 - c.beta2.powi(t)).sqrt() / (1.0 - c.beta1.powi(t));
        let eps_t = c.eps * (1.0 - c.beta2.powi(t)).sqrt();
        let mut off = 0;
        for (p, g) in tensors {
            let n = p.len().min(g.len()).min(self.m.len().saturating_sub(off));
            let m = &mut self.m[off..off + n];
            let v = &mut self.v[off..off + n];
            for i in 0..n {
                let gi = g[i];
                m[i] = c.beta1 * m[i] + (1.0 - c.beta1) * gi;
                v[i] = c.beta2 * v[i] + (1.0 - c.beta2) * gi * gi;
                // θ −= lr m̂ / (√v̂ + ε), rewritten with the corrections folded into lr_t, eps_t.
                p[i] -= lr_t * m[i] / (v[i].sqrt() + eps_t);
            }
            off += n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_step_moves_each_parameter_by_lr_against_its_gradient_sign() {
        // With bias correction, m̂ = g and v̂ = g² at t = 1: the step is lr · g / (|g| + ε).
        let mut a = Adam::new(AdamConfig::default(), 3);
        let mut p = [1.0, 1.0, 1.0];
        a.step([(&mut p[..], &[2.0, -0.5, 0.0][..])]);
        assert!((p[0] - 0.99).abs() < 1e-9 && (p[1] - 1.01).abs() < 1e-9 && p[2] == 1.0);
        assert_eq!(a.steps(), 1);
    }

    #[test]
    fn matches_the_textbook_update_over_several_steps() {
        let c = AdamConfig {
            lr: 0.1,
            beta1: 0.8,
            beta2: 0.9,
            eps: 1e-3,
        };
        let mut a = Adam::new(c, 2);
        let (mut p, mut q) = ([0.5], [-0.25]);
        let (mut mp, mut vp, mut x) = (0.0, 0.0, 0.5f64);
        for t in 1..=5 {
            let g = 2.0 * x; // d(x²)/dx, also applied to the second tensor scaled
            mp = c.beta1 * mp + (1.0 - c.beta1) * g;
            vp = c.beta2 * vp + (1.0 - c.beta2) * g * g;
            let mh = mp / (1.0 - c.beta1.powi(t));
            let vh = vp / (1.0 - c.beta2.powi(t));
            x -= c.lr * mh / (vh.sqrt() + c.eps);
            let gp = [2.0 * p[0]];
            let gq = [2.0 * q[0]];
            a.step([(&mut p[..], &gp[..]), (&mut q[..], &gq[..])]);
        }
        assert!((p[0] - x).abs() < 1e-12, "{} vs {x}", p[0]);
        assert!(
            q[0] > -0.25 && q[0] < 0.25,
            "the second tensor descends too: {}",
            q[0]
        );
    }

    #[test]
    fn minimises_a_quadratic() {
        let mut a = Adam::new(AdamConfig::default(), 2);
        let mut p = [3.0, -2.0];
        for _ in 0..2000 {
            let g = [2.0 * (p[0] - 1.0), 4.0 * (p[1] + 0.5)];
            a.step([(&mut p[..], &g[..])]);
        }
        assert!(
            (p[0] - 1.0).abs() < 1e-3 && (p[1] + 0.5).abs() < 1e-3,
            "{p:?}"
        );
    }
}
