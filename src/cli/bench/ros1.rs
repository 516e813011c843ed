//! `selfother bench ros1`: the pipeline in real time behind the ROS 1 bridge, as on a robot
//! where nothing waits for it. The benchmark starts its own roscore (a free loopback port)
//! and its own udpm port, then — each a process of this binary — the fake TIAGo, the bridge
//! and the five algorithm actors, one process each. It listens itself, on the bus and on
//! the arm's ROS topic, noting the wall-clock arrival of every frame's messages and every
//! trajectory, and prints: latency from a frame's stamp to each stage and to the trajectory
//! it causes (and from a joint state's stamp to its trajectory), the frames each stage
//! passed on and lost, and the CPU each process used. It stops what it started however it
//! ends (see [`super::procs`]).
//!
//! The latencies are of the wall clock against the stamps, which the fake TIAGo takes from
//! the wall clock (its epoch at sim time zero plus sim time): one machine, one clock.

use std::path::PathBuf;

use sim::SceneKind;

#[derive(clap::Args)]
#[cfg_attr(not(all(feature = "lcm", feature = "ros1")), allow(dead_code))]
pub struct Args {
    /// The fake TIAGo's scene.
    #[arg(long, default_value = "mirror")]
    scene: SceneKind,
    /// The scene's and the actors' seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The longest run, s (the fake TIAGo's time, which is real time); it ends earlier,
    /// --after-verdict seconds after a verdict.
    #[arg(long, default_value_t = 60.0)]
    duration: f64,
    /// How long to run on after the verdict, s.
    #[arg(long, default_value_t = 1.0)]
    after_verdict: f64,
    /// Keep the children's output (`NAME.log`, roscore's logs in `ros/`) in this directory
    /// [default: a temporary directory, removed at the end unless the run failed].
    #[arg(long, value_name = "DIR")]
    logs: Option<PathBuf>,
    /// Also write one row per frame to this CSV file: seq, stamp (epoch µs), and ms from the
    /// stamp to CAMERA_RGB, VISUAL_FEATURES, BELIEF, ARM_VELOCITY_CMD and the trajectory.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
}

#[cfg(not(all(feature = "lcm", feature = "ros1")))]
pub fn run(_: Args) -> anyhow::Result<()> {
    let missing: Vec<&str> = [
        ("lcm", cfg!(feature = "lcm")),
        ("ros1", cfg!(feature = "ros1")),
    ]
    .into_iter()
    .filter(|f| !f.1)
    .map(|f| f.0)
    .collect();
    anyhow::bail!(
        "selfother bench ros1 needs the {} feature{} (this selfother was built without): \
         rebuild with `cargo build --release --features lcm,ros1`",
        missing
            .iter()
            .map(|f| format!("`{f}`"))
            .collect::<Vec<_>>()
            .join(" and "),
        if missing.len() > 1 { "s" } else { "" }
    )
}

#[cfg(all(feature = "lcm", feature = "ros1"))]
pub use measure::run;

