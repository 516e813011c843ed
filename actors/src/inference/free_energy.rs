//! The active-inference update (paper Sec. 2.3.1, eqs. 1-2 and dF/dmu, dF/da; Alg. 1 lines
//! 8-24): one first-order Euler step of the belief mu, its first-order dynamics mu' and the
//! action a (joint velocities).
//!
//! With e_p = s_p − mu, e_v = s_v − g(mu), e_f = mu' − f(mu, rho) and J = dg/dmu:
//!
//! - mu_dot = mu' + e_p/Sigma_p + Jᵀ e_v/Sigma_v + (df/dmu)ᵀ e_f/Sigma_mu
//!   (eq. 1, mu_dot = mu' − dF/dmu, with Alg. 1 lines 11, 16, 21; Alg. 1 itself starts mu_dot
//!   from 0, eq. 1 from mu': we follow eq. 1, so that the goal moves the belief);
//! - mu'_dot = −e_f/Sigma_mu (the gradient of F in the generalised coordinate mu'; Alg. 1 leaves
//!   mu' implicit). Without a goal f = 0: mu' relaxes to rest;
//! - a_dot = −k_a · dt · (e_p/Sigma_p + Jᵀ e_v/Sigma_v) − c · a (eq. dF/da with ds_p/da = dt·I
//!   and ds_v/da = J·dt, Alg. 1 lines 12, 17; k_a and the damping c are ours, see
//!   [`InferenceConfig`]);
//! - mu += dt·mu_dot, mu' += dt·mu'_dot, a += dt·a_dot (Alg. 1 lines 23-24), then a is clipped to
//!   ±max_velocity and mu_dot to ±max_mu_dot.
//!
//! F (Laplace-approximated, Sec. 2.3.1) is reported for the modalities present:
//! F = Σ_m ½ (e_mᵀ e_m / Sigma_m + n_m ln(2π Sigma_m)). The visual variance used here is the
//! configured Sigma_v, not the MDN kernel's: a tight kernel would otherwise blow up the gains.

use nalgebra::Vector2;

use super::attractor::{attract, jacobian, Goal, Vector7};
use super::config::InferenceConfig;
use super::prediction::Prediction;
use super::InferenceError;

/// What the agent senses at one step; every part may be missing (Alg. 1's "if ∃ s").
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sensation<'a> {
    /// s_p: joint encoders, rad.
    pub s_p: Option<[f64; 7]>,
    /// s_v: the hand in the image, normalised by 640/480.
    pub s_v: Option<[f64; 2]>,
    /// g(mu), its variance and dg/dmu at the current belief (needed for s_v and image goals).
    pub prediction: Option<&'a Prediction>,
    /// rho: the current goal, if any.
    pub goal: Option<Goal>,
}

/// What one step computed (errors at the belief before the step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// e_p = s_p − mu.
    pub e_p: Option<[f64; 7]>,
    /// e_v = s_v − g(mu).
    pub e_v: Option<[f64; 2]>,
    /// e_f = mu' − f(mu, rho).
    pub e_f: Option<[f64; 7]>,
    /// The attractor f(mu, rho).
    pub f: Option<[f64; 7]>,
    /// mu_dot after saturation.
    pub mu_dot: [f64; 7],
    /// a_dot before the action's saturation.
    pub a_dot: [f64; 7],
    /// The free energy F at the belief before the step.
    pub free_energy: f64,
}

/// The belief (mu, mu') and the action a, updated by [`ActiveInference::step`].
#[derive(Debug, Clone, PartialEq)]
pub struct ActiveInference {
    cfg: InferenceConfig,
    mu: Vector7,
    mu_prime: Vector7,
    a: Vector7,
}

fn finite7(field: &'static str, v: &[f64; 7]) -> Result<Vector7, InferenceError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector7::from(*v))
    } else {
        Err(InferenceError::NonFinite { field })
    }
}

fn array(v: &Vector7) -> [f64; 7] {
    let mut out = [0.0; 7];
    out.copy_from_slice(v.as_slice());
    out
}

