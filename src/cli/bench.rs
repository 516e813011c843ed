//! `selfother bench …`: benchmarks that print a table (not timed tests).

mod buses;
mod codec;
mod lcm;
mod peer;
mod pipeline;
#[cfg(all(feature = "lcm", feature = "ros1"))]
mod procs;
mod report;
mod ros1;
mod stats;
#[cfg(all(feature = "lcm", feature = "ros1"))]
mod timeline;
mod transport;

#[derive(clap::Subcommand)]
pub enum Bench {
    /// The message layer against liblcm from C: publish→receive latency and throughput on
    /// loopback udpm (100 B and a 921,600-byte image), and encoding/decoding speed.
    /// Needs the `lcm` feature, cc, pkg-config, lcm-gen and liblcm-dev.
    Lcm(lcm::Args),
    /// The buses side by side: in-process, LCM udpm, Zenoh through a router, and the
    /// udpm -> Zenoh bridge; latency (p50, p99) and throughput for a JOINT_STATE-sized message
    /// and a 921,600-byte frame, and a 30 Hz frame stream. On loopback.
    Buses(buses::Args),
    /// The whole in-process pipeline in lock-step: times real time, frames per second,
    /// memory along a trial, and the paper suite's wall time estimated.
    Pipeline(pipeline::Args),
    /// The pipeline in real time behind the ROS 1 bridge (its own roscore, the fake TIAGo,
    /// one process per actor): latency from a frame's stamp to the trajectory it causes, at
    /// every stage (p50, p99, max), frames passed on and lost, CPU per process.
    /// Needs the `lcm` and `ros1` features and roscore.
    Ros1(ros1::Args),
}

pub fn run(b: Bench) -> anyhow::Result<()> {
    match b {
        Bench::Lcm(args) => lcm::run(args),
        Bench::Buses(args) => buses::run(args),
        Bench::Pipeline(args) => pipeline::run(args),
        Bench::Ros1(args) => ros1::run(args),
    }
}
