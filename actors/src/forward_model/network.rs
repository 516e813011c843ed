//! The MDN of Sec. 2.3.2: z = (μ − mean) / scale, h = tanh(W_h z + b_h), o = W_o h + b_o.
//! The 16 output rows follow `lcmtypes/mdn_model.lcm`: rows 0..4 are the mixing logits
//! (Π = softmax), rows 4..12 the kernel means s̄_i (kernel-major: x, y of kernel 0, then
//! kernel 1, …), rows 12..16 the log standard deviations ln σ_i (one per kernel: isotropic).

use crate::nn::activation::{argmax, log_sum_exp, tanh_grad_from_output};
use crate::nn::Dense;

/// Inputs: the 7 arm joints μ.
pub const INPUTS: usize = 7;
/// Hidden tanh units (Sec. 3).
pub const HIDDEN: usize = 20;
/// Gaussian kernels (Sec. 3).
pub const KERNELS: usize = 4;
/// Output dimensions: the normalised image position (x, y).
pub const OUTPUTS: usize = 2;
/// Output rows: logits, means, log sigmas.
pub const OUT_ROWS: usize = KERNELS * (OUTPUTS + 2);

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Output row of kernel `k`'s mixing logit.
pub const fn logit_row(k: usize) -> usize {
    k
}
/// Output row of coordinate `d` of kernel `k`'s mean.
pub const fn mean_row(k: usize, d: usize) -> usize {
    KERNELS + k * OUTPUTS + d
}
/// Output row of kernel `k`'s ln σ.
pub const fn log_sigma_row(k: usize) -> usize {
    KERNELS + KERNELS * OUTPUTS + k
}

/// The trained (or initial) network with its input standardisation.
#[derive(Debug, Clone, PartialEq)]
pub struct Mdn {
    pub hidden: Dense<INPUTS, HIDDEN>,
    pub out: Dense<HIDDEN, OUT_ROWS>,
    /// Subtracted from μ before the first layer (the training set's mean).
    pub input_mean: [f64; INPUTS],
    /// μ − mean is divided by it (the training set's standard deviation, or 1 for a joint
    /// that did not move).
    pub input_scale: [f64; INPUTS],
}

/// The Gaussian mixture the network outputs for one μ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mixture {
    /// Π_i (softmax of the logits).
    pub pi: [f64; KERNELS],
    /// s̄_i.
    pub means: [[f64; OUTPUTS]; KERNELS],
    /// ln σ_i.
    pub log_sigma: [f64; KERNELS],
}

/// g(μ) of Sec. 2.3.2: the most probable kernel's mean and variance and ∂g/∂μ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// i* = argmax_i Π_i.
    pub kernel: usize,
    /// g(μ) = s̄_{i*}.
    pub mean: [f64; OUTPUTS],
    /// σ_{i*}² (per coordinate: the kernels are isotropic).
    pub variance: f64,
    /// ∂s̄_{i*}/∂μ, row d = output coordinate, column j = joint.
    pub jacobian: [[f64; INPUTS]; OUTPUTS],
}

impl Prediction {
    /// Whether every number is finite and the variance positive.
    pub fn is_valid(&self) -> bool {
        self.mean.iter().all(|v| v.is_finite())
            && self.variance.is_finite()
            && self.variance > 0.0
            && self.jacobian.iter().flatten().all(|v| v.is_finite())
    }
}

/// The activations of one forward pass, kept for the backward pass.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Pass {
    pub z: [f64; INPUTS],
    pub h: [f64; HIDDEN],
    pub o: [f64; OUT_ROWS],
}

impl Mdn {
    /// Standardised input z = (μ − mean) / scale.
    #[inline]
    pub fn standardise(&self, mu: &[f64; INPUTS]) -> [f64; INPUTS] {
        let mut z = [0.0; INPUTS];
        for j in 0..INPUTS {
            z[j] = (mu[j] - self.input_mean[j]) / self.input_scale[j];
        }
        z
    }

