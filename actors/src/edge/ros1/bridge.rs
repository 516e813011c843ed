//! The ROS 1 bridge: a real TIAGo (or its rosbag, or the fake TIAGo) as the graph's edge.
//!
//! - `/joint_states` -> `JOINT_STATE` (the seven arm joints by name), `/xtion/rgb/image_raw`
//!   (`rgb8`, `bgr8`) or its `compressed` JPEG -> `CAMERA_RGB`; each `header.utime` is the ROS
//!   stamp, so a replayed bag gives the actors what the live run gave them.
//! - `ARM_VELOCITY_CMD` -> `/arm_controller/command`: a one-point trajectory to q + a·dt
//!   reached in dt ([`BridgeConfig::horizon_us`]), through the shared checks of
//!   [`crate::edge::command`]: names, NaN, velocity caps, soft position limits, and the age of
//!   the joint state the command answers. No command goes out while `/joint_states` is stale;
//!   when valid commands stop for the dead-man time the arm is held where it is, once; on
//!   stop (Ctrl-C) too. A dry run computes and logs every trajectory and sends none.
//! - A master that is down at start or restarts: a clear message, retries with backoff, and
//!   the node registers again; the LCM side keeps running and counts what it cannot pass on.
//! - `JOINT_STATE` and `CAMERA_RGB` leave in stamp order, as the simulator publishes them: a
//!   frame waits until a joint state stamped at or after it has gone out (at most
//!   [`BridgeConfig::frame_hold`]). The two topics come over separate TCP connections, and a
//!   joint state stamped 7–13 ms before a frame often arrives after it; the actors pair a
//!   frame with the newest joint state stamped before it *that has arrived*, so without the
//!   wait the pairing — and every result after it — would depend on arrival timing, and a
//!   bag played back would not give what the live run gave (`tests/ros1_rosbag.rs`).
//!
//! The bridge is a clock source: it reads the wall clock (for staleness, the dead-man timer
//! and the heartbeat), the actors read only the stamps it forwards.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use bus::{Bus, BusError, BusExt, ChannelStats};
use lcmtypes::selfother::{Header, JointVelocityCmd};
use lcmtypes::Message;
use roslibrust::ros1::{NodeHandle, Publisher, Subscriber};
use tokio::sync::mpsc;

use super::convert::{self, FrameError, ImageSize};
use super::master::{self, MasterState, Watchdog};
use super::msgs::{sensor_msgs, trajectory_msgs};
use super::names::RosNames;
use crate::channels::{ACTOR_STATUS, ARM_VELOCITY_CMD, CAMERA_RGB, JOINT_STATE};
use crate::edge::command::{self, ArmLimits};
use crate::edge::deadman::Deadman;
use crate::edge::status::{actor_status, EdgeReport};

/// `ACTOR_STATUS.actor` and `header.source`.
pub const NAME: &str = "ros1-bridge";

/// Camera messages roslibrust queues for the bridge (≈ 0.3 s at 30 Hz). With 2, a moment of
/// CPU starvation on a loaded machine dropped frames (`lagged`) that `rosbag record` kept.
pub const CAMERA_QUEUE: usize = 10;
/// `/joint_states` messages queued (1 s at 50 Hz).
pub const JOINT_STATES_QUEUE: usize = 50;

/// Which camera topic to read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraTopic {
    /// `sensor_msgs/Image`.
    Raw,
    /// `sensor_msgs/CompressedImage` (JPEG).
    Compressed,
}

/// A slow move to a pose before the trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartPose {
    pub target: [f64; 7],
    /// The fastest joint's speed, rad/s.
    pub speed: f64,
}

