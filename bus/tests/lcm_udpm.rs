//! The LCM backend against the real liblcm: udpm between two buses of one process and
//! between processes, memq, `file://` logs, and the errors bad input gets.
//!
//! Every udpm test has its own port (7761…) and channel prefix (`LFn_`), so tests running in
//! parallel, or other programs on the usual ports, cannot hear each other. Where UDP may
//! lose a datagram (the 921,600-byte message) the test publishes again until one arrives;
//! waits are generous and never assert on timing.

#![cfg(feature = "lcm")]

use std::process::{Command, Stdio};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use bus::conformance::{self, collect};
use bus::{Bus, BusError, LcmBus, LcmOptions, Received, Subscription};

use bus::conformance::WAIT;

fn udpm(port: u16) -> String {
    format!("udpm://239.255.76.67:{port}?ttl=0")
}

/// A bus whose subscriptions queue without limit, so a burst cannot overflow them while the
/// test machine is busy.
fn unlimited(url: &str) -> LcmBus {
    LcmBus::open_with(url, LcmOptions { queue_capacity: 0 }).unwrap()
}

#[test]
fn udpm_conforms() {
    // The receive buffer holds a whole 921,600-byte frame (subscribe_bytes's check).
    let url = format!("{}&recv_buf_size=4194304", udpm(7761));
    let (a, b) = (unlimited(&url), unlimited(&url));
    assert_eq!(a.url(), url);
    conformance::all(&a, &b, "LF1_");
}

#[test]
fn memq_conforms() {
    let bus = unlimited("memq://");
    conformance::all(&bus, &bus, "");
}

#[test]
fn udpm_carries_a_921600_byte_frame() {
    let url = format!("{}&recv_buf_size=4194304", udpm(7762));
    let (a, b) = (LcmBus::open(&url).unwrap(), LcmBus::open(&url).unwrap());
    let (_sub, rx) = collect(&b, "LF2_FRAME");
    let frame =
        |attempt: u8| -> Vec<u8> { (0..921_600u32).map(|i| (i % 251) as u8 ^ attempt).collect() };
    // UDP may drop a fragment; publish again until one whole frame arrives.
    let mut got = None;
    for attempt in 0..10u8 {
        a.publish("LF2_FRAME", &frame(attempt)).unwrap();
        match rx.recv_timeout(Duration::from_secs(3)) {
            Ok(msg) => {
                got = Some(msg);
                break;
            }
            Err(RecvTimeoutError::Timeout) => continue,
            Err(e) => panic!("{e}"),
        }
    }
    let (channel, data) = got.expect("no 921,600-byte frame arrived in 10 attempts");
    assert_eq!(channel, "LF2_FRAME");
    assert_eq!(data.len(), 921_600);
    let attempt = data[0]; // frame(k)[0] == k
    assert_eq!(data, frame(attempt));
}

/// Set in the child process of [`udpm_reaches_another_process`]: the URL to publish on.
const CHILD_ENV: &str = "SELFOTHER_LCM_TEST_CHILD_URL";

/// Runs in two roles. The parent subscribes, starts this test binary again as a child
/// (selected by [`CHILD_ENV`]), acknowledges what arrives and checks it; the child publishes
/// `PID:SEQ` until acknowledged, then exits.
#[test]
fn udpm_reaches_another_process() {
    if let Ok(url) = std::env::var(CHILD_ENV) {
        return child_publisher(&url);
    }
    let url = udpm(7766);
    let bus = unlimited(&url);
    let (_sub, rx) = collect(&bus, "LF6_XPROC");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "udpm_reaches_another_process",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_ENV, &url)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut seqs = Vec::new();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if let Ok((_, data)) = rx.recv_timeout(Duration::from_millis(100)) {
            let text = String::from_utf8(data).unwrap();
            let (pid, seq) = text.split_once(':').unwrap();
            assert_eq!(pid.parse::<u32>().unwrap(), child.id());
            seqs.push(seq.parse::<u32>().unwrap());
            bus.publish("LF6_ACK", b"ok").unwrap();
        }
    };
    let output = child.wait_with_output().unwrap();
    assert!(
        status.success(),
        "child failed: {status}\n{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(!seqs.is_empty());
    assert!(seqs.windows(2).all(|w| w[0] < w[1]), "{seqs:?}");
}

fn child_publisher(url: &str) {
    let bus = LcmBus::open(url).unwrap();
    let (_ack, acks) = collect(&bus, "LF6_ACK");
    let pid = std::process::id();
    for seq in 0..1000u32 {
        bus.publish("LF6_XPROC", format!("{pid}:{seq}").as_bytes())
            .unwrap();
        if acks.recv_timeout(Duration::from_millis(20)).is_ok() {
            return;
        }
    }
    panic!("the parent never acknowledged");
}

#[test]
fn memq_round_trip_and_handlers_may_publish() {
    let bus: Arc<dyn Bus> = bus::open("memq://").unwrap();
    assert_eq!(bus.url(), "memq://");
    let echo = Arc::clone(&bus);
    let _e = bus
        .subscribe(
            "PING",
            Box::new(move |m: &Received| echo.publish("PONG", &m.data).unwrap()),
        )
        .unwrap();
    let (_p, pong) = collect(&*bus, "PONG");
    let (_all, all) = collect(&*bus, ".*");
    bus.publish("PING", b"hi").unwrap();
    assert_eq!(
        pong.recv_timeout(WAIT).unwrap(),
        ("PONG".into(), b"hi".to_vec())
    );
    assert_eq!(all.recv_timeout(WAIT).unwrap().0, "PING");
    assert_eq!(all.recv_timeout(WAIT).unwrap().0, "PONG");
    bus.publish("EMPTY", b"").unwrap();
    assert_eq!(all.recv_timeout(WAIT).unwrap(), ("EMPTY".into(), vec![]));
}