impl ActiveInference {
    /// Starts with belief `mu0` (Alg. 1 line 2: "initial joints angle estimation"), mu' = a = 0.
    pub fn new(cfg: InferenceConfig, mu0: [f64; 7]) -> Result<Self, InferenceError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            mu: finite7("mu0", &mu0)?,
            mu_prime: Vector7::zeros(),
            a: Vector7::zeros(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &InferenceConfig {
        &self.cfg
    }

    /// The belief mu, rad.
    pub fn mu(&self) -> [f64; 7] {
        array(&self.mu)
    }

    /// mu': the belief's first-order dynamics, rad/s.
    pub fn mu_prime(&self) -> [f64; 7] {
        array(&self.mu_prime)
    }

    /// The action a: commanded joint velocities, rad/s.
    pub fn action(&self) -> [f64; 7] {
        array(&self.a)
    }

    /// Resets the belief to `mu` and stops (mu' = a = 0), e.g. after learning.
    pub fn reset(&mut self, mu: [f64; 7]) -> Result<(), InferenceError> {
        self.mu = finite7("mu", &mu)?;
        self.mu_prime = Vector7::zeros();
        self.a = Vector7::zeros();
        Ok(())
    }

    /// One Euler step of `dt` seconds (Alg. 1 lines 8-24). Bad input (dt ≤ 0, NaN, an invalid
    /// prediction) is an error and leaves the state unchanged.
    pub fn step(&mut self, s: &Sensation<'_>, dt: f64) -> Result<Step, InferenceError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(InferenceError::BadDt(dt));
        }
        if let Some(p) = s.prediction {
            if !p.is_valid() {
                return Err(InferenceError::NonFinite {
                    field: "prediction",
                });
            }
        }
        let c = &self.cfg;
        let mut mu_dot = self.mu_prime;
        let mut a_dot = Vector7::zeros();
        let mut free_energy = 0.0;
        let ln2pi = std::f64::consts::TAU.ln();

        // Proprioception, Alg. 1 lines 9-13.
        let e_p = match &s.s_p {
            Some(sp) => {
                let e = finite7("s_p", sp)? - self.mu;
                mu_dot += e / c.sigma_p;
                a_dot -= e / c.sigma_p * (c.action_gain * dt);
                free_energy +=
                    0.5 * (e.norm_squared() / c.sigma_p + 7.0 * (ln2pi + c.sigma_p.ln()));
                Some(array(&e))
            }
            None => None,
        };

        // Vision, Alg. 1 lines 14-18 (needs g and dg/dmu).
        let e_v = match (&s.s_v, s.prediction) {
            (Some(sv), Some(p)) => {
                if !sv.iter().all(|x| x.is_finite()) {
                    return Err(InferenceError::NonFinite { field: "s_v" });
                }
                let e = Vector2::new(sv[0] - p.mean[0], sv[1] - p.mean[1]);
                let jt_e = jacobian(p).transpose() * e / c.sigma_v;
                mu_dot += jt_e;
                a_dot -= jt_e * (c.action_gain * dt);
                free_energy +=
                    0.5 * (e.norm_squared() / c.sigma_v + 2.0 * (ln2pi + c.sigma_v.ln()));
                Some([e[0], e[1]])
            }
            _ => None,
        };

        // Goal attractor, Alg. 1 lines 19-22.
        let attraction = match &s.goal {
            Some(Goal::Joints(rho)) => {
                finite7("goal", rho)?;
                attract(
                    &Goal::Joints(*rho),
                    &self.mu,
                    None,
                    c.attractor_gain,
                    c.pinv_damping,
                )
            }
            Some(Goal::Image(rho)) => {
                if !rho.iter().all(|x| x.is_finite()) {
                    return Err(InferenceError::NonFinite { field: "goal" });
                }
                attract(
                    &Goal::Image(*rho),
                    &self.mu,
                    s.prediction,
                    c.attractor_gain,
                    c.pinv_damping,
                )
            }
            None => None,
        };
        let f = attraction.map(|at| at.f).unwrap_or_else(Vector7::zeros);
        let e_f = self.mu_prime - f;
        if let Some(at) = &attraction {
            mu_dot += at.df_dmu.transpose() * e_f / c.sigma_mu;
            free_energy +=
                0.5 * (e_f.norm_squared() / c.sigma_mu + 7.0 * (ln2pi + c.sigma_mu.ln()));
        }
        let mu_prime_dot = -e_f / c.sigma_mu;

        // Action damping (ours), then the Euler step, Alg. 1 lines 23-24, and saturations.
        a_dot -= self.a * c.action_damping;
        let mu_dot = mu_dot.map(|v| v.clamp(-c.max_mu_dot, c.max_mu_dot));
        self.mu += mu_dot * dt;
        self.mu_prime += mu_prime_dot * dt;
        self.a = (self.a + a_dot * dt).map(|v| v.clamp(-c.max_velocity, c.max_velocity));

        Ok(Step {
            e_p,
            e_v,
            e_f: attraction.map(|_| array(&e_f)),
            f: attraction.map(|at| array(&at.f)),
            mu_dot: array(&mu_dot),
            a_dot: array(&a_dot),
            free_energy,
        })
    }
}