/// What the bridge does.
#[derive(Debug, Clone)]
pub struct BridgeConfig {
    pub names: RosNames,
    /// Topic names before resolution (relative names resolve in the node's namespace).
    pub joint_states_topic: String,
    pub camera_topic: String,
    pub camera: CameraTopic,
    pub command_topic: String,
    pub image_size: ImageSize,
    /// Forward commands at all (off: sensing only, e.g. while a bag plays).
    pub commands: bool,
    /// Compute and log every trajectory, send none.
    pub dry_run: bool,
    pub limits: ArmLimits,
    /// dt of q + a·dt, and the trajectory's time_from_start, µs.
    pub horizon_us: i64,
    pub max_command_age_us: i64,
    pub deadman_us: i64,
    /// `/joint_states` older than this (wall clock) is stale: no commands.
    pub state_timeout: Duration,
    pub start_pose: Option<StartPose>,
    pub heartbeat: Duration,
    /// The longest a frame waits for a joint state stamped at or after it (then it goes
    /// anyway, counted as `frames_unordered`).
    pub frame_hold: Duration,
}

impl BridgeConfig {
    /// TIAGo's stock topics, the safety defaults (velocity cap `velocity_cap` rad/s).
    pub fn tiago(names: RosNames, velocity_cap: f64) -> Self {
        Self {
            names,
            joint_states_topic: tiago::ros::JOINT_STATES.into(),
            camera_topic: tiago::ros::CAMERA_IMAGE.into(),
            camera: CameraTopic::Raw,
            command_topic: tiago::ros::ARM_COMMAND.into(),
            image_size: ImageSize::TIAGO,
            commands: true,
            dry_run: false,
            limits: ArmLimits::tiago(velocity_cap),
            horizon_us: 100_000,
            max_command_age_us: 200_000,
            deadman_us: 300_000,
            state_timeout: Duration::from_millis(200),
            start_pose: None,
            heartbeat: Duration::from_secs(1),
            frame_hold: Duration::from_millis(100),
        }
    }
}

/// Why the bridge could not run.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    #[error(transparent)]
    Bus(#[from] BusError),
    #[error("cannot start the ROS runtime: {0}")]
    Runtime(std::io::Error),
}

/// The bridge's counters.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BridgeReport {
    pub joint_states: u64,
    pub frames: u64,
    /// ROS messages that could not be used (wrong joints, sizes, encodings, bad JPEG).
    pub bad_joint_states: u64,
    pub bad_frames: u64,
    /// ROS messages the subscriber queues dropped because the bridge fell behind.
    pub lagged: u64,
    /// Frames forwarded before any joint state stamped at or after them had come (waited
    /// [`BridgeConfig::frame_hold`]): their pairing with a joint state depends on timing.
    pub frames_unordered: u64,
    pub commands_received: u64,
    pub commands_sent: u64,
    /// Command values capped (velocity) or moved inside the soft limits (position).
    pub values_clamped: u64,
    /// Refused: unknown joints, NaN, too old.
    pub commands_rejected: u64,
    /// Of those, answering a joint state older than `max_command_age` (a slow sender or a
    /// loaded link, rather than a wrong command).
    pub commands_too_old: u64,
    /// Not sent: no fresh `/joint_states`, the start pose under way, no master, commands off.
    pub commands_withheld: u64,
    pub holds: u64,
    pub reconnects: u64,
}

impl std::fmt::Display for BridgeReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "joint states {} (bad {}), frames {} (bad {}, unordered {}), lagged {}; commands \
             received {} sent {} rejected {} (too old {}) withheld {}, values clamped {}, \
             holds {}, reconnects {}",
            self.joint_states,
            self.bad_joint_states,
            self.frames,
            self.bad_frames,
            self.frames_unordered,
            self.lagged,
            self.commands_received,
            self.commands_sent,
            self.commands_rejected,
            self.commands_too_old,
            self.commands_withheld,
            self.values_clamped,
            self.holds,
            self.reconnects
        )
    }
}

/// Runs the bridge between `bus` and ROS until `stop` is set.
pub fn run(
    bus: Arc<dyn Bus>,
    config: BridgeConfig,
    stop: Arc<AtomicBool>,
) -> Result<BridgeReport, BridgeError> {
    let runtime = super::runtime().map_err(BridgeError::Runtime)?;
    let stats = ChannelStats::new();
    let (tx, commands) = mpsc::unbounded_channel();
    let _sub =
        bus.subscribe_msg::<JointVelocityCmd, _>(ARM_VELOCITY_CMD, Arc::clone(&stats), move |m| {
            let _ = tx.send(m.msg);
        })?;
    let mut bridge = Bridge::new(bus, config, stats, stop);
    runtime.block_on(bridge.run(commands));
    Ok(bridge.report)
}