    #[inline]
    pub(crate) fn pass_standardised(&self, z: &[f64; INPUTS]) -> Pass {
        let mut h = self.hidden.forward(z);
        for v in &mut h {
            *v = v.tanh();
        }
        let o = self.out.forward(&h);
        Pass { z: *z, h, o }
    }

    /// The network's raw 16 outputs for μ (rows as in the module doc).
    pub fn outputs(&self, mu: &[f64; INPUTS]) -> [f64; OUT_ROWS] {
        self.pass_standardised(&self.standardise(mu)).o
    }

    /// The mixture for μ.
    pub fn mixture(&self, mu: &[f64; INPUTS]) -> Mixture {
        mixture_of(&self.outputs(mu))
    }

    /// g(μ), its variance and the kernel i*, without the Jacobian.
    pub fn g(&self, mu: &[f64; INPUTS]) -> ([f64; OUTPUTS], f64, usize) {
        let o = self.outputs(mu);
        let k = argmax(&o[..KERNELS]);
        (
            [o[mean_row(k, 0)], o[mean_row(k, 1)]],
            (2.0 * o[log_sigma_row(k)]).exp(),
            k,
        )
    }

    /// g(μ) with the analytic Jacobian ∂g/∂μ from the backward pass through the kernel i*'s
    /// mean rows: ∂s̄_{i*,d}/∂μ_j = Σ_h W_o[d, h] (1 − h_h²) W_h[h, j] / scale_j.
    ///
    /// The paper's Eq. for ∂g/∂μ multiplies this by the posterior weight and the prediction
    /// error (Bishop's gradient of the NLL); active inference (Eq. 5, 6) needs the Jacobian of
    /// g itself and applies the error there, which is what this returns.
    pub fn predict(&self, mu: &[f64; INPUTS]) -> Prediction {
        let p = self.pass_standardised(&self.standardise(mu));
        let k = argmax(&p.o[..KERNELS]);
        let mut jacobian = [[0.0; INPUTS]; OUTPUTS];
        for (d, jrow) in jacobian.iter_mut().enumerate() {
            let wo = &self.out.w[mean_row(k, d)];
            for ((w, h), wrow) in wo.iter().zip(&p.h).zip(&self.hidden.w) {
                let c = w * tanh_grad_from_output(*h);
                for (jv, wh) in jrow.iter_mut().zip(wrow) {
                    *jv += c * wh;
                }
            }
            for (jv, s) in jrow.iter_mut().zip(&self.input_scale) {
                *jv /= s;
            }
        }
        Prediction {
            kernel: k,
            mean: [p.o[mean_row(k, 0)], p.o[mean_row(k, 1)]],
            variance: (2.0 * p.o[log_sigma_row(k)]).exp(),
            jacobian,
        }
    }

    /// ℒ = −ln Σ_i Π_i 𝒩(y; s̄_i, σ_i² I) for one sample (Sec. 2.3.2), by log-sum-exp.
    pub fn nll(&self, mu: &[f64; INPUTS], y: &[f64; OUTPUTS]) -> f64 {
        nll_of(&self.outputs(mu), y).0
    }

    /// The mean NLL over a data set (NaN for an empty one).
    pub fn mean_nll(&self, inputs: &[[f64; INPUTS]], targets: &[[f64; OUTPUTS]]) -> f64 {
        let n = inputs.len().min(targets.len());
        inputs
            .iter()
            .zip(targets)
            .map(|(x, y)| self.nll(x, y))
            .sum::<f64>()
            / n as f64
    }

    /// Backward pass of one sample's NLL: adds its parameter gradients into `gh`, `go` and
    /// returns the NLL. `z` is the standardised input.
    #[inline]
    pub(crate) fn accumulate_grad(
        &self,
        z: &[f64; INPUTS],
        y: &[f64; OUTPUTS],
        gh: &mut Dense<INPUTS, HIDDEN>,
        go: &mut Dense<HIDDEN, OUT_ROWS>,
    ) -> f64 {
        let p = self.pass_standardised(z);
        let (loss, d_o) = nll_of(&p.o, y);
        Dense::accumulate_grad(&p.h, &d_o, go);
        let mut da = self.out.backward_input(&d_o);
        for (a, h) in da.iter_mut().zip(&p.h) {
            *a *= tanh_grad_from_output(*h);
        }
        Dense::accumulate_grad(&p.z, &da, gh);
        loss
    }

