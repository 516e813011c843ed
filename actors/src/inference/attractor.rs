//! The goal attractor f(mu, rho) of the prior p(mu'|mu, rho) (paper Sec. 2.3.1, Alg. 1
//! lines 19-22; Oliver, Lanillos, Cheng 2019), and its Jacobian df/dmu.
//!
//! - In joint space (before a forward model exists): f = gain · (rho_q − mu), so
//!   df/dmu = −gain · I.
//! - In the image (the paper's setting): f = gain · J⁺ (rho_v − g(mu)), with J = dg/dmu and the
//!   damped pseudo-inverse J⁺ = Jᵀ (J Jᵀ + lambda² I)⁻¹. We take df/dmu = −gain · J⁺ J, which
//!   drops the derivative of J⁺ itself (second derivatives of g), as the group's iCub code does.

use nalgebra::{Matrix2, SMatrix, SVector};

use super::prediction::Prediction;

/// 7-vector of joint quantities.
pub type Vector7 = SVector<f64, 7>;
/// 7x7 joint-space matrix.
pub type Matrix7 = SMatrix<f64, 7, 7>;
/// 2x7 image-by-joint matrix (dg/dmu).
pub type Matrix2x7 = SMatrix<f64, 2, 7>;

/// A goal rho for the attractor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// Joint angles, rad (joint-space attractor).
    Joints([f64; 7]),
    /// Hand position in the image, normalised by 640/480 (image attractor; needs g).
    Image([f64; 2]),
}

/// f(mu, rho) and df/dmu.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attraction {
    pub f: Vector7,
    pub df_dmu: Matrix7,
}

/// The damped pseudo-inverse J⁺ = Jᵀ (J Jᵀ + lambda² I)⁻¹ of a 2x7 Jacobian (7x2). `None`
/// when J Jᵀ + lambda² I is singular (only possible with lambda = 0 and a rank-deficient J).
pub fn damped_pinv(j: &Matrix2x7, lambda: f64) -> Option<SMatrix<f64, 7, 2>> {
    let jjt: Matrix2<f64> = j * j.transpose() + Matrix2::identity() * (lambda * lambda);
    let det = jjt[(0, 0)] * jjt[(1, 1)] - jjt[(0, 1)] * jjt[(1, 0)];
    if !det.is_finite() || det.abs() < 1e-300 {
        return None;
    }
    let inv = Matrix2::new(jjt[(1, 1)], -jjt[(0, 1)], -jjt[(1, 0)], jjt[(0, 0)]) / det;
    Some(j.transpose() * inv)
}

/// The attractor towards `goal` at belief `mu`. An image goal needs the prediction (g, J) at
/// `mu`; without one (or with a singular J and no damping) there is no attraction (`None`).
pub fn attract(
    goal: &Goal,
    mu: &Vector7,
    prediction: Option<&Prediction>,
    gain: f64,
    lambda: f64,
) -> Option<Attraction> {
    match goal {
        Goal::Joints(rho) => Some(Attraction {
            f: (Vector7::from(*rho) - mu) * gain,
            df_dmu: Matrix7::identity() * -gain,
        }),
        Goal::Image(rho) => {
            let p = prediction?;
            let j = jacobian(p);
            let pinv = damped_pinv(&j, lambda)?;
            let err = nalgebra::Vector2::new(rho[0] - p.mean[0], rho[1] - p.mean[1]);
            Some(Attraction {
                f: pinv * err * gain,
                df_dmu: pinv * j * -gain,
            })
        }
    }
}

/// dg/dmu of a prediction as a matrix.
pub fn jacobian(p: &Prediction) -> Matrix2x7 {
    Matrix2x7::from_fn(|r, c| p.jacobian[r][c])
}
