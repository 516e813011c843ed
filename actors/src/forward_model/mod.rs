//! The visual forward model g(μ) of Sec. 2.3.2: a Mixture Density Network (Bishop 1994) from
//! the 7 arm joints to the hand's image position (x/640, y/480), with 20 tanh hidden units and
//! 4 isotropic 2-D Gaussian kernels.
//!
//! - [`network`]: the network, its mixture, g(μ) (mean and variance of the most probable kernel
//!   i*, Eq. for i* and g(μ) in Sec. 2.3.2) and the analytic Jacobian ∂g/∂μ by the backward pass;
//!   the per-sample NLL ℒ = −ln Σ_i Π_i 𝒩(s̄_i, σ_i²) and its gradients.
//! - [`train`]: standardisation, minibatch Adam, seeded shuffles (Sec. 3: batch 200, 1000 epochs).
//! - [`lcm`]: conversion to and from `selfother.mdn_model_t`.

pub mod error;
pub mod lcm;
pub mod network;
pub mod train;

pub use error::MdnError;
pub use network::{Mdn, Mixture, Prediction, HIDDEN, INPUTS, KERNELS, OUTPUTS, OUT_ROWS};
pub use train::{fit, fit_error, MdnConfig, TrainReport};
