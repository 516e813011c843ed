//! What the tests that start real servers share: child processes in their own process groups
//! (stopped with SIGINT, then SIGKILL, when dropped: nothing outlives a test), their output
//! collected, a roscore of the test's own on a loopback port, ports unique to the test run,
//! and a recorded trial replayed through fresh actor processes.

#![allow(dead_code)]

pub mod netns;

use std::io::{BufRead, BufReader};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU16, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

use bus::{BusExt, ChannelStats};
use lcmtypes::selfother::{ActorStatus, SelfEvidence};
use lcmtypes::Message;

/// The algorithm actors, each a `selfother actor NAME`.
pub const ACTORS: [&str; 5] = [
    "perception",
    "contingency",
    "forward-model",
    "inference",
    "evidence",
];

/// A launch file (TOML) for a lock-step mirror trial on `bus`: the [`ACTORS`] with a 200 ms
/// heartbeat (restarted 200 ms after a crash if `respawn`), and the simulator (seed 1, waiting
/// for them, required) with `sim_args` added.
pub fn mirror_trial_launch(bus: &str, respawn: bool, sim_args: &[&str]) -> String {
    let mut text = format!("bus = \"{bus}\"\nbackoff_ms = 200\n");
    for a in ACTORS {
        text.push_str(&format!(
            "[[node]]\nname = \"{a}\"\nrun = [\"actor\", \"{a}\", \"--heartbeat-ms\", \"200\"]\n\
             respawn = {respawn}\n"
        ));
    }
    let start_after = ACTORS.join(",");
    let mut run = vec!["actor", "sim"];
    run.extend(lockstep_sim("mirror"));
    run.extend(["--start-after", &start_after]);
    run.extend(sim_args);
    let run: Vec<String> = run.iter().map(|a| format!("{a:?}")).collect();
    text.push_str(&format!(
        "[[node]]\nname = \"sim\"\nrun = [{}]\nrequired = true\n",
        run.join(", ")
    ));
    text
}

/// The simulator's arguments for a lock-step trial of `scene` (seed 1) that waits for each
/// frame's `SELF_EVIDENCE`.
pub fn lockstep_sim(scene: &str) -> [&str; 8] {
    [
        "--scene",
        scene,
        "--seed",
        "1",
        "--clock",
        "lockstep",
        "--barrier",
        "SELF_EVIDENCE",
    ]
}

/// A port no other test of this run (or of a run in parallel) uses: from the process id, then
/// counting up.
pub fn port() -> u16 {
    static NEXT: AtomicU16 = AtomicU16::new(0);
    let base = 20_000 + (std::process::id() % 2_000) as u16 * 16;
    base + NEXT.fetch_add(1, Ordering::Relaxed)
}

/// An LCM udpm URL on loopback (ttl 0) on `port`.
pub fn lcm_url(port: u16) -> String {
    format!("udpm://239.255.76.67:{port}?ttl=0&recv_buf_size=4194304")
}

/// The `ROS_HOME` of the ROS processes of the master on `port` (logs, the pid file): a
/// folder in the temporary directory, removed when that [`Roscore`] is dropped.
fn ros_home(port: u16) -> PathBuf {
    std::env::temp_dir().join(format!("selfother-ros-{port}"))
}

/// The environment every ROS client of a test gets: its master on loopback.
pub fn ros_env(port: u16) -> Vec<(String, String)> {
    vec![
        ("ROS_MASTER_URI".into(), format!("http://127.0.0.1:{port}")),
        ("ROS_IP".into(), "127.0.0.1".into()),
        ("ROS_HOSTNAME".into(), "127.0.0.1".into()),
        ("ROS_HOME".into(), ros_home(port).display().to_string()),
        // Debian's rospy, not another python3 on PATH.
        (
            "PATH".into(),
            format!("/usr/bin:{}", std::env::var("PATH").unwrap_or_default()),
        ),
    ]
}

/// The payloads on `channel` in an LCM log, in order.
pub fn logged(path: &std::path::Path, channel: &str) -> Vec<Vec<u8>> {
    let mut r = eventlog::LogReader::open(path).unwrap();
    let mut out = Vec::new();
    while let Some(item) = r.next_item().unwrap() {
        if let eventlog::Item::Event { event, .. } = item {
            if event.channel == channel {
                out.push(event.data);
            }
        }
    }
    out
}

/// Waits until each of `actors` has published an `ACTOR_STATUS` on `bus` (then it listens),
/// at most 60 s.
pub fn await_status(bus: &dyn bus::Bus, actors: &[&str]) {
    let (tx, rx) = mpsc::channel();
    let _s = bus
        .subscribe_msg::<ActorStatus, _>("ACTOR_STATUS", ChannelStats::new(), move |m| {
            let _ = tx.send(m.msg.actor);
        })
        .unwrap();
    let mut missing = actors.to_vec();
    let deadline = Instant::now() + Duration::from_secs(60);
    while !missing.is_empty() {
        assert!(Instant::now() < deadline, "no status from {missing:?}");
        if let Ok(a) = rx.recv_timeout(Duration::from_millis(100)) {
            missing.retain(|m| *m != a);
        }
    }
}

