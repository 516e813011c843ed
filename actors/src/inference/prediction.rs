//! The forward model's output for one belief (Alg. 1 lines 6-7, paper Sec. 2.3.2): the
//! predicted visual sensation g(mu), its variance and the Jacobian dg/dmu — the MDN's
//! [`Prediction`]. The MDN provides it in the pipeline; tests provide it from the simulator's
//! kinematics.

use crate::forward_model::Mdn;
pub use crate::forward_model::Prediction;

/// Anything that predicts the visual sensation from the joint belief.
pub trait ForwardModel {
    /// g(mu), its variance and dg/dmu at `mu`.
    fn predict(&self, mu: &[f64; 7]) -> Prediction;
}

impl ForwardModel for Mdn {
    fn predict(&self, mu: &[f64; 7]) -> Prediction {
        Mdn::predict(self, mu)
    }
}
