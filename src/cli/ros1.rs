//! `selfother actor ros1-bridge` and `selfother actor fake-tiago`: the ROS 1 edges (cargo
//! feature `ros1`). Both honour `ROS_MASTER_URI`, `ROS_IP`/`ROS_HOSTNAME` and
//! `ROS_NAMESPACE`, and take the `NAME:=VALUE` arguments roslaunch and users append
//! (`__name:=`, `__log:=`, `__ns:=`, remappings).

use super::record::DEFAULT_BUS;
use super::sim::SceneArgs;

/// What roslaunch and users append to a ROS node's command line.
#[derive(clap::Args)]
pub struct RosArgs {
    /// ROS arguments: `__name:=NAME`, `__ns:=NS`, `__log:=FILE`, `__ip:=IP`, `from:=to`
    /// remappings.
    #[arg(
        value_name = "ROS_ARGS",
        trailing_var_arg = true,
        allow_hyphen_values = true
    )]
    ros_args: Vec<String>,
}

#[derive(clap::Args)]
pub struct BridgeArgs {
    /// The bus the actors are on.
    #[arg(long, default_value = DEFAULT_BUS)]
    bus: String,
    /// Joint states (`sensor_msgs/JointState`); relative names resolve in the namespace.
    #[arg(long, default_value = tiago::ros::JOINT_STATES)]
    joint_states: String,
    /// The camera (`sensor_msgs/Image`, rgb8/bgr8).
    #[arg(long, default_value = tiago::ros::CAMERA_IMAGE)]
    camera: String,
    /// Read the camera as JPEG (`sensor_msgs/CompressedImage`) on `<camera>/compressed`.
    #[arg(long)]
    compressed: bool,
    /// The arm's trajectory topic; `arm_controller/safe_command` on a real robot adds PAL's
    /// self-collision filter.
    #[arg(long, default_value = tiago::ros::ARM_COMMAND)]
    command: String,
    /// Send no commands: sense only (e.g. while `rosbag play` feeds the bridge).
    #[arg(long)]
    no_commands: bool,
    /// Compute and log every trajectory, send none (the first thing to run on a robot).
    #[arg(long)]
    dry_run: bool,
    /// Velocity cap for every arm joint, rad/s (the URDF's own limits apply too).
    #[arg(long, default_value_t = 0.5)]
    max_velocity: f64,
    /// dt of q + a·dt: how far ahead each one-point trajectory reaches, s.
    #[arg(long, default_value_t = 0.1)]
    horizon: f64,
    /// Refuse commands answering a joint state older than this, s.
    #[arg(long, default_value_t = 0.2)]
    max_command_age: f64,
    /// Hold the arm when no valid command came for this long, s.
    #[arg(long, default_value_t = 0.3)]
    deadman: f64,
    /// Send no commands while the newest /joint_states is older than this, s.
    #[arg(long, default_value_t = 0.2)]
    state_timeout: f64,
    /// The longest a frame waits for a /joint_states stamped at or after it, s, so that the
    /// actors always get a frame's joint state before it (0: forward frames at once).
    #[arg(long, default_value_t = 0.1)]
    frame_hold: f64,
    /// Before the trial, move slowly to the wave's start pose (PAL's `wave` keypoint).
    #[arg(long)]
    start_pose: bool,
    /// The fastest joint's speed on the way to the start pose, rad/s.
    #[arg(long, default_value_t = 0.2)]
    start_speed: f64,
    /// Camera size the pipeline expects; other sizes are counted and dropped.
    #[arg(long, default_value_t = tiago::ros::CAMERA_WIDTH)]
    width: u32,
    #[arg(long, default_value_t = tiago::ros::CAMERA_HEIGHT)]
    height: u32,
    /// ACTOR_STATUS period, ms.
    #[arg(long, default_value_t = 1000)]
    heartbeat_ms: u64,
    #[command(flatten)]
    ros: RosArgs,
}

#[derive(clap::Args)]
pub struct FakeTiagoArgs {
    /// The bus for ACTOR_STATUS and --stop-after-verdict (the launcher adds it).
    #[arg(long)]
    bus: Option<String>,
    #[command(flatten)]
    scene: SceneArgs,
    /// Stop after this many seconds (default: until Ctrl-C).
    #[arg(long)]
    duration: Option<f64>,
    /// Also publish the camera as JPEG on `xtion/rgb/image_raw/compressed`.
    #[arg(long)]
    compressed: bool,
    /// Stop this many seconds after SELF_EVIDENCE on the bus carries a verdict.
    #[arg(long, value_name = "SECS")]
    stop_after_verdict: Option<f64>,
    /// Seconds between advertising the topics and the first message, for the subscribers
    /// waiting for them (the bridge, `rosbag record`) to connect.
    #[arg(long, value_name = "SECS", default_value_t = 1.0)]
    start_delay: f64,
    /// ACTOR_STATUS period, ms.
    #[arg(long, default_value_t = 1000)]
    heartbeat_ms: u64,
    #[command(flatten)]
    ros: RosArgs,
}

#[cfg(not(feature = "ros1"))]
const NOT_BUILT: &str = "this selfother was built without ROS 1: rebuild with \
                         `cargo build --release --features ros1` (or `--features lcm,ros1`)";

#[cfg(not(feature = "ros1"))]
pub fn run_bridge(_: BridgeArgs) -> anyhow::Result<()> {
    anyhow::bail!("{NOT_BUILT}")
}

