//! selfother's LCM message types.
//!
//! The structs are generated at build time from `lcmtypes/*.lcm` by `lcmgen` (see `build.rs`)
//! and encode exactly as lcm-gen's C, Python and Java code do, so stock LCM tools read our
//! traffic and our logs. [`runtime`] is what the generated code stands on.
//!
//! ```
//! use lcmtypes::{selfother::Contingency, Message};
//! let msg = Contingency { p_contingent: 0.9, ..Default::default() };
//! let bytes = msg.encode().unwrap();
//! assert_eq!(Contingency::decode(&bytes).unwrap(), msg);
//! ```

extern crate self as lcmtypes;

pub mod runtime;
pub mod testing;
pub mod view;

pub use runtime::{
    peek_fingerprint, peek_header, DecodeError, DecodeErrorKind, EncodeError, Message, Primitive,
    Reader, TypeInfo,
};
pub use testing::Dump;

include!(concat!(env!("OUT_DIR"), "/lcmtypes.rs"));

/// The type with this fingerprint, among selfother's own types.
pub fn type_by_fingerprint(fingerprint: u64) -> Option<&'static TypeInfo> {
    TYPES.iter().find(|t| t.fingerprint == fingerprint)
}

/// The type called `name` (`selfother.image_t`), among selfother's own types.
pub fn type_by_name(name: &str) -> Option<&'static TypeInfo> {
    TYPES.iter().find(|t| t.name == name)
}