    /// The mean NLL over a data set and its gradient with respect to every parameter (the
    /// input standardisation is fixed).
    pub fn loss_and_grad(
        &self,
        inputs: &[[f64; INPUTS]],
        targets: &[[f64; OUTPUTS]],
    ) -> (f64, Dense<INPUTS, HIDDEN>, Dense<HIDDEN, OUT_ROWS>) {
        let mut gh = Dense::zeros();
        let mut go = Dense::zeros();
        let n = inputs.len().min(targets.len());
        let mut loss = 0.0;
        for (x, y) in inputs.iter().zip(targets) {
            loss += self.accumulate_grad(&self.standardise(x), y, &mut gh, &mut go);
        }
        let s = 1.0 / n.max(1) as f64;
        gh.scale(s);
        go.scale(s);
        (loss * s, gh, go)
    }
}

/// The mixture encoded by the 16 outputs.
pub fn mixture_of(o: &[f64; OUT_ROWS]) -> Mixture {
    let logits: [usize; KERNELS] = std::array::from_fn(logit_row);
    let lse = log_sum_exp(&logits.map(|r| o[r]));
    Mixture {
        pi: logits.map(|r| (o[r] - lse).exp()),
        means: std::array::from_fn(|k| [o[mean_row(k, 0)], o[mean_row(k, 1)]]),
        log_sigma: std::array::from_fn(|k| o[log_sigma_row(k)]),
    }
}

/// One sample's NLL and its gradient with respect to the 16 outputs (Bishop 1994, with the
/// posterior γ_i = Π_i 𝒩_i / Σ_j Π_j 𝒩_j):
/// ∂ℒ/∂logit_i = Π_i − γ_i, ∂ℒ/∂s̄_i = γ_i (s̄_i − y) / σ_i², ∂ℒ/∂ln σ_i = γ_i (D − |y − s̄_i|² / σ_i²).
#[inline]
pub(crate) fn nll_of(o: &[f64; OUT_ROWS], y: &[f64; OUTPUTS]) -> (f64, [f64; OUT_ROWS]) {
    let d = OUTPUTS as f64;
    let mut logit = [0.0; KERNELS];
    logit.copy_from_slice(&o[..KERNELS]);
    let lse_pi = log_sum_exp(&logit);
    let mut joint = [0.0; KERNELS]; // ln Π_i + ln 𝒩_i
    let mut r2 = [0.0; KERNELS]; // |y − s̄_i|² / σ_i²
    for k in 0..KERNELS {
        let ls = o[log_sigma_row(k)];
        let inv_var = (-2.0 * ls).exp();
        let dx = y[0] - o[mean_row(k, 0)];
        let dy = y[1] - o[mean_row(k, 1)];
        r2[k] = (dx * dx + dy * dy) * inv_var;
        joint[k] = logit[k] - lse_pi - 0.5 * d * LN_2PI - d * ls - 0.5 * r2[k];
    }
    let lse = log_sum_exp(&joint);
    let mut g = [0.0; OUT_ROWS];
    for k in 0..KERNELS {
        let gamma = (joint[k] - lse).exp();
        let pi = (logit[k] - lse_pi).exp();
        g[logit_row(k)] = pi - gamma;
        let inv_var = (-2.0 * o[log_sigma_row(k)]).exp();
        for c in 0..OUTPUTS {
            g[mean_row(k, c)] = gamma * (o[mean_row(k, c)] - y[c]) * inv_var;
        }
        g[log_sigma_row(k)] = gamma * (d - r2[k]);
    }
    (-lse, g)
}
