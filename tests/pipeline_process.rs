//! The pipeline as real processes over LCM udpm (loopback, `ttl=0`): every actor its own
//! `selfother actor NAME`, the simulator in lock-step behind a barrier on `SELF_EVIDENCE`,
//! `selfother record` writing the run. The mirror ends "self" and another robot "other";
//! replaying the mirror log's camera and joints (no simulator) through fresh actor processes
//! gives the recorded `SELF_EVIDENCE` messages bit for bit. And under `selfother launch`,
//! killing the forward model while it trains (between `TRAINING_SET` and its `MDN_MODEL`): the
//! launcher restarts it, the evidence actor sends the request again, the restarted process
//! answers it, the mirror still ends "self", and garbage on every input channel is counted,
//! not fatal.

#![cfg(feature = "lcm")]

mod support;

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use bus::{Bus, BusExt, ChannelStats, LcmBus};
use lcmtypes::selfother::{ActorStatus, MdnModel, SelfEvidence, TrainingSet};
use lcmtypes::Message;
use support::{Proc, ACTORS};

fn url(port: u16) -> String {
    format!("udpm://239.255.76.67:{port}?ttl=0&recv_buf_size=4194304")
}

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// SIGINT, then it must end well.
fn stop(mut p: Proc) {
    let status = p.interrupt();
    assert!(
        status.success(),
        "{} failed: {status}\n{}",
        p.name,
        p.text()
    );
}

/// Every algorithm actor as its own process on `bus`.
fn actors(bus: &str) -> Vec<Proc> {
    ACTORS
        .iter()
        .map(|a| Proc::selfother(a, &["actor", a, "--bus", bus, "--heartbeat-ms", "200"], &[]))
        .collect()
}

fn verdict(evidence: &[Vec<u8>]) -> (i8, String) {
    let last = SelfEvidence::decode(evidence.last().expect("some SELF_EVIDENCE")).unwrap();
    (last.verdict, last.reason)
}

/// One live trial of `scene` as processes on `port`, recorded to `log`.
fn live_trial(scene: &str, port: u16, log: &Path) {
    let bus = url(port);
    let lcm = LcmBus::open(&bus).unwrap();
    let recorder = Proc::selfother(
        "recorder",
        &["record", "--bus", &bus, "-o", log.to_str().unwrap()],
        &[],
    );
    let actors = actors(&bus);
    support::await_status(&lcm, &ACTORS);
    let mut args = vec!["actor", "sim", "--bus", &bus];
    args.extend(support::lockstep_sim(scene));
    args.extend(["--duration", "60", "--stop-after-verdict", "0.5"]);
    let mut sim = Proc::selfother("sim", &args, &[]);
    let status = sim.wait(Duration::from_secs(600));
    assert!(status.success(), "sim: {}", sim.text());
    for a in actors {
        stop(a);
    }
    stop(recorder);
}

#[test]
fn mirror_is_self_robot_is_other_and_the_replay_matches_bit_for_bit() {
    let d = dir("pipeline_process");
    let mirror_log = d.join("mirror.lcm");
    live_trial("mirror", 7681, &mirror_log);
    let live = support::logged(&mirror_log, "SELF_EVIDENCE");
    let (v, reason) = verdict(&live);
    assert_eq!(v, SelfEvidence::VERDICT_SELF, "{reason}");

    let robot_log = d.join("robot.lcm");
    live_trial("robot", 7682, &robot_log);
    let (v, reason) = verdict(&support::logged(&robot_log, "SELF_EVIDENCE"));
    assert_eq!(v, SelfEvidence::VERDICT_OTHER, "{reason}");

    // Replay the mirror's sensors only, through fresh actors on another group.
    let replayed = d.join("replayed.lcm");
    support::replay_through_actors(&url(7683), &mirror_log, &replayed, &live);
}

/// What the fault test saw of the training, in the order its bus delivered it (one handle
/// thread runs every handler of an [`LcmBus`], so this is one order).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Seen {
    /// `TRAINING_SET` with this `header.seq`.
    Request(i64),
    /// `MDN_MODEL` answering the request with this `header.seq`.
    Model(i64),
    /// The forward model's `ACTOR_STATUS` said `STATE_STARTING` (its pid).
    Started(i32),
    /// The test SIGKILLed the forward model (`pid`) on the request `seq`.
    Killed { seq: i64, pid: i32 },
}