#[cfg(all(feature = "lcm", feature = "ros1"))]
mod measure {
    use std::collections::{BTreeMap, HashMap};
    use std::path::{Path, PathBuf};
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Arc, Mutex, MutexGuard};
    use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

    use actors::channels::{
        ACTOR_STATUS, ARM_VELOCITY_CMD, BELIEF, CAMERA_RGB, JOINT_STATE, SELF_EVIDENCE,
        VISUAL_FEATURES,
    };
    use actors::edge::ros1::{master, msgs::trajectory_msgs, names::RosNames};
    use anyhow::{bail, Context};
    use bus::{Bus, Subscription};
    use lcmtypes::selfother::{ActorStatus, SelfEvidence};
    use lcmtypes::{peek_header, Message};

    use super::super::procs::{self, Children, Usage};
    use super::super::report::aligned;
    use super::super::stats::quantile;
    use super::super::timeline::Timeline;
    use super::Args;

    const ACTORS: [&str; 5] = [
        "perception",
        "contingency",
        "forward-model",
        "inference",
        "evidence",
    ];
    const BRIDGE: &str = actors::edge::ros1::bridge::NAME;
    const TIAGO: &str = actors::edge::ros1::fake_tiago::NAME;
    const ROSCORE: &str = "roscore";
    /// The children's ACTOR_STATUS period: their counters are at most this old at the end.
    const HEARTBEAT_MS: u64 = 250;
    /// How often CPU and memory are read.
    const SAMPLE: Duration = Duration::from_millis(500);

    /// Wall clock, epoch µs: what the stamps are measured against.
    fn now_us() -> i64 {
        SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_micros() as i64)
    }

    /// The first verdict on `SELF_EVIDENCE`.
    #[derive(Debug, Clone, Copy)]
    struct Verdict {
        arrival: i64,
        verdict: i8,
        seq: i64,
        time_to_decision_s: f64,
    }

    /// What the benchmark heard on the bus and on ROS.
    #[derive(Default)]
    struct Heard {
        timeline: Timeline,
        /// The newest ACTOR_STATUS of each actor.
        statuses: BTreeMap<String, ActorStatus>,
        verdict: Option<Verdict>,
        /// Messages heard per channel.
        counts: BTreeMap<&'static str, u64>,
    }

    type Shared = Arc<Mutex<Heard>>;

    fn lock(h: &Shared) -> MutexGuard<'_, Heard> {
        h.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Notes the arrival of every message the latencies and counts need.
    fn listen(bus: &Arc<dyn Bus>, heard: &Shared) -> anyhow::Result<Vec<Subscription>> {
        let channels = [
            CAMERA_RGB,
            VISUAL_FEATURES,
            BELIEF,
            JOINT_STATE,
            ARM_VELOCITY_CMD,
            SELF_EVIDENCE,
            ACTOR_STATUS,
        ];
        let mut subs = Vec::new();
        for channel in channels {
            let heard = Arc::clone(heard);
            let handler = move |_: &Arc<str>, data: &[u8]| {
                let at = now_us();
                let Some((utime, seq)) = peek_header(data) else {
                    return;
                };
                let mut h = lock(&heard);
                *h.counts.entry(channel).or_default() += 1;
                let t = &mut h.timeline;
                match channel {
                    CAMERA_RGB => {
                        let f = t.frame(seq);
                        f.stamp = Some(utime);
                        f.camera = Some(at);
                    }
                    VISUAL_FEATURES => t.frame(seq).features = Some(at),
                    BELIEF => t.frame(seq).belief = Some(at),
                    JOINT_STATE => {
                        t.joint_states.insert(utime, at);
                    }
                    ARM_VELOCITY_CMD => t.commands.push((at, utime)),
                    SELF_EVIDENCE => {
                        t.evidence += 1;
                        if let Ok(e) = SelfEvidence::decode(data) {
                            if e.verdict != SelfEvidence::VERDICT_UNDECIDED && h.verdict.is_none() {
                                h.verdict = Some(Verdict {
                                    arrival: at,
                                    verdict: e.verdict,
                                    seq,
                                    time_to_decision_s: e.time_to_decision_s,
                                });
                            }
                        }
                    }
                    _ => {
                        if let Ok(s) = ActorStatus::decode(data) {
                            h.statuses.insert(s.actor.clone(), s);
                        }
                    }
                }
            };
            subs.push(
                bus.subscribe_bytes(channel, Box::new(handler))
                    .with_context(|| format!("subscribing to {channel}"))?,
            );
        }
        Ok(subs)
    }

    /// The benchmark's own ROS node, subscribed to the arm's trajectory topic.
    struct RosListener {
        runtime: tokio::runtime::Runtime,
        done: tokio::sync::watch::Sender<bool>,
        task: tokio::task::JoinHandle<()>,
    }

    impl RosListener {
        /// Registers with the master at `master_uri` and subscribes, within `timeout`.
        fn start(
            master_uri: &str,
            heard: &Shared,
            stop: &AtomicBool,
            timeout: Duration,
        ) -> anyhow::Result<Self> {
            let runtime = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(1)
                .thread_name("bench-ros1")
                .enable_all()
                .build()
                .context("starting the ROS runtime")?;
            let names = RosNames::new("selfother_bench", &[], |k| {
                (k == "ROS_MASTER_URI").then(|| master_uri.to_owned())
            })?;
            let topic = names.topic(tiago::ros::ARM_COMMAND);
            let deadline = Instant::now() + timeout;
            let nh = runtime
                .block_on(master::connect(
                    &names,
                    || stop.load(Ordering::Relaxed) || Instant::now() > deadline,
                    |why, _| tracing::debug!("bench's ROS node: {why}"),
                ))
                .with_context(|| format!("cannot register with the ROS master {master_uri}"))?;
            let mut sub = runtime
                .block_on(nh.subscribe::<trajectory_msgs::JointTrajectory>(&topic, 1000))
                .with_context(|| format!("subscribing to {topic}"))?;
            let (done, mut finish) = tokio::sync::watch::channel(false);
            let heard = Arc::clone(heard);
            let task = runtime.spawn(async move {
                loop {
                    tokio::select! {
                        m = sub.next() => match m {
                            Some(Ok(_)) => {
                                let at = now_us();
                                lock(&heard).timeline.trajectories.push(at);
                            }
                            Some(Err(e)) => tracing::warn!("bench's trajectory subscriber: {e:?}"),
                            None => break,
                        },
                        _ = finish.changed() => break,
                    }
                }
                drop(sub);
                drop(nh);
                // roslibrust unregisters in tasks of its own: give them a moment.
                tokio::time::sleep(Duration::from_millis(300)).await;
            });
            Ok(Self {
                runtime,
                done,
                task,
            })
        }

        /// Unsubscribes and leaves the ROS graph.
        fn finish(self) {
            let _ = self.done.send(true);
            let _ = self
                .runtime
                .block_on(async { tokio::time::timeout(Duration::from_secs(2), self.task).await });
            self.runtime.shutdown_timeout(Duration::from_secs(1));
        }
    }

    /// A port nothing listens on now (TCP on loopback for the master; UDP for the bus).
    fn free_port(udp: bool) -> anyhow::Result<u16> {
        let port = if udp {
            std::net::UdpSocket::bind("0.0.0.0:0")?.local_addr()?.port()
        } else {
            std::net::TcpListener::bind("127.0.0.1:0")?
                .local_addr()?
                .port()
        };
        Ok(port)
    }

    fn on_path(program: &str) -> Option<PathBuf> {
        std::env::split_paths(&std::env::var_os("PATH")?)
            .map(|d| d.join(program))
            .find(|p| p.is_file())
    }

    /// The last lines of a child's log, for an error message.
    fn tail(log: &Path) -> String {
        let text = std::fs::read_to_string(log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(15)..].join("\n")
    }

    /// Fails if a child has ended (with its log's tail).
    fn check_children(children: &mut Children) -> anyhow::Result<()> {
        if let Some((name, status)) = children.ended() {
            let log = children
                .get(&name)
                .map(|p| p.log.clone())
                .unwrap_or_default();
            bail!(
                "{name} ended ({status}) before the run did; its output ({}):\n{}",
                log.display(),
                tail(&log)
            );
        }
        Ok(())
    }

    /// Waits for the ROS master to take connections.
    fn await_master(
        port: u16,
        children: &mut Children,
        stop: &AtomicBool,
        timeout: Duration,
    ) -> anyhow::Result<()> {
        let deadline = Instant::now() + timeout;
        loop {
            let addr = std::net::SocketAddr::from(([127, 0, 0, 1], port));
            if std::net::TcpStream::connect_timeout(&addr, Duration::from_millis(200)).is_ok() {
                return Ok(());
            }
            check_children(children)?;
            if stop.load(Ordering::Relaxed) {
                bail!("interrupted");
            }
            if Instant::now() > deadline {
                bail!("roscore did not listen on port {port} within {timeout:?}");
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Waits for a status from every actor and from the bridge registered with the master.
    fn await_ready(
        heard: &Shared,
        children: &mut Children,
        stop: &AtomicBool,
        timeout: Duration,
    ) -> anyhow::Result<()> {
        let deadline = Instant::now() + timeout;
        loop {
            let missing: Vec<&str> = {
                let h = lock(heard);
                ACTORS
                    .iter()
                    .copied()
                    .filter(|a| !h.statuses.contains_key(*a))
                    .chain(
                        h.statuses
                            .get(BRIDGE)
                            .map_or(true, |s| !s.detail.contains("(registered)"))
                            .then_some(BRIDGE),
                    )
                    .collect()
            };
            if missing.is_empty() {
                return Ok(());
            }
            check_children(children)?;
            if stop.load(Ordering::Relaxed) {
                bail!("interrupted");
            }
            if Instant::now() > deadline {
                bail!(
                    "no ACTOR_STATUS within {timeout:?} from {} (the bridge: registered with \
                     the master)",
                    missing.join(", ")
                );
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// CPU and memory of every child's group and of this process, at one instant.
    #[derive(Clone)]
    struct Sample {
        at: Instant,
        groups: HashMap<u32, Usage>,
        own: Usage,
    }

    fn sample(children: &Children) -> Sample {
        let pids: Vec<u32> = children.iter().map(|p| p.pid).collect();
        let (groups, own) = procs::usage(&pids);
        Sample {
            at: Instant::now(),
            groups,
            own,
        }
    }

    /// How a run ended.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum End {
        Verdict,
        Duration,
        Interrupted,
    }

    /// Counters read from a `Display`ed report (the fake TIAGo's or the bridge's, in its log
    /// or its ACTOR_STATUS detail): the numbers of the last match of `pattern`.
    fn counters(texts: &[&str], pattern: &str) -> Option<Vec<u64>> {
        let re = regex::Regex::new(pattern).expect("a valid pattern");
        texts.iter().find_map(|t| {
            let c = re.captures_iter(t).last()?;
            c.iter()
                .skip(1)
                .map(|m| m.and_then(|m| m.as_str().parse().ok()))
                .collect()
        })
    }

    /// The fake TIAGo's `FakeTiagoReport`: joint states, frames, trajectories, rejected,
    /// physics ticks, late ticks.
    const TIAGO_REPORT: &str = r"(\d+) physics ticks \((\d+) late\), (\d+) joint states, (\d+) frames; trajectories (\d+) \(rejected (\d+)\)";
    /// The bridge's `BridgeReport`.
    const BRIDGE_REPORT: &str = r"joint states (\d+) \(bad (\d+)\), frames (\d+) \(bad (\d+)\), lagged (\d+); commands received (\d+) sent (\d+) rejected (\d+) \(too old \d+\) withheld (\d+), values clamped \d+, holds (\d+)";

    /// A channel counter of an actor's last status.
    fn channel_count(
        statuses: &BTreeMap<String, ActorStatus>,
        actor: &str,
        channel: &str,
        field: fn(&lcmtypes::selfother::ChannelCounters) -> i64,
    ) -> Option<u64> {
        let s = statuses.get(actor)?;
        Some(
            s.channels
                .iter()
                .find(|c| c.channel == channel)
                .map_or(0, |c| field(c).max(0) as u64),
        )
    }

    fn count(v: Option<u64>) -> String {
        v.map_or_else(|| "-".to_owned(), |v| v.to_string())
    }

    fn lost(before: Option<u64>, after: Option<u64>) -> String {
        match (before, after) {
            (Some(b), Some(a)) => (b as i64 - a as i64).to_string(),
            _ => "-".to_owned(),
        }
    }

    fn ms(us: Option<i64>) -> String {
        us.map_or_else(|| "-".to_owned(), |us| format!("{:.1}", us as f64 / 1e3))
    }

    fn latency_row(what: &str, samples: &[i64]) -> Vec<String> {
        vec![
            what.to_owned(),
            samples.len().to_string(),
            ms(quantile(samples, 0.5)),
            ms(quantile(samples, 0.99)),
            ms(samples.iter().copied().max()),
        ]
    }

    pub fn run(a: Args) -> anyhow::Result<()> {
        if !(a.duration.is_finite() && a.duration > 0.0) {
            bail!(
                "--duration must be a positive number of seconds, not {}",
                a.duration
            );
        }
        if !(a.after_verdict.is_finite() && a.after_verdict >= 0.0) {
            bail!(
                "--after-verdict must be zero or more seconds, not {}",
                a.after_verdict
            );
        }
        let roscore = on_path("roscore").context(
            "roscore is not on PATH: install ROS 1 (Debian: `apt install ros-core`, \
             as scripts/test.sh does) or source a ROS 1 setup.bash",
        )?;
        let exe = std::env::current_exe().context("finding this selfother binary")?;
        let stop = super::super::super::stop_on_signals()?;
        let (logs, temporary) = match &a.logs {
            Some(d) => (d.clone(), false),
            None => (
                std::env::temp_dir().join(format!("selfother-bench-ros1-{}", std::process::id())),
                true,
            ),
        };
        std::fs::create_dir_all(logs.join("ros"))
            .with_context(|| format!("creating {}", logs.display()))?;
        // The benchmark's own ROS node: loopback, as its children (roslibrust reads these).
        // Still single-threaded: no bus or runtime has started.
        std::env::set_var("ROS_IP", "127.0.0.1");
        std::env::remove_var("ROS_HOSTNAME");
        let result = bench(&a, &exe, &roscore, &logs, &stop);
        match (&result, temporary) {
            (Ok(()), true) => {
                let _ = std::fs::remove_dir_all(&logs);
            }
            (Err(_), _) | (_, false) => {
                eprintln!("bench ros1: the children's output is in {}", logs.display())
            }
        }
        result
    }

    fn bench(
        a: &Args,
        exe: &Path,
        roscore: &Path,
        logs: &Path,
        stop: &AtomicBool,
    ) -> anyhow::Result<()> {
        let master_port = free_port(false)?;
        let bus_port = free_port(true)?;
        let master_uri = format!("http://127.0.0.1:{master_port}");
        let url = format!("udpm://239.255.76.67:{bus_port}?ttl=0&recv_buf_size=4194304");
        let ros_dir = logs.join("ros").display().to_string();
        let ros_env = [
            ("ROS_MASTER_URI", master_uri.clone()),
            ("ROS_IP", "127.0.0.1".to_owned()),
            ("ROS_HOME", ros_dir.clone()),
            ("ROS_LOG_DIR", ros_dir),
        ];
        eprintln!(
            "bench ros1: scene {} seed {}, at most {} s; ROS master {master_uri}, bus {url}",
            a.scene.name(),
            a.seed,
            a.duration
        );
        let bus = bus::open(&url).with_context(|| format!("opening bus {url}"))?;
        let heard: Shared = Arc::default();
        let _subs = listen(&bus, &heard)?;
        let mut children = Children::default();
        let args = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let (seed, heartbeat) = (a.seed.to_string(), HEARTBEAT_MS.to_string());
        children.spawn(
            ROSCORE,
            roscore,
            &args(&["-p", &master_port.to_string()]),
            &ros_env,
            logs,
        )?;
        await_master(master_port, &mut children, stop, Duration::from_secs(30))?;
        for actor in ACTORS {
            let v = ["actor", actor, "--bus", &url, "--seed", &seed];
            let v = [&v[..], &["--heartbeat-ms", &heartbeat]].concat();
            children.spawn(actor, exe, &args(&v), &[], logs)?;
        }
        let v = ["actor", BRIDGE, "--bus", &url, "--heartbeat-ms", &heartbeat];
        children.spawn(BRIDGE, exe, &args(&v), &ros_env, logs)?;
        await_ready(&heard, &mut children, stop, Duration::from_secs(90))?;
        let ros = RosListener::start(&master_uri, &heard, stop, Duration::from_secs(30))?;
        // Let the subscriber's connection to the bridge come up before the first frame.
        std::thread::sleep(Duration::from_millis(500));
        let duration = a.duration.to_string();
        let v = [
            "actor",
            TIAGO,
            "--bus",
            &url,
            "--scene",
            a.scene.name(),
            "--seed",
            &seed,
            "--duration",
            &duration,
            "--heartbeat-ms",
            &heartbeat,
        ];
        children.spawn(TIAGO, exe, &args(&v), &ros_env, logs)?;
        let started = Instant::now();
        eprintln!(
            "bench ros1: every actor up; the fake TIAGo started (pid {})",
            children.get(TIAGO).map_or(0, |p| p.pid)
        );

        // The run: until the verdict (+ --after-verdict), the fake TIAGo's end, or Ctrl-C.
        let (mut first, mut last): (Option<Sample>, Option<Sample>) = (None, None);
        let end = loop {
            if stop.load(Ordering::Relaxed) {
                break End::Interrupted;
            }
            if !children.running(TIAGO) {
                break End::Duration;
            }
            check_children(&mut children)?;
            let (framed, verdict) = {
                let h = lock(&heard);
                (!h.timeline.frames.is_empty(), h.verdict)
            };
            if verdict.is_some_and(|v| now_us() >= v.arrival + (a.after_verdict * 1e6) as i64) {
                break End::Verdict;
            }
            if started.elapsed().as_secs_f64() > a.duration + 60.0 {
                bail!(
                    "the fake TIAGo did not stop after its --duration {}",
                    a.duration
                );
            }
            // CPU over the trial: from the first frame heard.
            if framed && last.as_ref().map_or(true, |s| s.at.elapsed() >= SAMPLE) {
                let s = sample(&children);
                first.get_or_insert_with(|| s.clone());
                last = Some(s);
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        if children.running(TIAGO) && first.is_some() {
            last = Some(sample(&children));
        }
        let wall_s = started.elapsed().as_secs_f64();
        children.stop(&[TIAGO], Duration::from_secs(5));
        // Let the pipeline finish the frames under way (a training can hold them seconds).
        let drain = Instant::now();
        let mut beliefs = (usize::MAX, Instant::now());
        while drain.elapsed() < Duration::from_secs(5) && !stop.load(Ordering::Relaxed) {
            let n = lock(&heard).counts.get(BELIEF).copied().unwrap_or(0) as usize;
            if n != beliefs.0 {
                beliefs = (n, Instant::now());
            } else if beliefs.1.elapsed() >= Duration::from_millis(500)
                && drain.elapsed() >= Duration::from_millis(2 * HEARTBEAT_MS + 100)
            {
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let rest: Vec<&str> = std::iter::once(BRIDGE).chain(ACTORS).collect();
        children.stop(&rest, Duration::from_secs(5));
        ros.finish();
        children.stop(&[ROSCORE], Duration::from_secs(10));

        let read = |name: &str| {
            children
                .get(name)
                .and_then(|p| std::fs::read_to_string(&p.log).ok())
                .unwrap_or_default()
        };
        let (tiago_log, bridge_log) = (read(TIAGO), read(BRIDGE));
        let h = lock(&heard);
        let detail = |actor: &str| {
            h.statuses
                .get(actor)
                .map(|s| s.detail.clone())
                .unwrap_or_default()
        };
        let (tiago_status, bridge_status) = (detail(TIAGO), detail(BRIDGE));
        let tiago = counters(&[tiago_log.as_str(), &tiago_status], TIAGO_REPORT);
        let bridge = counters(&[bridge_log.as_str(), &bridge_status], BRIDGE_REPORT);
        if let Some(path) = &a.csv {
            write_csv(path, &h.timeline)?;
        }
        print_report(&Report {
            args: a,
            heard: &h,
            end,
            wall_s,
            tiago: tiago.as_deref(),
            bridge: bridge.as_deref(),
            cpu: first.zip(last),
            children: &children,
        });
        Ok(())
    }

    /// Each frame's latencies, one row per frame.
    fn write_csv(path: &Path, timeline: &Timeline) -> anyhow::Result<()> {
        let mut out = String::from(
            "seq,stamp_us,camera_rgb_ms,visual_features_ms,belief_ms,arm_velocity_cmd_ms,\
             trajectory_ms\n",
        );
        for (seq, stamp, stages) in timeline.frame_latencies() {
            out.push_str(&format!("{seq},{stamp}"));
            for l in stages {
                out.push(',');
                if let Some(us) = l {
                    out.push_str(&format!("{:.3}", us as f64 / 1e3));
                }
            }
            out.push('\n');
        }
        std::fs::write(path, out).with_context(|| format!("writing {}", path.display()))
    }

    struct Report<'a> {
        args: &'a Args,
        heard: &'a Heard,
        end: End,
        wall_s: f64,
        tiago: Option<&'a [u64]>,
        bridge: Option<&'a [u64]>,
        cpu: Option<(Sample, Sample)>,
        children: &'a Children,
    }

    fn print_report(r: &Report<'_>) {
        let h = r.heard;
        let heard = |channel: &str| h.counts.get(channel).copied();
        let status = |actor: &str, channel: &str, published: bool| {
            let field: fn(&lcmtypes::selfother::ChannelCounters) -> i64 = if published {
                |c| c.published
            } else {
                |c| c.received
            };
            channel_count(&h.statuses, actor, channel, field)
        };
        let first_stamp = h.timeline.frames.values().filter_map(|f| f.stamp).min();
        println!(
            "selfother bench ros1: scene {} seed {}; fake TIAGo -> ROS 1 -> ros1-bridge -> LCM \
             udpm -> 5 actor processes -> ros1-bridge -> ROS 1 trajectories",
            r.args.scene.name(),
            r.args.seed
        );
        let ran = first_stamp.map_or(r.wall_s, |s| {
            (h.timeline
                .frames
                .values()
                .filter_map(|f| f.camera)
                .max()
                .unwrap_or(s)
                - s) as f64
                / 1e6
        });
        match h.verdict {
            Some(v) => println!(
                "verdict: {} at frame {}, {:.1} s to decision (SELF_EVIDENCE.time_to_decision_s), \
                 heard {:.1} s after the first frame's stamp; run: {:.1} s of frames",
                match v.verdict {
                    SelfEvidence::VERDICT_SELF => "self",
                    _ => "other",
                },
                v.seq,
                v.time_to_decision_s,
                first_stamp.map_or(f64::NAN, |s| (v.arrival - s) as f64 / 1e6),
                ran
            ),
            None => println!(
                "verdict: undecided after {ran:.1} s of frames ({})",
                match r.end {
                    End::Interrupted => "interrupted",
                    _ => "--duration reached",
                }
            ),
        }
        println!();

        let c = h.timeline.chains();
        let rows = vec![
            latency_row(
                "frame stamp -> CAMERA_RGB on LCM (ROS + bridge)",
                &c.frame[0],
            ),
            latency_row("frame stamp -> VISUAL_FEATURES (perception)", &c.frame[1]),
            latency_row("frame stamp -> BELIEF (inference)", &c.frame[2]),
            latency_row(
                "frame stamp -> ARM_VELOCITY_CMD (next after BELIEF)",
                &c.frame[3],
            ),
            latency_row("frame stamp -> trajectory on ROS (end to end)", &c.frame[4]),
            latency_row("joint state stamp -> JOINT_STATE on LCM", &c.joint[0]),
            latency_row("joint state stamp -> ARM_VELOCITY_CMD", &c.joint[1]),
            latency_row("joint state stamp -> trajectory on ROS", &c.joint[2]),
        ];
        print!(
            "{}",
            aligned(
                &["latency", "n", "p50 ms", "p99 ms", "max ms"],
                &rows,
                |i| i == 0
            )
        );
        println!();

        let tiago = |i: usize| r.tiago.and_then(|t| t.get(i).copied());
        let bridge = |i: usize| r.bridge.and_then(|b| b.get(i).copied());
        let published = tiago(3);
        let forwarded = status(BRIDGE, CAMERA_RGB, true).or(bridge(2));
        let received = status("perception", CAMERA_RGB, false);
        let features = status("perception", VISUAL_FEATURES, true);
        let beliefs = status("inference", BELIEF, true);
        let answered = status("evidence", SELF_EVIDENCE, true);
        let ended = Some(c.frame[4].len() as u64);
        let frame_rows = vec![
            vec![
                "published by fake-tiago (ROS)".into(),
                count(published),
                "-".into(),
                "-".into(),
                format!(
                    "late physics ticks {} of {} (a late frame is late from its stamp on)",
                    count(tiago(1)),
                    count(tiago(0))
                ),
            ],
            vec![
                "forwarded by ros1-bridge (CAMERA_RGB)".into(),
                count(forwarded),
                lost(published, forwarded),
                count(heard(CAMERA_RGB)),
                format!(
                    "mid-run {} (stamp gaps), the rest while connecting or at the end; \
                     lagged in the bridge's queue {}, bad {}",
                    h.timeline.frames_missing(),
                    count(bridge(4)),
                    count(bridge(3))
                ),
            ],
            vec![
                "received by perception".into(),
                count(received),
                lost(forwarded, received),
                "-".into(),
                "".into(),
            ],
            vec![
                "handled by perception (VISUAL_FEATURES)".into(),
                count(features),
                lost(received, features),
                count(heard(VISUAL_FEATURES)),
                "".into(),
            ],
            vec![
                "stepped by inference (BELIEF)".into(),
                count(beliefs),
                lost(features, beliefs),
                count(heard(BELIEF)),
                "".into(),
            ],
            vec![
                "answered by evidence (SELF_EVIDENCE)".into(),
                count(answered),
                lost(beliefs, answered),
                count(heard(SELF_EVIDENCE)),
                "".into(),
            ],
            vec![
                "followed by a trajectory (end to end)".into(),
                count(ended),
                lost(heard(BELIEF), ended),
                "-".into(),
                "of the BELIEFs heard here".into(),
            ],
        ];
        print!(
            "{}",
            aligned(
                &["frames", "count", "lost", "heard here", "note"],
                &frame_rows,
                |i| i == 0 || i == 4
            )
        );
        println!();

        let js_published = tiago(2);
        let js_forwarded = status(BRIDGE, JOINT_STATE, true).or(bridge(0));
        let commands = status("inference", ARM_VELOCITY_CMD, true);
        let cmd_received = status(BRIDGE, ARM_VELOCITY_CMD, false).or(bridge(5));
        let sent = bridge(6);
        let executed = tiago(4);
        let command_rows = vec![
            vec![
                "joint states published by fake-tiago (ROS)".into(),
                count(js_published),
                "-".into(),
                "-".into(),
                "".into(),
            ],
            vec![
                "forwarded by ros1-bridge (JOINT_STATE)".into(),
                count(js_forwarded),
                lost(js_published, js_forwarded),
                count(heard(JOINT_STATE)),
                format!(
                    "mid-run {} (stamp gaps); bad {}",
                    h.timeline.joint_states_missing(),
                    count(bridge(1))
                ),
            ],
            vec![
                "answered by inference (ARM_VELOCITY_CMD)".into(),
                count(commands),
                lost(js_forwarded, commands),
                count(heard(ARM_VELOCITY_CMD)),
                "".into(),
            ],
            vec![
                "received by ros1-bridge".into(),
                count(cmd_received),
                lost(commands, cmd_received),
                "-".into(),
                "".into(),
            ],
            vec![
                "trajectories sent by ros1-bridge".into(),
                count(sent),
                // Holds are sent besides the commands.
                lost(
                    cmd_received,
                    sent.zip(bridge(9)).map(|(s, h)| s.saturating_sub(h)),
                ),
                count(Some(h.timeline.trajectories.len() as u64)),
                format!(
                    "rejected {}, withheld {}; holds {} (sent too, not lost)",
                    count(bridge(7)),
                    count(bridge(8)),
                    count(bridge(9))
                ),
            ],
            vec![
                "trajectories taken by fake-tiago".into(),
                count(executed),
                lost(sent, executed),
                "-".into(),
                format!("refused {}", count(tiago(5))),
            ],
        ];
        print!(
            "{}",
            aligned(
                &[
                    "joint states, commands",
                    "count",
                    "lost",
                    "heard here",
                    "note"
                ],
                &command_rows,
                |i| i == 0 || i == 4
            )
        );
        println!();

        let mut cpu_rows = Vec::new();
        if let Some((a, b)) = &r.cpu {
            let wall = (b.at - a.at).as_secs_f64().max(1e-9);
            let row = |name: &str, pid: String, u0: Usage, u1: Usage| {
                let cpu = (u1.cpu_s - u0.cpu_s).max(0.0);
                vec![
                    name.to_owned(),
                    pid,
                    u1.processes.to_string(),
                    format!("{:.1}", 100.0 * cpu / wall),
                    format!("{cpu:.1}"),
                    format!("{:.0}", u1.rss_mib),
                ]
            };
            let order = [TIAGO, BRIDGE].into_iter().chain(ACTORS).chain([ROSCORE]);
            for name in order {
                let Some(p) = r.children.get(name) else {
                    continue;
                };
                let (u0, u1) = (
                    a.groups.get(&p.pid).copied().unwrap_or_default(),
                    b.groups.get(&p.pid).copied().unwrap_or_default(),
                );
                cpu_rows.push(row(name, p.pid.to_string(), u0, u1));
            }
            cpu_rows.push(row(
                "bench (its LCM and ROS listeners)",
                std::process::id().to_string(),
                a.own,
                b.own,
            ));
            println!("CPU over {wall:.1} s of the run (100 % = one core):");
        }
        print!(
            "{}",
            aligned(
                &["process", "pid", "procs", "CPU %", "CPU s", "RSS MiB"],
                &cpu_rows,
                |i| i == 0
            )
        );
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn reports_are_read_back() {
            let tiago = "fake-tiago: 2950 physics ticks (3 late), 2950 joint states, 1770 frames; \
                         trajectories 2900 (rejected 0); reconnects 0";
            assert_eq!(
                counters(&[tiago], TIAGO_REPORT),
                Some(vec![2950, 3, 2950, 1770, 2900, 0])
            );
            let bridge = "ros1-bridge: joint states 2950 (bad 0), frames 1769 (bad 0), lagged 1; \
                          commands received 2949 sent 2901 rejected 0 (too old 0) withheld 48, \
                          values clamped 12, holds 2, reconnects 0";
            assert_eq!(
                counters(&["nothing here", bridge], BRIDGE_REPORT),
                Some(vec![2950, 0, 1769, 0, 1, 2949, 2901, 0, 48, 2])
            );
            assert_eq!(counters(&["nothing"], TIAGO_REPORT), None);
        }
    }
}