/// The newest arm joint state.
#[derive(Debug, Clone, Copy)]
struct Latest {
    q: [f64; 7],
    utime: i64,
    received: Instant,
}

/// Frames waiting for the joint state stamped at or after them, in arrival order: what
/// leaves after each joint state goes out keeps `JOINT_STATE` and `CAMERA_RGB` in stamp
/// order on the bus. Pure (the caller passes the time), generic for tests.
#[derive(Debug)]
struct StampOrder<F> {
    waiting: std::collections::VecDeque<(i64, Instant, F)>,
    /// The newest joint state's stamp that went out.
    newest_state: Option<i64>,
    hold: Duration,
}

impl<F> StampOrder<F> {
    /// More frames than this waiting means joint states have stopped: the oldest go.
    const MAX_WAITING: usize = 30;

    fn new(hold: Duration) -> Self {
        Self {
            waiting: Default::default(),
            newest_state: None,
            hold,
        }
    }

    /// A joint state stamped `utime` went out.
    fn joint_state(&mut self, utime: i64) {
        self.newest_state = Some(self.newest_state.map_or(utime, |n| n.max(utime)));
    }

    fn frame(&mut self, utime: i64, now: Instant, frame: F) {
        self.waiting.push_back((utime, now, frame));
    }

    /// The frames that may go now, oldest first, each with whether it waited out the hold
    /// (no joint state stamped at or after it came).
    fn due(&mut self, now: Instant) -> Vec<(F, bool)> {
        let mut out = Vec::new();
        while let Some(&(utime, since, _)) = self.waiting.front() {
            let covered = self.newest_state.is_some_and(|n| n >= utime);
            let waited_out =
                now.duration_since(since) >= self.hold || self.waiting.len() > Self::MAX_WAITING;
            if !(covered || waited_out) {
                break;
            }
            let (_, _, f) = self.waiting.pop_front().expect("front exists");
            out.push((f, !covered));
        }
        out
    }

    /// Every waiting frame (stopping).
    fn flush(&mut self) -> Vec<(F, bool)> {
        self.waiting.drain(..).map(|(_, _, f)| (f, true)).collect()
    }
}

/// How a session with the master ended.
enum SessionEnd {
    Stopped,
    Reconnect(String),
}

struct Bridge {
    bus: Arc<dyn Bus>,
    config: BridgeConfig,
    stats: Arc<ChannelStats>,
    stop: Arc<AtomicBool>,
    report: BridgeReport,
    latest: Option<Latest>,
    /// The last `JOINT_STATE` made (velocities for messages without them).
    last_joint_state: Option<lcmtypes::selfother::JointState>,
    clock: Clock,
    joint_seq: i64,
    frame_seq: i64,
    order: StampOrder<lcmtypes::selfother::Image>,
    deadman: Deadman,
    /// The start pose is under way until then (commands withheld).
    starting_until: Option<Instant>,
    start_pose_done: bool,
    /// When the start pose's trajectory last went out.
    start_sent: Option<Instant>,
    epoch: Instant,
    last_input_utime: i64,
    status_seq: i64,
    connected: bool,
    /// Rate limit for warnings: the count at which the next one is due, per kind.
    warned: std::collections::BTreeMap<&'static str, u64>,
}

type CommandRx = mpsc::UnboundedReceiver<JointVelocityCmd>;

/// The camera subscription, raw or compressed.
enum Camera {
    Raw(Subscriber<sensor_msgs::Image>),
    Compressed(Subscriber<sensor_msgs::CompressedImage>),
}

/// One camera message, or why there is none.
enum CameraMsg {
    Frame(Result<lcmtypes::selfother::Image, FrameError>),
    Lagged(u64),
    Error(String),
    Closed,
}