#[cfg(not(feature = "ros1"))]
pub fn run_fake_tiago(_: FakeTiagoArgs) -> anyhow::Result<()> {
    anyhow::bail!("{NOT_BUILT}")
}

#[cfg(feature = "ros1")]
pub use with_ros::{run_bridge, run_fake_tiago};

#[cfg(feature = "ros1")]
mod with_ros {
    use std::time::Duration;

    use actors::edge::command::ArmLimits;
    use actors::edge::ros1::bridge::{self, BridgeConfig, CameraTopic, StartPose};
    use actors::edge::ros1::convert::ImageSize;
    use actors::edge::ros1::fake_tiago::{self, FakeTiagoConfig};
    use actors::edge::ros1::names::RosNames;
    use anyhow::Context;

    use super::{BridgeArgs, FakeTiagoArgs};

    /// The node's names; `__ip:=`/`__hostname:=` become `ROS_IP`/`ROS_HOSTNAME`, which
    /// roslibrust reads.
    fn names(default: &str, args: &[String]) -> anyhow::Result<RosNames> {
        let names = RosNames::new(default, args, |k| std::env::var(k).ok())?;
        for (var, value) in [("ROS_IP", &names.ip), ("ROS_HOSTNAME", &names.hostname)] {
            if let Some(v) = value {
                // Still single-threaded: no runtime or bus has started.
                std::env::set_var(var, v);
            }
        }
        Ok(names)
    }

    fn seconds(what: &str, s: f64) -> anyhow::Result<i64> {
        if !(s.is_finite() && s > 0.0) {
            anyhow::bail!("--{what} must be a positive number of seconds, not {s}");
        }
        Ok((s * 1e6) as i64)
    }

    pub fn run_bridge(a: BridgeArgs) -> anyhow::Result<()> {
        let names = names("ros1_bridge", &a.ros.ros_args)?;
        if !(a.max_velocity.is_finite() && a.max_velocity > 0.0) {
            anyhow::bail!("--max-velocity must be positive, not {}", a.max_velocity);
        }
        let mut config = BridgeConfig::tiago(names, a.max_velocity);
        config.joint_states_topic = a.joint_states;
        config.camera_topic = match a.compressed {
            true => format!("{}/compressed", a.camera),
            false => a.camera,
        };
        config.camera = match a.compressed {
            true => CameraTopic::Compressed,
            false => CameraTopic::Raw,
        };
        config.command_topic = a.command;
        config.commands = !a.no_commands;
        config.dry_run = a.dry_run;
        config.limits = ArmLimits::tiago(a.max_velocity);
        config.horizon_us = seconds("horizon", a.horizon)?;
        config.max_command_age_us = seconds("max-command-age", a.max_command_age)?;
        config.deadman_us = seconds("deadman", a.deadman)?;
        config.state_timeout =
            Duration::from_micros(seconds("state-timeout", a.state_timeout)? as u64);
        if !(a.frame_hold.is_finite() && a.frame_hold >= 0.0) {
            anyhow::bail!(
                "--frame-hold must be 0 or more seconds, not {}",
                a.frame_hold
            );
        }
        config.frame_hold = Duration::from_secs_f64(a.frame_hold);
        config.start_pose = a.start_pose.then_some(StartPose {
            target: tiago::wave::START,
            speed: a.start_speed,
        });
        config.image_size = ImageSize {
            width: a.width,
            height: a.height,
        };
        config.heartbeat = Duration::from_millis(a.heartbeat_ms.max(1));
        let bus = bus::open(&a.bus).with_context(|| format!("opening bus {}", a.bus))?;
        let stop = super::super::stop_on_signals()?;
        eprintln!(
            "ros1-bridge: {} <-> ROS master {} as {}{}",
            a.bus,
            config.names.master_uri,
            config.names.node,
            if config.dry_run { " (dry run)" } else { "" }
        );
        let report = bridge::run(bus, config, stop)?;
        eprintln!("ros1-bridge: {report}");
        Ok(())
    }

    pub fn run_fake_tiago(a: FakeTiagoArgs) -> anyhow::Result<()> {
        let names = names("fake_tiago", &a.ros.ros_args)?;
        if !(a.start_delay.is_finite() && a.start_delay >= 0.0) {
            anyhow::bail!(
                "--start-delay must be 0 or more seconds, not {}",
                a.start_delay
            );
        }
        let config = FakeTiagoConfig {
            start_delay: Duration::from_secs_f64(a.start_delay),
            names,
            scene: a.scene.load()?,
            duration_s: a.duration,
            compressed: a.compressed,
            stop_after_verdict: a.stop_after_verdict,
            heartbeat: Duration::from_millis(a.heartbeat_ms.max(1)),
        };
        if config.stop_after_verdict.is_some() && a.bus.is_none() {
            anyhow::bail!("--stop-after-verdict needs --bus (where SELF_EVIDENCE comes)");
        }
        let bus = a
            .bus
            .as_deref()
            .map(|url| bus::open(url).with_context(|| format!("opening bus {url}")))
            .transpose()?;
        let stop = super::super::stop_on_signals()?;
        eprintln!(
            "fake-tiago: scene {} seed {} on ROS master {} as {}",
            config.scene.scene.name(),
            config.scene.seed,
            config.names.master_uri,
            config.names.node
        );
        let report = fake_tiago::run(bus, config, stop)?;
        eprintln!("fake-tiago: {report}");
        Ok(())
    }
}
