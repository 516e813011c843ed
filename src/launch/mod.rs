//! `selfother launch`: supervised processes from a launch file.

pub mod file;
pub mod supervisor;

pub use file::LaunchFile;
pub use supervisor::{supervise, Outcome};
