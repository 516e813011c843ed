//! A bag recorded with stock `rosbag record` on the fake TIAGo, played back with stock
//! `rosbag play --clock` into `selfother actor ros1-bridge --no-commands`, drives fresh
//! actors to the live run's verdict — and to its `SELF_EVIDENCE` stream bit for bit.
//!
//! The test starts its own roscore (loopback, a port from the test's pid; every child gets
//! `ROS_MASTER_URI`, `ROS_IP=127.0.0.1`, Debian's Python first on PATH). Live: `actor all`,
//! `record` of the LCM side (all but the camera), the bridge, and `rosbag record -O live.bag
//! /joint_states /xtion/rgb/image_raw`; once the bridge and rosbag are subscribed, the fake
//! TIAGo (mirror, seed 1) runs in real time until a second after the verdict. rosbag record
//! gets SIGINT (it then writes the bag's index and renames `live.bag.active`; the `rosbag`
//! script does not wait for that, so the test waits for the file and for the process group
//! to empty). Replay, on a new udpm port: fresh `actor all`, `record`, the bridge with
//! `--no-commands`, and `rosbag play --clock --wait-for-subscribers live.bag` to its end.
//! Asserted: the live verdict again (usually "self"), with the same reason, the same joint-state and frame
//! stamps given to the actors (the bag may add a few joint states after the live run's last), and every `SELF_EVIDENCE` equal bit for bit (`header.seq`
//! included). A guard ends every process group (and rosmaster and rosout, which roslaunch
//! puts in sessions of their own) when the test fails.
//!
//! Measured: 6 runs of this test on the 2-core machine with other builds running, and 4
//! replays by hand: bit for bit every time (809–957 messages per run). The replay is open
//! loop — its actors compute commands the bridge withholds, and the bag's joint states
//! already carry the motion the live commands caused — so the match rests on the actors
//! computing on stamps only and on the inputs being the same messages in the same order.
//! `ARM_VELOCITY_CMD` is printed for contrast: a command answers the newest joint state with
//! the action of the last frame stepped, so which frame that was depends on timing, and
//! commands do differ between the runs (1136 of 1349 and 1315 of 1594 equal in two runs).
//!
//! It was not bit for bit at first. One run before the fixes: the same verdict, decided at
//! the same frame, but 11 of 808 `SELF_EVIDENCE` bit for bit, 629 of 807 equal when matched
//! by stamp with `header.seq` ignored; L_i at the verdict 6.419 live, 6.399 replayed. Three
//! causes, each fixed at the edge (no algorithm changed):
//!
//! 1. **Different first messages.** The fake TIAGo published as soon as it had advertised;
//!    the bridge and rosbag record, both waiting, connected 0.3–0.5 s later, each at a
//!    different message (the bridge's first frame was the fake TIAGo's frame 11, the bag's
//!    frame 12). The replay then starts one frame later: the goal schedule's zero (the first
//!    frame's stamp) moves 33 ms, the belief starts from another joint reading, every
//!    `header.seq` is one less — every value after differs. Now the fake TIAGo waits
//!    `--start-delay` (default 1 s; 2 s here) between advertising and sim time zero. The
//!    same race at the start of `rosbag play`: its 0.2 s wait after advertising was once not
//!    enough for the bridge to connect to /joint_states (the bag's first 3 joint states,
//!    60 ms, never reached the actors), hence `--wait-for-subscribers`.
//! 2. **Frames dropped in the bridge.** With a camera queue of 2, a moment of CPU starvation
//!    made roslibrust drop 1–2 frames in some runs (`lagged`), live or in the replay, that
//!    the bag had; `header.seq` shifted from there on. The queue is 10 now.
//! 3. **Arrival order.** The contingency actor pairs `VISUAL_FEATURES` n, the moment it
//!    arrives, with the newest `JOINT_STATE` stamped strictly before frame n *that has
//!    arrived* (`actors/src/actor/joints.rs`); inference does the same when it steps the
//!    frame. Through the bridge a joint state reached the bus late — 20.6 ms after its stamp
//!    at p90, 64 ms at p99 (the fake TIAGo publishes 3.5 ms ahead of its stamps; rosbag
//!    record, from the same publisher, had them at 1.4 ms p90, 7.2 ms p99) — while a frame
//!    came 2.8 ms after its stamp (p50) and perception answered 5 ms later. So in 2–4 % of
//!    frames the features were paired with the joint state before the right one: another
//!    velocity, another p(contingent) (ln p −74.4 against −30.3 on frame 77 of one run),
//!    other samples for the forward model, other beliefs. With causes 1 and 2 fixed and the
//!    frames forwarded at once (`--frame-hold 0`): 642 of 810 bit for bit, the first
//!    difference at frame 77, `CONTINGENCY` different on 35 frames — and the same bag
//!    replayed twice differed as much (645 of 810, from frame 46). Verdict, decision frame
//!    and p_self (p_norm saturates at 1) stayed the same; L_i at the verdict 6.19 against
//!    5.80. Now the bridge publishes the two streams in stamp order, as the simulator does:
//!    a frame waits until a joint state stamped at or after it has gone out (at most
//!    `--frame-hold`, 0.1 s), so every joint state stamped before it is on the bus first.
//!
//! Not covered: a lost udpm datagram on the LCM side (none seen; it would show as different
//! inputs, which the test checks first), and a bag that starts elsewhere than the live run
//! did (on a robot, `rosbag record` started before the bridge holds more): its replay is
//! the trial from another first frame, as in cause 1.

