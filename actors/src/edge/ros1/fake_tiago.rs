//! The simulator as a fake TIAGo on ROS 1, for users without a robot and for the tests: it
//! publishes exactly TIAGo's topics, types and rates — `joint_states` (50 Hz, every joint
//! name of the robot), `xtion/rgb/image_raw` (30 Hz, `bgr8` as Gazebo does) and, if asked,
//! `xtion/rgb/image_raw/compressed` (JPEG) — and executes `arm_controller/command`
//! trajectories as a position trajectory controller does ([`crate::edge::trajectory`]). It
//! runs in real time and stamps its messages with the wall clock at sim time zero plus sim
//! time, like a robot's drivers. Sim time zero comes [`FakeTiagoConfig::start_delay`] after
//! its topics are advertised, so the subscribers that were waiting for it (the bridge,
//! `rosbag record`) have connected and all get the trial from its first message, as
//! `rosbag play --delay` does (otherwise each missed a different first 0.3–0.5 s).
//!
//! With a bus it also publishes its `ACTOR_STATUS` there and can stop a while after the first
//! verdict on `SELF_EVIDENCE` (what a launch file needs to end a trial).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use bus::{Bus, BusError, BusExt, ChannelStats};
use lcmtypes::selfother::Header;
use roslibrust::ros1::{NodeHandle, Publisher};
use sim::image::Encoding;
use sim::robot::{JointReading, JOINT_NAMES as SIM_JOINTS};
use sim::scene::SceneError;
use sim::{SceneConfig, Sim};

use super::convert::{self, stamp};
use super::master::{self, MasterState, Watchdog};
use super::msgs::{sensor_msgs, std_msgs, trajectory_msgs};
use super::names::RosNames;
use crate::channels::ACTOR_STATUS;
use crate::edge::sim::{ClockMode, Pacer};
use crate::edge::status::{actor_status, EdgeReport};
use crate::edge::trajectory::Trajectory;
use crate::edge::verdict::FirstVerdict;

/// `ACTOR_STATUS.actor`.
pub const NAME: &str = "fake-tiago";

/// What to run.
#[derive(Debug, Clone)]
pub struct FakeTiagoConfig {
    pub names: RosNames,
    pub scene: SceneConfig,
    /// Stop after this much sim time, s (`None`: until stopped).
    pub duration_s: Option<f64>,
    /// Also publish the camera as JPEG on `…/compressed`.
    pub compressed: bool,
    /// Stop this many seconds after a verdict on the bus's `SELF_EVIDENCE`.
    pub stop_after_verdict: Option<f64>,
    pub heartbeat: Duration,
    /// Between advertising the topics and sim time zero.
    pub start_delay: Duration,
}

/// Why the fake TIAGo could not run.
#[derive(Debug, thiserror::Error)]
pub enum FakeTiagoError {
    #[error("cannot build the scene: {0}")]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Bus(#[from] BusError),
    #[error("cannot start the ROS runtime: {0}")]
    Runtime(std::io::Error),
}

/// Counters of a run.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FakeTiagoReport {
    pub physics_ticks: u64,
    pub joint_states: u64,
    pub frames: u64,
    pub trajectories: u64,
    /// Trajectories refused (wrong joints, NaN, bad times) or undecodable.
    pub trajectories_rejected: u64,
    /// Ticks that started late by more than one tick (the machine could not keep up).
    pub late_ticks: u64,
    pub reconnects: u64,
}

impl std::fmt::Display for FakeTiagoReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} physics ticks ({} late), {} joint states, {} frames; trajectories {} \
             (rejected {}); reconnects {}",
            self.physics_ticks,
            self.late_ticks,
            self.joint_states,
            self.frames,
            self.trajectories,
            self.trajectories_rejected,
            self.reconnects
        )
    }
}

/// The ROS side: the node and its topics.
struct Ros {
    _nh: NodeHandle,
    joints: Publisher<sensor_msgs::JointState>,
    image: Publisher<sensor_msgs::Image>,
    compressed: Option<Publisher<sensor_msgs::CompressedImage>>,
    _commands: tokio::task::JoinHandle<()>,
    watchdog: Watchdog,
}

/// A trajectory message, or a message that did not decode.
type Incoming = Result<trajectory_msgs::JointTrajectory, String>;

impl Ros {
    /// Registers (retrying while the master is down) and sets up the topics; `None` if
    /// stopped first.
    async fn connect(
        config: &FakeTiagoConfig,
        stop: &AtomicBool,
        commands: mpsc::Sender<Incoming>,
    ) -> Option<Self> {
        let names = &config.names;
        loop {
            let nh = master::connect(
                names,
                || stop.load(Ordering::Relaxed),
                |why, wait| {
                    tracing::warn!(
                        "ROS master {} not reachable ({why}); retrying in {:.1} s",
                        names.master_uri,
                        wait.as_secs_f64()
                    )
                },
            )
            .await?;
            match Self::topics(nh, config, commands.clone()).await {
                Ok(ros) => return Some(ros),
                Err(e) => tracing::warn!("cannot set up TIAGo's topics: {e}; trying again"),
            }
        }
    }

