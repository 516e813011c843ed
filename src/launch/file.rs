//! Launch files (`launch/*.toml`): which nodes to start, on which bus and host, with which
//! arguments and environment, whether to restart them and whether the run needs them.
//!
//! ```toml
//! bus = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
//! stop_timeout_ms = 3000              # SIGINT, then SIGKILL after this long
//!
//! [[node]]
//! name = "sim"
//! run = ["actor", "sim", "--scene", "mirror"]   # a selfother command; `--bus BUS` is added
//! host = "robot"                      # only with `--host robot`
//! respawn = true                      # restart after a failure, with backoff
//! required = true                     # when it ends for good, stop everything
//! env = { SELFOTHER_LOG = "debug" }
//!
//! [[node]]
//! name = "router"
//! run = ["router", "--listen", "tcp/0.0.0.0:7447"]
//! with_bus = false                    # a selfother command that takes no `--bus`
//!
//! [[node]]
//! name = "logger"
//! exec = ["lcm-logger", "--lcm-url=udpm://239.255.76.67:7667?ttl=0", "run.lcm"]  # any program
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

/// A parsed launch file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaunchFile {
    /// The bus every `run` node is given as `--bus`.
    pub bus: String,
    /// How long stopping waits after SIGINT before SIGKILL, ms.
    #[serde(default = "default_stop_timeout_ms")]
    pub stop_timeout_ms: u64,
    /// First restart delay, ms; it doubles with every failure in a row, up to `max_backoff_ms`.
    #[serde(default = "default_backoff_ms")]
    pub backoff_ms: u64,
    #[serde(default = "default_max_backoff_ms")]
    pub max_backoff_ms: u64,
    #[serde(default, rename = "node")]
    pub nodes: Vec<Node>,
}

/// One process to supervise.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Node {
    pub name: String,
    /// A selfother command line (`["actor", "sim", …]`); the launcher adds `--bus BUS`.
    pub run: Option<Vec<String>>,
    /// Any other program and its arguments.
    pub exec: Option<Vec<String>>,
    /// Whether a `run` command is given `--bus BUS` (`false` for `router`, which has none).
    #[serde(default = "yes")]
    pub with_bus: bool,
    /// Start only under `--host HOST`; without a host, only when no `--host` is given.
    pub host: Option<String>,
    /// Restart after a failure (non-zero exit or a signal).
    #[serde(default)]
    pub respawn: bool,
    /// When this node ends and is not restarted, stop every node.
    #[serde(default)]
    pub required: bool,
    #[serde(default)]
    pub env: BTreeMap<String, String>,
}

fn yes() -> bool {
    true
}
fn default_stop_timeout_ms() -> u64 {
    3000
}
fn default_backoff_ms() -> u64 {
    500
}
fn default_max_backoff_ms() -> u64 {
    10_000
}

/// What is wrong with a launch file. The message includes the cause (its fields are not
/// `source`s, so an error chain does not print the cause twice).
#[derive(Debug, thiserror::Error)]
pub enum LaunchFileError {
    #[error("cannot read {path}: {error}")]
    Read { path: String, error: std::io::Error },
    #[error("{path}: {error}")]
    Parse {
        path: String,
        error: Box<toml::de::Error>,
    },
    #[error("{path}: node '{node}': {reason}")]
    Node {
        path: String,
        node: String,
        reason: String,
    },
    #[error("{path}: {error}")]
    Bus { path: String, error: bus::BusError },
}

/// What a node runs: the program and its arguments.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CommandLine {
    pub program: String,
    pub args: Vec<String>,
}

impl LaunchFile {
    /// Reads and checks `path`: known fields only, unique node names, exactly one of `run` and
    /// `exec` per node, and a bus this binary can open.
    pub fn load(path: &Path) -> Result<Self, LaunchFileError> {
        let shown = path.display().to_string();
        Self::parse(&shown, &read(path, &shown)?)
    }

    /// Reads and checks `path` as [`LaunchFile::load`] does, except that its bus may need a
    /// backend this binary was built without (for `selfother graph`, which opens no bus).
    pub fn load_any_bus(path: &Path) -> Result<Self, LaunchFileError> {
        let shown = path.display().to_string();
        let file = Self::parse_nodes(&shown, &read(path, &shown)?)?;
        match bus::check_url(&file.bus) {
            Ok(_) | Err(bus::BusError::NotBuilt { .. }) => Ok(file),
            Err(error) => Err(LaunchFileError::Bus { path: shown, error }),
        }
    }

    /// Parses and checks launch-file text; `path` names it in errors.
    pub fn parse(path: &str, text: &str) -> Result<Self, LaunchFileError> {
        let file = Self::parse_nodes(path, text)?;
        bus::check_url(&file.bus).map_err(|error| LaunchFileError::Bus {
            path: path.to_owned(),
            error,
        })?;
        Ok(file)
    }

