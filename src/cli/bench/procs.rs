//! The processes a benchmark starts, and what they cost. Each child runs in its own process
//! group (a Ctrl-C in the terminal reaches only the benchmark), is told to end (SIGTERM) if
//! the benchmark dies first, and is stopped with SIGINT — then SIGKILL, for it and every
//! process under it — when the benchmark ends, however it ends ([`Children`] stops them on
//! drop). "Under it" is the process tree, not the group: roslaunch puts rosmaster and rosout
//! in groups of their own. CPU time and memory come from `/proc/PID/stat`, summed over each
//! child's tree.

use std::collections::HashMap;
use std::fs::File;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;

/// A started child: its output goes to `log`.
pub struct Proc {
    pub name: String,
    pub pid: u32,
    pub log: PathBuf,
    child: Option<Child>,
}

/// Every child of a run, stopped (last started first) when dropped.
#[derive(Default)]
pub struct Children {
    procs: Vec<Proc>,
}

fn killpg(pgid: u32, sig: libc::c_int) {
    // SAFETY: killpg(2) on the process group of a child we have not reaped (so the group
    // is still ours).
    unsafe {
        libc::killpg(pgid as libc::pid_t, sig);
    }
}

impl Children {
    /// Starts `program args` as `name`, in its own process group, with `env` added, stdout
    /// and stderr to `logs/NAME.log`.
    pub fn spawn(
        &mut self,
        name: &str,
        program: &Path,
        args: &[String],
        env: &[(&str, String)],
        logs: &Path,
    ) -> anyhow::Result<u32> {
        let log = logs.join(format!("{name}.log"));
        let out = File::create(&log).with_context(|| format!("creating {}", log.display()))?;
        let err = out.try_clone()?;
        let parent = std::process::id() as libc::pid_t;
        let mut cmd = Command::new(program);
        cmd.args(args)
            .envs(env.iter().map(|(k, v)| (k, v)))
            .env_remove("ROS_HOSTNAME")
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .process_group(0);
        // SAFETY: only async-signal-safe calls between fork and exec.
        unsafe {
            cmd.pre_exec(move || {
                // The benchmark gone (killed, or a second Ctrl-C): end too.
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                if libc::getppid() != parent {
                    libc::_exit(1);
                }
                Ok(())
            });
        }
        let child = cmd
            .spawn()
            .with_context(|| format!("starting {name} ({})", program.display()))?;
        let pid = child.id();
        self.procs.push(Proc {
            name: name.to_owned(),
            pid,
            log,
            child: Some(child),
        });
        Ok(pid)
    }

    /// The child called `name`.
    pub fn get(&self, name: &str) -> Option<&Proc> {
        self.procs.iter().find(|p| p.name == name)
    }

    pub fn iter(&self) -> impl Iterator<Item = &Proc> {
        self.procs.iter()
    }

    /// The first child that has ended, with how, if one has.
    pub fn ended(&mut self) -> Option<(String, String)> {
        self.procs.iter_mut().find_map(|p| {
            let status = p.child.as_mut()?.try_wait().ok()??;
            p.child = None;
            Some((p.name.clone(), status.to_string()))
        })
    }

    /// Whether `name` is still running.
    pub fn running(&mut self, name: &str) -> bool {
        self.procs
            .iter_mut()
            .find(|p| p.name == name)
            .and_then(|p| p.child.as_mut())
            .is_some_and(|c| matches!(c.try_wait(), Ok(None)))
    }

    /// Stops the children called `names` at once: SIGINT to each, then, for each, waits until
    /// it and every process under it have ended, at most `timeout`, and SIGKILLs what is left.
    pub fn stop(&mut self, names: &[&str], timeout: Duration) {
        let stats = all_stats();
        let mut procs: Vec<(&mut Proc, Vec<Stat>)> = self
            .procs
            .iter_mut()
            .filter(|p| names.contains(&p.name.as_str()))
            .map(|p| {
                let tree = tree(&stats, p.pid);
                (p, tree)
            })
            .collect();
        for (p, tree) in procs.iter_mut() {
            let running = p
                .child
                .as_mut()
                .is_some_and(|c| matches!(c.try_wait(), Ok(None)));
            if running {
                killpg(p.pid, libc::SIGINT);
            } else if let Some(leader) = tree.iter().find(|s| s.pid == p.pid) {
                // Not our child any more: only if it is still the process we started.
                signal(leader, libc::SIGINT);
            }
        }
        let deadline = Instant::now() + timeout;
        for (p, tree) in procs {
            loop {
                if let Some(c) = p.child.as_mut() {
                    if matches!(c.try_wait(), Ok(Some(_)) | Err(_)) {
                        p.child = None;
                    }
                }
                let alive: Vec<&Stat> = tree.iter().filter(|s| s.alive()).collect();
                if p.child.is_none() && alive.is_empty() {
                    break;
                }
                if Instant::now() >= deadline {
                    tracing::warn!("{} did not stop in {timeout:?}: killed", p.name);
                    for s in &alive {
                        signal(s, libc::SIGKILL);
                    }
                    if let Some(mut c) = p.child.take() {
                        let _ = c.kill();
                        let _ = c.wait();
                    }
                    // SIGKILL is delivered, not waited for: let them go.
                    let gone = Instant::now() + Duration::from_secs(1);
                    while alive.iter().any(|s| s.alive()) && Instant::now() < gone {
                        std::thread::sleep(Duration::from_millis(10));
                    }
                    break;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        }
    }

    /// Stops every child still running, the last started first.
    pub fn stop_all(&mut self, timeout: Duration) {
        let names: Vec<String> = self.procs.iter().rev().map(|p| p.name.clone()).collect();
        for name in names {
            self.stop(&[&name], timeout);
        }
    }
}

impl Drop for Children {
    fn drop(&mut self) {
        self.stop_all(Duration::from_secs(5));
    }
}

/// One look at a process and everything under it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Usage {
    /// User + system CPU time of the live processes, s.
    pub cpu_s: f64,
    /// Their resident memory, MiB.
    pub rss_mib: f64,
    pub processes: usize,
}

/// What `/proc/PID/stat` says of a live process.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Stat {
    pid: u32,
    ppid: u32,
    /// utime + stime, clock ticks.
    ticks: u64,
    /// Since boot, clock ticks: with the pid, which process this is (pids are reused).
    start: u64,
    rss_pages: u64,
}

