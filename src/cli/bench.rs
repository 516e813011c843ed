//! `selfother bench …`: benchmarks that print a table (not timed tests).

mod codec;
mod lcm;
mod peer;
mod pipeline;
mod report;
mod stats;
mod transport;

#[derive(clap::Subcommand)]
pub enum Bench {
    /// The message layer against liblcm from C: publish→receive latency and throughput on
    /// loopback udpm (100 B and a 921,600-byte image), and encoding/decoding speed.
    /// Needs the `lcm` feature, cc, pkg-config, lcm-gen and liblcm-dev.
    Lcm(lcm::Args),
    /// The whole in-process pipeline in lock-step: times real time, frames per second,
    /// memory along a trial, and the paper suite's wall time estimated.
    Pipeline(pipeline::Args),
}

pub fn run(b: Bench) -> anyhow::Result<()> {
    match b {
        Bench::Lcm(args) => lcm::run(args),
        Bench::Pipeline(args) => pipeline::run(args),
    }
}
