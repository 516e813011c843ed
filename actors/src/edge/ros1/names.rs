//! ROS 1 names as every ROS tool takes them: the master from `ROS_MASTER_URI`, the namespace
//! from `ROS_NAMESPACE`, and the special arguments roslaunch and users append —
//! `__name:=`, `__ns:=`, `__log:=`, `__master:=`, `__ip:=`, `__hostname:=` and remappings
//! `from:=to`. Pure: the environment is passed in.

use std::collections::BTreeMap;

/// Where and as whom a node meets the ROS graph.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RosNames {
    /// `http://HOST:PORT` of the ROS master.
    pub master_uri: String,
    /// The node's resolved name (`/ns/name`).
    pub node: String,
    /// The namespace relative names resolve in (`/` or `/ns/`).
    pub namespace: String,
    /// `__ip:=` / `__hostname:=`, to be set as `ROS_IP` / `ROS_HOSTNAME` (roslibrust reads
    /// those).
    pub ip: Option<String>,
    pub hostname: Option<String>,
    /// Resolved `from` -> resolved `to`.
    remaps: BTreeMap<String, String>,
}

/// A special argument that is not understood.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("ROS argument '{0}' is not NAME:=VALUE")]
pub struct RosArgError(pub String);

impl RosNames {
    /// Names for node `default_name` from `args` (the `X:=Y` arguments) and the environment
    /// variables `env` gives (`ROS_MASTER_URI`, `ROS_NAMESPACE`).
    pub fn new(
        default_name: &str,
        args: &[String],
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<Self, RosArgError> {
        let mut master_uri = env("ROS_MASTER_URI")
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| "http://localhost:11311".into());
        let mut namespace = env("ROS_NAMESPACE").unwrap_or_default();
        let mut name = default_name.to_owned();
        let (mut ip, mut hostname) = (None, None);
        let mut remaps = Vec::new();
        for arg in args {
            let (key, value) = arg
                .split_once(":=")
                .ok_or_else(|| RosArgError(arg.clone()))?;
            match key {
                "__name" => name = value.to_owned(),
                "__ns" => namespace = value.to_owned(),
                "__master" => master_uri = value.to_owned(),
                "__ip" => ip = Some(value.to_owned()),
                "__hostname" => hostname = Some(value.to_owned()),
                // roslaunch's log file: we log to stderr, which roslaunch captures.
                "__log" => {}
                k if k.starts_with("__") => return Err(RosArgError(arg.clone())),
                _ => remaps.push((key.to_owned(), value.to_owned())),
            }
        }
        let namespace = format!("/{}/", namespace.trim_matches('/')).replace("//", "/");
        let mut names = Self {
            master_uri,
            node: String::new(),
            namespace,
            ip,
            hostname,
            remaps: BTreeMap::new(),
        };
        names.node = names.resolve_plain(&name);
        names.remaps = remaps
            .iter()
            .map(|(f, t)| (names.resolve_plain(f), names.resolve_plain(t)))
            .collect();
        Ok(names)
    }

    fn resolve_plain(&self, name: &str) -> String {
        if name.starts_with('/') {
            name.to_owned()
        } else {
            format!("{}{}", self.namespace, name.trim_start_matches('~'))
        }
    }

    /// A topic name as this node sees it: relative names in the namespace, then remapped.
    pub fn topic(&self, name: &str) -> String {
        let resolved = self.resolve_plain(name);
        self.remaps.get(&resolved).cloned().unwrap_or(resolved)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn defaults_and_environment() {
        let n = RosNames::new("ros1_bridge", &[], |_| None).unwrap();
        assert_eq!(n.master_uri, "http://localhost:11311");
        assert_eq!(n.node, "/ros1_bridge");
        assert_eq!(n.topic("joint_states"), "/joint_states");
        assert_eq!(n.topic("/xtion/rgb/image_raw"), "/xtion/rgb/image_raw");
        let env = |k: &str| match k {
            "ROS_MASTER_URI" => Some("http://robot:11311".to_owned()),
            "ROS_NAMESPACE" => Some("tiago".to_owned()),
            _ => None,
        };
        let n = RosNames::new("ros1_bridge", &[], env).unwrap();
        assert_eq!(n.master_uri, "http://robot:11311");
        assert_eq!(n.node, "/tiago/ros1_bridge");
        assert_eq!(n.topic("joint_states"), "/tiago/joint_states");
        assert_eq!(n.topic("/joint_states"), "/joint_states");
    }

    #[test]
    fn roslaunch_arguments_and_remaps() {
        let n = RosNames::new(
            "ros1_bridge",
            &args(&[
                "joint_states:=/robot/joint_states",
                "__name:=bridge",
                "__log:=/root/.ros/log/x/bridge-1.log",
                "__ns:=/lab/",
                "__ip:=198.18.0.2",
            ]),
            |_| None,
        )
        .unwrap();
        assert_eq!(n.node, "/lab/bridge");
        assert_eq!(n.topic("joint_states"), "/robot/joint_states");
        assert_eq!(n.topic("xtion/rgb/image_raw"), "/lab/xtion/rgb/image_raw");
        assert_eq!(n.ip.as_deref(), Some("198.18.0.2"));
        assert_eq!(
            RosNames::new("b", &args(&["oops"]), |_| None),
            Err(RosArgError("oops".into()))
        );
        assert!(RosNames::new("b", &args(&["__nonsense:=1"]), |_| None).is_err());
    }
}
