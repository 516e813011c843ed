//! PAL's play_motion `wave` keypoints (arm_1 … arm_7, rad; TIAGO.md): the start pose, then
//! the two ends of a stroke. The simulator's built-in wave and the inference actor's goals
//! (before the forward model exists) both move between them.

/// Where the wave starts (and the ROS bridge's optional start pose).
pub const START: [f64; 7] = [0.09, -0.680, -3.109, 2.088, -1.120, -0.031, -2.0];
/// The stroke end with the hand furthest to the robot's right (−y).
pub const RIGHT: [f64; 7] = [0.09, -0.735, -2.940, 1.834, -1.120, -0.031, -2.0];
/// The stroke end with the hand furthest to the robot's left (+y).
pub const LEFT: [f64; 7] = [0.09, -0.723, -2.939, 2.18, -1.120, -0.031, -2.04];
