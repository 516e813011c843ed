//! The simulator on a bus: the clock source that replaces the ROS bridge.
//!
//! It publishes `JOINT_STATE` (50 Hz sim time, `header.seq` = the control tick k),
//! `CAMERA_RGB` and `SIM_TRUTH` (30 Hz, `header.seq` = the frame number) and, once per sim
//! second, `ACTOR_STATUS`; it obeys `ARM_VELOCITY_CMD`. Every `header.utime` is sim time.
//!
//! Clock modes ([`ClockMode`]): scaled (`speed` 1.0 is real time) applies the newest command
//! before each physics tick; lock-step, after publishing joint state k, waits for the command
//! whose `tick` is k, at most `timeout`: a command that does not come is counted as missing,
//! reported (rate-limited) and the run goes on, the robot's dead-man timeout stopping the arm.
//! Commands for an earlier tick are stale: counted and dropped. Bad commands (unknown
//! joints, NaN) are counted and dropped; the previous command stays until the dead-man timeout.
//!
//! With `wave` set the arm follows the built-in wave and bus commands are only counted.
//!
//! A lock-step [`Barrier`] closes the loop through the whole pipeline: after publishing frame
//! n the simulator waits until a message with `header.seq` ≥ n arrives on the barrier channel
//! (`SELF_EVIDENCE`, the last stage), so every stage sees frame n before the world moves on,
//! however long a stage takes (training the forward model). A barrier that does not open in
//! time is counted and the run goes on; until a frame is answered again the next frames are
//! waited for a tenth as long ([`Barrier::wait`]): a message lost on the way (a router that
//! restarted) leaves a stage waiting for it, and that stage steps on without it only once its
//! bounded queue is full, which takes as many frames as the queue holds.
//!
//! The camera develops frames on a thread of its own ([`darkroom`]). With
//! `camera.latency_frames` = L, frame n is published when frame n+L is taken, stamped with
//! its capture time, as a real camera delivers a frame a moment after taking it; meanwhile
//! the darkroom draws the newer frames, so in lock-step the actors' work on frame n and the
//! drawing of frame n+1 overlap instead of taking turns. Every byte still follows from the
//! seed: the barrier waits as before, only for an older frame.
//!
//! A frame the scene's camera loses (`camera.drop_probability`, [`Sim::frame_dropped`]) is
//! rendered but not published on `CAMERA_RGB` (its `SIM_TRUTH` still is: a recording shows
//! which frames were lost), and the barrier does not wait for it: nobody will answer it.

pub mod clock;
pub mod darkroom;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::Instant;

use bus::{Bus, BusError, BusExt, ChannelStats};
use lcmtypes::selfother::{ActorStatus, Header, JointVelocityCmd};
use lcmtypes::{peek_fingerprint, peek_header, type_by_fingerprint};
use sim::robot::CommandOutcome;
use sim::scene::SceneError;
use sim::{SceneConfig, Sim, World};

pub use clock::{ClockMode, Pacer};
use darkroom::{Darkroom, DarkroomError, Developed};

use super::command::{self, ArmLimits};
use super::deadman::Deadman;
use super::status::{actor_status, EdgeReport};
use super::verdict::FirstVerdict;

use crate::channels::{ACTOR_STATUS, ARM_VELOCITY_CMD, CAMERA_RGB, JOINT_STATE, SIM_TRUTH};

/// What to run.
#[derive(Debug, Clone)]
pub struct SimNodeConfig {
    pub scene: SceneConfig,
    pub clock: ClockMode,
    /// Stop after this much sim time, seconds (`None`: until stopped).
    pub duration_s: Option<f64>,
    /// Follow the built-in wave instead of bus commands.
    pub wave: bool,
    /// Lock-step only: after each frame, wait for the pipeline to answer it.
    pub barrier: Option<Barrier>,
    /// Before the first tick, wait until every actor named here has published an
    /// `ACTOR_STATUS` (at most `start_timeout`), so a pipeline of processes sees frame 0.
    pub start_after: Vec<String>,
    pub start_timeout: std::time::Duration,
    /// Stop this many sim seconds after a `SELF_EVIDENCE` with a verdict.
    pub stop_after_verdict: Option<f64>,
}

impl SimNodeConfig {
    /// Runs `scene` with `clock`, no barrier, nothing awaited, until stopped.
    pub fn new(scene: SceneConfig, clock: ClockMode) -> Self {
        Self {
            scene,
            clock,
            duration_s: None,
            wave: false,
            barrier: None,
            start_after: Vec::new(),
            start_timeout: std::time::Duration::from_secs(30),
            stop_after_verdict: None,
        }
    }
}

/// Wait after publishing frame n until a message with `header.seq` ≥ n comes on `channel`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Barrier {
    pub channel: String,
    pub timeout: std::time::Duration,
}