impl Stat {
    /// Whether this very process still runs (not ended, not a zombie, pid not reused).
    fn alive(&self) -> bool {
        read_stat(self.pid).is_some_and(|s| s.start == self.start)
    }
}

/// A `/proc/PID/stat` line; `None` for a zombie (it has ended, its parent — perhaps init —
/// has not reaped it yet).
fn parse_stat(line: &str) -> Option<Stat> {
    let pid = line.split_whitespace().next()?.parse().ok()?;
    // The command name is in parentheses and may hold anything: the fields follow the last ')'.
    let rest: Vec<&str> = line[line.rfind(')')? + 1..].split_whitespace().collect();
    if matches!(rest.first(), Some(&("Z" | "X" | "x"))) {
        return None;
    }
    let field = |n: usize| rest.get(n - 3).and_then(|v| v.parse::<u64>().ok());
    Some(Stat {
        pid,
        ppid: field(4)? as u32,
        ticks: field(14)? + field(15)?,
        start: field(22)?,
        rss_pages: field(24)?,
    })
}

fn read_stat(pid: u32) -> Option<Stat> {
    parse_stat(&std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?)
}

/// Every live process.
fn all_stats() -> Vec<Stat> {
    std::fs::read_dir("/proc")
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.parse::<u32>().ok())
        .filter_map(read_stat)
        .collect()
}

/// `root` and every process under it, from `stats`.
fn tree(stats: &[Stat], root: u32) -> Vec<Stat> {
    let mut out: Vec<Stat> = stats.iter().filter(|s| s.pid == root).copied().collect();
    let mut i = 0;
    while i < out.len() {
        let parent = out[i].pid;
        out.extend(stats.iter().filter(|s| s.ppid == parent && s.pid != root));
        i += 1;
    }
    out
}

/// Sends `sig` to the process `s` describes, if it is still that process.
fn signal(s: &Stat, sig: libc::c_int) {
    if s.alive() {
        // SAFETY: kill(2); the pid was checked to be the process we saw (same start time).
        unsafe {
            libc::kill(s.pid as libc::pid_t, sig);
        }
    }
}

/// The usage of each of `roots` (with everything under it) and of this process, now.
pub fn usage(roots: &[u32]) -> (HashMap<u32, Usage>, Usage) {
    // SAFETY: sysconf has no preconditions.
    let (tick, page) = unsafe {
        (
            libc::sysconf(libc::_SC_CLK_TCK).max(1) as f64,
            libc::sysconf(libc::_SC_PAGESIZE).max(1) as f64,
        )
    };
    let sum = |procs: &[Stat]| {
        procs.iter().fold(Usage::default(), |u, s| Usage {
            cpu_s: u.cpu_s + s.ticks as f64 / tick,
            rss_mib: u.rss_mib + s.rss_pages as f64 * page / (1024.0 * 1024.0),
            processes: u.processes + 1,
        })
    };
    let stats = all_stats();
    let groups = roots.iter().map(|&r| (r, sum(&tree(&stats, r)))).collect();
    let me: Vec<Stat> = stats
        .iter()
        .filter(|s| s.pid == std::process::id())
        .copied()
        .collect();
    (groups, sum(&me))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stat_fields_after_a_name_with_spaces_and_parens() {
        let line = "4242 (my (odd) name) S 1 4200 4200 0 -1 4194560 100 0 0 0 \
                    250 50 0 0 20 0 3 0 12345 123456789 789 18446744073709551615";
        let s = parse_stat(line).unwrap();
        assert_eq!(
            (s.pid, s.ppid, s.ticks, s.start, s.rss_pages),
            (4242, 1, 300, 12345, 789)
        );
        assert_eq!(parse_stat("garbage"), None);
        let zombie = "77 (sleep) Z 1 4200 4200 0 -1 0 0 0 0 0 1 1 0 0 20 0 1 0 1 0 0 0";
        assert_eq!(parse_stat(zombie), None);
    }

    #[test]
    fn this_process_is_measured() {
        let (_, own) = usage(&[]);
        assert_eq!(own.processes, 1);
        assert!(own.rss_mib > 0.0 && own.cpu_s >= 0.0, "{own:?}");
    }

    #[test]
    fn a_child_group_is_stopped_with_its_children() {
        let dir = std::env::temp_dir().join(format!("selfother-procs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut children = Children::default();
        // A shell with a child, both ignoring SIGINT: only SIGKILL, to each, ends them.
        let pid = children
            .spawn(
                "sh",
                Path::new("/bin/sh"),
                &["-c".into(), "trap '' INT; sleep 30 & wait".into()],
                &[],
                &dir,
            )
            .unwrap();
        let deadline = Instant::now() + Duration::from_secs(5);
        while tree(&all_stats(), pid).len() < 2 {
            assert!(Instant::now() < deadline, "the shell's sleep did not start");
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(children.running("sh"));
        let before = tree(&all_stats(), pid);
        children.stop(&["sh"], Duration::from_millis(300));
        let left: Vec<&Stat> = before.iter().filter(|s| s.alive()).collect();
        assert!(left.is_empty(), "{left:?}");
        assert!(!children.running("sh"));
        drop(children);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
