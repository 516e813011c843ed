//! What is true of PAL Robotics' TIAGo whichever edge drives it (../shared/TIAGO.md): the
//! URDF's joints, limits and kinematic chains ([`kinematics`]), PAL's wave keypoints
//! ([`wave`]) and the robot's ROS 1 interface — topics, rates, the names in `/joint_states`
//! ([`ros`]). The simulator, the ROS bridge and the algorithms all take them from here.

pub mod kinematics;
pub mod ros;
pub mod wave;

pub use kinematics::{Joint, JointKind, ARM};