/// Replays the camera and joints of the trial recorded in `log` (at half speed, no
/// simulator) on `bus` through fresh processes of the [`ACTORS`], records what they decide
/// to `out` and asserts that it is `live`, the trial's `SELF_EVIDENCE`, bit for bit. A Zenoh
/// bus needs its router running.
pub fn replay_through_actors(bus: &str, log: &Path, out: &Path, live: &[Vec<u8>]) {
    let listener = bus::open(bus).unwrap();
    let out_arg = out.to_str().unwrap();
    let record = [
        "record",
        "--bus",
        bus,
        "-o",
        out_arg,
        "--channel",
        "SELF_EVIDENCE",
    ];
    let mut recorder = Proc::selfother("recorder", &record, &[]);
    assert!(
        recorder.until("recording", Duration::from_secs(60)),
        "{}",
        recorder.text()
    );
    let mut actors: Vec<Proc> = ACTORS
        .iter()
        .map(|a| Proc::selfother(a, &["actor", a, "--bus", bus, "--heartbeat-ms", "200"], &[]))
        .collect();
    await_status(&*listener, &ACTORS);
    let log_arg = log.to_str().unwrap();
    let replay_args = [
        "replay",
        log_arg,
        "--bus",
        bus,
        "--channel",
        "JOINT_STATE|CAMERA_RGB",
        "--speed",
        "0.5",
    ];
    let mut replay = Proc::selfother("replay", &replay_args, &[]);
    assert!(
        replay.wait(Duration::from_secs(600)).success(),
        "{}",
        replay.text()
    );
    // Until the recorder has logged an answer to every frame (it flushes every 200 ms while
    // idle), or nothing more has come for 10 s.
    let mut logged_now = 0;
    let mut last_progress = std::time::Instant::now();
    while logged_now < live.len() && last_progress.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(100));
        let n = logged(out, "SELF_EVIDENCE").len();
        if n > logged_now {
            logged_now = n;
            last_progress = std::time::Instant::now();
        }
    }
    for a in &mut actors {
        assert!(a.interrupt().success(), "{}:\n{}", a.name, a.text());
    }
    assert!(recorder.interrupt().success(), "{}", recorder.text());
    let replayed = logged(out, "SELF_EVIDENCE");
    assert_eq!(replayed.len(), live.len(), "one SELF_EVIDENCE per frame");
    for (i, (a, b)) in live.iter().zip(&replayed).enumerate() {
        assert!(
            a == b,
            "SELF_EVIDENCE {i} differs:\nlive     {:?}\nreplayed {:?}",
            SelfEvidence::decode(a),
            SelfEvidence::decode(b)
        );
    }
}

/// Runs `selfother ARGS` to its end and returns what it printed.
pub fn run_selfother(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_selfother"))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run selfother: {e}"))
}

/// A child process in its own process group, its stdout and stderr lines collected.
pub struct Proc {
    pub name: String,
    child: Child,
    output: Arc<Mutex<Vec<String>>>,
    done: Option<ExitStatus>,
}

