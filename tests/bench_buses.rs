//! `selfother bench buses --quick` prints a row for every bus and payload, the throughput
//! table and the three goal lines (their values are reported, not asserted: these
//! machines are shared and noisy).

#![cfg(all(feature = "lcm", feature = "zenoh"))]

mod support;

#[test]
fn the_table_has_every_bus_payload_and_goal() {
    let port = support::port();
    // Four ports from here: support::port() hands out consecutive ones, so take three more.
    for _ in 0..3 {
        support::port();
    }
    let out = support::run_selfother(&[
        "bench",
        "buses",
        "--quick",
        "--messages",
        "40",
        "--port",
        &port.to_string(),
        "--log",
        "warn",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let buses = [
        "inproc",
        "lcm udpm",
        "zenoh (2 clients, router)",
        "zenoh (2 peers, direct)",
        "udpm -> bridge -> zenoh",
    ];
    for bus in buses {
        for payload in ["JOINT_STATE (316 B)", "CAMERA_RGB (921,600 B)"] {
            assert!(
                text.lines()
                    .any(|l| l.starts_with(bus) && l.contains(payload)),
                "no row {bus} / {payload}:\n{text}"
            );
        }
        assert!(
            text.lines()
                .any(|l| l.starts_with(bus) && l.contains(" of 90")),
            "no 30 Hz count for {bus}:\n{text}"
        );
    }
    for goal in [
        "within 2x of LCM udpm latency",
        "30 Hz frames with zero loss over Zenoh",
        "the bridge adds < 1 ms p50",
    ] {
        assert!(text.contains(goal), "no goal line {goal:?}:\n{text}");
    }
}
