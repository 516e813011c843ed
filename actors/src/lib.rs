//! selfother's actors: each decodes its inputs, calls pure library code, encodes its outputs.
//!
//! So far: [`sim`], the simulated TIAGo on a bus — a clock source that publishes
//! `JOINT_STATE`, `CAMERA_RGB` and `SIM_TRUTH` and obeys `ARM_VELOCITY_CMD`, in real time,
//! scaled time or lock-step.

pub mod actor;
pub mod channels;
pub mod config;
pub mod contingency;
pub mod evidence;
pub mod forward_model;
pub mod graph;
pub mod inference;
pub mod nn;
pub mod perception;
pub mod pipeline;
pub mod robust;
pub mod sim;
