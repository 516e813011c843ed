//! The simulator on a bus: rates, lock-step, commands, missing commands, bad commands,
//! determinism. Everything runs on a private in-process bus.

use std::sync::atomic::AtomicBool;
use std::sync::mpsc::Receiver;
use std::sync::Arc;
use std::time::Duration;

use actors::channels::{ARM_VELOCITY_CMD, CAMERA_RGB, JOINT_STATE, SIM_TRUTH};
use actors::edge::command::arm_command;
use actors::edge::sim::{run, ClockMode, SimNodeConfig, SimNodeReport};
use bus::conformance::collect;
use bus::{Bus, BusExt, ChannelStats, InprocBus, Subscription};
use lcmtypes::selfother::{Header, Image, JointState, SimTruth};
use lcmtypes::Message;
use sim::{SceneConfig, SceneKind};

const LOCKSTEP: ClockMode = ClockMode::LockStep {
    timeout: Duration::from_secs(10),
};

/// A run of `scene` whose camera delivers each frame the tick it takes it (no latency, the
/// default: the counts below are per tick).
fn config(scene: SceneKind, clock: ClockMode, duration_s: f64, wave: bool) -> SimNodeConfig {
    let scene = SceneConfig::new(scene, 3);
    assert_eq!(scene.camera.latency_frames, 0);
    SimNodeConfig {
        duration_s: Some(duration_s),
        wave,
        ..SimNodeConfig::new(scene, clock)
    }
}

/// Answers every JOINT_STATE with the command `velocity(tick)` for its tick.
fn controller(bus: &Arc<InprocBus>, velocity: fn(i64) -> [f64; 7]) -> Subscription {
    let out = Arc::clone(bus);
    bus.subscribe_msg::<JointState, _>(JOINT_STATE, ChannelStats::new(), move |m| {
        let tick = m.msg.header.seq;
        let header = Header {
            utime: m.msg.header.utime,
            seq: tick,
            source: "test".into(),
        };
        out.publish_msg(ARM_VELOCITY_CMD, &arm_command(header, tick, velocity(tick)))
            .unwrap();
    })
    .unwrap()
}

/// Everything published on `rx` until `n` messages of `channel` have arrived.
fn drain(rx: &Receiver<(String, Vec<u8>)>, channel: &str, n: u64) -> Vec<(String, Vec<u8>)> {
    let mut all = Vec::new();
    let mut seen = 0;
    while seen < n {
        let m = rx.recv_timeout(Duration::from_secs(30)).expect("a message");
        seen += u64::from(m.0 == channel);
        all.push(m);
    }
    all
}

fn run_on(bus: &Arc<InprocBus>, config: SimNodeConfig) -> SimNodeReport {
    run(&**bus, config, &AtomicBool::new(false)).unwrap()
}

