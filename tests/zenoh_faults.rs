//! Faults across hosts, over Zenoh: three network namespaces as in `tests/zenoh_hosts.rs`;
//! during one mirror trial the robot's link is cut for three seconds (`ip link set … down`),
//! the hub's router is killed (the launcher restarts it; every client finds it again) and the
//! robot's perception process is killed (restarted). The run reports each fault — frames the
//! simulator waited for in vain, the restarts — decides nevertheless, and nothing panics.
//!
//! Needs root (namespaces): elsewhere the test says so and passes without running.

#![cfg(feature = "zenoh")]

mod support;

use std::path::{Path, PathBuf};
use std::time::Duration;

use lcmtypes::selfother::SelfEvidence;
use lcmtypes::Message;
use support::netns::Hosts;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/launch/pipeline-zenoh.toml");

fn last_evidence(log: &Path) -> SelfEvidence {
    let all = support::logged(log, "SELF_EVIDENCE");
    SelfEvidence::decode(all.last().expect("some SELF_EVIDENCE")).unwrap()
}

fn kill(pid: u32) {
    // SAFETY: kill(2) on a process this test's launcher started (found among its children).
    unsafe {
        libc::kill(pid as libc::pid_t, libc::SIGKILL);
    }
}

#[test]
fn a_cut_link_a_killed_router_and_a_killed_actor_are_reported_and_the_mirror_still_decides() {
    let hosts = match Hosts::star("f", "hub", &["robot", "workstation"]) {
        Ok(h) => h,
        Err(e) => {
            eprintln!("SKIPPED: this test needs network namespaces, which were refused here: {e}");
            return;
        }
    };
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("zenoh_faults");
    let _ = std::fs::remove_dir_all(&out);
    let mut hub = hosts.selfother(
        "hub",
        &[
            "launch",
            FILE,
            "--host",
            "hub",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(
        hub.until("recording", Duration::from_secs(60)),
        "{}",
        hub.text()
    );
    let bus = |leaf: &str| format!("zenoh://{}:7447", hosts.hub_addr(leaf));
    let ws_bus = bus("workstation");
    let mut ws = hosts.selfother(
        "workstation",
        &["launch", FILE, "--host", "workstation", "--bus", &ws_bus],
    );
    let robot_bus = bus("robot");
    let mut robot = hosts.selfother(
        "robot",
        &[
            "launch", FILE, "--host", "robot", "--bus", &robot_bus, "--scene", "mirror",
        ],
    );
    // The trial is under way once the simulator has its actors.
    assert!(
        robot.until("[sim] sim: scene mirror", Duration::from_secs(60)),
        "{}",
        robot.text()
    );
    std::thread::sleep(Duration::from_secs(4));

    hosts.set_link("robot", false);
    std::thread::sleep(Duration::from_secs(3));
    hosts.set_link("robot", true);
    std::thread::sleep(Duration::from_secs(2));

    let router = hub.child_running("router").expect("the router process");
    kill(router);
    std::thread::sleep(Duration::from_secs(2));
    let perception = robot
        .child_running("perception")
        .expect("the perception process");
    kill(perception);

    let status = robot.wait(Duration::from_secs(600));
    let robot_text = robot.text();
    assert!(status.success(), "robot: {status}\n{robot_text}");
    assert!(ws.interrupt().success(), "workstation:\n{}", ws.text());
    assert!(hub.interrupt().success(), "hub:\n{}", hub.text());
    let hub_text = hub.text();
    for (what, text) in [
        ("robot", &robot_text),
        ("hub", &hub_text),
        ("workstation", &ws.text()),
    ] {
        assert!(!text.contains("panicked"), "{what} panicked:\n{text}");
    }
    // Reported: the restarts, and the frames nobody answered while the link was down.
    assert!(hub_text.contains("router exited"), "{hub_text}");
    assert!(robot_text.contains("perception exited"), "{robot_text}");
    let unanswered: u64 = robot_text
        .lines()
        .find_map(|l| l.split("frames unanswered ").nth(1))
        .and_then(|n| n.split(|c: char| !c.is_ascii_digit()).next()?.parse().ok())
        .unwrap_or_else(|| panic!("no simulator summary:\n{robot_text}"));
    assert!(unanswered > 0, "the cut went unreported:\n{robot_text}");
    let e = last_evidence(&out.join("run.lcm"));
    assert_eq!(
        e.verdict,
        SelfEvidence::VERDICT_SELF,
        "{}\n{robot_text}",
        e.reason
    );
    eprintln!(
        "decided \"self\" ({}) with {unanswered} frames unanswered",
        e.reason
    );
}
