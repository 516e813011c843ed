//! `zenoh…` bus URLs and the Zenoh configuration they stand for.
//!
//! ```text
//! zenoh                                      client of a router on this machine (tcp/127.0.0.1:7447)
//! zenoh://198.18.0.1:7447                    client of the router at that address (tcp)
//! zenoh://tls/hub.lan:7447?config=tls.json5  client over TLS, keys and certificates from the file
//! zenoh://?mode=client&connect=tcp/HOST:7447&connect=tcp/HOST2:7447
//! zenoh://?mode=peer&listen=tcp/0.0.0.0:7447 a peer others connect to
//! zenoh://?config=FILE.json5&robot=tiago-2   everything from a Zenoh config file, another robot
//! zenoh://127.0.0.1:7447?frames=block        camera frames wait under congestion (replays)
//! ```
//!
//! Query options: `mode` (`client` | `peer` | `router`; `client` unless something is to be
//! listened on), `connect` and `listen` (Zenoh endpoints, repeatable or comma-separated),
//! `config` (a Zenoh JSON5 file read first; the URL's options override it), `robot` (the
//! key's robot name, [`DEFAULT_ROBOT`] by default) and `scouting=multicast` (Zenoh's multicast
//! discovery, off unless asked) and `frames` (`drop`, the default, or `block`: what this bus's
//! camera frames do when the link's queue is full, [`FrameCongestion`]). A client given nowhere to connect connects to
//! [`DEFAULT_ROUTER`], where `selfother router` listens by default.

use std::path::{Path, PathBuf};

use super::qos::FrameCongestion;
use crate::BusError;

/// The robot name in keys when the URL gives none.
pub const DEFAULT_ROBOT: &str = "tiago";

/// The endpoint a client connects to when the URL names none: `selfother router`'s default.
pub const DEFAULT_ROUTER: &str = "tcp/127.0.0.1:7447";

/// A Zenoh session's role (Zenoh's `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Talks only to a router (or a listening peer) it connects to.
    Client,
    /// Talks to the peers and routers it connects to or that connect to it.
    Peer,
    /// Routes between clients and peers.
    Router,
}

impl Mode {
    fn parse(url: &str, value: &str) -> Result<Self, BusError> {
        match value {
            "client" => Ok(Self::Client),
            "peer" => Ok(Self::Peer),
            "router" => Ok(Self::Router),
            _ => Err(bad(url, "mode must be client, peer or router")),
        }
    }

    /// The word Zenoh's configuration uses.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Client => "client",
            Self::Peer => "peer",
            Self::Router => "router",
        }
    }
}

/// What a `zenoh…` URL asks for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ZenohUrl {
    /// The session's role.
    pub mode: Mode,
    /// Endpoints to connect to (`tcp/HOST:PORT`, `tls/HOST:PORT`).
    pub connect: Vec<String>,
    /// Endpoints to listen on.
    pub listen: Vec<String>,
    /// A Zenoh JSON5 configuration file, read before the options above are applied.
    pub config: Option<PathBuf>,
    /// The robot name: keys are `selfother/<robot>/<CHANNEL>`.
    pub robot: String,
    /// Whether Zenoh's multicast scouting is on.
    pub multicast_scouting: bool,
    /// What this bus's camera frames do when the link's queue is full.
    pub frames: FrameCongestion,
}

fn bad(url: &str, reason: &str) -> BusError {
    BusError::BadUrl {
        url: url.to_owned(),
        reason: reason.to_owned(),
    }
}

/// Zenoh endpoints start with a protocol this build has (`tcp/…`, `tls/…`).
fn check_endpoint(url: &str, endpoint: &str) -> Result<(), BusError> {
    let ok = ["tcp/", "tls/"]
        .iter()
        .any(|p| endpoint.strip_prefix(p).is_some_and(|a| a.contains(':')));
    if ok {
        Ok(())
    } else {
        Err(bad(
            url,
            &format!(
                "endpoint '{endpoint}' is not tcp/HOST:PORT or tls/HOST:PORT (the only \
                 Zenoh links this build has)"
            ),
        ))
    }
}

