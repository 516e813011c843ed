//! The forward model's output for one belief (Alg. 1 lines 6-7, paper Sec. 2.3.2): the
//! predicted visual sensation g(mu), its variance and the Jacobian dg/dmu. The MDN provides it
//! in the pipeline; tests provide it from the simulator's kinematics.

use serde::{Deserialize, Serialize};

/// g(mu), its isotropic variance and dg/dmu, for the 7 arm joints and a 2-D image point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Prediction {
    /// g(mu): the predicted hand position in the image, normalised by 640/480.
    pub g: [f64; 2],
    /// Variance of the selected MDN kernel (sigma_{i*}², isotropic), normalised units².
    pub variance: f64,
    /// dg/dmu: `jacobian[row][joint]` = d g_row / d mu_joint.
    pub jacobian: [[f64; 7]; 2],
}

impl Prediction {
    /// Whether every number is finite and the variance positive.
    pub fn is_valid(&self) -> bool {
        self.g.iter().all(|v| v.is_finite())
            && self.variance.is_finite()
            && self.variance > 0.0
            && self.jacobian.iter().flatten().all(|v| v.is_finite())
    }
}

/// Anything that predicts the visual sensation from the joint belief.
pub trait ForwardModel {
    /// g(mu), its variance and dg/dmu at `mu`.
    fn predict(&self, mu: &[f64; 7]) -> Prediction;
}
