//! `selfother actor NAME --bus URL`: one actor as one process.

use std::time::Duration;

use actors::sim::{ClockMode, SimNodeConfig};

use super::record::DEFAULT_BUS;
use super::sim::SceneArgs;

#[derive(clap::Subcommand)]
pub enum Actor {
    /// The simulated TIAGo: publishes JOINT_STATE, CAMERA_RGB, SIM_TRUTH; obeys ARM_VELOCITY_CMD.
    Sim(SimArgs),
}

#[derive(clap::Args)]
pub struct SimArgs {
    /// The bus (`udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304`, `inproc`, …).
    #[arg(long, default_value = DEFAULT_BUS)]
    bus: String,
    #[command(flatten)]
    scene: SceneArgs,
    /// Clock: `scaled` (real time times --speed) or `lockstep` (wait for each tick's command).
    #[arg(long, default_value = "scaled", value_parser = ["scaled", "lockstep"])]
    clock: String,
    /// Sim seconds per wall second with `--clock scaled`.
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// With `--clock lockstep`: how long to wait for a tick's command before going on, ms.
    #[arg(long, default_value_t = 1000)]
    lockstep_timeout_ms: u64,
    /// Stop after this many sim seconds (default: run until Ctrl-C).
    #[arg(long)]
    duration: Option<f64>,
    /// Follow the built-in wave instead of ARM_VELOCITY_CMD.
    #[arg(long)]
    wave: bool,
}

pub fn run(actor: Actor) -> anyhow::Result<()> {
    match actor {
        Actor::Sim(a) => run_sim(a),
    }
}

fn run_sim(a: SimArgs) -> anyhow::Result<()> {
    if !(a.speed.is_finite() && a.speed > 0.0) {
        anyhow::bail!("--speed must be a positive number, not {}", a.speed);
    }
    let clock = match a.clock.as_str() {
        "lockstep" => ClockMode::LockStep {
            timeout: Duration::from_millis(a.lockstep_timeout_ms),
        },
        _ => ClockMode::Scaled { speed: a.speed },
    };
    let config = SimNodeConfig {
        scene: a.scene.load()?,
        clock,
        duration_s: a.duration,
        wave: a.wave,
    };
    let bus = bus::open(&a.bus)?;
    let stop = super::stop_on_signals()?;
    eprintln!(
        "sim: scene {} seed {} on {} ({:?})",
        config.scene.scene.name(),
        config.scene.seed,
        a.bus,
        config.clock
    );
    let report = actors::sim::run(&*bus, config, &stop)?;
    eprintln!("sim: {report}");
    Ok(())
}
