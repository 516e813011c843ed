//! `selfother launch`: supervised processes from a launch file.

pub mod file;
pub mod supervisor;
pub mod trial;

pub use file::LaunchFile;
pub use supervisor::{supervise, Outcome};
pub use trial::Trial;