impl Barrier {
    /// How long to wait for the answer to a frame: `timeout`, or a tenth of it while
    /// `behind` (the last frame waited for went unanswered).
    pub fn wait(&self, behind: bool) -> std::time::Duration {
        if behind {
            self.timeout / 10
        } else {
            self.timeout
        }
    }
}

/// Why the node stopped early.
#[derive(Debug, thiserror::Error)]
pub enum SimNodeError {
    #[error("cannot build the scene: {0}")]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Bus(#[from] BusError),
    #[error(transparent)]
    Camera(#[from] DarkroomError),
}

/// Counters of a run.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SimNodeReport {
    pub physics_ticks: u64,
    pub joint_states: u64,
    /// Camera frames published.
    pub frames: u64,
    /// Camera frames rendered but lost (`camera.drop_probability`): not published.
    pub frames_dropped: u64,
    pub commands_applied: u64,
    /// Lock-step: control ticks whose command did not come in time.
    pub commands_missing: u64,
    /// Commands answering an earlier tick than the one awaited.
    pub commands_stale: u64,
    /// Commands dropped: unknown or repeated joints, non-finite values, wrong lengths.
    pub commands_rejected: u64,
    /// Command values clamped to a joint's velocity limit.
    pub values_clamped: u64,
    /// Commands that did not decode.
    pub decode_errors: u64,
    /// Lock-step barrier: frames the pipeline did not answer in time.
    pub barrier_missing: u64,
}

impl std::fmt::Display for SimNodeReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} physics ticks, {} joint states, {} frames (dropped {}); commands applied {}, \
             missing {}, stale {}, rejected {}, values clamped {}, decode errors {}, frames \
             unanswered {}",
            self.physics_ticks,
            self.joint_states,
            self.frames,
            self.frames_dropped,
            self.commands_applied,
            self.commands_missing,
            self.commands_stale,
            self.commands_rejected,
            self.values_clamped,
            self.decode_errors,
            self.barrier_missing
        )
    }
}

struct Node<'a> {
    bus: &'a dyn Bus,
    sim: World,
    /// Develops the frames the world exposes, on its own thread.
    darkroom: Darkroom,
    config: SimNodeConfig,
    commands: Receiver<JointVelocityCmd>,
    /// `header.seq` of each message on the barrier channel.
    answers: Receiver<i64>,
    /// The last frame waited for went unanswered ([`Barrier::wait`]).
    behind: bool,
    /// The first verdict on `SELF_EVIDENCE`, watched with `stop_after_verdict`.
    verdict: Option<FirstVerdict>,
    stats: Arc<ChannelStats>,
    report: SimNodeReport,
    control_tick: i64,
    /// Holds the arm when scaled-clock commands stop (lock-step waits for each instead).
    deadman: Deadman,
    started: Instant,
}

/// Runs the simulator on `bus` until the configured duration has passed or `stop` is set.
pub fn run(
    bus: &dyn Bus,
    config: SimNodeConfig,
    stop: &AtomicBool,
) -> Result<SimNodeReport, SimNodeError> {
    let (sim, imager) = Sim::new(config.scene.clone())?.into_parts();
    let darkroom = Darkroom::start(imager)?;
    let node_deadman_s = config.scene.robot.command_timeout;
    let stats = ChannelStats::new();
    let (tx, commands) = mpsc::channel();
    let _sub =
        bus.subscribe_msg::<JointVelocityCmd, _>(ARM_VELOCITY_CMD, Arc::clone(&stats), move |m| {
            let _ = tx.send(m.msg);
        })?;
    let (tx, answers) = mpsc::channel();
    let _barrier = match &config.barrier {
        Some(b) if matches!(config.clock, ClockMode::LockStep { .. }) => {
            Some(bus.subscribe_bytes(
                &b.channel,
                Box::new(move |_: &Arc<str>, data: &[u8]| {
                    // Only selfother messages count (garbage must not open the barrier).
                    let known =
                        peek_fingerprint(data).is_some_and(|f| type_by_fingerprint(f).is_some());
                    if let Some((_, seq)) = peek_header(data).filter(|_| known) {
                        let _ = tx.send(seq);
                    }
                }),
            )?)
        }
        _ => None,
    };
    let verdict = config
        .stop_after_verdict
        .map(|_| FirstVerdict::watch(bus, Arc::clone(&stats)))
        .transpose()?;
    wait_for_actors(bus, &config.start_after, config.start_timeout, stop)?;
    let mut node = Node {
        bus,
        sim,
        darkroom,
        config,
        commands,
        answers,
        behind: false,
        verdict,
        stats,
        report: SimNodeReport::default(),
        control_tick: -1,
        deadman: Deadman::new((node_deadman_s * 1e6) as i64),
        started: Instant::now(),
    };
    node.run(stop)?;
    // Its last word: stopping (a monitor expects the silence that follows).
    if let Err(e) = node.publish_status(true) {
        tracing::warn!("sim: the last ACTOR_STATUS did not go out: {e}");
    }
    Ok(node.finish())
}

