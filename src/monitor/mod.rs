//! `selfother monitor`: a live view of a running system from anywhere on its bus. It hears
//! every channel, keeps what the actors' heartbeats (`ACTOR_STATUS`) and the evidence
//! (`SELF_EVIDENCE`) say, and draws it ([`view`]). The picture ([`model`]) is pure: the shell
//! (`cli::monitor`) passes it the bytes and their arrival times.

pub mod actors;
pub mod channels;
pub mod evidence;
pub mod model;
pub mod view;
pub mod window;

pub use model::{Monitor, Settings};
