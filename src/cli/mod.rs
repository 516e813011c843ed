//! The subcommands: each a module with its clap `Args` and a `run`.

pub mod bench;
pub mod log_info;
pub mod record;
pub mod replay;
pub mod sim;
