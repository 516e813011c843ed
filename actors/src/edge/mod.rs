//! The graph's edges: the clock sources that publish what a TIAGo senses (`JOINT_STATE`,
//! `CAMERA_RGB`) and obey what the actors command (`ARM_VELOCITY_CMD`). A launch file picks
//! one; the actors cannot tell them apart.
//!
//! - [`sim`]: the simulated TIAGo on a bus (real time, scaled time or lock-step);
//! - `ros1` (cargo feature `ros1`): the bridge to a real TIAGo over ROS 1, and the simulator
//!   speaking ROS as a fake TIAGo.
//!
//! What both share lives here, written once: [`command`] turns an `ARM_VELOCITY_CMD` into the
//! arm's seven velocities and checks it (joint names, NaN, age, velocity caps, soft position
//! limits); [`deadman`] stops the arm when valid commands stop; [`status`] is the edge's
//! `ACTOR_STATUS`; [`trajectory`] is what TIAGo's position trajectory controller does with the
//! bridge's commands (the fake TIAGo runs it); [`verdict`] watches for the verdict an edge
//! stops after.

pub mod command;
pub mod deadman;
#[cfg(feature = "ros1")]
pub mod ros1;
pub mod sim;
pub mod status;
pub mod trajectory;
pub mod verdict;
