//! The simulated TIAGo. So far: its kinematics ([`kinematics`]) from PAL's URDF, the head
//! camera ([`camera`]) and a planar mirror ([`mirror`]).

pub mod camera;
pub mod kinematics;
pub mod mirror;