impl ZenohUrl {
    /// Parses what follows `zenoh://` (`rest`, maybe empty) of `url`.
    pub fn parse(url: &str, rest: &str) -> Result<Self, BusError> {
        let (target, query) = rest.split_once('?').unwrap_or((rest, ""));
        let mut mode = None;
        let mut connect = Vec::new();
        let mut listen = Vec::new();
        let mut config = None;
        let mut robot = DEFAULT_ROBOT.to_owned();
        let mut multicast_scouting = false;
        let mut frames = FrameCongestion::default();
        if !target.is_empty() {
            // `zenoh://HOST:PORT` (tcp) or `zenoh://tls/HOST:PORT`.
            let endpoint = if target.contains('/') {
                target.to_owned()
            } else {
                format!("tcp/{target}")
            };
            check_endpoint(url, &endpoint)?;
            connect.push(endpoint);
        }
        for kv in query.split('&').filter(|kv| !kv.is_empty()) {
            let (key, value) = kv
                .split_once('=')
                .ok_or_else(|| bad(url, &format!("option '{kv}' has no '=value'")))?;
            match key {
                "mode" => mode = Some(Mode::parse(url, value)?),
                "connect" | "listen" => {
                    for endpoint in value.split(',').filter(|e| !e.is_empty()) {
                        check_endpoint(url, endpoint)?;
                        let list = if key == "connect" {
                            &mut connect
                        } else {
                            &mut listen
                        };
                        list.push(endpoint.to_owned());
                    }
                }
                "config" => config = Some(PathBuf::from(value)),
                "robot" => {
                    let valid = !value.is_empty()
                        && value
                            .chars()
                            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
                    if !valid {
                        return Err(bad(
                            url,
                            "robot must be a non-empty name of letters, digits, '-', '_', '.'",
                        ));
                    }
                    robot = value.to_owned();
                }
                "scouting" => match value {
                    "multicast" => multicast_scouting = true,
                    "off" => multicast_scouting = false,
                    _ => return Err(bad(url, "scouting must be multicast or off")),
                },
                "frames" => match value {
                    "drop" => frames = FrameCongestion::Drop,
                    "block" => frames = FrameCongestion::Block,
                    _ => return Err(bad(url, "frames must be drop or block")),
                },
                _ => {
                    return Err(bad(
                        url,
                        &format!(
                            "unknown option '{key}' (zenoh URLs take mode, connect, listen, \
                             config, robot, scouting, frames)"
                        ),
                    ))
                }
            }
        }
        let mode = mode.unwrap_or(if listen.is_empty() {
            Mode::Client
        } else {
            Mode::Peer
        });
        if mode == Mode::Client && !listen.is_empty() {
            return Err(bad(
                url,
                "a client does not listen: use mode=peer to listen",
            ));
        }
        if mode == Mode::Client && connect.is_empty() && config.is_none() {
            connect.push(DEFAULT_ROUTER.to_owned());
        }
        Ok(Self {
            mode,
            connect,
            listen,
            config,
            robot,
            multicast_scouting,
            frames,
        })
    }

    /// A router's session ([`super::Router`]): listening on `listen`, the rest from the Zenoh
    /// JSON5 file `config`, no multicast scouting.
    pub(super) fn router(listen: &[String], config: Option<&Path>) -> Self {
        Self {
            mode: Mode::Router,
            connect: Vec::new(),
            listen: listen.to_vec(),
            config: config.map(Path::to_path_buf),
            robot: DEFAULT_ROBOT.to_owned(),
            multicast_scouting: false,
            frames: FrameCongestion::default(),
        }
    }

    /// The key prefix of this robot's channels: `selfother/<robot>`.
    pub fn key_prefix(&self) -> String {
        format!("selfother/{}", self.robot)
    }

    /// The Zenoh configuration: the file (if any), then mode, endpoints and scouting.
    pub fn config(&self, url: &str) -> Result<zenoh::Config, BusError> {
        let open_err = |reason: String| BusError::Open {
            url: url.to_owned(),
            reason,
        };
        let mut config = match &self.config {
            Some(path) => zenoh::Config::from_file(path).map_err(|e| {
                open_err(format!(
                    "cannot read the Zenoh config file {}: {e}",
                    path.display()
                ))
            })?,
            None => zenoh::Config::default(),
        };
        let set = |config: &mut zenoh::Config, key: &str, value: String| {
            config
                .insert_json5(key, &value)
                .map_err(|e| open_err(format!("Zenoh refused {key} = {value}: {e}")))
        };
        set(&mut config, "mode", json_str(self.mode.as_str()))?;
        if !self.connect.is_empty() {
            set(&mut config, "connect/endpoints", json_list(&self.connect))?;
        }
        if !self.listen.is_empty() {
            set(&mut config, "listen/endpoints", json_list(&self.listen))?;
        }
        set(
            &mut config,
            "scouting/multicast/enabled",
            self.multicast_scouting.to_string(),
        )?;
        if self.mode == Mode::Client {
            // A client waits for its router however long it takes, and finds it again after
            // the router restarts, so hosts may start in any order.
            set(&mut config, "connect/timeout_ms", "-1".to_owned())?;
            set(&mut config, "connect/exit_on_failure", "false".to_owned())?;
        }
        Ok(config)
    }
}

