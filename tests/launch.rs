//! `selfother launch`: real child processes, restarts with backoff, Ctrl-C stops all (SIGINT,
//! then SIGKILL), required nodes, hosts, and a bus the binary was built without.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

fn write_launch(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("launch-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The launcher, with its stdout and stderr merged into one line stream.
fn launch(path: &std::path::Path, extra: &[&str]) -> (Child, Lines) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_selfother"))
        .arg("launch")
        .arg(path)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, rx) = mpsc::channel();
    for pipe in [
        Box::new(child.stdout.take().unwrap()) as Box<dyn std::io::Read + Send>,
        Box::new(child.stderr.take().unwrap()),
    ] {
        let tx = tx.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(pipe).lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
    }
    (
        child,
        Lines {
            rx,
            seen: Vec::new(),
        },
    )
}

/// The launcher's output lines, kept as they arrive.
struct Lines {
    rx: Receiver<String>,
    seen: Vec<String>,
}

impl Lines {
    /// Waits (up to 60 s) until some line so far contains `want`; panics with the output if
    /// none does.
    fn until(&mut self, want: &str) -> &[String] {
        let deadline = Instant::now() + Duration::from_secs(60);
        while !self.seen.iter().any(|l| l.contains(want)) {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.rx.recv_timeout(left) {
                Ok(line) => self.seen.push(line),
                Err(_) => panic!("no line with {want:?}; saw:\n{}", self.seen.join("\n")),
            }
        }
        &self.seen
    }

    fn has(&self, exact: &str) -> bool {
        self.seen.iter().any(|l| l == exact)
    }
}

fn interrupt(child: &Child) {
    // SAFETY: kill(2) on the launcher we spawned.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGINT);
    }
}

fn wait(mut child: Child) -> std::process::ExitStatus {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        assert!(Instant::now() < deadline, "the launcher did not end");
        std::thread::sleep(Duration::from_millis(20));
    }
}

const LOOP_UNTIL_INT: &str =
    "trap 'echo got INT; exit 0' INT; echo up; while :; do sleep 0.05; done";

#[test]
fn failed_nodes_restart_with_backoff_and_ctrl_c_stops_all() {
    let path = write_launch(
        "restart.toml",
        &format!(
            r#"bus = "inproc"
backoff_ms = 20
max_backoff_ms = 80
[[node]]
name = "flaky"
exec = ["sh", "-c", "echo run; exit 3"]
respawn = true
[[node]]
name = "steady"
exec = ["sh", "-c", "{LOOP_UNTIL_INT}"]
"#
        ),
    );
    let (child, mut out) = launch(&path, &[]);
    out.until("restart 4 in 0.1 s");
    assert!(out.has("[flaky] run"));
    out.until("flaky exited (exit status: 3); restart 1 in 0.0 s");
    out.until("restart 3 in 0.1 s"); // 20, 40, 80 (the cap), 80 ms
    out.until("[steady] up");
    interrupt(&child);
    out.until("steady stopped");
    assert!(out.has("[steady] got INT"), "{:?}", out.seen);
    assert!(wait(child).success());
}

#[test]
fn a_node_ignoring_sigint_is_killed_after_the_timeout() {
    let path = write_launch(
        "stubborn.toml",
        r#"bus = "inproc"
stop_timeout_ms = 300
[[node]]
name = "stubborn"
exec = ["sh", "-c", "trap '' INT; echo up; while :; do sleep 0.05; done"]
"#,
    );
    let (child, mut out) = launch(&path, &[]);
    out.until("[stubborn] up");
    interrupt(&child);
    out.until("stubborn did not stop within 0.3 s: killed");
    assert!(wait(child).success());
}

#[test]
fn a_required_node_ending_stops_the_others() {
    let path = write_launch(
        "required.toml",
        &format!(
            r#"bus = "inproc"
[[node]]
name = "main"
exec = ["sh", "-c", "sleep 0.3; exit 2"]
required = true
[[node]]
name = "helper"
exec = ["sh", "-c", "{LOOP_UNTIL_INT}"]
"#
        ),
    );
    let (child, mut out) = launch(&path, &[]);
    out.until("required node main ended (exit status: 2)");
    out.until("helper stopped");
    assert!(!wait(child).success());
}

#[test]
fn hosts_pick_their_nodes_and_run_nodes_get_the_bus() {
    let path = write_launch(
        "hosts.toml",
        r#"bus = "inproc"
[[node]]
name = "sim"
run = ["actor", "sim", "--scene", "static", "--duration", "0.1", "--clock", "lockstep", "--lockstep-timeout-ms", "1"]
host = "robot"
[[node]]
name = "elsewhere"
exec = ["echo", "I should not run"]
host = "workstation"
"#,
    );
    let (child, mut out) = launch(&path, &["--host", "robot"]);
    out.until("sim exited (exit status: 0)");
    out.until("[sim] sim: scene static seed 0 on inproc");
    out.until("[sim] sim: 15 physics ticks, 6 joint states, 4 frames");
    assert!(wait(child).success());
    out.seen.extend(out.rx.try_iter());
    assert!(!out.seen.iter().any(|l| l.contains("should not run")));
    let (child, mut out) = launch(&path, &["--host", "nobody"]);
    out.until("no nodes for host 'nobody'");
    assert!(!wait(child).success());
}

#[test]
fn a_bus_the_binary_lacks_is_refused_with_that_sentence() {
    let path = write_launch(
        "zenoh.toml",
        "bus = \"zenoh\"\n[[node]]\nname = \"a\"\nexec = [\"true\"]\n",
    );
    let (child, mut out) = launch(&path, &[]);
    if cfg!(feature = "zenoh") {
        out.until("a exited (exit status: 0)");
        assert!(wait(child).success());
    } else {
        let sentence = "bus URL 'zenoh' needs the 'zenoh' backend, but this binary was built \
                        without it (rebuild with `--features zenoh`)";
        let seen = out.until(sentence);
        let line = seen.iter().find(|l| l.contains(sentence)).unwrap();
        assert_eq!(line.matches(sentence).count(), 1, "said once: {line}");
        assert!(!wait(child).success());
    }
    let path = write_launch(
        "udpm.toml",
        "bus = \"udpm://239.255.76.67:7667?ttl=0\"\n[[node]]\nname = \"a\"\nexec = [\"true\"]\n",
    );
    let (child, mut out) = launch(&path, &[]);
    if cfg!(feature = "lcm") {
        out.until("a exited (exit status: 0)");
        assert!(wait(child).success());
    } else {
        out.until(
            "bus URL 'udpm://239.255.76.67:7667?ttl=0' needs the 'lcm' backend, but this binary \
             was built without it (rebuild with `--features lcm`)",
        );
        assert!(!wait(child).success());
    }
}
