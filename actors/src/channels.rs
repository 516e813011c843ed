//! The channel names of DESIGN.md.

pub const JOINT_STATE: &str = "JOINT_STATE";
pub const CAMERA_RGB: &str = "CAMERA_RGB";
pub const ARM_VELOCITY_CMD: &str = "ARM_VELOCITY_CMD";
pub const SIM_TRUTH: &str = "SIM_TRUTH";
pub const VISUAL_FEATURES: &str = "VISUAL_FEATURES";
pub const CONTINGENCY: &str = "CONTINGENCY";
pub const BELIEF: &str = "BELIEF";
pub const PREDICTION: &str = "PREDICTION";
pub const TRAINING_SET: &str = "TRAINING_SET";
pub const MDN_MODEL: &str = "MDN_MODEL";
pub const SELF_EVIDENCE: &str = "SELF_EVIDENCE";
pub const ACTOR_STATUS: &str = "ACTOR_STATUS";
