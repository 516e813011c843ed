//! The channel names of DESIGN.md.

pub const JOINT_STATE: &str = "JOINT_STATE";
pub const CAMERA_RGB: &str = "CAMERA_RGB";
pub const ARM_VELOCITY_CMD: &str = "ARM_VELOCITY_CMD";
pub const SIM_TRUTH: &str = "SIM_TRUTH";
pub const ACTOR_STATUS: &str = "ACTOR_STATUS";
