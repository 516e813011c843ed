//! TIAGo's ROS 1 interface (TIAGO.md): the topics a bridge or a fake TIAGo speaks, their
//! rates, the camera, and every joint name `/joint_states` carries. Topic names are relative,
//! as in PAL's nodes: they resolve in the node's namespace (`/` unless `ROS_NAMESPACE` or
//! `__ns:=` say otherwise), so `joint_states` is `/joint_states` on a stock TIAGo.

/// `sensor_msgs/JointState`, every joint of the robot.
pub const JOINT_STATES: &str = "joint_states";
/// `sensor_msgs/Image` from the head's Xtion.
pub const CAMERA_IMAGE: &str = "xtion/rgb/image_raw";
/// `sensor_msgs/CompressedImage` (JPEG), image_transport's `compressed` republisher.
pub const CAMERA_COMPRESSED: &str = "xtion/rgb/image_raw/compressed";
/// `trajectory_msgs/JointTrajectory` to the arm's position trajectory controller.
pub const ARM_COMMAND: &str = "arm_controller/command";
/// PAL's self-collision filter in front of [`ARM_COMMAND`] (real robots only).
pub const ARM_SAFE_COMMAND: &str = "arm_controller/safe_command";

/// `joint_state_controller`'s `publish_rate`, Hz.
pub const JOINT_STATES_HZ: f64 = 50.0;
/// The head camera's frame rate, Hz.
pub const CAMERA_HZ: f64 = 30.0;
/// The head camera's image size, pixels.
pub const CAMERA_WIDTH: u32 = 640;
pub const CAMERA_HEIGHT: u32 = 480;

/// Every joint a TIAGo (steel, parallel gripper) reports on `/joint_states`, in the
/// alphabetical order Gazebo's `joint_state_controller` uses: arm, casters, gripper, head,
/// suspension, torso, wheels. Consumers must pick joints by name, never by index.
pub const JOINT_NAMES: [&str; 24] = [
    "arm_1_joint",
    "arm_2_joint",
    "arm_3_joint",
    "arm_4_joint",
    "arm_5_joint",
    "arm_6_joint",
    "arm_7_joint",
    "caster_back_left_1_joint",
    "caster_back_left_2_joint",
    "caster_back_right_1_joint",
    "caster_back_right_2_joint",
    "caster_front_left_1_joint",
    "caster_front_left_2_joint",
    "caster_front_right_1_joint",
    "caster_front_right_2_joint",
    "gripper_left_finger_joint",
    "gripper_right_finger_joint",
    "head_1_joint",
    "head_2_joint",
    "suspension_left_joint",
    "suspension_right_joint",
    "torso_lift_joint",
    "wheel_left_joint",
    "wheel_right_joint",
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{ARM, HEAD, TORSO};

    #[test]
    fn joint_states_name_every_joint_the_simulation_moves() {
        for j in ARM.iter().chain(&HEAD).chain([&TORSO]) {
            assert!(JOINT_NAMES.contains(&j.name), "{} missing", j.name);
        }
        let mut sorted = JOINT_NAMES;
        sorted.sort_unstable();
        assert_eq!(sorted, JOINT_NAMES, "alphabetical, no repeats");
        sorted.windows(2).for_each(|w| assert_ne!(w[0], w[1]));
    }
}