fn json_str(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

fn json_list(items: &[String]) -> String {
    let items: Vec<String> = items.iter().map(|s| json_str(s)).collect();
    format!("[{}]", items.join(","))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(rest: &str) -> Result<ZenohUrl, BusError> {
        ZenohUrl::parse(&format!("zenoh://{rest}"), rest)
    }

    #[test]
    fn bare_zenoh_is_a_client_of_the_local_router() {
        let u = parse("").unwrap();
        assert_eq!(u.mode, Mode::Client);
        assert_eq!(u.connect, [DEFAULT_ROUTER]);
        assert!(u.listen.is_empty() && !u.multicast_scouting);
        assert_eq!(u.frames, FrameCongestion::Drop);
        assert_eq!(u.key_prefix(), "selfother/tiago");
    }

    #[test]
    fn host_port_shorthand_and_options() {
        let u = parse("198.18.0.1:7447?robot=tiago-2").unwrap();
        assert_eq!(
            (u.mode, u.connect.as_slice()),
            (Mode::Client, &["tcp/198.18.0.1:7447".to_owned()][..])
        );
        assert_eq!(u.key_prefix(), "selfother/tiago-2");
        let u = parse("127.0.0.1:7447?frames=block").unwrap();
        assert_eq!(u.frames, FrameCongestion::Block);
        let u = parse("tls/hub:7447?config=/etc/z.json5").unwrap();
        assert_eq!(u.connect, ["tls/hub:7447"]);
        assert_eq!(u.config, Some(PathBuf::from("/etc/z.json5")));
        let u =
            parse("?listen=tcp/0.0.0.0:7447&connect=tcp/a:1,tcp/b:2&scouting=multicast").unwrap();
        assert_eq!(u.mode, Mode::Peer);
        assert_eq!(u.listen, ["tcp/0.0.0.0:7447"]);
        assert_eq!(u.connect, ["tcp/a:1", "tcp/b:2"]);
        assert!(u.multicast_scouting);
        assert_eq!(parse("?mode=router").unwrap().mode, Mode::Router);
    }

    #[test]
    fn bad_options_are_named() {
        for (rest, needle) in [
            ("?mode=boss", "mode must be"),
            ("?colour=red", "unknown option 'colour'"),
            ("?connect=udp/a:1", "not tcp/HOST:PORT"),
            ("?connect=tcp/nohost", "not tcp/HOST:PORT"),
            ("?robot=a/b", "robot must be"),
            ("?frames=some", "frames must be drop or block"),
            (
                "?mode=client&listen=tcp/0.0.0.0:1",
                "a client does not listen",
            ),
            ("?mode", "has no '=value'"),
        ] {
            let e = parse(rest).unwrap_err().to_string();
            assert!(e.contains(needle), "{rest}: {e}");
        }
    }

    #[test]
    fn the_config_has_what_the_url_says() {
        let u = parse("?mode=peer&listen=tcp/127.0.0.1:0").unwrap();
        let c = u.config("zenoh://test").unwrap();
        let json = format!("{c}");
        assert!(json.contains("\"peer\""), "{json}");
        assert!(json.contains("tcp/127.0.0.1:0"), "{json}");
        let missing = parse("?config=/nonexistent/z.json5").unwrap();
        let e = missing.config("zenoh://x").unwrap_err().to_string();
        assert!(e.contains("/nonexistent/z.json5"), "{e}");
    }

    #[test]
    fn a_routers_config_is_made_the_same_way() {
        let dir = std::env::temp_dir().join(format!("selfother-zenoh-url-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("router.json5");
        std::fs::write(&file, "{ scouting: { multicast: { enabled: true } } }").unwrap();
        let c = ZenohUrl::router(&["tcp/127.0.0.1:0".to_owned()], Some(&file))
            .config("router")
            .unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let get = |key| c.get_json(key).unwrap();
        assert_eq!(get("mode"), "\"router\"");
        assert_eq!(get("listen/endpoints"), "[\"tcp/127.0.0.1:0\"]");
        assert_eq!(
            get("scouting/multicast/enabled"),
            "false",
            "off, as for a URL"
        );
    }
}