/// Waits until each of `actors` has published an `ACTOR_STATUS`, at most `timeout`.
fn wait_for_actors(
    bus: &dyn Bus,
    actors: &[String],
    timeout: std::time::Duration,
    stop: &AtomicBool,
) -> Result<(), SimNodeError> {
    if actors.is_empty() {
        return Ok(());
    }
    let (tx, seen) = mpsc::channel();
    let _sub =
        bus.subscribe_msg::<ActorStatus, _>(ACTOR_STATUS, ChannelStats::new(), move |m| {
            let _ = tx.send(m.msg.actor);
        })?;
    let mut missing: Vec<&String> = actors.iter().collect();
    let deadline = Instant::now() + timeout;
    while !missing.is_empty() && !stop.load(Ordering::Relaxed) {
        let left = deadline.saturating_duration_since(Instant::now());
        match seen.recv_timeout(left.min(std::time::Duration::from_millis(100))) {
            Ok(actor) => missing.retain(|a| **a != actor),
            Err(_) if left.is_zero() => {
                tracing::warn!(
                    ?missing,
                    "these actors did not report within {timeout:?}; starting anyway"
                );
                return Ok(());
            }
            Err(_) => {}
        }
    }
    Ok(())
}

impl Node<'_> {
    fn header(&self, seq: i64) -> Header {
        Header {
            utime: self.sim.utime(),
            seq,
            source: "sim".into(),
        }
    }

    fn run(&mut self, stop: &AtomicBool) -> Result<(), SimNodeError> {
        let mut pacer = Pacer::new(self.config.clock);
        let end = self.config.duration_s.unwrap_or(f64::INFINITY);
        let status_every = self.sim.config().rates.physics_hz.round().max(1.0) as u64;
        let mut due = self.sim.initial_tick();
        loop {
            if due.camera {
                self.take_frame()?;
            }
            if due.joint_state {
                self.publish_joint_state()?;
            }
            if self.sim.tick() % status_every == 0 {
                self.publish_status(false)?;
            }
            if stop.load(Ordering::Relaxed) || self.sim.time() >= end || self.verdict_done() {
                return Ok(());
            }
            self.apply_commands(due.joint_state);
            pacer.wait_until(self.sim.time());
            due = self.sim.step();
            self.report.physics_ticks += 1;
        }
    }

    /// Takes the frame due and publishes the one taken `camera.latency_frames` before it
    /// (this one, without latency). The darkroom has the newer frames already: it draws them
    /// while the actors work on the one published.
    fn take_frame(&mut self) -> Result<(), SimNodeError> {
        let exposure = self.sim.expose();
        self.darkroom.expose(exposure)?;
        let latency = self.sim.config().camera.latency_frames as usize;
        while self.darkroom.pending() > latency {
            let developed = self.darkroom.take()?;
            self.publish_frame(developed)?;
        }
        Ok(())
    }

    /// Publishes a developed frame and its truth (a lost frame: its truth only), then, in
    /// lock-step, waits for the pipeline to answer it.
    fn publish_frame(&mut self, developed: Developed) -> Result<(), BusError> {
        let published = developed.image.is_some();
        if let Some(image) = developed.image {
            self.bus.publish_owned(CAMERA_RGB, image)?;
            self.stats.published(CAMERA_RGB);
            self.report.frames += 1;
        } else {
            self.report.frames_dropped += 1;
        }
        self.bus.publish_owned(SIM_TRUTH, developed.truth)?;
        self.stats.published(SIM_TRUTH);
        if published {
            self.await_barrier(developed.frame as i64);
        }
        Ok(())
    }

    /// Whether the verdict came long enough ago.
    fn verdict_done(&self) -> bool {
        match (&self.verdict, self.config.stop_after_verdict) {
            (Some(v), Some(tail)) => v.long_ago(self.sim.utime(), tail),
            _ => false,
        }
    }

    /// Lock-step with a barrier: waits until the pipeline has answered `frame`, just
    /// published.
    fn await_barrier(&mut self, frame: i64) {
        let Some(barrier) = &self.config.barrier else {
            return;
        };
        if !matches!(self.config.clock, ClockMode::LockStep { .. }) {
            return;
        }
        let wait = barrier.wait(self.behind);
        let deadline = Instant::now() + wait;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.answers.recv_timeout(left) {
                Ok(seq) if seq >= frame => {
                    self.behind = false;
                    return;
                }
                Ok(_) => {}
                Err(_) => {
                    self.behind = true;
                    self.report.barrier_missing += 1;
                    let n = self.report.barrier_missing;
                    if n.is_power_of_two() {
                        tracing::warn!(
                            frame,
                            missing = n,
                            "no {} for this frame within {:?}; going on",
                            barrier.channel,
                            wait
                        );
                    }
                    return;
                }
            }
        }
    }

    fn publish_joint_state(&mut self) -> Result<(), BusError> {
        self.control_tick += 1;
        let header = self.header(self.control_tick);
        let msg = self.sim.read_joints().to_lcm(header);
        self.bus.publish_msg(JOINT_STATE, &msg)?;
        self.stats.published(JOINT_STATE);
        self.report.joint_states += 1;
        Ok(())
    }

    /// Applies what commands have come (scaled clock), or waits for the one answering the
    /// control tick just published (lock-step).
    fn apply_commands(&mut self, just_published: bool) {
        if self.config.wave {
            self.sim.wave_command();
            while self.commands.try_recv().is_ok() {}
            return;
        }
        match self.config.clock {
            ClockMode::Scaled { .. } => {
                while let Ok(cmd) = self.commands.try_recv() {
                    self.apply(&cmd);
                }
                if self.deadman.expired(self.sim.utime()) {
                    self.sim.command(&[0.0; 7]);
                }
            }
            ClockMode::LockStep { timeout } if just_published => self.await_command(timeout),
            ClockMode::LockStep { .. } => {}
        }
    }

    fn await_command(&mut self, timeout: std::time::Duration) {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.commands.recv_timeout(left) {
                Ok(cmd) if cmd.tick == self.control_tick => {
                    self.apply(&cmd);
                    return;
                }
                Ok(_) => self.report.commands_stale += 1,
                Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => {
                    self.report.commands_missing += 1;
                    let n = self.report.commands_missing;
                    if n.is_power_of_two() {
                        tracing::warn!(
                            tick = self.control_tick,
                            missing = n,
                            "no ARM_VELOCITY_CMD for this tick within {timeout:?}; going on"
                        );
                    }
                    return;
                }
            }
        }
    }

    fn apply(&mut self, cmd: &JointVelocityCmd) {
        let checked = match command::check(cmd, &ArmLimits::urdf()) {
            Ok(c) => c,
            Err(why) => return self.reject(&why.to_string()),
        };
        match self.sim.command(&checked.velocity) {
            CommandOutcome::Applied { clamped } => {
                self.report.commands_applied += 1;
                self.report.values_clamped += (checked.clamped + clamped) as u64;
                self.deadman.commanded(self.sim.utime());
            }
            CommandOutcome::Rejected(why) => self.reject(&format!("{why:?}")),
        }
    }

    fn reject(&mut self, why: &str) {
        self.report.commands_rejected += 1;
        if self.report.commands_rejected.is_power_of_two() {
            tracing::warn!(
                rejected = self.report.commands_rejected,
                "dropped an ARM_VELOCITY_CMD: {why}"
            );
        }
    }

    fn publish_status(&mut self, stopping: bool) -> Result<(), BusError> {
        let r = &self.report;
        let status = actor_status(
            &self.stats,
            EdgeReport {
                actor: "sim",
                header: self.header(self.sim.tick() as i64),
                degraded: r.commands_missing + r.commands_rejected > 0,
                stopping,
                last_input_utime: self.sim.utime(),
                dropped: &[(ARM_VELOCITY_CMD, r.commands_rejected + r.commands_stale)],
                detail: format!(
                    "scene {} seed {}; commands applied {} missing {} stale {} rejected {}; \
                     dead-man stops {}; frames dropped {}; {:.1} s of sim time in {:.1} s",
                    self.sim.config().scene.name(),
                    self.sim.config().seed,
                    r.commands_applied,
                    r.commands_missing,
                    r.commands_stale,
                    r.commands_rejected,
                    self.deadman.fired(),
                    r.frames_dropped,
                    self.sim.time(),
                    self.started.elapsed().as_secs_f64(),
                ),
            },
        );
        self.bus.publish_msg(ACTOR_STATUS, &status)?;
        self.stats.published(ACTOR_STATUS);
        Ok(())
    }

    fn finish(mut self) -> SimNodeReport {
        self.report.decode_errors = self.stats.counters(ARM_VELOCITY_CMD).decode_errors;
        self.report
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn behind_the_barrier_waits_a_tenth_as_long() {
        let b = Barrier {
            channel: "SELF_EVIDENCE".into(),
            timeout: Duration::from_secs(5),
        };
        assert_eq!(b.wait(false), Duration::from_secs(5));
        assert_eq!(b.wait(true), Duration::from_millis(500));
    }
}
