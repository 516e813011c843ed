//! Test-only LCM types that cover the whole type language (every primitive, fixed, variable
//! and mixed multi-dimensional arrays, nested, cross-file and cross-package structs,
//! constants, an empty struct). Used by the generator's and the interop tests.

include!(concat!(env!("OUT_DIR"), "/lcmtypes_test.rs"));
