//! The log-likelihood of one visual sample (paper Sec. 2.3.4, first equation; Alg. 1
//! line 26): L_i = −½ (e_vᵀ Sigma_v⁻¹ e_v + ln det Sigma_v + n ln 2π), with Sigma_v isotropic
//! (the MDN's kernels are, Sec. 3), so e_vᵀ Sigma_v⁻¹ e_v = |e_v|²/sigma² and
//! ln det Sigma_v = n ln sigma².
//!
//! **With an outlier process** ([`with_outliers`]): perception reports the largest
//! moving blob, and now and then that is the forearm, a reflection or a shadow rather than the
//! hand. The Gaussian alone scores such a frame −½|e_v|²/sigma² — −160 for a 100 px miss at
//! sigma = 6 px — and one of them outweighs seconds of good predictions. So the observation
//! model is a mixture: with probability 1 − epsilon s_v is the hand, N(g(mu), Sigma_v); with
//! probability epsilon it is anything in the image, uniform over the normalised image
//! [0, 1]² (density 1):
//!
//! L_i = ln((1 − epsilon) N(e_v; 0, Sigma_v) + epsilon).
//!
//! A surprise still costs (L_i ≥ ln epsilon, far below a good prediction's ≈ 7), but a bounded
//! amount; a model that never predicts scores ln epsilon on every frame. epsilon = 0 is the
//! paper's formula.
//!
//! **Under the whole mixture** ([`mixture_log_likelihood`]): the paper scores s_v against g(mu),
//! the most probable kernel's mean. But the MDN is a density, p(s_v | mu) = Σ_i Π_i
//! N(s_v; s̄_i, σ_i²), and where the blob is sometimes the hand and sometimes the forearm it
//! learns both, in two kernels: scoring against one of them calls every view of the other a
//! surprise. The inlier term can be the mixture's density instead (`likelihood = "mixture"`).

use crate::forward_model::Mixture;

/// L_i for an error `e_v` (any dimension n) and isotropic variance `variance` (> 0).
pub fn log_likelihood(e_v: &[f64], variance: f64) -> f64 {
    let n = e_v.len() as f64;
    let sq: f64 = e_v.iter().map(|e| e * e).sum();
    -0.5 * (sq / variance + n * variance.ln() + n * std::f64::consts::TAU.ln())
}

/// ln(e^a + e^b) without overflow or underflow.
fn log_add_exp(a: f64, b: f64) -> f64 {
    let (hi, lo) = if a > b { (a, b) } else { (b, a) };
    if lo == f64::NEG_INFINITY {
        return hi;
    }
    hi + (lo - hi).exp().ln_1p()
}

/// The outlier process around an inlier log-density `l`: ln((1 − epsilon) e^l + epsilon);
/// `epsilon` in [0, 1).
pub fn with_outliers(l: f64, epsilon: f64) -> f64 {
    let inlier = (1.0 - epsilon).ln() + l;
    if epsilon <= 0.0 {
        return inlier;
    }
    log_add_exp(inlier, epsilon.ln())
}

/// ln p(s_v | mu) = ln Σ_i Π_i N(s_v; s̄_i, max(σ_i², floor) I) for the mixture the MDN gives
/// at mu (Sec. 2.3.2's density), each kernel's variance floored like Sigma_v.
pub fn mixture_log_likelihood(s_v: &[f64; 2], m: &Mixture, variance_floor: f64) -> f64 {
    m.pi.iter()
        .zip(&m.means)
        .zip(&m.log_sigma)
        .map(|((pi, mean), ls)| {
            let var = (2.0 * ls).exp().max(variance_floor);
            pi.ln() + log_likelihood(&[s_v[0] - mean[0], s_v[1] - mean[1]], var)
        })
        .fold(f64::NEG_INFINITY, log_add_exp)
}

/// ln p(cont), with p clamped to [floor, 1] so that a certain "not contingent" gives a large
/// finite penalty instead of −∞.
pub fn ln_p_cont(p: f64, floor: f64) -> f64 {
    p.clamp(floor, 1.0).ln()
}
