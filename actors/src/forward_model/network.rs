//! The MDN of Sec. 2.3.2: z = (μ − mean) / scale, h = tanh(W_h z + b_h), o = W_o h + b_o.
//! The 16 output rows follow `lcmtypes/mdn_model.lcm`: rows 0..4 are the mixing logits
//! (Π = softmax), rows 4..12 the kernel means s̄_i (kernel-major: x, y of kernel 0, then
//! kernel 1, …), rows 12..16 the log standard deviations ln σ_i (one per kernel: isotropic).

use crate::nn::activation::{argmax, log_sum_exp, tanh_grad_from_output};
use crate::nn::lanes;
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
    pub h: [f64; HIDDEN],
    pub o: [f64; OUT_ROWS],
}

/// The activations of L samples' forward passes, side by side (`h[unit][l]`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Passes<const L: usize> {
    pub h: [[f64; L]; HIDDEN],
    pub o: [[f64; L]; OUT_ROWS],
}

/// The samples one call of [`Mdn::accumulate_grad_lanes`] takes in training: two AVX2 vectors.
pub(crate) const LANES: usize = 8;

/// A minibatch: the samples `batch` (indices) of the standardised inputs `z` and targets `y`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Minibatch<'a> {
    pub z: &'a [[f64; INPUTS]],
    pub y: &'a [[f64; OUTPUTS]],
    pub batch: &'a [usize],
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
        let p = self.passes(&z.map(|v| [v]));
        Pass {
            h: p.h.map(|[v]| v),
            o: p.o.map(|[v]| v),
        }
    }

    /// The forward passes of L standardised inputs side by side.
    #[inline(always)]
    pub(crate) fn passes<const L: usize>(&self, z: &[[f64; L]; INPUTS]) -> Passes<L> {
        let mut h = self.hidden.forward_lanes(z);
        lanes::tanh_in_place(h.as_flattened_mut());
        let o = self.out.forward_lanes(&h);
        Passes { h, o }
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
        let [loss] = nll_lanes(&self.outputs(mu).map(|v| [v]), &y.map(|v| [v])).0;
        loss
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

    /// Backward pass of L samples' NLLs (standardised inputs `z`, targets `y`): adds their
    /// parameter gradients into `gh`, `go`, sample after sample, and returns their NLLs. The
    /// forward passes and the NLLs' gradients with respect to the outputs are computed side by
    /// side; the backward pass into the weights one sample at a time (each is a vector
    /// operation over a layer's inputs already).
    #[inline(always)]
    pub(crate) fn accumulate_grad_lanes<const L: usize>(
        &self,
        z: &[[f64; INPUTS]; L],
        y: &[[f64; OUTPUTS]; L],
        gh: &mut Dense<INPUTS, HIDDEN>,
        go: &mut Dense<HIDDEN, OUT_ROWS>,
    ) -> [f64; L] {
        let p = self.passes(&lanes::side_by_side(z));
        let (loss, d_o) = nll_lanes(&p.o, &lanes::side_by_side(y));
        for (l, z) in z.iter().enumerate() {
            let (h, d_o) = (lanes::lane(&p.h, l), lanes::lane(&d_o, l));
            Dense::accumulate_grad(&h, &d_o, go);
            let mut da = self.out.backward_input(&d_o);
            for (a, h) in da.iter_mut().zip(&h) {
                *a *= tanh_grad_from_output(*h);
            }
            Dense::accumulate_grad(z, &da, gh);
        }
        loss
    }

    /// The summed NLL of the minibatch `b` and its gradient added into `gh`, `go`, [`LANES`]
    /// samples at a time, in AVX2 where the CPU has it ([`simd::dispatch`]; the same
    /// bits either way).
    pub(crate) fn accumulate_batch(
        &self,
        b: Minibatch<'_>,
        gh: &mut Dense<INPUTS, HIDDEN>,
        go: &mut Dense<HIDDEN, OUT_ROWS>,
    ) -> f64 {
        simd::dispatch(
            #[inline(always)]
            || self.accumulate_batch_inline(b, gh, go),
        )
    }

    /// [`Self::accumulate_batch`]'s body, compiled into whichever copy calls it.
    #[inline(always)]
    fn accumulate_batch_inline(
        &self,
        Minibatch { z, y, batch }: Minibatch<'_>,
        gh: &mut Dense<INPUTS, HIDDEN>,
        go: &mut Dense<HIDDEN, OUT_ROWS>,
    ) -> f64 {
        let mut total = 0.0;
        let chunks = batch.chunks_exact(LANES);
        let rest = chunks.remainder();
        for c in chunks {
            let zs = std::array::from_fn(|l| z[c[l]]);
            let ys = std::array::from_fn(|l| y[c[l]]);
            for loss in self.accumulate_grad_lanes::<LANES>(&zs, &ys, gh, go) {
                total += loss;
            }
        }
        for &i in rest {
            let [loss] = self.accumulate_grad_lanes(&[z[i]], &[y[i]], gh, go);
            total += loss;
        }
        total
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
        let z: Vec<_> = inputs[..n].iter().map(|x| self.standardise(x)).collect();
        let all: Vec<usize> = (0..n).collect();
        let b = Minibatch {
            z: &z,
            y: targets,
            batch: &all,
        };
        let loss = self.accumulate_batch(b, &mut gh, &mut go);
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

/// L samples' NLLs and their gradients with respect to the 16 outputs (Bishop 1994, with the
/// posterior γ_i = Π_i 𝒩_i / Σ_j Π_j 𝒩_j):
/// ∂ℒ/∂logit_i = Π_i − γ_i, ∂ℒ/∂s̄_i = γ_i (s̄_i − y) / σ_i², ∂ℒ/∂ln σ_i = γ_i (D − |y − s̄_i|² / σ_i²).
/// Outputs, targets and results are side by side (`o[row][l]`).
///
/// Both softmaxes (Π from the logits, γ from ln Π_i + ln 𝒩_i) are shifted by their maximum and
/// normalised by their sum, so each sample's 12 exponentials go in two passes of
/// [`lanes::exp_in_place`].
#[inline(always)]
pub(crate) fn nll_lanes<const L: usize>(
    o: &[[f64; L]; OUT_ROWS],
    y: &[[f64; L]; OUTPUTS],
) -> ([f64; L], [[f64; L]; OUT_ROWS]) {
    let d = OUTPUTS as f64;
    let logit = |k: usize| &o[logit_row(k)];
    let log_sigma = |k: usize| &o[log_sigma_row(k)];
    let mut top = [f64::NEG_INFINITY; L];
    for k in 0..KERNELS {
        for (t, v) in top.iter_mut().zip(logit(k)) {
            *t = t.max(*v);
        }
    }
    // Rows 0..K: e^(logit_i − max), for Π. Rows K..2K: e^(−2 ln σ_i) = 1 / σ_i².
    let mut e = [[0.0; L]; 2 * KERNELS];
    for k in 0..KERNELS {
        for l in 0..L {
            e[k][l] = logit(k)[l] - top[l];
            e[KERNELS + k][l] = -2.0 * log_sigma(k)[l];
        }
    }
    lanes::exp_in_place(e.as_flattened_mut());
    let (e_pi, inv_var) = e.split_at(KERNELS);
    let sum_pi: [f64; L] = std::array::from_fn(|l| e_pi.iter().map(|e| e[l]).sum());
    let lse_pi: [f64; L] = std::array::from_fn(|l| top[l] + sum_pi[l].ln());
    let mut joint = [[0.0; L]; KERNELS]; // ln Π_i + ln 𝒩_i
    let mut r2 = [[0.0; L]; KERNELS]; // |y − s̄_i|² / σ_i²
    let mut top_joint = [f64::NEG_INFINITY; L];
    for k in 0..KERNELS {
        for l in 0..L {
            let dx = y[0][l] - o[mean_row(k, 0)][l];
            let dy = y[1][l] - o[mean_row(k, 1)][l];
            r2[k][l] = (dx * dx + dy * dy) * inv_var[k][l];
            joint[k][l] =
                logit(k)[l] - lse_pi[l] - 0.5 * d * LN_2PI - d * log_sigma(k)[l] - 0.5 * r2[k][l];
            top_joint[l] = top_joint[l].max(joint[k][l]);
        }
    }
    let mut e_joint = joint;
    for row in e_joint.iter_mut() {
        for (e, t) in row.iter_mut().zip(&top_joint) {
            *e -= t;
        }
    }
    lanes::exp_in_place(e_joint.as_flattened_mut());
    let sum_joint: [f64; L] = std::array::from_fn(|l| e_joint.iter().map(|e| e[l]).sum());
    let mut g = [[0.0; L]; OUT_ROWS];
    for k in 0..KERNELS {
        for l in 0..L {
            let gamma = e_joint[k][l] / sum_joint[l];
            g[logit_row(k)][l] = e_pi[k][l] / sum_pi[l] - gamma;
            for c in 0..OUTPUTS {
                g[mean_row(k, c)][l] = gamma * (o[mean_row(k, c)][l] - y[c][l]) * inv_var[k][l];
            }
            g[log_sigma_row(k)][l] = gamma * (d - r2[k][l]);
        }
    }
    let loss = std::array::from_fn(|l| -(top_joint[l] + sum_joint[l].ln()));
    (loss, g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::Rng;

    fn network_and_samples(n: usize) -> (Mdn, Vec<[f64; INPUTS]>, Vec<[f64; OUTPUTS]>) {
        let mut rng = Rng::stream(7, "mdn-lanes-test");
        let mut mdn = Mdn {
            hidden: Dense::xavier(&mut rng),
            out: Dense::xavier(&mut rng),
            input_mean: [0.0; INPUTS],
            input_scale: [1.0; INPUTS],
        };
        mdn.out.b[log_sigma_row(2)] = -3.0; // one sharp kernel: γ far from Π
        let z = (0..n)
            .map(|_| std::array::from_fn(|_| rng.range([-2.0, 2.0])))
            .collect();
        let y = (0..n)
            .map(|_| std::array::from_fn(|_| rng.uniform()))
            .collect();
        (mdn, z, y)
    }

    /// Eight samples side by side give each sample's NLL and the gradient sum of eight
    /// one-sample passes, bit for bit: lanes are a schedule, not an approximation.
    #[test]
    fn side_by_side_is_sample_by_sample_bit_for_bit() {
        let (mdn, z, y) = network_and_samples(LANES);
        let (mut gh, mut go) = (Dense::zeros(), Dense::zeros());
        let zs: [_; LANES] = z.clone().try_into().unwrap();
        let ys: [_; LANES] = y.clone().try_into().unwrap();
        let losses = mdn.accumulate_grad_lanes(&zs, &ys, &mut gh, &mut go);
        let (mut gh1, mut go1) = (Dense::zeros(), Dense::zeros());
        for (l, loss) in losses.iter().enumerate() {
            let [one] = mdn.accumulate_grad_lanes(&[z[l]], &[y[l]], &mut gh1, &mut go1);
            assert_eq!(one.to_bits(), loss.to_bits());
            assert_eq!(one, mdn.nll(&z[l], &y[l]));
        }
        assert_eq!((gh, go), (gh1, go1));
        assert!(go.params().all(f64::is_finite) && go.params().any(|g| g != 0.0));
    }

    /// The AVX2 copy of a minibatch's gradient and the baseline one agree bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_and_baseline_batches_agree_bit_for_bit() {
        if !simd::avx2() {
            return;
        }
        let (mdn, z, y) = network_and_samples(29);
        let batch: Vec<usize> = (0..29).rev().collect();
        let (mut gh, mut go) = (Dense::zeros(), Dense::zeros());
        let b = Minibatch {
            z: &z,
            y: &y,
            batch: &batch,
        };
        let total = mdn.accumulate_batch_inline(b, &mut gh, &mut go);
        let (mut gh2, mut go2) = (Dense::zeros(), Dense::zeros());
        // SAFETY: AVX2 is present (checked above).
        let total2 = unsafe {
            simd::with_avx2(
                #[inline(always)]
                || mdn.accumulate_batch_inline(b, &mut gh2, &mut go2),
            )
        };
        assert_eq!(total.to_bits(), total2.to_bits());
        assert_eq!((gh, go), (gh2, go2));
    }
}
