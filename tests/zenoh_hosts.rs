//! The system over Zenoh on several hosts, for real: three network namespaces of the test's
//! own (`hub`, `robot`, `workstation`; veth links, 198.18.0.0/24, no default route, the robot
//! and the workstation unable to reach each other), each running `selfother launch
//! launch/pipeline-zenoh.toml --host NAME` with `--bus` naming the router's address that host
//! reaches. The mirror trial ends "self" and the other robot "other"; the log recorded on the
//! hub, replayed on one machine through fresh actors, gives its `SELF_EVIDENCE` bit for bit.
//!
//! Needs root (namespaces): elsewhere each test says so and passes without running.

#![cfg(feature = "zenoh")]

mod support;

use std::path::{Path, PathBuf};
use std::time::Duration;

use lcmtypes::selfother::SelfEvidence;
use lcmtypes::Message;
use support::netns::Hosts;
use support::Proc;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/launch/pipeline-zenoh.toml");
const LEAVES: [&str; 2] = ["robot", "workstation"];

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The three hosts, or `None` (with the reason printed) where the kernel refuses.
fn hosts(tag: &str) -> Option<Hosts> {
    match Hosts::star(tag, "hub", &LEAVES) {
        Ok(h) => Some(h),
        Err(e) => {
            eprintln!("SKIPPED: this test needs network namespaces, which were refused here: {e}");
            None
        }
    }
}

/// The router's address as `leaf` reaches it.
fn router_url(hosts: &Hosts, leaf: &str) -> String {
    format!("zenoh://{}:7447", hosts.hub_addr(leaf))
}

fn last_verdict(evidence: &[Vec<u8>]) -> SelfEvidence {
    SelfEvidence::decode(evidence.last().expect("some SELF_EVIDENCE")).unwrap()
}

/// One trial of `scene` over the three hosts, recorded on the hub to `out/run.lcm`.
fn trial(hosts: &Hosts, scene: &str, out: &Path) {
    let out_arg = out.to_str().unwrap();
    let mut hub = hosts.selfother("hub", &["launch", FILE, "--host", "hub", "--out", out_arg]);
    assert!(
        hub.until("recording", Duration::from_secs(60)),
        "the hub's recorder never started:\n{}",
        hub.text()
    );
    let ws_bus = router_url(hosts, "workstation");
    let mut ws = hosts.selfother(
        "workstation",
        &["launch", FILE, "--host", "workstation", "--bus", &ws_bus],
    );
    let robot_bus = router_url(hosts, "robot");
    let mut robot = hosts.selfother(
        "robot",
        &[
            "launch", FILE, "--host", "robot", "--bus", &robot_bus, "--scene", scene,
        ],
    );
    let status = robot.wait(Duration::from_secs(600));
    assert!(status.success(), "robot: {status}\n{}", robot.text());
    assert!(ws.interrupt().success(), "workstation:\n{}", ws.text());
    assert!(hub.interrupt().success(), "hub:\n{}", hub.text());
}

#[test]
fn three_hosts_decide_and_the_hub_log_replays_bit_for_bit_on_one_machine() {
    let Some(hosts) = hosts("a") else { return };
    // The robot and the workstation reach only the hub.
    assert!(hosts.routes("robot", &hosts.hub_addr("robot")));
    assert!(!hosts.routes("robot", &hosts.addr("workstation")));
    assert!(!hosts.routes("workstation", &hosts.addr("robot")));

    let d = dir("zenoh_hosts");
    let mirror = d.join("mirror");
    trial(&hosts, "mirror", &mirror);
    let live = support::logged(&mirror.join("run.lcm"), "SELF_EVIDENCE");
    let e = last_verdict(&live);
    assert_eq!(
        e.verdict,
        SelfEvidence::VERDICT_SELF,
        "mirror: {}",
        e.reason
    );

    let robot = d.join("robot");
    trial(&hosts, "robot", &robot);
    let e = last_verdict(&support::logged(&robot.join("run.lcm"), "SELF_EVIDENCE"));
    assert_eq!(
        e.verdict,
        SelfEvidence::VERDICT_OTHER,
        "robot: {}",
        e.reason
    );
    drop(hosts);

    // The mirror's camera and joints, replayed on this machine through a router on loopback
    // and fresh actors, as the workstation's and the robot's ran them.
    let endpoint = format!("tcp/127.0.0.1:{}", support::port());
    // Every frame is to arrive: frames wait when the link is busy instead of being dropped.
    let bus = format!(
        "zenoh://{}?frames=block",
        endpoint.trim_start_matches("tcp/")
    );
    let _router = Proc::selfother("router", &["router", "--listen", &endpoint], &[]);
    let replayed = d.join("replayed.lcm");
    support::replay_through_actors(&bus, &mirror.join("run.lcm"), &replayed, &live);
}
