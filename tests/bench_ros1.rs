//! `selfother bench ros1 --duration 8` end to end: its own roscore, the fake TIAGo, the
//! bridge and five actor processes; the table has every row (no timing is asserted: machines
//! are noisy), frames made it all the way to trajectories, and nothing it started is left
//! running afterwards. Needs roscore (scripts/test.sh installs Debian's ROS 1).

#![cfg(all(feature = "lcm", feature = "ros1"))]

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Processes whose command line contains `needle` (other than this test).
fn processes_with(needle: &str) -> Vec<String> {
    let me = std::process::id().to_string();
    std::fs::read_dir("/proc")
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy() != me.as_str())
        .filter_map(|e| std::fs::read(e.path().join("cmdline")).ok())
        .map(|c| String::from_utf8_lossy(&c).replace('\0', " "))
        .filter(|c| c.contains(needle))
        .collect()
}

#[test]
fn bench_ros1_prints_every_row_and_leaves_nothing_running() {
    let mut bench = Command::new(env!("CARGO_BIN_EXE_selfother"))
        .args(["bench", "ros1", "--duration", "8"])
        .env("SELFOTHER_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut pipes = [
        Box::new(bench.stdout.take().unwrap()) as Box<dyn Read + Send>,
        Box::new(bench.stderr.take().unwrap()),
    ]
    .map(|mut p| {
        std::thread::spawn(move || {
            let mut s = String::new();
            let _ = p.read_to_string(&mut s);
            s
        })
    })
    .into_iter();
    let deadline = Instant::now() + Duration::from_secs(300);
    let status = loop {
        if let Some(s) = bench.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > deadline {
            // SAFETY: kill(2) on our child; its children end with it (parent-death signal).
            unsafe { libc::kill(bench.id() as libc::pid_t, libc::SIGKILL) };
            break bench.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let out = pipes.next().unwrap().join().unwrap();
    let err = pipes.next().unwrap().join().unwrap();
    let all = format!("stdout:\n{out}\nstderr:\n{err}");

    // Nothing left: no process on the run's bus or master port.
    let line = err
        .lines()
        .find(|l| l.contains("ROS master http://127.0.0.1:"))
        .unwrap_or_else(|| panic!("no master/bus line:\n{all}"));
    let port = line
        .split("http://127.0.0.1:")
        .nth(1)
        .and_then(|s| s.split(|c: char| !c.is_ascii_digit()).next())
        .unwrap()
        .to_owned();
    let bus = line.split("bus ").nth(1).unwrap().trim().to_owned();
    let deadline = Instant::now() + Duration::from_secs(15);
    loop {
        let left: Vec<String> = processes_with(&bus)
            .into_iter()
            .chain(
                processes_with(&format!("-p {port}"))
                    .into_iter()
                    .filter(|c| c.contains("ros")),
            )
            .collect();
        if left.is_empty() {
            break;
        }
        assert!(Instant::now() < deadline, "left running: {left:#?}\n{all}");
        std::thread::sleep(Duration::from_millis(100));
    }

    assert!(status.success(), "{status}\n{all}");
    for row in [
        "verdict:",
        "frame stamp -> CAMERA_RGB on LCM",
        "frame stamp -> VISUAL_FEATURES",
        "frame stamp -> BELIEF",
        "frame stamp -> ARM_VELOCITY_CMD",
        "frame stamp -> trajectory on ROS (end to end)",
        "joint state stamp -> JOINT_STATE on LCM",
        "joint state stamp -> ARM_VELOCITY_CMD",
        "joint state stamp -> trajectory on ROS",
        "published by fake-tiago (ROS)",
        "forwarded by ros1-bridge (CAMERA_RGB)",
        "received by perception",
        "handled by perception (VISUAL_FEATURES)",
        "stepped by inference (BELIEF)",
        "answered by evidence (SELF_EVIDENCE)",
        "followed by a trajectory",
        "trajectories sent by ros1-bridge",
        "trajectories taken by fake-tiago",
        "CPU over",
    ] {
        assert!(out.contains(row), "no row '{row}':\n{all}");
    }
    for process in [
        "fake-tiago",
        "ros1-bridge",
        "perception",
        "contingency",
        "forward-model",
        "inference",
        "evidence",
        "roscore",
        "bench",
    ] {
        assert!(
            out.lines().any(|l| l.starts_with(process)),
            "no CPU row for {process}:\n{all}"
        );
    }
    // Frames went all the way: some end-to-end samples (how fast is not asserted).
    let n: u64 = out
        .lines()
        .find_map(|l| l.split_once("(end to end)"))
        .and_then(|(_, rest)| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no end-to-end count:\n{all}"));
    assert!(n > 0, "no frame reached a trajectory:\n{all}");
}