impl Proc {
    /// Starts `program` with `args` and `env` added to the environment.
    pub fn spawn(name: &str, program: &str, args: &[&str], env: &[(String, String)]) -> Self {
        let mut cmd = Command::new(program);
        cmd.args(args)
            .envs(env.iter().cloned())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0);
        let mut child = cmd
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {program}: {e}"));
        let output = Arc::new(Mutex::new(Vec::new()));
        for pipe in [
            Box::new(child.stdout.take().unwrap()) as Box<dyn std::io::Read + Send>,
            Box::new(child.stderr.take().unwrap()),
        ] {
            let output = Arc::clone(&output);
            std::thread::spawn(move || {
                for line in BufReader::new(pipe).lines().map_while(Result::ok) {
                    output.lock().unwrap().push(line);
                }
            });
        }
        Self {
            name: name.into(),
            child,
            output,
            done: None,
        }
    }

    /// `selfother ARGS`.
    pub fn selfother(name: &str, args: &[&str], env: &[(String, String)]) -> Self {
        let mut env = env.to_vec();
        env.push(("SELFOTHER_LOG".into(), "info,zenoh=warn".into()));
        Self::spawn(name, env!("CARGO_BIN_EXE_selfother"), args, &env)
    }

    /// Its process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The first child process whose command line contains `word` (a node of a launcher).
    pub fn child_running(&self, word: &str) -> Option<u32> {
        children(self.child.id()).into_iter().find(|&pid| {
            std::fs::read(format!("/proc/{pid}/cmdline"))
                .is_ok_and(|c| String::from_utf8_lossy(&c).split('\0').any(|a| a == word))
        })
    }

    /// Everything it printed so far.
    pub fn text(&self) -> String {
        self.output.lock().unwrap().join("\n")
    }

    /// Waits until some line it printed contains `want`, at most `timeout`.
    pub fn until(&self, want: &str, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if self.output.lock().unwrap().iter().any(|l| l.contains(want)) {
                return true;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        false
    }

    fn group_signal(&self, sig: libc::c_int) {
        // SAFETY: kill(2) on the process group of a child we spawned with process_group(0).
        unsafe {
            libc::kill(-(self.child.id() as libc::pid_t), sig);
        }
    }

    /// SIGKILL to it and every descendant, also those in groups of their own (roslaunch
    /// starts rosmaster in a new session).
    fn kill_tree(&self) {
        let mut doomed = vec![self.child.id()];
        let mut i = 0;
        while i < doomed.len() {
            doomed.extend(children(doomed[i]));
            i += 1;
        }
        for &pid in &doomed {
            // SAFETY: kill(2) on our child and the processes it started.
            unsafe {
                libc::kill(pid as libc::pid_t, libc::SIGKILL);
            }
        }
        // A descendant that is not our child (rosmaster) holds its sockets until it has
        // exited: wait for that (at most 5 s), so that its port is free for a successor.
        let deadline = Instant::now() + Duration::from_secs(5);
        while doomed[1..].iter().any(|&pid| alive(pid)) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Whether it is still running.
    pub fn running(&mut self) -> bool {
        if self.done.is_none() {
            self.done = self.child.try_wait().ok().flatten();
        }
        self.done.is_none()
    }

    /// Waits for it to end by itself, at most `timeout` (then kills it and panics).
    pub fn wait(&mut self, timeout: Duration) -> ExitStatus {
        let deadline = Instant::now() + timeout;
        while self.running() {
            if Instant::now() > deadline {
                self.group_signal(libc::SIGKILL);
                panic!("{} did not end in {timeout:?}:\n{}", self.name, self.text());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        self.done.unwrap()
    }

    /// SIGINT to its group, then waits (SIGKILL after 20 s); its exit status.
    pub fn interrupt(&mut self) -> ExitStatus {
        if self.running() {
            self.group_signal(libc::SIGINT);
        }
        let deadline = Instant::now() + Duration::from_secs(20);
        while self.running() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
        if self.running() {
            self.kill_tree();
        }
        self.child.wait().unwrap()
    }

    /// SIGKILL to it and everything it started, at once.
    pub fn kill(&mut self) {
        self.kill_tree();
        let status = self.child.wait().ok();
        self.done = status;
    }

    /// Unless it has ended: SIGINT to its group, then (after at most 5 s) SIGKILL to it and
    /// everything it started. What dropping it does.
    pub fn stop(&mut self) {
        if self.running() {
            self.group_signal(libc::SIGINT);
            let deadline = Instant::now() + Duration::from_secs(5);
            while self.running() && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(20));
            }
            self.kill_tree();
            let _ = self.child.wait();
        }
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Whether `pid` is a process that has not exited yet (a zombie has: its sockets are closed).
fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|stat| {
        stat.rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .is_some_and(|state| state != "Z" && state != "X")
    })
}

/// The processes whose parent is `pid` (from /proc).
fn children(pid: u32) -> Vec<u32> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    dir.filter_map(|e| {
        let child: u32 = e.ok()?.file_name().to_str()?.parse().ok()?;
        let stat = std::fs::read_to_string(format!("/proc/{child}/stat")).ok()?;
        // pid (comm) state ppid …: comm may hold spaces, so read after the last ')'.
        let ppid: u32 = stat
            .rsplit_once(')')?
            .1
            .split_whitespace()
            .nth(1)?
            .parse()
            .ok()?;
        (ppid == pid).then_some(child)
    })
    .collect()
}

/// A roscore of the test's own on 127.0.0.1:`port`; stopped when dropped, and its
/// `ROS_HOME` ([`ros_env`]) removed. Drop the ROS clients of a test before its roscore (declare
/// them after it), so that none writes there once it is gone.
pub struct Roscore {
    pub port: u16,
    pub proc: Proc,
}

impl Roscore {
    /// Starts it and waits until the master answers (at most 30 s).
    pub fn start(port: u16) -> Self {
        let p = port.to_string();
        let proc = Proc::spawn("roscore", "/usr/bin/roscore", &["-p", &p], &ros_env(port));
        let core = Self { port, proc };
        core.await_master();
        core
    }

    /// Waits until `rosnode list` answers.
    pub fn await_master(&self) {
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let ok = Command::new("/usr/bin/rosnode")
                .arg("list")
                .envs(ros_env(self.port))
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success());
            if ok {
                return;
            }
            assert!(
                Instant::now() < deadline,
                "roscore on {} did not come up:\n{}",
                self.port,
                self.proc.text()
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// The environment its clients need.
    pub fn env(&self) -> Vec<(String, String)> {
        ros_env(self.port)
    }
}

impl Drop for Roscore {
    fn drop(&mut self) {
        // Stopped first, so that nothing of it writes there any more.
        self.proc.stop();
        let _ = std::fs::remove_dir_all(ros_home(self.port));
    }
}
