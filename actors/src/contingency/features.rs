//! The classifier's input (Sec. 2.3.3, Fig. 5): joint velocities, flow-direction histogram,
//! optionally the joints μ.

use crate::perception::histogram::BINS;

/// Arm joints.
pub const JOINTS: usize = 7;
/// Input width: 7 velocities, 10 histogram bins, 7 joint angles (zeroed unless the model uses μ).
pub const NUM_FEATURES: usize = JOINTS + BINS + JOINTS;

/// One observation: what the arm did and what the camera saw move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Features {
    /// Joint velocities (the action a), rad/s.
    pub velocity: [f64; JOINTS],
    /// Normalised histogram of flow directions over moving pixels (all zero: nothing moved).
    pub histogram: [f64; BINS],
    /// Joint angles μ, rad.
    pub mu: [f64; JOINTS],
}

impl Features {
    /// The input vector; μ's entries are zero unless `use_mu`.
    pub fn vector(&self, use_mu: bool) -> [f64; NUM_FEATURES] {
        let mut v = [0.0; NUM_FEATURES];
        v[..JOINTS].copy_from_slice(&self.velocity);
        v[JOINTS..JOINTS + BINS].copy_from_slice(&self.histogram);
        if use_mu {
            v[JOINTS + BINS..].copy_from_slice(&self.mu);
        }
        v
    }

    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.velocity
            .iter()
            .chain(&self.histogram)
            .chain(&self.mu)
            .all(|v| v.is_finite())
    }
}