#[test]
fn lock_step_publishes_at_the_rates_and_obeys_commands() {
    let bus = InprocBus::new("inproc");
    let _ctl = controller(&bus, |_| [0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let (_all, rx) = collect(&*bus, ".*");
    let report = run_on(&bus, config(SceneKind::Mirror, LOCKSTEP, 2.0, false));
    // Ticks at 0, 20 ms, … 2 s; frames at 0, 33 ms, … 2 s.
    assert_eq!(report.joint_states, 101);
    assert_eq!(report.frames, 61);
    assert_eq!(report.physics_ticks, 300);
    // Every tick but the last was answered (the run ends after publishing it).
    assert_eq!(report.commands_applied, 100);
    assert_eq!((report.commands_missing, report.commands_stale), (0, 0));
    let msgs = drain(&rx, JOINT_STATE, 101);
    let states: Vec<JointState> = msgs
        .iter()
        .filter(|m| m.0 == JOINT_STATE)
        .map(|m| JointState::decode(&m.1).unwrap())
        .collect();
    for (k, s) in states.iter().enumerate() {
        assert_eq!(s.header.seq, k as i64);
        assert_eq!(s.header.utime, k as i64 * 20_000, "sim time in the header");
        assert_eq!(s.name[0], "arm_1_joint");
    }
    // 0.2 rad/s on arm_1 for 2 s (the encoders are noisy: a loose bound).
    let moved = states[100].position[0] - states[0].position[0];
    assert!((moved - 0.4).abs() < 0.02, "arm_1 moved {moved}");
    let frames: Vec<Image> = msgs
        .iter()
        .filter(|m| m.0 == CAMERA_RGB)
        .map(|m| Image::decode(&m.1).unwrap())
        .collect();
    assert!(!frames.is_empty());
    assert_eq!(
        (frames[0].width, frames[0].height, frames[0].data.len()),
        (640, 480, 921_600)
    );
    let truth: Vec<SimTruth> = msgs
        .iter()
        .filter(|m| m.0 == SIM_TRUTH)
        .map(|m| SimTruth::decode(&m.1).unwrap())
        .collect();
    assert_eq!(truth[0].scene, "mirror");
    assert!(truth[0].mirror_present);
}

#[test]
fn missing_commands_are_counted_and_the_run_goes_on() {
    let bus = InprocBus::new("inproc");
    let clock = ClockMode::LockStep {
        timeout: Duration::from_millis(2),
    };
    let report = run_on(&bus, config(SceneKind::Static, clock, 0.2, false));
    assert_eq!(report.joint_states, 11);
    assert_eq!(report.commands_missing, 10);
    assert_eq!(report.commands_applied, 0);
}

#[test]
fn absurd_commands_are_rejected_or_clamped_and_counted() {
    let bus = InprocBus::new("inproc");
    let _ctl = controller(&bus, |tick| match tick % 3 {
        0 => [f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        1 => [1e9, -1e9, 0.0, 0.0, 0.0, 0.0, 0.0],
        _ => [0.1; 7],
    });
    let (_js, rx) = collect(&*bus, JOINT_STATE);
    let report = run_on(&bus, config(SceneKind::Static, LOCKSTEP, 0.5, false));
    assert_eq!(report.joint_states, 26);
    assert_eq!(report.commands_rejected, 9, "ticks 0, 3, … 24 sent NaN");
    assert_eq!(report.commands_applied, 16);
    assert_eq!(
        report.values_clamped,
        2 * 8,
        "ticks 1, 4, … 22 sent ±1e9 twice"
    );
    let states: Vec<JointState> = drain(&rx, JOINT_STATE, 26)
        .iter()
        .map(|m| JointState::decode(&m.1).unwrap())
        .collect();
    for s in &states {
        for (i, q) in s.position.iter().take(7).enumerate() {
            let j = &sim::kinematics::ARM[i];
            assert!(q.is_finite());
            assert!(
                *q >= j.lower - 0.01 && *q <= j.upper + 0.01,
                "{} at {q}",
                j.name
            );
        }
    }
}

fn published(seed: u64) -> Vec<(String, Vec<u8>)> {
    let bus = InprocBus::new("inproc");
    let _ctl = controller(&bus, |tick| [0.05 * ((tick % 7) as f64 - 3.0); 7]);
    let (_s, rx) = collect(&*bus, "JOINT_STATE|CAMERA_RGB|SIM_TRUTH");
    let mut c = config(SceneKind::Mirror, LOCKSTEP, 0.4, false);
    c.scene.seed = seed;
    let report = run_on(&bus, c);
    drain(&rx, JOINT_STATE, report.joint_states)
}

#[test]
fn the_same_seed_publishes_the_same_bytes() {
    let a = published(5);
    assert_eq!(a, published(5));
    assert_ne!(a, published(6));
}

#[test]
fn scaled_time_with_the_built_in_wave() {
    let bus = InprocBus::new("inproc");
    let (_s, rx) = collect(&*bus, CAMERA_RGB);
    let report = run_on(
        &bus,
        config(
            SceneKind::Robot,
            ClockMode::Scaled { speed: 20.0 },
            0.5,
            true,
        ),
    );
    assert_eq!((report.frames, report.joint_states), (16, 26));
    assert_eq!(drain(&rx, CAMERA_RGB, 16).len(), 16);
}

#[test]
fn lost_frames_are_not_published_nor_waited_for_in_lock_step() {
    let bus = InprocBus::new("inproc");
    // The pipeline's stand-in: answers every frame on the barrier channel at once.
    let out = Arc::clone(&bus);
    let _answer = bus
        .subscribe_bytes(
            CAMERA_RGB,
            Box::new(move |_: &Arc<str>, data: &[u8]| out.publish("ANSWER", data).unwrap()),
        )
        .unwrap();
    let (_s, rx) = collect(&*bus, "CAMERA_RGB|SIM_TRUTH");
    let mut c = config(SceneKind::Static, LOCKSTEP, 1.0, true);
    c.scene.camera.drop_probability = 0.5;
    let timeout = Duration::from_secs(3);
    c.barrier = Some(actors::edge::sim::Barrier {
        channel: "ANSWER".into(),
        timeout,
    });
    let report = run_on(&bus, c);
    // A dropped frame waited for would have timed out on the barrier: counted here, not timed.
    assert_eq!(report.barrier_missing, 0, "{report}");
    assert_eq!(report.frames + report.frames_dropped, 31);
    assert!(
        (8..=23).contains(&report.frames_dropped),
        "{} of 31 dropped",
        report.frames_dropped
    );
    let msgs = drain(&rx, SIM_TRUTH, 31);
    let frames: Vec<i64> = msgs
        .iter()
        .filter(|m| m.0 == CAMERA_RGB)
        .map(|m| Image::decode(&m.1).unwrap().header.seq)
        .collect();
    assert_eq!(frames.len() as u64, report.frames);
    assert!(
        frames.windows(2).any(|w| w[1] > w[0] + 1),
        "gaps in {frames:?}"
    );
}

/// Frames and truths of a lock-step wave (the arm ignores the bus, so the world is the same
/// whatever the latency), each with the number of joint states published before it.
fn frames_with_latency(latency: u32) -> Vec<(u64, String, Vec<u8>)> {
    let bus = InprocBus::new("inproc");
    let (_s, rx) = collect(&*bus, "JOINT_STATE|CAMERA_RGB|SIM_TRUTH");
    let mut c = config(SceneKind::Mirror, LOCKSTEP, 0.5, true);
    c.scene.camera.latency_frames = latency;
    let report = run_on(&bus, c);
    let mut states = 0;
    drain(&rx, JOINT_STATE, report.joint_states)
        .into_iter()
        .filter_map(|(channel, data)| match channel == JOINT_STATE {
            true => {
                states += 1;
                None
            }
            false => Some((states, channel, data)),
        })
        .collect()
}

#[test]
fn camera_latency_delays_each_frame_and_changes_no_byte() {
    let now = frames_with_latency(0);
    let late = frames_with_latency(2);
    // 16 frames in 0.5 s; the last two are still in the darkroom when the run ends.
    assert_eq!(now.len(), 2 * 16);
    assert_eq!(late.len(), 2 * 14);
    for (k, (a, b)) in now.iter().zip(&late).enumerate() {
        // The same bytes: the header too, so a late frame keeps the time it was taken.
        assert_eq!((&a.1, &a.2), (&b.1, &b.2), "message {k}");
        // Frame n goes out when frame n+2 is taken: 2/30 s later, 3 or 4 joint states (50 Hz).
        assert!(
            (3..=4).contains(&(b.0 - a.0)),
            "message {k}: {} -> {}",
            a.0,
            b.0
        );
    }
}
