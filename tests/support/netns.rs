//! Several hosts on one machine: network namespaces of the test's own, linked in a star by
//! veth pairs, addresses from the benchmarking range 198.18.0.0/24, no default route. Leaf
//! `i` (from 0) and the hub share the /30 `198.18.0.4i/30`: the hub is `.4i+1`, the leaf
//! `.4i+2`; leaves cannot reach each other (no routes, no forwarding). Names carry the test
//! process's id and a tag, so parallel tests and runs never share one. Dropping the
//! [`Hosts`] deletes the namespaces (and with them the veths).

use std::process::Command;
use std::sync::atomic::{AtomicU32, Ordering};

/// Counts the stars of this process, for unique veth names.
static NEXT_STAR: AtomicU32 = AtomicU32::new(0);

/// The namespaces of one test.
pub struct Hosts {
    hub: String,
    leaves: Vec<String>,
    /// Namespace names, created so far.
    created: Vec<String>,
    tag: String,
    /// The start of this star's veth names, unique in this process.
    veth_base: String,
}

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("cannot run ip: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {} failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

impl Hosts {
    /// A hub linked to each leaf. `Err` says why the kernel refused (then skip the test).
    pub fn star(tag: &str, hub: &str, leaves: &[&str]) -> Result<Self, String> {
        let mut hosts = Self {
            hub: hub.to_owned(),
            leaves: leaves.iter().map(|l| l.to_string()).collect(),
            created: Vec::new(),
            tag: format!("{}{tag}", std::process::id()),
            veth_base: format!(
                "v{}s{}",
                std::process::id() % 100_000,
                NEXT_STAR.fetch_add(1, Ordering::Relaxed)
            ),
        };
        for host in std::iter::once(hub).chain(leaves.iter().copied()) {
            let ns = hosts.ns(host);
            ip(&["netns", "add", &ns])?;
            hosts.created.push(ns.clone());
            ip(&["-n", &ns, "link", "set", "lo", "up"])?;
        }
        for (i, leaf) in leaves.iter().enumerate() {
            let (h, l) = (hosts.veth(i, 'h'), hosts.veth(i, 'l'));
            ip(&[
                "link",
                "add",
                &h,
                "netns",
                &hosts.ns(hub),
                "type",
                "veth",
                "peer",
                "name",
                &l,
                "netns",
                &hosts.ns(leaf),
            ])?;
            for (ns, dev, addr) in [
                (hosts.ns(hub), &h, hosts.hub_addr(leaf)),
                (hosts.ns(leaf), &l, hosts.addr(leaf)),
            ] {
                ip(&["-n", &ns, "addr", "add", &format!("{addr}/30"), "dev", dev])?;
                ip(&["-n", &ns, "link", "set", dev, "up"])?;
            }
        }
        Ok(hosts)
    }

    /// The namespace of `host`.
    pub fn ns(&self, host: &str) -> String {
        format!("so{}-{host}", self.tag)
    }

    fn index(&self, leaf: &str) -> usize {
        self.leaves
            .iter()
            .position(|l| l == leaf)
            .unwrap_or_else(|| panic!("{leaf} is not a leaf of this star"))
    }

    /// The veth end of leaf `i`'s link in the hub (`'h'`) or the leaf (`'l'`); ≤ 15 bytes.
    fn veth(&self, i: usize, end: char) -> String {
        format!("{}{end}{i}", self.veth_base)
    }

    /// The hub's address on `leaf`'s link: where that leaf reaches the hub.
    pub fn hub_addr(&self, leaf: &str) -> String {
        format!("198.18.0.{}", 4 * self.index(leaf) + 1)
    }

    /// `leaf`'s address.
    pub fn addr(&self, leaf: &str) -> String {
        format!("198.18.0.{}", 4 * self.index(leaf) + 2)
    }

    /// The argv prefix (of `ip`) that runs a program in `host`'s namespace.
    fn exec_in(&self, host: &str) -> Vec<String> {
        ["netns", "exec"]
            .iter()
            .map(|s| s.to_string())
            .chain([self.ns(host)])
            .collect()
    }

    /// `selfother ARGS` (the binary under test) in `host`'s namespace, logging warnings.
    pub fn selfother(&self, host: &str, args: &[&str]) -> super::Proc {
        let mut argv = self.exec_in(host);
        argv.push(env!("CARGO_BIN_EXE_selfother").to_owned());
        argv.extend(args.iter().map(|a| a.to_string()));
        let argv: Vec<&str> = argv.iter().map(String::as_str).collect();
        super::Proc::spawn(
            host,
            "ip",
            &argv,
            &[("SELFOTHER_LOG".into(), "warn".into())],
        )
    }

    /// Cuts (`up == false`) or restores `leaf`'s link, at the hub's end.
    pub fn set_link(&self, leaf: &str, up: bool) {
        let dev = self.veth(self.index(leaf), 'h');
        let state = if up { "up" } else { "down" };
        ip(&["-n", &self.ns(&self.hub), "link", "set", &dev, state]).unwrap();
    }

    /// Whether `from` has a route to `to_addr` (the kernel's answer to `ip route get`).
    pub fn routes(&self, from: &str, to_addr: &str) -> bool {
        ip(&["-n", &self.ns(from), "route", "get", to_addr]).is_ok()
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        for ns in &self.created {
            if let Err(e) = ip(&["netns", "del", ns]) {
                eprintln!("could not remove namespace {ns}: {e}");
            }
        }
    }
}