    /// Parses launch-file text and checks everything but the bus.
    fn parse_nodes(path: &str, text: &str) -> Result<Self, LaunchFileError> {
        let file: LaunchFile = toml::from_str(text).map_err(|e| LaunchFileError::Parse {
            path: path.to_owned(),
            error: Box::new(e),
        })?;
        let bad = |node: &Node, reason: &str| LaunchFileError::Node {
            path: path.to_owned(),
            node: node.name.clone(),
            reason: reason.to_owned(),
        };
        for (i, node) in file.nodes.iter().enumerate() {
            if node.name.is_empty() || file.nodes[..i].iter().any(|n| n.name == node.name) {
                return Err(bad(node, "node names must be unique and not empty"));
            }
            match (&node.run, &node.exec) {
                (Some(run), None) if !run.is_empty() => {}
                (None, Some(exec)) if !exec.is_empty() => {}
                _ => return Err(bad(node, "give exactly one of `run` and `exec`, not empty")),
            }
        }
        Ok(file)
    }

    /// The nodes to start under `host` (`None`: no `--host` given).
    pub fn nodes_for(&self, host: Option<&str>) -> Vec<&Node> {
        self.nodes
            .iter()
            .filter(|n| n.host.as_deref() == host)
            .collect()
    }
}

fn read(path: &Path, shown: &str) -> Result<String, LaunchFileError> {
    std::fs::read_to_string(path).map_err(|error| LaunchFileError::Read {
        path: shown.to_owned(),
        error,
    })
}

impl Node {
    /// The command line, `selfother` being `exe`.
    pub fn command_line(&self, exe: &str, bus: &str) -> CommandLine {
        match (&self.run, &self.exec) {
            (Some(run), _) => CommandLine {
                program: exe.to_owned(),
                args: run
                    .iter()
                    .cloned()
                    .chain(
                        self.with_bus
                            .then(|| ["--bus".to_owned(), bus.to_owned()])
                            .into_iter()
                            .flatten(),
                    )
                    .collect(),
            },
            (None, Some(exec)) => CommandLine {
                program: exec[0].clone(),
                args: exec[1..].to_vec(),
            },
            (None, None) => unreachable!("checked by LaunchFile::parse"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = r#"
        bus = "inproc"
        [[node]]
        name = "sim"
        run = ["actor", "sim", "--scene", "mirror"]
        host = "robot"
        respawn = true
        required = true
        env = { A = "1" }
        [[node]]
        name = "echo"
        exec = ["echo", "hi"]
        [[node]]
        name = "router"
        run = ["router"]
        with_bus = false
    "#;

    #[test]
    fn parses_and_filters_by_host() {
        let f = LaunchFile::parse("t.toml", OK).unwrap();
        assert_eq!(f.stop_timeout_ms, 3000);
        assert_eq!(f.nodes.len(), 3);
        assert_eq!(f.nodes_for(Some("robot"))[0].name, "sim");
        assert_eq!(f.nodes_for(None)[0].name, "echo");
        assert_eq!(f.nodes[2].command_line("s", "zenoh").args, ["router"]);
        assert!(f.nodes_for(Some("other")).is_empty());
        let c = f.nodes[0].command_line("/bin/selfother", "inproc");
        assert_eq!(c.program, "/bin/selfother");
        assert_eq!(
            c.args,
            ["actor", "sim", "--scene", "mirror", "--bus", "inproc"]
        );
        let e = f.nodes[1].command_line("/bin/selfother", "inproc");
        assert_eq!(
            (e.program.as_str(), e.args.as_slice()),
            ("echo", &["hi".to_owned()][..])
        );
    }

    #[test]
    fn the_launch_files_in_the_repository_parse_and_their_commands_are_valid() {
        use clap::Parser;
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/launch");
        let mut checked = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension() != Some("toml".as_ref()) {
                continue;
            }
            // Their buses may need backends this build lacks (LCM, Zenoh): not checked here.
            let f = LaunchFile::load_any_bus(&path).unwrap_or_else(|e| panic!("{e}"));
            for n in f.nodes.iter().filter(|n| n.run.is_some()) {
                let c = n.command_line("selfother", &f.bus);
                let argv = std::iter::once("selfother".to_owned()).chain(c.args.clone());
                if let Err(e) = crate::Cli::try_parse_from(argv) {
                    panic!("{}: node {}: {e}", path.display(), n.name);
                }
                checked += 1;
            }
        }
        assert!(checked >= 10, "{checked} run lines checked");
    }

    #[test]
    fn errors_name_the_file_and_the_problem() {
        let e = |t: &str| LaunchFile::parse("bad.toml", t).unwrap_err().to_string();
        assert!(e("bus = \"inproc\"\nfoo = 1").contains("unknown field `foo`"));
        let both = "bus = \"inproc\"\n[[node]]\nname = \"a\"\nrun = [\"x\"]\nexec = [\"y\"]";
        assert!(
            e(both).contains("node 'a': give exactly one"),
            "{}",
            e(both)
        );
        let twice = "bus = \"inproc\"\n[[node]]\nname = \"a\"\nrun = [\"x\"]\n[[node]]\nname = \"a\"\nrun = [\"x\"]";
        assert!(e(twice).contains("unique"));
        assert!(e("bus = \"tcp://x\"").contains("bad bus URL"));
        let zenoh = LaunchFile::parse("z.toml", "bus = \"zenoh\"");
        if cfg!(feature = "zenoh") {
            assert!(zenoh.is_ok());
        } else {
            assert!(e("bus = \"zenoh\"").contains("rebuild with `--features zenoh`"));
        }
    }
}
