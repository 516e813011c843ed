//! The simulated TIAGo: what the robot would publish (`JOINT_STATE`, `CAMERA_RGB`) and what
//! only a simulator knows (`SIM_TRUTH`, true optical flow), as pure library code — no bus, no
//! clock; sim time is a tick count.
//!
//! - [`kinematics`], [`camera`], [`mirror`]: PAL's URDF chains, the Xtion pinhole, a planar mirror.
//! - [`robot`]: the joint integrator (limits, dead-man timeout, encoder noise); [`motion`]:
//!   the built-in wave as joint velocities.
//! - [`config`]: every parameter of a run, with defaults; [`scene`]: the seven scenes and their
//!   agents; [`model`]: TIAGo and a person as solids ([`shape`], [`material`]).
//! - [`render`]: the CPU renderer; [`image`]: frames; [`truth`]: per-frame truth; [`flow`]:
//!   true optical flow; [`png`]: PNG files and contact sheets.
//! - [`world::Sim`]: all of it together, stepped tick by tick; [`imager`]: the camera apart
//!   from the world (a frame is an [`Exposure`] of the world, developed by the [`Imager`]).
//!
//! ```
//! use sim::{config::{SceneConfig, SceneKind}, world::Sim};
//! let mut sim = Sim::new(SceneConfig::new(SceneKind::Mirror, 1)).unwrap();
//! sim.next_wave_frame();
//! let hand = sim.truth().hand("mirror").unwrap();
//! assert!(hand.visible && hand.is_self);
//! ```

pub mod camera;
pub mod config;
pub mod flow;
pub mod image;
pub mod imager;
pub mod material;
pub mod mirror;
pub mod model;
pub mod motion;
pub mod png;
pub mod render;
pub mod rng;
pub mod robot;
pub mod scene;
pub mod shape;
pub mod truth;
pub mod world;

pub use config::{SceneConfig, SceneKind};
pub use imager::{Exposure, Imager};
/// TIAGo's URDF chains live with the other TIAGo facts, in the `tiago` crate.
pub use tiago::kinematics;
pub use world::{Sim, World};
