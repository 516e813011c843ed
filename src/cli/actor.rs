//! `selfother actor NAME --bus URL`: one actor as one process.

use std::sync::atomic::Ordering;
use std::time::Duration;

use actors::pipeline::{start, ActorKind, Settings};
use anyhow::Context;

use actors::edge::sim::{Barrier, ClockMode, SimNodeConfig};

use super::record::DEFAULT_BUS;
use super::sim::SceneArgs;

#[derive(clap::Subcommand)]
pub enum Actor {
    /// The simulated TIAGo: publishes JOINT_STATE, CAMERA_RGB, SIM_TRUTH; obeys ARM_VELOCITY_CMD.
    Sim(SimArgs),
    /// A TIAGo over ROS 1: /joint_states, the camera -> JOINT_STATE, CAMERA_RGB;
    /// ARM_VELOCITY_CMD -> /arm_controller/command, within the safety limits (feature `ros1`).
    Ros1Bridge(super::ros1::BridgeArgs),
    /// The simulator as a fake TIAGo on ROS 1: TIAGo's topics, rates and trajectory
    /// controller, in real time (feature `ros1`).
    FakeTiago(super::ros1::FakeTiagoArgs),
    /// CAMERA_RGB -> VISUAL_FEATURES (optical flow, the moving blob s_v, the flow histogram).
    Perception(NodeArgs),
    /// VISUAL_FEATURES + JOINT_STATE -> CONTINGENCY (p that the motion is my own).
    Contingency(NodeArgs),
    /// TRAINING_SET -> MDN_MODEL (trains the forward model); BELIEF -> PREDICTION.
    ForwardModel(NodeArgs),
    /// VISUAL_FEATURES + JOINT_STATE + MDN_MODEL -> BELIEF, ARM_VELOCITY_CMD.
    Inference(NodeArgs),
    /// BELIEF + CONTINGENCY -> SELF_EVIDENCE (the verdict), TRAINING_SET.
    Evidence(NodeArgs),
    /// Every algorithm actor (perception … evidence) in this one process.
    All(NodeArgs),
    /// Records the bus to an LCM event log (as `selfother record`).
    Recorder(super::record::Args),
}

/// What every algorithm actor takes.
#[derive(clap::Args)]
pub struct NodeArgs {
    /// The bus (`udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304`, `inproc`, …).
    #[arg(long, default_value = DEFAULT_BUS)]
    bus: String,
    #[command(flatten)]
    algorithms: super::config::AlgorithmArgs,
    /// The trial's seed: the goal schedule and the forward model's initialisation (as
    /// `selfother demo --seed`).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// ACTOR_STATUS period, ms.
    #[arg(long, default_value_t = 1000)]
    heartbeat_ms: u64,
    /// Camera frames when perception falls behind: `every` handles each in order (the
    /// result depends on the inputs only: lock-step trials, replays that must match), `newest`
    /// skips to the newest waiting frame and counts the skipped ones as `superseded` in
    /// ACTOR_STATUS (real time: a robot, the fake TIAGo; the launch files for them set it).
    #[arg(long, default_value = "every", value_name = "every|newest")]
    frames: actors::actor::Mailbox,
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
    /// With `--clock lockstep`: after each frame, wait for a message on this channel whose
    /// header.seq is the frame's (`SELF_EVIDENCE`: the whole pipeline has seen the frame).
    #[arg(long, value_name = "CHANNEL")]
    barrier: Option<String>,
    /// How long to wait at the barrier before going on, ms (a tenth of it after a frame
    /// went unanswered, until a frame is answered again).
    #[arg(long, default_value_t = 5000)]
    barrier_timeout_ms: u64,
    /// Before starting, wait (at most --start-timeout-ms) for an ACTOR_STATUS from each of
    /// these actors, comma-separated (`perception,contingency,forward-model,inference,evidence`).
    #[arg(long, value_delimiter = ',', value_name = "ACTORS")]
    start_after: Vec<String>,
    #[arg(long, default_value_t = 30000)]
    start_timeout_ms: u64,
    /// Stop this many sim seconds after SELF_EVIDENCE carries a verdict.
    #[arg(long, value_name = "SECS")]
    stop_after_verdict: Option<f64>,
}

pub fn run(actor: Actor) -> anyhow::Result<()> {
    match actor {
        Actor::Sim(a) => run_sim(a),
        Actor::Ros1Bridge(a) => super::ros1::run_bridge(a),
        Actor::FakeTiago(a) => super::ros1::run_fake_tiago(a),
        Actor::Perception(a) => run_nodes(&[ActorKind::Perception], a),
        Actor::Contingency(a) => run_nodes(&[ActorKind::Contingency], a),
        Actor::ForwardModel(a) => run_nodes(&[ActorKind::ForwardModel], a),
        Actor::Inference(a) => run_nodes(&[ActorKind::Inference], a),
        Actor::Evidence(a) => run_nodes(&[ActorKind::Evidence], a),
        Actor::All(a) => run_nodes(&ActorKind::ALL, a),
        Actor::Recorder(a) => super::record::run(a),
    }
}

/// Runs algorithm actors on a bus until SIGINT/SIGTERM; prints their counters at the end.
fn run_nodes(kinds: &[ActorKind], a: NodeArgs) -> anyhow::Result<()> {
    let (config, contingency) = a.algorithms.load()?;
    let settings = Settings {
        config,
        seed: a.seed,
        contingency,
        heartbeat: Duration::from_millis(a.heartbeat_ms.max(1)),
        mailbox: a.frames,
    };
    let bus = bus::open(&a.bus).with_context(|| format!("opening bus {}", a.bus))?;
    let stop = super::stop_on_signals()?;
    let names: Vec<_> = kinds.iter().map(|k| k.name()).collect();
    eprintln!("{}: on {} (seed {})", names.join(", "), a.bus, a.seed);
    let system = actix::System::new();
    let statuses = system.block_on(async move {
        let actors = start(bus, kinds, &settings)?;
        while !stop.load(Ordering::Relaxed) {
            actix::clock::sleep(Duration::from_millis(50)).await;
        }
        anyhow::Ok(actors.statuses().await)
    })?;
    for s in statuses {
        eprintln!(
            "{}: {} in, {} out, {} undecodable; {}",
            s.actor, s.messages_in, s.messages_out, s.decode_errors, s.detail
        );
    }
    Ok(())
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
        duration_s: a.duration,
        wave: a.wave,
        barrier: a.barrier.map(|channel| Barrier {
            channel,
            timeout: Duration::from_millis(a.barrier_timeout_ms),
        }),
        start_after: a.start_after,
        start_timeout: Duration::from_millis(a.start_timeout_ms),
        stop_after_verdict: a.stop_after_verdict,
        ..SimNodeConfig::new(a.scene.load()?, clock)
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
    let report = actors::edge::sim::run(&*bus, config, &stop)?;
    eprintln!("sim: {report}");
    Ok(())
}
