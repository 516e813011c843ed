//! The ROS 1 message types, generated at build time from the vendored definitions in
//! `actors/ros1_msgs/` (std_msgs/Header, sensor_msgs/{JointState, Image, CompressedImage},
//! trajectory_msgs/{JointTrajectory, JointTrajectoryPoint}) with their MD5 sums and full
//! definitions, so rospy, rostopic and rosbag take them as their own.

#![allow(clippy::all, unused, non_snake_case, missing_docs)]

include!(concat!(env!("OUT_DIR"), "/ros1_msgs.rs"));
