//! selfother's actors: each decodes its inputs, calls pure library code, encodes its outputs.
//!
//! - the algorithms, pure: [`perception`], [`contingency`], [`forward_model`], [`inference`],
//!   [`evidence`] (with [`nn`], [`robust`], [`config`], and [`simd`], which runs their hot loops
//!   in an AVX2 copy where the CPU has it);
//! - [`actor`]: each algorithm as an actor on a bus; [`pipeline`]: them all, and one trial;
//! - [`edge`]: the clock sources at the graph's edge that feed the actors and obey their
//!   commands — the simulated TIAGo and the ROS 1 bridge to a real one.

pub mod actor;
pub mod channels;
pub mod config;
pub mod contingency;
pub mod cpu;
pub mod edge;
pub mod evidence;
pub mod forward_model;
pub mod graph;
pub mod inference;
pub mod nn;
pub mod perception;
pub mod pipeline;
pub mod robust;
