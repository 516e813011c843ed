//! `selfother actor sim` as its own process over LCM udpm, in lock-step with a controller in
//! this process: every joint state is answered, the run is complete and deterministic in
//! its counts, and the process exits cleanly.

#![cfg(feature = "lcm")]

use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use bus::{BusExt, ChannelStats, LcmBus};
use lcmtypes::selfother::{Header, JointState, JointVelocityCmd, SimTruth};

const URL: &str = "udpm://239.255.76.67:7671?ttl=0&recv_buf_size=4194304";

#[test]
fn the_sim_process_runs_in_lock_step_with_a_remote_controller() {
    let bus = std::sync::Arc::new(LcmBus::open(URL).unwrap());
    let (states_tx, states) = mpsc::channel();
    let out = std::sync::Arc::clone(&bus);
    let _ctl = bus
        .subscribe_msg::<JointState, _>("JOINT_STATE", ChannelStats::new(), move |m| {
            let tick = m.msg.header.seq;
            let cmd = JointVelocityCmd {
                header: Header {
                    utime: m.msg.header.utime,
                    seq: tick,
                    source: "test".into(),
                },
                tick,
                num_joints: 1,
                name: vec!["arm_1_joint".into()],
                velocity: vec![0.1],
            };
            out.publish_msg("ARM_VELOCITY_CMD", &cmd).unwrap();
            let _ = states_tx.send(m.msg);
        })
        .unwrap();
    let (truth_tx, truth) = mpsc::channel();
    let _t = bus
        .subscribe_msg::<SimTruth, _>("SIM_TRUTH", ChannelStats::new(), move |m| {
            let _ = truth_tx.send(m.msg);
        })
        .unwrap();

    let mut child = Command::new(env!("CARGO_BIN_EXE_selfother"))
        .args([
            "actor", "sim", "--bus", URL, "--scene", "mirror", "--seed", "4",
        ])
        .args([
            "--clock",
            "lockstep",
            "--lockstep-timeout-ms",
            "5000",
            "--duration",
            "1",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > Duration::from_secs(120) {
            child.kill().unwrap();
            panic!("the sim process did not finish");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert!(status.success(), "{stderr}");
    assert!(
        stderr.contains(
            "51 joint states, 31 frames (dropped 0); commands applied 50, missing 0, stale 0, rejected 0"
        ),
        "{stderr}"
    );
    // The sim waited for the answer to every joint state, so each one reached this process.
    let seqs: Vec<i64> = (0..51)
        .map(|_| {
            states
                .recv_timeout(Duration::from_secs(10))
                .unwrap()
                .header
                .seq
        })
        .collect();
    assert_eq!(seqs, (0..=50).collect::<Vec<_>>());
    let frames: Vec<SimTruth> = truth.try_iter().collect();
    assert!(!frames.is_empty() && frames.iter().all(|t| t.scene == "mirror" && t.seed == 4));
}
