//! Parameters of the active-inference update (paper Sec. 2.3.1, Alg. 1 lines 1, 8-24), with
//! documented defaults. Starting values follow TIAGO.md ("parameter values from the same
//! group's public code"), rescaled where our units differ (s_v is normalised by 640/480).

use serde::{Deserialize, Serialize};

use super::InferenceError;

/// Every parameter of [`super::ActiveInference`]. Loadable from TOML/JSON; every missing field
/// takes its default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InferenceConfig {
    /// Sigma_p: proprioceptive variance, rad² (Alg. 1 line 11). Default 0.1 (Oliver et al.'s
    /// iCub code).
    pub sigma_p: f64,
    /// Sigma_v: visual variance in normalised image units² (Alg. 1 line 16). Default 1: the
    /// visual term J^T e_v / Sigma_v still pulls the belief towards the seen hand, but gently.
    /// The MDN's Jacobian is large and changes fast where its kernels are narrow, and with the
    /// iCub code's 1e4 px² (0.02 here) the belief and the action flipped sign frame to frame
    /// (the action saturated at ±max_velocity, measured on the mirror scene), which moved the
    /// arm off the learnt wave and made the model's error, not the scene, decide the trial.
    /// Oliver et al. found the same trade-off: the variances must absorb the robot's own noise.
    pub sigma_v: f64,
    /// Sigma_mu: variance of the attractor prior p(mu'|mu, rho) (Alg. 1 line 21). Default 1.
    pub sigma_mu: f64,
    /// Multiplies the action update (Alg. 1 lines 12, 17: `a_dot -= k_a · (…)·dt`). The paper's
    /// a_dot carries one factor dt, then `a += dt · a_dot`: an integral controller of gain
    /// dt/Sigma_p per second², 0.2 /s² at dt = 0.02 s: far too slow to move an arm unless
    /// scaled. Default 500, so that k_a·dt/Sigma_p = 100 /s² at dt = 0.02 s (a natural
    /// frequency of 10 rad/s for the arm following its belief). As in Alg. 1 the loop gain
    /// scales with dt: retune when changing the rate.
    pub action_gain: f64,
    /// Damping of the action, 1/s: `a_dot -= action_damping · a`. Not in Alg. 1; without it the
    /// integral action of lines 12 and 17 oscillates around the belief. Default 15 (a damping
    /// ratio of 0.75 with the default gain at dt = 0.02 s).
    pub action_damping: f64,
    /// Gain of the attractor f(mu, rho), 1/s. Default 2: the iCub code used 1 (TIAGO.md), but
    /// the proprioceptive pull e_p/Sigma_p holds the belief back, and with 1 the arm covers
    /// only about half of a left/right stroke in a 2 s goal; with 2, about 80%.
    pub attractor_gain: f64,
    /// Damping lambda of the pseudo-inverse J⁺ = Jᵀ (J Jᵀ + lambda² I)⁻¹ used by the image
    /// attractor. Default 0.05 (normalised image units per rad).
    pub pinv_damping: f64,
    /// Saturation of the action a (a commanded joint velocity), rad/s, every joint. Default
    /// 0.35 rad/s (20 °/s; the iCub code capped at 10 °/s, TIAGo's slowest arm joint allows
    /// 1.76 rad/s).
    pub max_velocity: f64,
    /// Saturation of the belief velocity |mu_dot| per joint, rad/s: keeps one bad prediction
    /// from throwing the belief across the joint range. Default 3.
    pub max_mu_dot: f64,
}

impl Default for InferenceConfig {
    fn default() -> Self {
        Self {
            sigma_p: 0.1,
            sigma_v: 1.0,
            sigma_mu: 1.0,
            action_gain: 500.0,
            action_damping: 15.0,
            attractor_gain: 2.0,
            pinv_damping: 0.05,
            max_velocity: 0.35,
            max_mu_dot: 3.0,
        }
    }
}

impl InferenceConfig {
    /// Checks that variances, gains and saturations are finite and positive (damping may be 0).
    pub fn validate(&self) -> Result<(), InferenceError> {
        let positive = [
            ("sigma_p", self.sigma_p),
            ("sigma_v", self.sigma_v),
            ("sigma_mu", self.sigma_mu),
            ("max_velocity", self.max_velocity),
            ("max_mu_dot", self.max_mu_dot),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(InferenceError::Config { field: name });
            }
        }
        let non_negative = [
            ("action_gain", self.action_gain),
            ("action_damping", self.action_damping),
            ("attractor_gain", self.attractor_gain),
            ("pinv_damping", self.pinv_damping),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(InferenceError::Config { field: name });
            }
        }
        Ok(())
    }
}