impl Camera {
    /// The next frame, numbered `seq`; `clock` stamps the unstamped ones (and says so).
    async fn next(&mut self, seq: i64, size: ImageSize, clock: &mut Clock) -> CameraMsg {
        match self {
            Camera::Raw(s) => match s.next().await {
                Some(Ok(m)) => {
                    let utime = clock.stamp(&m.header);
                    CameraMsg::Frame(convert::image(NAME, &m, utime, seq, size))
                }
                Some(Err(e)) => subscriber_error(e),
                None => CameraMsg::Closed,
            },
            Camera::Compressed(s) => match s.next().await {
                Some(Ok(m)) => {
                    let utime = clock.stamp(&m.header);
                    CameraMsg::Frame(convert::compressed(NAME, &m, utime, seq, size))
                }
                Some(Err(e)) => subscriber_error(e),
                None => CameraMsg::Closed,
            },
        }
    }
}

/// Stamps for messages whose publisher left `header.stamp` at zero: the wall clock when they
/// came (a rosbag of such a robot then replays differently; the count says it happened).
#[derive(Debug, Default)]
struct Clock {
    unstamped: u64,
}

impl Clock {
    fn stamp(&mut self, h: &super::msgs::std_msgs::Header) -> i64 {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_micros() as i64);
        let (utime, unstamped) = convert::stamp_or(h, now);
        if unstamped {
            self.unstamped += 1;
            if self.unstamped.is_power_of_two() {
                tracing::warn!(
                    "{} messages came with a zero header.stamp; stamped with the bridge's clock",
                    self.unstamped
                );
            }
        }
        utime
    }
}

/// roslibrust's subscriber error is not nameable: a lag is told by its text.
fn subscriber_error(e: impl std::fmt::Debug) -> CameraMsg {
    let text = format!("{e:?}");
    match lagged(&text) {
        Some(n) => CameraMsg::Lagged(n),
        None => CameraMsg::Error(text),
    }
}

fn lagged(text: &str) -> Option<u64> {
    text.strip_prefix("Lagged(")?
        .strip_suffix(')')?
        .parse()
        .ok()
}

impl Bridge {
    fn new(
        bus: Arc<dyn Bus>,
        config: BridgeConfig,
        stats: Arc<ChannelStats>,
        stop: Arc<AtomicBool>,
    ) -> Self {
        let deadman = Deadman::new(config.deadman_us);
        let order = StampOrder::new(config.frame_hold);
        Self {
            bus,
            config,
            stats,
            stop,
            report: BridgeReport::default(),
            latest: None,
            last_joint_state: None,
            clock: Clock::default(),
            joint_seq: 0,
            frame_seq: 0,
            order,
            deadman,
            starting_until: None,
            start_pose_done: false,
            start_sent: None,
            epoch: Instant::now(),
            last_input_utime: 0,
            status_seq: 0,
            connected: false,
            warned: Default::default(),
        }
    }

