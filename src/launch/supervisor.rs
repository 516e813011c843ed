//! Supervision: start every node as a child process, prefix and pass on its output, restart
//! failed nodes with backoff, and stop everything on SIGINT/SIGTERM (SIGINT to each child,
//! SIGKILL after the launch file's `stop_timeout_ms`).

use std::io::{BufRead, BufReader, Read, Write};
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use super::file::{LaunchFile, Node};

/// A node that has run this long without failing has its backoff reset.
const STABLE_AFTER: Duration = Duration::from_secs(10);
/// How often the supervisor looks at its children.
const POLL: Duration = Duration::from_millis(20);

/// Why the launcher ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// Every node ended on its own, none failed for good.
    Finished,
    /// Stopped by a signal.
    Stopped,
    /// A required node ended for good (with its status).
    RequiredEnded { node: String, status: String },
    /// Nodes failed and were not restarted.
    Failed(Vec<String>),
}

struct Slot<'a> {
    node: &'a Node,
    child: Option<Child>,
    started: Instant,
    restarts: u32,
    failures_in_a_row: u32,
    restart_at: Option<Instant>,
    done: Option<ExitStatus>,
}

/// Passes a child's output on, each line prefixed with `[name] `.
fn forward(name: &str, pipe: impl Read + Send + 'static, to_stderr: bool) {
    let prefix = format!("[{name}] ");
    std::thread::spawn(move || {
        for line in BufReader::new(pipe).lines() {
            let Ok(line) = line else { break };
            // A closed stdout of the launcher itself is no reason to stop the child.
            let _ = if to_stderr {
                writeln!(std::io::stderr().lock(), "{prefix}{line}")
            } else {
                writeln!(std::io::stdout().lock(), "{prefix}{line}")
            };
        }
    });
}

fn say(line: std::fmt::Arguments<'_>) {
    let _ = writeln!(std::io::stderr().lock(), "[launch] {line}");
}

fn spawn(node: &Node, exe: &str, bus: &str) -> std::io::Result<Child> {
    let cmd = node.command_line(exe, bus);
    // Its own process group: a Ctrl-C in the terminal reaches only the launcher, which then
    // sends each child exactly one SIGINT (a second one would make it exit at once).
    let mut child = Command::new(&cmd.program)
        .process_group(0)
        .args(&cmd.args)
        .envs(&node.env)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()?;
    if let Some(out) = child.stdout.take() {
        forward(&node.name, out, false);
    }
    if let Some(err) = child.stderr.take() {
        forward(&node.name, err, true);
    }
    Ok(child)
}

fn signal(child: &Child, sig: libc::c_int) {
    // SAFETY: kill(2) with a pid we spawned and have not yet reaped.
    unsafe {
        libc::kill(child.id() as libc::pid_t, sig);
    }
}

/// Runs `nodes` of `file` until they end, a required one ends, or `stop` is raised.
pub fn supervise(file: &LaunchFile, nodes: &[&Node], exe: &str, stop: &AtomicBool) -> Outcome {
    let now = Instant::now();
    let mut slots: Vec<Slot> = nodes
        .iter()
        .map(|&node| Slot {
            node,
            child: None,
            started: now,
            restarts: 0,
            failures_in_a_row: 0,
            restart_at: Some(now),
            done: None,
        })
        .collect();
    let mut failed = Vec::new();
    loop {
        if stop.load(Ordering::Relaxed) {
            stop_all(&mut slots, Duration::from_millis(file.stop_timeout_ms));
            return Outcome::Stopped;
        }
        for slot in slots.iter_mut() {
            if let Some(at) = slot.restart_at {
                if Instant::now() >= at {
                    slot.restart_at = None;
                    start(slot, exe, &file.bus);
                }
            }
            let Some(child) = slot.child.as_mut() else {
                continue;
            };
            let status = match child.try_wait() {
                Ok(Some(status)) => status,
                Ok(None) => continue,
                Err(e) => {
                    say(format_args!("cannot wait for {}: {e}", slot.node.name));
                    continue;
                }
            };
            slot.child = None;
            let failure = !status.success();
            if failure && slot.node.respawn {
                if slot.started.elapsed() >= STABLE_AFTER {
                    slot.failures_in_a_row = 0;
                }
                slot.failures_in_a_row += 1;
                slot.restarts += 1;
                let delay = backoff(file, slot.failures_in_a_row);
                say(format_args!(
                    "{} exited ({status}); restart {} in {:.1} s",
                    slot.node.name,
                    slot.restarts,
                    delay.as_secs_f64()
                ));
                slot.restart_at = Some(Instant::now() + delay);
                continue;
            }
            say(format_args!("{} exited ({status})", slot.node.name));
            slot.done = Some(status);
            if failure {
                failed.push(slot.node.name.clone());
            }
            if slot.node.required {
                let outcome = Outcome::RequiredEnded {
                    node: slot.node.name.clone(),
                    status: status.to_string(),
                };
                stop_all(&mut slots, Duration::from_millis(file.stop_timeout_ms));
                return outcome;
            }
        }
        if slots.iter().all(|s| s.done.is_some()) {
            return if failed.is_empty() {
                Outcome::Finished
            } else {
                Outcome::Failed(failed)
            };
        }
        std::thread::sleep(POLL);
    }
}

fn start(slot: &mut Slot, exe: &str, bus: &str) {
    match spawn(slot.node, exe, bus) {
        Ok(child) => {
            say(format_args!(
                "started {} (pid {})",
                slot.node.name,
                child.id()
            ));
            slot.child = Some(child);
            slot.started = Instant::now();
        }
        Err(e) => {
            // A program that cannot start will not start next time either: it ends here.
            say(format_args!("cannot start {}: {e}", slot.node.name));
            slot.done = Some(ExitStatus::default());
        }
    }
}

/// The delay before restart number `n` of a run of failures: backoff, doubling, capped.
fn backoff(file: &LaunchFile, n: u32) -> Duration {
    let ms = file
        .backoff_ms
        .saturating_mul(1u64 << n.saturating_sub(1).min(20))
        .min(file.max_backoff_ms);
    Duration::from_millis(ms)
}

/// SIGINT to every running child, then SIGKILL to those still running after `timeout`.
fn stop_all(slots: &mut [Slot], timeout: Duration) {
    for slot in slots.iter() {
        if let Some(child) = &slot.child {
            signal(child, libc::SIGINT);
        }
    }
    let deadline = Instant::now() + timeout;
    for slot in slots.iter_mut() {
        let Some(mut child) = slot.child.take() else {
            continue;
        };
        loop {
            match child.try_wait() {
                Ok(Some(status)) => {
                    say(format_args!("{} stopped ({status})", slot.node.name));
                    break;
                }
                Ok(None) if Instant::now() < deadline => std::thread::sleep(POLL),
                _ => {
                    let _ = child.kill();
                    let _ = child.wait();
                    say(format_args!(
                        "{} did not stop within {:.1} s: killed",
                        slot.node.name,
                        timeout.as_secs_f64()
                    ));
                    break;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_doubles_and_is_capped() {
        let f = LaunchFile::parse(
            "t",
            "bus = \"inproc\"\nbackoff_ms = 100\nmax_backoff_ms = 1000",
        )
        .unwrap();
        let ms: Vec<u128> = (1..=6).map(|n| backoff(&f, n).as_millis()).collect();
        assert_eq!(ms, [100, 200, 400, 800, 1000, 1000]);
    }
}