#[test]
fn killing_the_forward_model_while_it_trains_costs_a_restart_not_the_verdict() {
    let d = dir("pipeline_fault");
    let port = 7684;
    let bus = url(port);
    let launch = d.join("fault.toml");
    let text = support::mirror_trial_launch(
        &bus,
        true,
        &["--duration", "60", "--stop-after-verdict", "0.5"],
    );
    std::fs::write(&launch, text).unwrap();

    let lcm = Arc::new(LcmBus::open(&bus).unwrap());
    // actor -> (pid, most decode errors it reported)
    let seen = Arc::new(Mutex::new(
        std::collections::HashMap::<String, (i32, i64)>::new(),
    ));
    let log = Arc::new(Mutex::new(Vec::<Seen>::new()));
    let _status = {
        let (seen, log) = (Arc::clone(&seen), Arc::clone(&log));
        lcm.subscribe_msg::<ActorStatus, _>("ACTOR_STATUS", ChannelStats::new(), move |m| {
            if m.msg.actor == "forward-model" && m.msg.state == ActorStatus::STATE_STARTING {
                log.lock().unwrap().push(Seen::Started(m.msg.pid));
            }
            let mut seen = seen.lock().unwrap();
            let e = seen.entry(m.msg.actor).or_insert((0, 0));
            *e = (m.msg.pid, e.1.max(m.msg.decode_errors));
        })
        .unwrap()
    };
    // The first training request kills the forward model at once, in the handler that sees
    // it: the request is then on the bus and its answer is not (the forward model answers
    // only after fitting the MDN, which takes far longer than this handler), so the process
    // dies with the request in its socket or half-fitted — either way the answer can only
    // come from the restarted process, after the evidence actor sends the request again.
    let _t = {
        let (seen, log) = (Arc::clone(&seen), Arc::clone(&log));
        lcm.subscribe_msg::<TrainingSet, _>("TRAINING_SET", ChannelStats::new(), move |m| {
            let seq = m.msg.header.seq;
            let mut log = log.lock().unwrap();
            log.push(Seen::Request(seq));
            if log.iter().any(|s| matches!(s, Seen::Killed { .. })) {
                return;
            }
            let pid = seen.lock().unwrap().get("forward-model").map_or(0, |e| e.0);
            // Never kill(0, ...) (the whole process group): no status yet, no kill.
            if pid > 0 {
                // SAFETY: kill(2) on the forward-model process the launcher started for
                // this test (its own udpm port).
                unsafe {
                    libc::kill(pid, libc::SIGKILL);
                }
                log.push(Seen::Killed { seq, pid });
            }
        })
        .unwrap()
    };
    let _m = {
        let log = Arc::clone(&log);
        lcm.subscribe_msg::<MdnModel, _>("MDN_MODEL", ChannelStats::new(), move |m| {
            log.lock().unwrap().push(Seen::Model(m.msg.header.seq));
        })
        .unwrap()
    };
    let last = Arc::new(Mutex::new(None::<SelfEvidence>));
    let _e = {
        let last = Arc::clone(&last);
        lcm.subscribe_msg::<SelfEvidence, _>("SELF_EVIDENCE", ChannelStats::new(), move |m| {
            *last.lock().unwrap() = Some(m.msg);
        })
        .unwrap()
    };

    let mut launcher = Proc::selfother("launch", &["launch", launch.to_str().unwrap()], &[]);
    support::await_status(&*lcm, &ACTORS);
    // Garbage on every input channel: counted by the actors, nothing else happens.
    for channel in [
        "CAMERA_RGB",
        "JOINT_STATE",
        "VISUAL_FEATURES",
        "CONTINGENCY",
        "BELIEF",
        "TRAINING_SET",
        "MDN_MODEL",
        "SELF_EVIDENCE",
    ] {
        lcm.publish(channel, b"\x00garbage, not an LCM message")
            .unwrap();
    }
    let status = launcher.wait(Duration::from_secs(600));
    let out = launcher.text();
    assert!(status.success(), "{out}");
    let log = log.lock().unwrap().clone();

    // Killed while it trained: after the request, before its answer.
    let Some(k) = log.iter().position(|s| matches!(s, Seen::Killed { .. })) else {
        panic!("the forward model was never asked to train, so never killed: {log:?}\n{out}");
    };
    let Seen::Killed { seq, pid } = log[k] else {
        unreachable!()
    };
    let answer = log.iter().position(|s| *s == Seen::Model(seq));
    let resent = log[k + 1..]
        .iter()
        .position(|s| *s == Seen::Request(seq))
        .map(|i| k + 1 + i);
    if let Some(answer) = answer {
        assert!(
            resent.is_some_and(|r| r < answer),
            "the kill came too late: MDN_MODEL {seq} came before TRAINING_SET {seq} was sent \
             again, so the killed forward model had answered it: {log:?}\n{out}"
        );
    }
    assert!(
        out.contains("forward-model exited") && out.contains("restart 1"),
        "the restart is reported:\n{out}"
    );
    // The restarted forward model (another pid) said it was starting, was sent the same
    // request again (the evidence actor's answer to that STATE_STARTING; the two come from
    // different processes, so the test may hear them in either order) and answered it.
    assert!(
        log[k..]
            .iter()
            .any(|s| matches!(s, Seen::Started(p) if *p != pid)),
        "no restarted forward model said STATE_STARTING: {log:?}\n{out}"
    );
    let requests = log.iter().filter(|s| **s == Seen::Request(seq)).count();
    assert!(
        requests >= 2,
        "TRAINING_SET {seq} was sent {requests} time(s): not again to the restarted forward \
         model: {log:?}\n{out}"
    );
    assert!(
        answer.is_some(),
        "no MDN_MODEL answered TRAINING_SET {seq} after the restart: {log:?}\n{out}"
    );

    let e = last.lock().unwrap().clone().expect("SELF_EVIDENCE");
    assert_eq!(
        e.verdict,
        SelfEvidence::VERDICT_SELF,
        "the forward model killed on TRAINING_SET {seq}, the mirror (seed 1) is still \
         \"self\": {e:?}\n{log:?}\n{out}"
    );
    for a in ACTORS {
        let errors = seen.lock().unwrap()[a].1;
        assert!(
            errors >= 1,
            "{a} counted the garbage on its inputs ({errors})"
        );
    }
}