#[test]
fn memq_panicking_handlers_are_counted_and_keep_their_subscriptions() {
    let bus = LcmBus::open("memq://").unwrap();
    let (tx, rx) = mpsc::channel();
    let _s = bus
        .subscribe(
            "P",
            Box::new(move |m: &Received| {
                if m.data.as_ref() == b"boom" {
                    panic!("handler panics on purpose");
                }
                let _ = tx.send(m.data.to_vec());
            }),
        )
        .unwrap();
    let (tx, borrowed) = mpsc::channel();
    let _b = bus
        .subscribe_bytes(
            "P",
            Box::new(move |_: &Arc<str>, data: &[u8]| {
                if data == b"boom" {
                    panic!("borrowing handler panics on purpose");
                }
                let _ = tx.send(data.to_vec());
            }),
        )
        .unwrap();
    bus.publish("P", b"boom").unwrap();
    bus.publish("P", b"after").unwrap();
    assert_eq!(rx.recv_timeout(WAIT).unwrap(), b"after");
    assert_eq!(borrowed.recv_timeout(WAIT).unwrap(), b"after");
    assert_eq!(bus.handler_panics(), 2);
}

#[test]
fn memq_a_subscription_may_be_dropped_inside_its_own_handler() {
    let bus = LcmBus::open("memq://").unwrap();
    let slot: Arc<Mutex<Option<Subscription>>> = Arc::default();
    let (tx, rx) = mpsc::channel();
    let in_handler = Arc::clone(&slot);
    let (_probe, probe) = collect(&bus, "ONCE");
    let sub = bus
        .subscribe(
            "ONCE",
            Box::new(move |m: &Received| {
                let _ = tx.send(m.data.to_vec());
                let mine = in_handler.lock().unwrap().take();
                drop(mine);
            }),
        )
        .unwrap();
    *slot.lock().unwrap() = Some(sub);
    for data in [b"1", b"2", b"3"] {
        bus.publish("ONCE", data).unwrap();
    }
    for want in [b"1", b"2", b"3"] {
        assert_eq!(probe.recv_timeout(WAIT).unwrap().1, want);
    }
    assert_eq!(rx.recv_timeout(WAIT).unwrap(), b"1");
    assert_eq!(rx.recv_timeout(WAIT), Err(RecvTimeoutError::Disconnected));
}

#[test]
fn bad_urls_are_errors_naming_the_url() {
    for url in [
        "udpm://300.1.2.3:7667?ttl=0",
        "file:///nonexistent-lcmffi-dir/x.lcm?mode=r",
    ] {
        match LcmBus::open(url) {
            Err(e @ BusError::Open { .. }) => assert!(e.to_string().contains(url), "{e}"),
            other => panic!("{url}: {:?}", other.map(|b| b.url().to_owned())),
        }
    }
    assert!(matches!(
        bus::open("udpm://300.1.2.3:7667"),
        Err(BusError::Open { .. })
    ));
    assert!(matches!(
        LcmBus::open("inproc"),
        Err(BusError::BadUrl { .. })
    ));
    assert!(matches!(
        LcmBus::open("memq://\0"),
        Err(BusError::BadUrl { .. })
    ));
}

#[test]
fn bad_channels_and_patterns_are_errors() {
    let bus = LcmBus::open("memq://").unwrap();
    let too_long = "X".repeat(64);
    for channel in ["", "A\0B", too_long.as_str()] {
        assert!(
            matches!(bus.publish(channel, b"x"), Err(BusError::BadChannel { .. })),
            "{channel:?}"
        );
    }
    bus.publish(&"X".repeat(63), b"x").unwrap();
    for pattern in ["(", "A)|(B", "A\0"] {
        assert!(
            matches!(
                bus.subscribe(pattern, Box::new(|_: &Received| {})),
                Err(BusError::BadPattern { .. })
            ),
            "{pattern:?}"
        );
    }
}

#[test]
fn file_log_written_then_replayed() {
    let path = std::env::temp_dir().join(format!("lcmffi-test-{}.lcm", std::process::id()));
    let path_str = path.to_str().unwrap();
    let messages: Vec<(String, Vec<u8>)> = (0..20u8)
        .map(|i| (format!("LOG_{}", i % 3), vec![i; 100 * usize::from(i)]))
        .collect();
    {
        let writer = LcmBus::open(&format!("file://{path_str}?mode=w")).unwrap();
        for (channel, data) in &messages {
            writer.publish(channel, data).unwrap();
        }
    }
    // An LCM event log: each event starts with the sync word 0xEDA1DA01.
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(bytes[..4], [0xED, 0xA1, 0xDA, 0x01]);

    let reader = LcmBus::open(&format!("file://{path_str}?mode=r&speed=0")).unwrap();
    assert!(matches!(
        reader.publish("LOG_0", b"x"),
        Err(BusError::Publish { .. })
    ));
    // Nothing is replayed before the first subscription.
    assert!(!reader.replay_finished());
    let (_all, all) = collect(&reader, "LOG_.*");
    let (_one, one) = collect(&reader, "LOG_1");
    for want in &messages {
        assert_eq!(&all.recv_timeout(WAIT).unwrap(), want);
    }
    assert!(reader.wait_replay_finished(WAIT));
    assert!(all.try_recv().is_err());
    // The second subscription came after replay began; it sees a suffix of LOG_1's events.
    let got: Vec<_> = one.try_iter().collect();
    let log_1: Vec<_> = messages
        .iter()
        .filter(|m| m.0 == "LOG_1")
        .cloned()
        .collect();
    assert!(log_1.ends_with(&got), "{got:?}");
    std::fs::remove_file(&path).unwrap();
}
