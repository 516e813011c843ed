//! `selfother bench …`: benchmarks that print a table (not timed tests).

mod codec;
mod lcm;
mod peer;
mod report;
mod stats;
mod transport;

#[derive(clap::Subcommand)]
pub enum Bench {
    /// The message layer against liblcm from C: publish→receive latency and throughput on
    /// loopback udpm (100 B and a 921,600-byte image), and encoding/decoding speed.
    /// Needs the `lcm` feature, cc, pkg-config, lcm-gen and liblcm-dev.
    Lcm(lcm::Args),
}

pub fn run(b: Bench) -> anyhow::Result<()> {
    match b {
        Bench::Lcm(args) => lcm::run(args),
    }
}
