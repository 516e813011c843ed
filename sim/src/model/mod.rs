//! What the agents look like, as solids on their kinematic frames.

pub mod human;
pub mod tiago;
