//! The actors of DESIGN.md on a bus: each a [`Node`] — decode its inputs, call the pure
//! library code, encode its outputs — run by one generic actix shell ([`shell`]) that counts
//! messages and publishes an `ACTOR_STATUS` heartbeat.
//!
//! Every stage works per camera frame n, keyed by `header.seq` = n, and publishes exactly one
//! message per frame and stage (also when nothing was seen), so downstream joins are exact:
//!
//! ```text
//! CAMERA_RGB n ─ perception ─ VISUAL_FEATURES n ─┬─ contingency ─ CONTINGENCY n ─┐
//! JOINT_STATE ───────────────────────────────────┼───────────────────────────────┤
//!                                                └─ inference ─ BELIEF n ────────┴─ evidence
//! evidence ─ TRAINING_SET ─ forward-model ─ MDN_MODEL ─ inference, evidence      ─ SELF_EVIDENCE n
//! inference ─ ARM_VELOCITY_CMD (one per JOINT_STATE tick) ─ sim / robot
//! ```
//!
//! The proprioception that goes with frame n is the newest `JOINT_STATE` stamped strictly
//! before the frame ([`joints::JointHistory`]); a stage that waits for a forward model holds
//! later frames until it comes. So the outputs depend only on the inputs' stamps and order,
//! not on timing: a replayed log gives the same messages bit for bit.

pub mod contingency;
pub mod evidence;
pub mod forward_model;
pub mod inference;
pub mod joints;
pub mod node;
pub mod perception;
pub mod shell;

pub use node::{Mailbox, Node, NodeError, Outbox};
pub use shell::{spawn, NodeHandle};
