//! `selfother bridge` between LCM udpm and Zenoh, as processes on loopback: what is published
//! on either side reaches the other once (no echo loop), small messages, fragmented ones and
//! 921,600-byte frames alike, and a log recorded on one side equals a log recorded on the
//! other, channel by channel, message for message.

#![cfg(all(feature = "lcm", feature = "zenoh"))]

mod support;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use bus::{Bus, LcmBus, ZenohBus};
use eventlog::{Item, LogReader};
use support::Proc;

/// Every channel's payloads in a log, in order.
fn by_channel(path: &Path) -> BTreeMap<String, Vec<Vec<u8>>> {
    let mut r = LogReader::open(path).unwrap();
    let mut out: BTreeMap<String, Vec<Vec<u8>>> = BTreeMap::new();
    while let Some(item) = r.next_item().unwrap() {
        if let Item::Event { event, .. } = item {
            out.entry(event.channel).or_default().push(event.data);
        }
    }
    out
}

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn both_sides_see_the_same_messages_once_and_their_logs_are_equal() {
    let d = dir("zenoh_bridge");
    let lcm_url = support::lcm_url(support::port());
    let endpoint = format!("127.0.0.1:{}", support::port());
    let zenoh_url = format!("zenoh://{endpoint}");
    let _router = Proc::selfother(
        "router",
        &["router", "--listen", &format!("tcp/{endpoint}")],
        &[],
    );
    let (lcm_log, zenoh_log) = (d.join("lcm.lcm"), d.join("zenoh.lcm"));
    let mut recorders: Vec<Proc> = [(&lcm_url, &lcm_log), (&zenoh_url, &zenoh_log)]
        .iter()
        .map(|(bus, log)| {
            Proc::selfother(
                "record",
                &["record", "--bus", bus, "-o", log.to_str().unwrap()],
                &[],
            )
        })
        .collect();
    for r in &recorders {
        assert!(
            r.until("recording", Duration::from_secs(60)),
            "{}",
            r.text()
        );
    }
    let mut bridge = Proc::selfother(
        "bridge",
        &["bridge", "--from", &lcm_url, "--to", &zenoh_url],
        &[],
    );
    assert!(
        bridge.until("[bridge]", Duration::from_secs(60)),
        "{}",
        bridge.text()
    );

    let lcm = LcmBus::open(&lcm_url).unwrap();
    let zenoh = ZenohBus::open(&zenoh_url).unwrap();
    for channel in ["L_SMALL", "L_BIG", "CAMERA_RGB"] {
        // The bridge's Zenoh session listens (it subscribed before printing).
        assert!(lcm
            .wait_for_subscribers(channel, Duration::from_secs(10))
            .unwrap());
    }
    assert!(zenoh
        .wait_for_subscribers("Z_SMALL", Duration::from_secs(10))
        .unwrap());
    let mut frame = vec![7u8; 921_600];
    for i in 0..50u8 {
        lcm.publish("L_SMALL", &[i; 40]).unwrap();
        zenoh.publish("Z_SMALL", &[i; 40]).unwrap();
        if i % 5 == 0 {
            lcm.publish("L_BIG", &vec![i; 70_000]).unwrap();
        }
        if i % 10 == 0 {
            frame[0] = i;
            lcm.publish("CAMERA_RGB", &frame).unwrap();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    // The bridge's heartbeat, a second or two of them, on both sides.
    std::thread::sleep(Duration::from_secs(2));
    assert!(bridge.interrupt().success(), "{}", bridge.text());
    for r in &mut recorders {
        assert!(r.interrupt().success(), "{}", r.text());
    }

    let (mut on_lcm, on_zenoh) = (by_channel(&lcm_log), by_channel(&zenoh_log));
    // liblcm's probe of its own socket, sent by the LCM recorder before the bridge started.
    on_lcm.remove("LCM_SELF_TEST");
    let count = |log: &BTreeMap<String, Vec<Vec<u8>>>, c: &str| log.get(c).map_or(0, Vec::len);
    for (channel, n) in [
        ("L_SMALL", 50),
        ("Z_SMALL", 50),
        ("L_BIG", 10),
        ("CAMERA_RGB", 5),
    ] {
        assert_eq!(count(&on_lcm, channel), n, "{channel} on LCM");
        assert_eq!(count(&on_zenoh, channel), n, "{channel} on Zenoh");
    }
    assert!(
        count(&on_lcm, "ACTOR_STATUS") >= 1,
        "the bridge's heartbeat"
    );
    assert!(
        on_lcm == on_zenoh,
        "the two logs differ: {:?} vs {:?}",
        on_lcm.iter().map(|(c, m)| (c, m.len())).collect::<Vec<_>>(),
        on_zenoh
            .iter()
            .map(|(c, m)| (c, m.len()))
            .collect::<Vec<_>>()
    );
    let text = bridge.text();
    let summary = text
        .lines()
        .find(|l| l.contains("[bridge] stopped"))
        .unwrap_or_else(|| panic!("no summary:\n{text}"));
    // Each side also echoes the bridge's own heartbeats: echoes are at least the other way's.
    let (forward, back) = summary
        .split_once("; ")
        .unwrap_or_else(|| panic!("{summary}"));
    assert!(forward.contains("-> zenoh://"), "{summary}");
    for (line, forwarded) in [(forward, 65), (back, 50)] {
        let n = |what: &str| -> u64 {
            let tail = &line[line.find(what).unwrap_or_else(|| panic!("{line}")) + what.len()..];
            tail.split(|c: char| !c.is_ascii_digit())
                .next()
                .unwrap()
                .parse()
                .unwrap()
        };
        assert_eq!(n("forwarded "), forwarded, "{summary}");
        assert!(n("echoes ") >= 115 - forwarded, "{summary}");
        assert_eq!(n("dropped "), 0, "{summary}");
    }
}