    async fn topics(
        nh: NodeHandle,
        config: &FakeTiagoConfig,
        commands: mpsc::Sender<Incoming>,
    ) -> Result<Self, roslibrust::ros1::NodeError> {
        let n = &config.names;
        let joints = nh
            .advertise(&n.topic(tiago::ros::JOINT_STATES), 50, false)
            .await?;
        let image = nh
            .advertise(&n.topic(tiago::ros::CAMERA_IMAGE), 2, false)
            .await?;
        let compressed = match config.compressed {
            true => Some(
                nh.advertise(&n.topic(tiago::ros::CAMERA_COMPRESSED), 2, false)
                    .await?,
            ),
            false => None,
        };
        let mut sub = nh
            .subscribe::<trajectory_msgs::JointTrajectory>(&n.topic(tiago::ros::ARM_COMMAND), 10)
            .await?;
        let forward = tokio::spawn(async move {
            while let Some(m) = sub.next().await {
                if commands.send(m.map_err(|e| format!("{e:?}"))).is_err() {
                    return;
                }
            }
        });
        let watchdog = Watchdog::start(&nh, n).await;
        Ok(Self {
            _nh: nh,
            joints,
            image,
            compressed,
            _commands: forward,
            watchdog,
        })
    }
}

/// Runs the fake TIAGo until the duration has passed, the verdict came or `stop` is set.
pub fn run(
    bus: Option<Arc<dyn Bus>>,
    mut config: FakeTiagoConfig,
    stop: Arc<AtomicBool>,
) -> Result<FakeTiagoReport, FakeTiagoError> {
    config.scene.camera.encoding = Encoding::Bgr8;
    let mut sim = Sim::new(config.scene.clone())?;
    let runtime = super::runtime().map_err(FakeTiagoError::Runtime)?;
    let stats = ChannelStats::new();
    let verdict = match (&bus, config.stop_after_verdict) {
        (Some(bus), Some(_)) => Some(FirstVerdict::watch(&**bus, Arc::clone(&stats))?),
        _ => None,
    };
    let (tx, commands) = mpsc::channel();
    let Some(mut ros) = runtime.block_on(Ros::connect(&config, &stop, tx.clone())) else {
        return Ok(FakeTiagoReport::default());
    };
    tracing::info!(
        "fake TIAGo: scene {} seed {} on {} as {}; starting in {:?}",
        config.scene.scene.name(),
        config.scene.seed,
        config.names.master_uri,
        config.names.node,
        config.start_delay
    );
    // Subscribers connect meanwhile (the runtime's threads accept them).
    let delay = Instant::now();
    while delay.elapsed() < config.start_delay {
        if stop.load(Ordering::Relaxed) {
            return Ok(FakeTiagoReport::default());
        }
        std::thread::sleep(Duration::from_millis(20).min(config.start_delay));
    }
    let epoch = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as i64);
    let mut report = FakeTiagoReport::default();
    let mut controller = Trajectory::hold(0, sim.robot().configuration().arm);
    let mut pacer = Pacer::new(ClockMode::REAL_TIME);
    // Sim time 0 is now, on the wall clock and for the pacer.
    pacer.wait_until(0.0);
    let dt_us = (1e6 / sim.config().rates.physics_hz) as i64;
    let end = config.duration_s.unwrap_or(f64::INFINITY);
    let started = Instant::now();
    let mut heartbeat = Instant::now();
    let (mut js_seq, mut frame_seq) = (0u32, 0u32);
    let mut due = sim.initial_tick();
    loop {
        let now = epoch + sim.utime();
        if due.camera {
            let image = ros_image(sim.render(), stamp(now), frame_seq);
            frame_seq = frame_seq.wrapping_add(1);
            let compressed = ros.compressed.as_ref().map(|_| jpeg(&image));
            runtime.block_on(async {
                let _ = ros.image.publish(&image).await;
                if let (Some(p), Some(Some(c))) = (&ros.compressed, &compressed) {
                    let _ = p.publish(c).await;
                }
            });
            report.frames += 1;
        }
        if due.joint_state {
            let msg = ros_joint_state(&sim.read_joints(), stamp(now), js_seq);
            js_seq = js_seq.wrapping_add(1);
            let _ = runtime.block_on(ros.joints.publish(&msg));
            report.joint_states += 1;
        }
        let t = sim.utime();
        while let Ok(m) = commands.try_recv() {
            let q = sim.robot().configuration().arm;
            let accepted = m.and_then(|msg| {
                let points = convert::arm_points(&msg).map_err(|e| e.to_string())?;
                Trajectory::new(t, q, &points).map_err(|e| e.to_string())
            });
            match accepted {
                Ok(traj) => {
                    controller = traj;
                    report.trajectories += 1;
                }
                Err(why) => {
                    report.trajectories_rejected += 1;
                    if report.trajectories_rejected.is_power_of_two() {
                        tracing::warn!("refused a trajectory: {why}");
                    }
                }
            }
        }
        // The position controller: reach the trajectory's next sample in one tick.
        let q = sim.robot().configuration().arm;
        let want = controller.sample(t + dt_us);
        let v: [f64; 7] = std::array::from_fn(|i| (want[i] - q[i]) * 1e6 / dt_us as f64);
        sim.command(&v);

        if heartbeat.elapsed() >= config.heartbeat {
            heartbeat = Instant::now();
            if let Some(bus) = &bus {
                let status = status(&stats, &report, &sim, now, started);
                if bus.publish_msg(ACTOR_STATUS, &status).is_ok() {
                    stats.published(ACTOR_STATUS);
                }
            }
            if ros.watchdog.state() == MasterState::Forgotten {
                tracing::warn!("the ROS master restarted and forgot this node; registering again");
                drop(ros);
                let Some(again) = runtime.block_on(Ros::connect(&config, &stop, tx.clone())) else {
                    return Ok(report);
                };
                ros = again;
                report.reconnects += 1;
            }
        }
        let tail = config.stop_after_verdict.unwrap_or(0.0);
        let decided = verdict.as_ref().is_some_and(|v| v.long_ago(now, tail));
        if stop.load(Ordering::Relaxed) || sim.time() >= end || decided {
            break;
        }
        // Step, then wait until the new time is due: what is published is never stamped
        // ahead of the wall clock.
        due = sim.step();
        report.physics_ticks += 1;
        let late = started.elapsed().as_secs_f64() - sim.time();
        if late > 1.0 / sim.config().rates.physics_hz {
            report.late_ticks += 1;
        }
        pacer.wait_until(sim.time());
    }
    // The last messages are queued in the publishers' connection tasks: let them reach every
    // subscriber before the publishers go (a rosbag got the last 3 joint states the bridge
    // did not, once).
    runtime.block_on(async { tokio::time::sleep(Duration::from_millis(200)).await });
    drop(ros);
    // roslibrust unregisters from the master in tasks of its own: give them a moment.
    runtime.block_on(async { tokio::time::sleep(Duration::from_millis(300)).await });
    Ok(report)
}

