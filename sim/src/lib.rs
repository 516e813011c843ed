//! The simulated TIAGo. So far: its kinematics ([`kinematics`]) from PAL's URDF.

pub mod kinematics;
