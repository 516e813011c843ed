//! Accumulated evidence and p_self (paper Sec. 2.3.4; Alg. 1 lines 25-29).
//!
//! **Leaky, not windowed, and a mean, not a sum.** Taken literally, L = L + L_i + ln p(cont)
//! is a running sum whose terms do not average to zero, so it drifts to ±∞ at a rate set by
//! the camera's frame rate, and exp(L) under/overflows within seconds. We keep instead an
//! exponentially weighted mean of the per-sample log-evidence x_i = L_i + ln p(cont):
//!
//! L ← L + w (x_i − L),  w = 1 − exp(−Δt/tau),
//!
//! with Δt the time since the previous visual sample, at most `max_gap` (the first sample sets
//! L = x_1). It is the leaky sum Σ e^{−(t−t_i)/tau} x_i divided by its weights, with time
//! counted only while the hand is seen, so: it stays within the range of the x_i
//! (LOGMIN/LOGMAX keep one meaning whatever the frame rate), it forgets at a rate set in
//! seconds (replays at any speed give the same L for the same stamps), it needs no buffer, a
//! single surprise decays smoothly instead of dropping out of a window at once, and a pause
//! in which nothing is seen neither erases the evidence nor hands it to the next sample.
//!
//! **p_norm in log space by default.** The paper writes p_norm = (exp(L) − LOGMIN)/(LOGMAX −
//! LOGMIN). With L a mean log-density, exp(L) is a geometric-mean likelihood — finite, but
//! densities of 2-D normalised coordinates range over orders of magnitude (e^4 ≈ 55 at a
//! perfect prediction, e^−40 at a bad one), so a linear normalisation saturates at one end
//! and cannot tell a bad model from a terrible one. LOGMIN/LOGMAX, by their names, are bounds
//! of the log-evidence: [`NormSpace::Log`] computes (L − LOGMIN)/(LOGMAX − LOGMIN), which is
//! linear in the squared visual error. [`NormSpace::Linear`] keeps the literal formula
//! (exp(L) computed with L capped at 700 so it cannot overflow). Both are clipped to [0, 1].
//!
//! [`Accumulation::Sum`] keeps the paper's running sum, for comparison.
//!
//! Then p_self ← p_self + K (p_norm − p_self) per visual sample (Alg. 1 line 29).

use super::config::{Accumulation, EvidenceConfig, NormSpace};
use super::likelihood::{ln_p_cont, log_likelihood, mixture_log_likelihood, with_outliers};
use crate::forward_model::Mixture;

/// The numbers of one evidence update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvidenceSample {
    /// L_i of this sample.
    pub l_i: f64,
    /// ln p(cont) of this sample (after the floor).
    pub ln_p_cont: f64,
    /// L after the update (leaky mean log-evidence).
    pub l: f64,
    /// p_norm after the update, in [0, 1].
    pub p_norm: f64,
    /// p_self after the update, in [0, 1].
    pub p_self: f64,
}

/// L, p_norm and p_self, updated per visual sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Evidence {
    cfg: EvidenceConfig,
    l: Option<f64>,
    last_t: f64,
    p_norm: f64,
    p_self: f64,
}

impl Evidence {
    /// Empty evidence: no L yet, p_norm = 0, p_self = the configured prior (undecided, 0.5, by
    /// default; Alg. 1 line 2 sets L = 0).
    pub fn new(cfg: EvidenceConfig) -> Self {
        Self {
            p_self: cfg.p_self_prior,
            cfg,
            l: None,
            last_t: 0.0,
            p_norm: 0.0,
        }
    }

    /// The current L (None before the first sample).
    pub fn l(&self) -> Option<f64> {
        self.l
    }

    /// The current p_norm.
    pub fn p_norm(&self) -> f64 {
        self.p_norm
    }

    /// The current p_self.
    pub fn p_self(&self) -> f64 {
        self.p_self
    }

    /// p_norm for a given L (clipped to [0, 1]).
    pub fn normalise(&self, l: f64) -> f64 {
        let (lo, hi) = (self.cfg.log_min, self.cfg.log_max);
        let x = match self.cfg.norm_space {
            NormSpace::Log => l,
            NormSpace::Linear => l.min(700.0).exp(),
        };
        let p = (x - lo) / (hi - lo);
        if p.is_nan() {
            0.0
        } else {
            p.clamp(0.0, 1.0)
        }
    }

    /// One visual sample at time `t` s: error `e_v`, variance `variance` (floored by the
    /// config), classifier output `p_cont`. The caller checks that inputs are finite.
    pub fn update(&mut self, t: f64, e_v: &[f64; 2], variance: f64, p_cont: f64) -> EvidenceSample {
        let var = variance.max(self.cfg.sigma_v_floor);
        self.accumulate(t, log_likelihood(e_v, var), p_cont)
    }

    /// One visual sample scored under the forward model's whole mixture at mu (each kernel's
    /// variance floored by the config).
    pub fn update_mixture(
        &mut self,
        t: f64,
        s_v: &[f64; 2],
        mixture: &Mixture,
        p_cont: f64,
    ) -> EvidenceSample {
        let l = mixture_log_likelihood(s_v, mixture, self.cfg.sigma_v_floor);
        self.accumulate(t, l, p_cont)
    }

    /// L_i from the inlier log-density `inlier` (with the outlier process), then L, p_norm
    /// and p_self.
    fn accumulate(&mut self, t: f64, inlier: f64, p_cont: f64) -> EvidenceSample {
        let l_i = with_outliers(inlier, self.cfg.outlier_probability);
        let lnp = ln_p_cont(p_cont, self.cfg.p_cont_floor);
        let x = l_i + lnp;
        let l = match (self.l, self.cfg.accumulation) {
            (None, _) => x,
            (Some(l), Accumulation::Sum) => l + x,
            (Some(l), Accumulation::LeakyMean) => {
                let dt = (t - self.last_t).clamp(0.0, self.cfg.max_gap);
                let w = 1.0 - (-dt / self.cfg.tau).exp();
                l + w * (x - l)
            }
        };
        self.l = Some(l);
        self.last_t = t;
        self.p_norm = self.normalise(l);
        self.p_self = (self.p_self + self.cfg.k * (self.p_norm - self.p_self)).clamp(0.0, 1.0);
        EvidenceSample {
            l_i,
            ln_p_cont: lnp,
            l,
            p_norm: self.p_norm,
            p_self: self.p_self,
        }
    }
}
