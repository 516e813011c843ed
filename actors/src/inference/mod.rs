//! Active inference (paper Sec. 2.3.1, Alg. 1 lines 8-24): the belief mu of the 7 arm
//! joints, its first-order dynamics mu' and the action a, updated by Euler steps that descend
//! the free energy F, pulled towards left/right goals by the attractor f(mu, rho).
//!
//! - [`free_energy`]: the update itself ([`ActiveInference`], [`Sensation`], [`Step`]);
//! - [`attractor`]: f(mu, rho) in joint space or in the image (damped pseudo-inverse);
//! - [`goals`]: the 2 s goals with random 0-3 s pauses (Sec. 3.1);
//! - [`prediction`]: the forward model's g(mu), variance and dg/dmu;
//! - [`config`]: [`InferenceConfig`] with documented defaults.
//!
//! Pure: no I/O, no clock; time comes in as `dt` (and `t` for the goal schedule).

pub mod attractor;
pub mod config;
pub mod free_energy;
pub mod goals;
pub mod prediction;

pub use attractor::{Goal, Matrix2x7, Vector7};
pub use config::InferenceConfig;
pub use free_energy::{ActiveInference, Sensation, Step};
pub use goals::{GoalConfig, GoalSchedule, Side};
pub use prediction::{ForwardModel, Prediction};

/// Why an inference call was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InferenceError {
    /// A configuration value is out of range.
    #[error("inference config: `{field}` must be finite and positive (or ≥ 0 for gains)")]
    Config { field: &'static str },
    /// An input held NaN or infinity.
    #[error("inference input `{field}` is not finite")]
    NonFinite { field: &'static str },
    /// The time step is not a positive finite number.
    #[error("inference time step {0} s is not positive and finite")]
    BadDt(f64),
}