fn status(
    stats: &ChannelStats,
    report: &FakeTiagoReport,
    sim: &Sim,
    now: i64,
    started: Instant,
) -> lcmtypes::selfother::ActorStatus {
    actor_status(
        stats,
        EdgeReport {
            actor: NAME,
            header: Header {
                utime: now,
                seq: report.physics_ticks as i64,
                source: NAME.into(),
            },
            degraded: report.trajectories_rejected > 0,
            stopping: false,
            last_input_utime: now,
            dropped: &[],
            detail: format!(
                "scene {} seed {}; {report}; {:.1} s of sim time in {:.1} s",
                sim.config().scene.name(),
                sim.config().seed,
                sim.time(),
                started.elapsed().as_secs_f64()
            ),
        },
    )
}

/// `/joint_states` as TIAGo's `joint_state_controller` sends it: every joint of the robot;
/// those the simulation does not move at 0.
fn ros_joint_state(
    r: &JointReading,
    stamp: roslibrust::codegen::integral_types::Time,
    seq: u32,
) -> sensor_msgs::JointState {
    let value = |values: &[f64; 10], name: &str| {
        SIM_JOINTS
            .iter()
            .position(|j| *j == name)
            .map_or(0.0, |k| values[k])
    };
    let names = tiago::ros::JOINT_NAMES;
    sensor_msgs::JointState {
        header: std_msgs::Header {
            seq,
            stamp,
            frame_id: String::new(),
        },
        name: names.iter().map(|n| n.to_string()).collect(),
        position: names.iter().map(|n| value(&r.position, n)).collect(),
        velocity: names.iter().map(|n| value(&r.velocity, n)).collect(),
        effort: vec![0.0; names.len()],
    }
}

/// A rendered frame as `sensor_msgs/Image`.
fn ros_image(
    img: &sim::image::Image,
    stamp: roslibrust::codegen::integral_types::Time,
    seq: u32,
) -> sensor_msgs::Image {
    sensor_msgs::Image {
        header: std_msgs::Header {
            seq,
            stamp,
            frame_id: "xtion_rgb_optical_frame".into(),
        },
        height: img.height,
        width: img.width,
        encoding: img.encoding.name().into(),
        is_bigendian: 0,
        step: img.row_stride() as u32,
        data: img.data.clone(),
    }
}

/// The frame as image_transport's `compressed` plugin sends it (JPEG, quality 90).
fn jpeg(img: &sensor_msgs::Image) -> Option<sensor_msgs::CompressedImage> {
    let color = match img.encoding.as_str() {
        "bgr8" => jpeg_encoder::ColorType::Bgr,
        _ => jpeg_encoder::ColorType::Rgb,
    };
    let mut data = Vec::new();
    jpeg_encoder::Encoder::new(&mut data, 90)
        .encode(&img.data, img.width as u16, img.height as u16, color)
        .ok()?;
    Some(sensor_msgs::CompressedImage {
        header: img.header.clone(),
        format: format!("{}; jpeg compressed bgr8", img.encoding),
        data,
    })
}