    fn stopping(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// µs on the bridge's own clock (the dead-man timer's).
    fn now_us(&self) -> i64 {
        self.epoch.elapsed().as_micros() as i64
    }

    /// Logs the 1st, 2nd, 4th, 8th … occurrence of `kind`.
    fn warn(&mut self, kind: &'static str, n: u64, why: &dyn std::fmt::Display) {
        let due = self.warned.entry(kind).or_insert(1);
        if n >= *due {
            *due = n.saturating_mul(2);
            tracing::warn!("{kind} ({n} so far): {why}");
        }
    }

    async fn run(&mut self, mut commands: CommandRx) {
        let mut heartbeat = Instant::now();
        while !self.stopping() {
            let names = self.config.names.clone();
            let stop = Arc::clone(&self.stop);
            let master = names.master_uri.clone();
            let connecting = master::connect(
                &names,
                || stop.load(Ordering::Relaxed),
                |why, wait| {
                    tracing::warn!(
                        "ROS master {master} not reachable as {} ({why}); retrying in {:.1} s \
                         (set ROS_MASTER_URI, ROS_IP or ROS_HOSTNAME if this is the wrong address)",
                        names.node,
                        wait.as_secs_f64()
                    );
                },
            );
            // While there is no master, keep the LCM side answering: count what comes.
            tokio::pin!(connecting);
            let nh = loop {
                tokio::select! {
                    nh = &mut connecting => break nh,
                    Some(_) = commands.recv() => {
                        self.report.commands_received += 1;
                        self.report.commands_withheld += 1;
                    }
                    _ = tokio::time::sleep(Duration::from_millis(100)) => {
                        self.heartbeat_due(&mut heartbeat);
                    }
                }
            };
            let Some(nh) = nh else { break };
            self.connected = true;
            tracing::info!(
                "on the ROS master {} as {}",
                self.config.names.master_uri,
                self.config.names.node
            );
            match self.session(&nh, &mut commands, &mut heartbeat).await {
                SessionEnd::Stopped => break,
                SessionEnd::Reconnect(why) => {
                    self.connected = false;
                    self.report.reconnects += 1;
                    tracing::warn!("{why}; registering with the master again");
                }
            }
        }
        self.publish_status();
        // roslibrust unregisters from the master in tasks of its own: give them a moment.
        tokio::time::sleep(Duration::from_millis(300)).await;
    }

    async fn session(
        &mut self,
        nh: &NodeHandle,
        commands: &mut CommandRx,
        heartbeat: &mut Instant,
    ) -> SessionEnd {
        let n = &self.config.names;
        let (js_topic, cam_topic, cmd_topic) = (
            n.topic(&self.config.joint_states_topic),
            n.topic(&self.config.camera_topic),
            n.topic(&self.config.command_topic),
        );
        let joints = nh
            .subscribe::<sensor_msgs::JointState>(&js_topic, JOINT_STATES_QUEUE)
            .await;
        let camera = match self.config.camera {
            CameraTopic::Raw => nh
                .subscribe(&cam_topic, CAMERA_QUEUE)
                .await
                .map(Camera::Raw),
            CameraTopic::Compressed => nh
                .subscribe(&cam_topic, CAMERA_QUEUE)
                .await
                .map(Camera::Compressed),
        };
        let arm = if self.config.commands && !self.config.dry_run {
            nh.advertise::<trajectory_msgs::JointTrajectory>(&cmd_topic, 10, false)
                .await
                .map(Some)
        } else {
            Ok(None)
        };
        let (mut joints, mut camera, arm) = match (joints, camera, arm) {
            (Ok(j), Ok(c), Ok(a)) => (j, c, a),
            (j, c, a) => {
                let why = [j.err(), c.err(), a.err()]
                    .into_iter()
                    .flatten()
                    .map(|e| e.to_string())
                    .collect::<Vec<_>>()
                    .join("; ");
                return SessionEnd::Reconnect(format!("cannot subscribe or advertise: {why}"));
            }
        };
        tracing::info!(
            "reading {js_topic} and {cam_topic}; {}",
            match (&arm, self.config.dry_run) {
                (Some(_), _) => format!("commanding {cmd_topic}"),
                (None, true) => format!("dry run: logging what would go to {cmd_topic}"),
                (None, false) => "commands off".to_owned(),
            }
        );
        let watchdog = Watchdog::start(nh, &self.config.names).await;
        let mut master_down_since: Option<Instant> = None;
        let mut tick = tokio::time::interval(Duration::from_millis(20));
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        loop {
            let (seq, size) = (self.frame_seq, self.config.image_size);
            tokio::select! {
                m = joints.next() => match m {
                    Some(Ok(js)) => self.on_joint_state(&js, arm.as_ref()).await,
                    Some(Err(e)) => match subscriber_error(e) {
                        CameraMsg::Lagged(k) => self.report.lagged += k,
                        _ => self.bad("bad /joint_states", &"undecodable"),
                    },
                    None => return SessionEnd::Reconnect("the /joint_states subscription closed".into()),
                },
                m = camera.next(seq, size, &mut self.clock) => match m {
                    CameraMsg::Frame(frame) => self.on_frame(frame),
                    CameraMsg::Lagged(k) => self.report.lagged += k,
                    CameraMsg::Error(e) => self.bad_frame(&e),
                    CameraMsg::Closed => return SessionEnd::Reconnect("the camera subscription closed".into()),
                },
                Some(cmd) = commands.recv() => self.on_command(&cmd, arm.as_ref()).await,
                _ = tick.tick() => {
                    self.release_frames();
                    if self.stopping() {
                        for (img, _) in self.order.flush() {
                            self.publish_frame(img, true);
                        }
                        if self.deadman.armed() {
                            self.hold(arm.as_ref(), "stopping").await;
                        }
                        // Let the hold leave before the connection goes.
                        tokio::time::sleep(Duration::from_millis(200)).await;
                        return SessionEnd::Stopped;
                    }
                    if !nh.is_ok() {
                        return SessionEnd::Reconnect("the ROS master shut this node down (another node took its name?)".into());
                    }
                    let now = self.now_us();
                    if self.deadman.expired(now) {
                        self.hold(arm.as_ref(), "dead-man: no valid command").await;
                    }
                    self.heartbeat_due(heartbeat);
                    match watchdog.state() {
                        MasterState::Forgotten => {
                            return SessionEnd::Reconnect("the ROS master restarted and forgot this node".into());
                        }
                        MasterState::Unreachable => {
                            if master_down_since.is_none() {
                                tracing::warn!(
                                    "the ROS master {} does not answer; topics already connected keep flowing",
                                    self.config.names.master_uri
                                );
                            }
                            master_down_since.get_or_insert_with(Instant::now);
                        }
                        MasterState::Registered => master_down_since = None,
                    }
                }
            }
        }
    }

    fn heartbeat_due(&mut self, last: &mut Instant) {
        if last.elapsed() >= self.config.heartbeat {
            *last = Instant::now();
            self.publish_status();
        }
    }

    fn bad(&mut self, kind: &'static str, why: &dyn std::fmt::Display) {
        self.report.bad_joint_states += 1;
        let n = self.report.bad_joint_states;
        self.warn(kind, n, why);
    }

    fn bad_frame(&mut self, why: &dyn std::fmt::Display) {
        self.report.bad_frames += 1;
        let n = self.report.bad_frames;
        self.warn("dropped a camera image", n, why);
    }

    fn publish<M: Message>(&mut self, channel: &'static str, msg: &M) {
        match self.bus.publish_msg(channel, msg) {
            Ok(()) => self.stats.published(channel),
            Err(e) => {
                let n = self.stats.counters(channel).published;
                self.warn("cannot publish on the bus", n + 1, &e);
            }
        }
    }

    async fn on_joint_state(
        &mut self,
        js: &sensor_msgs::JointState,
        arm: Option<&Publisher<trajectory_msgs::JointTrajectory>>,
    ) {
        self.stats.received(tiago::ros::JOINT_STATES);
        let utime = self.clock.stamp(&js.header);
        let previous = self.last_joint_state.as_ref();
        let msg = match convert::joint_state(NAME, js, utime, self.joint_seq, previous) {
            Ok(m) => m,
            Err(e) => return self.bad("dropped a /joint_states", &e),
        };
        self.joint_seq += 1;
        self.report.joint_states += 1;
        self.last_input_utime = msg.header.utime;
        let q: [f64; 7] = std::array::from_fn(|i| msg.position[i]);
        self.latest = Some(Latest {
            q,
            utime: msg.header.utime,
            received: Instant::now(),
        });
        self.publish(JOINT_STATE, &msg);
        self.order.joint_state(msg.header.utime);
        self.last_joint_state = Some(msg);
        self.release_frames();
        if let Some(pose) = self.config.start_pose {
            self.move_to_start(q, pose, arm).await;
        }
    }

    fn on_frame(&mut self, frame: Result<lcmtypes::selfother::Image, FrameError>) {
        self.stats.received(tiago::ros::CAMERA_IMAGE);
        match frame {
            Ok(img) => {
                self.frame_seq += 1;
                self.order.frame(img.header.utime, Instant::now(), img);
                self.release_frames();
            }
            Err(e) => self.bad_frame(&e),
        }
    }

    /// Publishes the frames whose joint states have gone out (or that waited long enough).
    fn release_frames(&mut self) {
        for (img, unordered) in self.order.due(Instant::now()) {
            self.publish_frame(img, unordered);
        }
    }

    fn publish_frame(&mut self, img: lcmtypes::selfother::Image, unordered: bool) {
        self.report.frames += 1;
        if unordered {
            self.report.frames_unordered += 1;
            let n = self.report.frames_unordered;
            self.warn(
                "forwarded a frame with no /joint_states stamped at or after it",
                n,
                &format!(
                    "none came within {:?}: normal once where the joint states end; \
                     for many frames, are /joint_states flowing and on the camera's clock?",
                    self.config.frame_hold
                ),
            );
        }
        self.last_input_utime = img.header.utime;
        self.publish(CAMERA_RGB, &img);
    }

    /// The slow move to the start pose, before any command: its trajectory goes out on the
    /// first joint state and again every half second (from where the arm is then) until the
    /// move's time is up, so a controller that connects late still gets it; commands wait.
    async fn move_to_start(
        &mut self,
        q: [f64; 7],
        pose: StartPose,
        arm: Option<&Publisher<trajectory_msgs::JointTrajectory>>,
    ) {
        let now = Instant::now();
        let resend = Duration::from_millis(500);
        match (self.start_pose_done, self.starting_until, self.start_sent) {
            (false, _, _) => {}
            (true, Some(until), Some(sent)) if now < until && now - sent >= resend => {}
            _ => return,
        }
        let (target, _) = self.config.limits.clamp_position(pose.target);
        let farthest = (0..7).map(|i| (target[i] - q[i]).abs()).fold(0.0, f64::max);
        let secs = (farthest / pose.speed.abs().max(1e-3)).max(1.0);
        if !self.start_pose_done {
            self.start_pose_done = true;
            tracing::info!("moving to the start pose {target:?} in {secs:.1} s; commands wait");
            self.starting_until = Some(now + Duration::from_secs_f64(secs + 0.5));
        }
        self.start_sent = Some(now);
        let us = (secs * 1e6) as i64;
        self.send(arm, convert::arm_trajectory(target, us), "start pose")
            .await;
    }

    async fn on_command(
        &mut self,
        cmd: &JointVelocityCmd,
        arm: Option<&Publisher<trajectory_msgs::JointTrajectory>>,
    ) {
        self.report.commands_received += 1;
        if !self.config.commands {
            self.report.commands_withheld += 1;
            return;
        }
        if let Some(until) = self.starting_until {
            if Instant::now() < until {
                self.report.commands_withheld += 1;
                return;
            }
            self.starting_until = None;
            tracing::info!("at the start pose; commands from now on");
        }
        let checked = command::check(cmd, &self.config.limits).and_then(|c| {
            let newest = self.latest.map_or(i64::MIN, |l| l.utime);
            command::check_age(cmd.header.utime, newest, self.config.max_command_age_us).map(|()| c)
        });
        let checked = match checked {
            Ok(c) => c,
            Err(why) => {
                self.report.commands_rejected += 1;
                if matches!(why, command::Rejection::TooOld { .. }) {
                    self.report.commands_too_old += 1;
                }
                let n = self.report.commands_rejected;
                return self.warn("refused an ARM_VELOCITY_CMD", n, &why);
            }
        };
        let fresh = self
            .latest
            .filter(|l| l.received.elapsed() <= self.config.state_timeout);
        let Some(latest) = fresh else {
            self.report.commands_withheld += 1;
            let n = self.report.commands_withheld;
            return self.warn(
                "withheld an ARM_VELOCITY_CMD",
                n,
                &format!(
                    "no /joint_states in the last {:?}",
                    self.config.state_timeout
                ),
            );
        };
        let dt = self.config.horizon_us as f64 * 1e-6;
        let (target, moved) =
            command::step_target(latest.q, checked.velocity, dt, &self.config.limits);
        self.report.values_clamped += (checked.clamped + moved) as u64;
        let trajectory = convert::arm_trajectory(target, self.config.horizon_us);
        if self.send(arm, trajectory, "command").await {
            self.deadman.commanded(self.now_us());
        }
    }

    /// One hold trajectory at the newest position.
    async fn hold(&mut self, arm: Option<&Publisher<trajectory_msgs::JointTrajectory>>, why: &str) {
        let Some(latest) = self.latest else { return };
        let (q, _) = self.config.limits.clamp_position(latest.q);
        self.report.holds += 1;
        tracing::info!("holding the arm at {q:?} ({why})");
        self.send(arm, convert::arm_trajectory(q, self.config.horizon_us), why)
            .await;
    }

    /// Sends `trajectory` (or, in a dry run, logs it); whether it counts as sent.
    async fn send(
        &mut self,
        arm: Option<&Publisher<trajectory_msgs::JointTrajectory>>,
        trajectory: trajectory_msgs::JointTrajectory,
        what: &str,
    ) -> bool {
        if self.config.dry_run {
            let p = &trajectory.points[0];
            tracing::info!(
                "dry run: {what}: positions {:?} in {} ms (not sent)",
                p.positions,
                convert::duration_us(&p.time_from_start) / 1000
            );
            self.report.commands_sent += 1;
            return true;
        }
        let Some(arm) = arm else { return false };
        match arm.publish(&trajectory).await {
            Ok(()) => {
                self.report.commands_sent += 1;
                self.stats.published(tiago::ros::ARM_COMMAND);
                true
            }
            Err(e) => {
                self.report.commands_withheld += 1;
                let n = self.report.commands_withheld;
                self.warn("cannot send a trajectory", n, &e);
                false
            }
        }
    }

    fn publish_status(&mut self) {
        let r = &self.report;
        let status = actor_status(
            &self.stats,
            EdgeReport {
                actor: NAME,
                header: Header {
                    utime: self.last_input_utime,
                    seq: self.status_seq,
                    source: NAME.into(),
                },
                degraded: !self.connected
                    || r.bad_frames + r.bad_joint_states + r.commands_rejected > 0,
                stopping: false,
                last_input_utime: self.last_input_utime,
                dropped: &[
                    (JOINT_STATE, r.bad_joint_states),
                    (CAMERA_RGB, r.bad_frames + r.lagged),
                    (ARM_VELOCITY_CMD, r.commands_rejected + r.commands_withheld),
                ],
                detail: format!(
                    "ROS master {} ({}){}; {r}",
                    self.config.names.master_uri,
                    if self.connected {
                        "registered"
                    } else {
                        "not reachable"
                    },
                    if self.config.dry_run { "; dry run" } else { "" },
                ),
            },
        );
        self.status_seq += 1;
        self.publish(ACTOR_STATUS, &status);
    }
}

#[cfg(test)]
mod tests {
    use super::StampOrder;
    use std::time::{Duration, Instant};