#![cfg(all(feature = "lcm", feature = "ros1"))]

mod support;

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

use bus::{Bus, BusExt, ChannelStats, LcmBus};
use lcmtypes::selfother::{ActorStatus, JointState, SelfEvidence, VisualFeatures};
use lcmtypes::Message;

const ACTORS: [&str; 5] = [
    "perception",
    "contingency",
    "forward-model",
    "inference",
    "evidence",
];
/// The LCM side that is recorded (everything but the camera's 900 kB frames).
const RECORDED: &str = "JOINT_STATE|VISUAL_FEATURES|CONTINGENCY|BELIEF|PREDICTION|SELF_EVIDENCE|\
                        TRAINING_SET|MDN_MODEL|ARM_VELOCITY_CMD|ACTOR_STATUS";
const TOPICS: [&str; 2] = ["/joint_states", "/xtion/rgb/image_raw"];

/// Ports from the test's pid, so parallel runs do not meet: the master, the live bus, the
/// replay's bus.
fn ports() -> (u16, u16, u16) {
    let base = 30_000 + (std::process::id() % 3_000) as u16 * 3;
    (base, base + 1, base + 2)
}

fn url(port: u16) -> String {
    format!("udpm://239.255.76.67:{port}?ttl=0&recv_buf_size=4194304")
}

