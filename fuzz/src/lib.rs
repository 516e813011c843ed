//! What the fuzz targets share: the invariants they assert, which are the ones the garbage
//! tests assert (their `check` modules, included by path, so both always agree), and the
//! inputs they start from.

#[path = "../../lcmtypes/testtypes/tests/garbage/check.rs"]
pub mod decode;

#[path = "../../eventlog/tests/garbage/check.rs"]
pub mod log;

pub mod seeds;