    #[test]
    fn lag_is_read_from_the_error_text() {
        assert_eq!(super::lagged("Lagged(12)"), Some(12));
        assert_eq!(super::lagged("Closed"), None);
    }

    #[test]
    fn a_frame_waits_for_the_joint_state_stamped_at_or_after_it() {
        let t0 = Instant::now();
        let mut o = StampOrder::new(Duration::from_millis(100));
        o.joint_state(0);
        o.frame(33, t0, "a");
        o.frame(66, t0, "b");
        assert!(o.due(t0).is_empty(), "the state stamped 20 may still come");
        o.joint_state(20);
        assert!(o.due(t0).is_empty());
        o.joint_state(40);
        assert_eq!(o.due(t0), [("a", false)]);
        o.joint_state(80);
        assert_eq!(o.due(t0), [("b", false)]);
        // Stamped before a state that went out: at once.
        o.frame(70, t0, "c");
        assert_eq!(o.due(t0), [("c", false)]);
    }

    #[test]
    fn without_joint_states_a_frame_goes_after_the_hold() {
        let t0 = Instant::now();
        let mut o = StampOrder::new(Duration::from_millis(100));
        o.frame(33, t0, 1);
        assert!(o.due(t0 + Duration::from_millis(99)).is_empty());
        assert_eq!(o.due(t0 + Duration::from_millis(100)), [(1, true)]);
        for i in 0..=StampOrder::<i32>::MAX_WAITING as i32 {
            o.frame(100 + i64::from(i), t0, i);
        }
        assert_eq!(o.due(t0), [(0, true)], "too many waiting: the oldest goes");
        assert_eq!(o.flush().len(), StampOrder::<i32>::MAX_WAITING);
    }
}