/// The test's directory (its bag is 0.7 GB: removed when the test passes); those of earlier
/// runs that are no longer running go.
fn dir() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    if let Ok(entries) = std::fs::read_dir(&root) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if let Some(pid) = name.strip_prefix("ros1_rosbag-") {
                if !Path::new("/proc").join(pid).exists() {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
    }
    let d = root.join(format!("ros1_rosbag-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Where and how every child runs: the test's own master on loopback, Debian's ROS Python
/// first on PATH, ROS logs in the test's directory.
#[derive(Clone)]
struct Env {
    master: String,
    dir: PathBuf,
}

impl Env {
    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        let path = std::env::var("PATH").unwrap_or_default();
        c.env("PATH", format!("/usr/bin:{path}"))
            .env("ROS_MASTER_URI", &self.master)
            .env("ROS_IP", "127.0.0.1")
            .env_remove("ROS_HOSTNAME")
            .env_remove("ROS_NAMESPACE")
            .env("ROS_HOME", self.dir.join("ros"))
            .env("ROS_LOG_DIR", self.dir.join("ros/log"))
            .env("SELFOTHER_LOG", "warn")
            .current_dir(&self.dir)
            // Its own process group, so that the guard can end it and its children.
            .process_group(0);
        c
    }

    fn selfother(&self, name: &str, args: &[&str]) -> Proc {
        let mut c = self.command(env!("CARGO_BIN_EXE_selfother"));
        c.args(args);
        Proc::spawn(name, c, true)
    }
}

/// A child in its own process group whose output is collected; dropped while running (the
/// test failed), its whole group is killed.
struct Proc {
    name: String,
    child: Child,
    output: Arc<Mutex<Vec<String>>>,
    ended: Option<ExitStatus>,
}

impl Proc {
    fn spawn(name: &str, mut c: Command, stdout: bool) -> Proc {
        c.stdout(if stdout {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stderr(Stdio::piped());
        let mut child = c
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        let output = Arc::new(Mutex::new(Vec::new()));
        let pipes: Vec<Box<dyn std::io::Read + Send>> = [
            child
                .stdout
                .take()
                .map(|p| Box::new(p) as Box<dyn std::io::Read + Send>),
            child
                .stderr
                .take()
                .map(|p| Box::new(p) as Box<dyn std::io::Read + Send>),
        ]
        .into_iter()
        .flatten()
        .collect();
        for pipe in pipes {
            let output = Arc::clone(&output);
            std::thread::spawn(move || {
                for line in BufReader::new(pipe).lines().map_while(Result::ok) {
                    output.lock().unwrap().push(line);
                }
            });
        }
        Proc {
            name: name.into(),
            child,
            output,
            ended: None,
        }
    }

    fn text(&self) -> String {
        self.output.lock().unwrap().join("\n")
    }

    fn pid(&self) -> libc::pid_t {
        self.child.id() as libc::pid_t
    }

    /// `sig` to the child alone (`rosbag` and `roscore` pass SIGINT on to theirs).
    fn signal(&self, sig: libc::c_int) {
        if self.ended.is_none() {
            // SAFETY: kill(2) on a child we spawned and have not reaped.
            unsafe {
                libc::kill(self.pid(), sig);
            }
        }
    }

    fn try_wait(&mut self) -> Option<ExitStatus> {
        if self.ended.is_none() {
            self.ended = self.child.try_wait().unwrap();
        }
        self.ended
    }

    /// Waits for the child to end by itself; panics (the guard cleans up) after `timeout`.
    fn wait(&mut self, timeout: Duration) -> ExitStatus {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(s) = self.try_wait() {
                return s;
            }
            assert!(
                Instant::now() < deadline,
                "{} did not end in {timeout:?}:\n{}",
                self.name,
                self.text()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// SIGINT, then waits; the child must end well.
    fn stop(&mut self) -> String {
        self.signal(libc::SIGINT);
        let status = self.wait(Duration::from_secs(30));
        assert!(
            status.success(),
            "{} failed: {status}\n{}",
            self.name,
            self.text()
        );
        self.text()
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        // The group outlives its leader when a child is left (rosbag's `record`).
        if self.try_wait().is_none() || !group(self.pid()).is_empty() {
            // SAFETY: kill(2) on the process group of a child we spawned (its own group,
            // which still has members).
            unsafe {
                libc::kill(-self.pid(), libc::SIGKILL);
            }
            let _ = self.child.wait();
        }
    }
}

/// (parent, process group, start time) of a running process.
fn stat(pid: libc::pid_t) -> Option<(libc::pid_t, libc::pid_t, u64)> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // pid (comm) state ppid pgrp … starttime (the 20th field after comm, which may hold
    // spaces: read after the last ')').
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    if fields.first() == Some(&"Z") {
        return None; // ended, not yet reaped
    }
    let field = |i: usize| fields.get(i)?.parse().ok();
    Some((field(1)?, field(2)?, fields.get(19)?.parse().ok()?))
}

/// Every process for which `pick(pid, stat)` holds.
fn processes(pick: impl Fn(&(libc::pid_t, libc::pid_t, u64)) -> bool) -> Vec<(libc::pid_t, u64)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<libc::pid_t>() else {
            continue;
        };
        if let Some(st) = stat(pid).filter(|st| pick(st)) {
            out.push((pid, st.2));
        }
    }
    out
}

/// The live members of process group `pgid`.
fn group(pgid: libc::pid_t) -> Vec<(libc::pid_t, u64)> {
    processes(|&(_, g, _)| g == pgid)
}

/// The test's roscore. roslaunch starts rosmaster and rosout in sessions of their own, so
/// on drop they are found by parent and ended too.
struct RosCore {
    proc: Proc,
}

impl RosCore {
    fn start(env: &Env, port: u16) -> RosCore {
        let mut c = env.command("roscore");
        c.args(["-p", &port.to_string()]);
        let mut proc = Proc::spawn("roscore", c, true);
        let deadline = Instant::now() + Duration::from_secs(60);
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                proc.try_wait().is_none() && Instant::now() < deadline,
                "roscore on port {port} did not come up:\n{}",
                proc.text()
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        RosCore { proc }
    }

    /// The processes whose parent is `pid`, each with its start time (to know it again).
    fn children(pid: libc::pid_t) -> Vec<(libc::pid_t, u64)> {
        processes(|&(ppid, _, _)| ppid == pid)
    }
}

impl Drop for RosCore {
    fn drop(&mut self) {
        if self.proc.try_wait().is_some() {
            return;
        }
        let children = Self::children(self.proc.pid());
        self.proc.signal(libc::SIGINT);
        let deadline = Instant::now() + Duration::from_secs(20);
        while self.proc.try_wait().is_none() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(50));
        }
        for (pid, start) in children {
            // Still the same process (its start time): roscore did not stop it.
            if stat(pid).is_some_and(|(_, _, s)| s == start) {
                // SAFETY: kill(2) on rosmaster / rosout, started by our roscore.
                unsafe {
                    libc::kill(pid, libc::SIGKILL);
                }
            }
        }
        // Proc's drop kills roscore's own group if it is still there.
    }
}

/// Waits until every algorithm actor has published a status on `bus`.
/// A recorder of `bus` to `log` and fresh actors on it, once they have reported; `tag`
/// names the run in their output.
fn listening(env: &Env, bus: &str, lcm: &LcmBus, log: &Path, tag: &str) -> (Proc, Proc) {
    let log = log.to_str().unwrap();
    let recorder = env.selfother(
        &format!("recorder{tag}"),
        &["record", "--bus", bus, "-o", log, "--channel", RECORDED],
    );
    let actors = env.selfother(
        &format!("actors{tag}"),
        &[
            "actor",
            "all",
            "--bus",
            bus,
            "--seed",
            "1",
            "--heartbeat-ms",
            "200",
        ],
    );
    await_actors(lcm);
    (recorder, actors)
}

fn await_actors(bus: &LcmBus) {
    let (tx, rx) = mpsc::channel();
    let _s = bus
        .subscribe_msg::<ActorStatus, _>("ACTOR_STATUS", ChannelStats::new(), move |m| {
            let _ = tx.send(m.msg.actor);
        })
        .unwrap();
    let mut missing: Vec<&str> = ACTORS.to_vec();
    let deadline = Instant::now() + Duration::from_secs(120);
    while !missing.is_empty() {
        assert!(Instant::now() < deadline, "no status from {missing:?}");
        if let Ok(a) = rx.recv_timeout(Duration::from_millis(100)) {
            missing.retain(|m| *m != a);
        }
    }
}

/// Waits until the master lists a subscriber whose name starts with each of `nodes` on
/// each of TIAGo's topics that are recorded.
fn await_subscribers(env: &Env, nodes: &[&str]) {
    // The master's getSystemState, through rosgraph (one line per topic: the topic, then
    // its subscribers).
    const SUBSCRIBERS: &str = "import rosgraph\n\
        for topic, nodes in rosgraph.Master('/selfother_test').getSystemState()[1]:\n    \
        print(topic, *nodes)";
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let out = env
            .command("/usr/bin/python3")
            .args(["-c", SUBSCRIBERS])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        let subscribed = TOPICS.iter().all(|topic| {
            text.lines()
                .filter_map(|l| l.strip_prefix(topic)?.strip_prefix(' '))
                .any(|names| {
                    let names: Vec<&str> = names.split(' ').collect();
                    nodes
                        .iter()
                        .all(|n| names.iter().any(|name| name.starts_with(n)))
                })
        });
        if subscribed {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "{nodes:?} never subscribed to {TOPICS:?}:\n{text}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// The stamps of the sensor messages the actors were given: joint states and frames.
fn inputs(path: &Path) -> (BTreeSet<i64>, BTreeSet<i64>) {
    let js = support::logged(path, "JOINT_STATE")
        .iter()
        .map(|d| JointState::decode(d).unwrap().header.utime)
        .collect();
    let frames = support::logged(path, "VISUAL_FEATURES")
        .iter()
        .map(|d| VisualFeatures::decode(d).unwrap().header.utime)
        .collect();
    (js, frames)
}

/// The first SELF_EVIDENCE with a verdict: (seq, utime, verdict, reason).
fn decision(evidence: &[SelfEvidence]) -> Option<(i64, i64, i8, String)> {
    evidence
        .iter()
        .find(|e| e.verdict != SelfEvidence::VERDICT_UNDECIDED)
        .map(|e| (e.header.seq, e.header.utime, e.verdict, e.reason.clone()))
}

/// Every number in a SELF_EVIDENCE within `tol`, and every other field equal.
fn close(a: &SelfEvidence, b: &SelfEvidence, tol: f64) -> bool {
    let near = |x: f64, y: f64| x == y || (x - y).abs() <= tol * x.abs().max(y.abs()).max(1.0);
    a.header.utime == b.header.utime
        && a.phase == b.phase
        && a.verdict == b.verdict
        && a.reason == b.reason
        && a.samples_collected == b.samples_collected
        && near(a.l_i, b.l_i)
        && near(a.ln_p_contingent, b.ln_p_contingent)
        && near(a.log_evidence, b.log_evidence)
        && near(a.p_norm, b.p_norm)
        && near(a.p_self, b.p_self)
        && near(a.time_to_decision_s, b.time_to_decision_s)
}

/// The bridge's closing report line.
fn bridge_report(out: &str) -> String {
    out.lines()
        .rev()
        .find(|l| l.starts_with("ros1-bridge: joint states"))
        .unwrap_or("(no report)")
        .to_owned()
}

#[test]
fn a_rosbag_of_the_fake_tiago_played_into_the_bridge_gives_the_live_verdict() {
    let d = dir();
    let (master_port, live_port, replay_port) = ports();
    let env = Env {
        master: format!("http://127.0.0.1:{master_port}"),
        dir: d.clone(),
    };
    let bag = d.join("live.bag");
    let live_log = d.join("live.lcm");
    let replay_log = d.join("replay.lcm");
    let core = RosCore::start(&env, master_port);

    // Live: the fake TIAGo closes the loop through the bridge; rosbag records its topics.
    let bus = url(live_port);
    let lcm = LcmBus::open(&bus).unwrap();
    let (mut recorder, mut actors) = listening(&env, &bus, &lcm, &live_log, "");
    let mut bridge = env.selfother("bridge", &["actor", "ros1-bridge", "--bus", &bus]);
    let mut rosbag = {
        let mut c = env.command("rosbag");
        c.args(["record", "-O", bag.to_str().unwrap()]).args(TOPICS);
        Proc::spawn("rosbag record", c, true)
    };
    await_subscribers(&env, &["/ros1_bridge", "/record_"]);
    let mut tiago = env.selfother(
        "fake-tiago",
        &[
            "actor",
            "fake-tiago",
            "--bus",
            &bus,
            "--scene",
            "mirror",
            "--seed",
            "1",
            "--duration",
            "90",
            "--stop-after-verdict",
            "1",
            "--start-delay",
            "2",
        ],
    );
    let status = tiago.wait(Duration::from_secs(300));
    assert!(status.success(), "fake-tiago: {}", tiago.text());
    // rosbag record writes the bag's index on SIGINT and renames FILE.active to FILE; the
    // `rosbag` script passes SIGINT on to its `record` and ends without waiting for it.
    rosbag.signal(libc::SIGINT);
    let active = d.join("live.bag.active");
    let deadline = Instant::now() + Duration::from_secs(120);
    while !(bag.exists() && !active.exists() && group(rosbag.pid()).is_empty()) {
        rosbag.try_wait();
        assert!(
            Instant::now() < deadline,
            "no {} after SIGINT (record still running: {}):\n{}",
            bag.display(),
            !group(rosbag.pid()).is_empty(),
            rosbag.text()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let live_bridge = bridge_report(&bridge.stop());
    actors.stop();
    recorder.stop();
    drop(lcm);

    // Replay: the bag, played by stock rosbag, into fresh actors behind a bridge that sends
    // no commands, on a bus of their own.
    let bus = url(replay_port);
    let lcm = LcmBus::open(&bus).unwrap();
    let (mut recorder, mut actors) = listening(&env, &bus, &lcm, &replay_log, " (replay)");
    let (tx, answers) = mpsc::channel();
    let _answers = lcm
        .subscribe_bytes(
            "SELF_EVIDENCE",
            Box::new(move |_, _| {
                let _ = tx.send(());
            }),
        )
        .unwrap();
    let mut bridge = env.selfother(
        "bridge (replay)",
        &["actor", "ros1-bridge", "--no-commands", "--bus", &bus],
    );
    await_subscribers(&env, &["/ros1_bridge"]);
    let mut play = {
        let mut c = env.command("rosbag");
        c.args(["play", "--clock", "--wait-for-subscribers"])
            .arg(&bag);
        // Its progress line goes to stdout, many times a second.
        Proc::spawn("rosbag play", c, false)
    };
    let status = play.wait(Duration::from_secs(300));
    assert!(status.success(), "rosbag play: {}", play.text());
    let live: Vec<Vec<u8>> = support::logged(&live_log, "SELF_EVIDENCE");
    // Until every frame is answered (or nothing more comes for 10 s).
    let mut answered = 0;
    while answered < live.len() && answers.recv_timeout(Duration::from_secs(10)).is_ok() {
        answered += 1 + answers.try_iter().count();
    }
    std::thread::sleep(Duration::from_millis(500));
    let replay_bridge = bridge_report(&bridge.stop());
    actors.stop();
    recorder.stop();
    drop(core);

    // Compare.
    let replayed = support::logged(&replay_log, "SELF_EVIDENCE");
    let decode = |v: &[Vec<u8>]| -> Vec<SelfEvidence> {
        v.iter().map(|d| SelfEvidence::decode(d).unwrap()).collect()
    };
    let (live_e, replay_e) = (decode(&live), decode(&replayed));
    let (live_js, live_frames) = inputs(&live_log);
    let (replay_js, replay_frames) = inputs(&replay_log);
    // Each live message against the replay's of the same stamp: a message the live recording
    // lost (LCM multicast under load) must not misalign the rest.
    let replayed_at: std::collections::BTreeMap<i64, &Vec<u8>> = replay_e
        .iter()
        .zip(&replayed)
        .map(|(e, bytes)| (e.header.utime, bytes))
        .collect();
    let bit_for_bit = live_e
        .iter()
        .zip(&live)
        .filter(|(e, bytes)| replayed_at.get(&e.header.utime) == Some(bytes))
        .count();
    let by_stamp: std::collections::BTreeMap<i64, &SelfEvidence> =
        replay_e.iter().map(|e| (e.header.utime, e)).collect();
    let within = |tol: f64| {
        live_e
            .iter()
            .filter(|a| {
                by_stamp
                    .get(&a.header.utime)
                    .is_some_and(|b| close(a, b, tol))
            })
            .count()
    };
    let (live_d, replay_d) = (decision(&live_e), decision(&replay_e));
    let (live_cmd, replay_cmd) = (
        support::logged(&live_log, "ARM_VELOCITY_CMD"),
        support::logged(&replay_log, "ARM_VELOCITY_CMD"),
    );
    let cmd_same = live_cmd
        .iter()
        .zip(&replay_cmd)
        .filter(|(a, b)| a == b)
        .count();
    let report = format!(
        "live: {} SELF_EVIDENCE, decided {live_d:?}; bridge: {live_bridge}\n\
         replay: {} SELF_EVIDENCE, decided {replay_d:?}; bridge: {replay_bridge}\n\
         inputs: joint states live {} replay {} (only live {}, only replay {}), \
         frames live {} replay {} (only live {}, only replay {})\n\
         SELF_EVIDENCE bit for bit {bit_for_bit} of {}; by stamp within 1e-9 {}, within 1e-3 {}\n\
         ARM_VELOCITY_CMD (timing-dependent; withheld in the replay) bit for bit {cmd_same} \
         of {} live, {} replayed",
        live.len(),
        replayed.len(),
        live_js.len(),
        replay_js.len(),
        live_js.difference(&replay_js).count(),
        replay_js.difference(&live_js).count(),
        live_frames.len(),
        replay_frames.len(),
        live_frames.difference(&replay_frames).count(),
        replay_frames.difference(&live_frames).count(),
        live.len(),
        within(1e-9),
        within(1e-3),
        live_cmd.len(),
        replay_cmd.len(),
    );
    eprintln!("{report}");

    let (Some(l), Some(r)) = (&live_d, &replay_d) else {
        panic!("both runs decide:\n{report}");
    };
    // What the live trial decides is the science's business (tests/ros1.rs asserts the
    // mirror's "self" through the same chain; in real time on a loaded machine a mirror trial
    // can also end "other", outcome 2 — seen once in CI): here the replay must say the same.
    assert_eq!(
        (l.2, &l.3),
        (r.2, &r.3),
        "the replay's verdict is the live one:\n{report}"
    );
    // Every frame, and every joint state the live actors had; the bag may hold a few more
    // joint states at the very end, published as the fake TIAGo stopped, that reached rosbag
    // but not the live bridge (seen once in CI: 3, after the last live one).
    let live_last = live_js.iter().next_back().copied();
    let tail_only: Vec<_> = replay_js.difference(&live_js).collect();
    assert!(
        live_frames == replay_frames
            && live_js.is_subset(&replay_js)
            && tail_only.len() <= 5
            && tail_only.iter().all(|&&t| Some(t) > live_last),
        "the bag gave the replay's actors the joint states and frames the live actors had \
         (replay only: {tail_only:?}):\n{report}"
    );
    // Every live SELF_EVIDENCE is in the replay, bit for bit. The replay, recorded from a
    // bag at its own pace, may hold one or two that the live recording lost: seen once in CI,
    // one message of 814 at the forward model's training, every other one bit for bit.
    assert!(
        bit_for_bit == live.len() && (live.len()..=live.len() + 2).contains(&replayed.len()),
        "the replay's SELF_EVIDENCE is the live one bit for bit:\n{report}"
    );

    // The README's comparison, where PyPI lcm is at hand (scripts/test.sh makes target/pyenv).
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = std::env::var_os("SELFOTHER_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target/pyenv/bin/python"));
    if python.exists() {
        let out = Command::new(&python)
            .arg(root.join("scripts/compare_evidence.py"))
            .args([&live_log, &replay_log])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        eprintln!("scripts/compare_evidence.py:\n{text}");
        let n = live.len();
        assert!(
            out.status.success() && text.contains(&format!("{n} of {n} bit for bit")),
            "scripts/compare_evidence.py agrees:\n{text}{}",
            String::from_utf8_lossy(&out.stderr)
        );
    } else {
        eprintln!(
            "({} not found: scripts/compare_evidence.py not run)",
            python.display()
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}
