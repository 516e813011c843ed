//! The LCM backend against the real liblcm: udpm between two buses of one process and
//! between processes, memq, `file://` logs, and the errors bad input gets.
//!
//! Every udpm test has its own port (7761…) and channel prefix (`LFn_`), so tests running in
//! parallel, or other programs on the usual ports, cannot hear each other. Where UDP may
//! lose a datagram (the 921,600-byte message) the test publishes again until one arrives;
//! waits are generous and never assert on timing.

#![cfg(feature = "lcm")]

use std::process::{Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use bus::{Bus, BusError, BusExt, ChannelStats, LcmBus, LcmOptions, Received, Subscription};
use lcmtypes::selfother::{Contingency, Header};
use lcmtypes::Message;

/// How long a test waits for something that should arrive at once.
const WAIT: Duration = Duration::from_secs(10);

fn udpm(port: u16) -> String {
    format!("udpm://239.255.76.67:{port}?ttl=0")
}

/// A bus whose subscriptions queue without limit, so a burst cannot overflow them while the
/// test machine is busy.
fn unlimited(url: &str) -> LcmBus {
    LcmBus::open_with(url, LcmOptions { queue_capacity: 0 }).unwrap()
}

fn collect(bus: &dyn Bus, pattern: &str) -> (Subscription, Receiver<(String, Vec<u8>)>) {
    let (tx, rx) = mpsc::channel();
    let sub = bus
        .subscribe(
            pattern,
            Box::new(move |m: &Received| {
                let _ = tx.send((m.channel.to_string(), m.data.to_vec()));
            }),
        )
        .unwrap();
    (sub, rx)
}

#[test]
fn udpm_small_messages_flow_between_two_buses_in_order() {
    let url = udpm(7761);
    let (a, b) = (unlimited(&url), unlimited(&url));
    assert_eq!(a.url(), url);
    let (_sub, rx) = collect(&b, "LF1_SMALL");
    for i in 0..50u8 {
        a.publish("LF1_SMALL", &vec![i; usize::from(i) + 1])
            .unwrap();
    }
    for i in 0..50u8 {
        let (channel, data) = rx.recv_timeout(WAIT).unwrap();
        assert_eq!(channel, "LF1_SMALL");
        assert_eq!(data, vec![i; usize::from(i) + 1]);
    }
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

#[test]
fn udpm_patterns_match_whole_channel_names() {
    let url = udpm(7763);
    let (a, b) = (unlimited(&url), unlimited(&url));
    let (_cam, cam) = collect(&b, "LF3_CAM.*");
    let (_ab, ab) = collect(&b, "LF3_A|LF3_B");
    let (_n, numbered) = collect(&b, r"LF3_N\d+");
    // Non-matching channels go first: were they delivered, they would arrive first.
    for channel in [
        "LF3_IMU",
        "LF3_AB",
        "X_LF3_CAM",
        "LF3_CAM_RGB",
        "LF3_A",
        "LF3_CAM_DEPTH",
        "LF3_B",
        "LF3_Nx",
        "LF3_N12",
    ] {
        a.publish(channel, channel.as_bytes()).unwrap();
    }
    for want in ["LF3_CAM_RGB", "LF3_CAM_DEPTH"] {
        assert_eq!(
            cam.recv_timeout(WAIT).unwrap(),
            (want.into(), want.as_bytes().to_vec())
        );
    }
    for want in ["LF3_A", "LF3_B"] {
        assert_eq!(ab.recv_timeout(WAIT).unwrap().0, want);
    }
    assert_eq!(numbered.recv_timeout(WAIT).unwrap().0, "LF3_N12");
    assert!(cam.try_recv().is_err());
    assert!(ab.try_recv().is_err());
    assert!(numbered.try_recv().is_err());
}

#[test]
fn udpm_dropping_the_subscription_stops_delivery_and_frees_the_handler() {
    let url = udpm(7764);
    let (a, b) = (unlimited(&url), unlimited(&url));
    // The probe is there from the start: liblcm matches subscriptions when it dispatches,
    // so a subscription made later could still see messages published before it.
    let (_probe, probe) = collect(&b, "LF4_X");
    let (sub, rx) = collect(&b, "LF4_X");
    a.publish("LF4_X", b"1").unwrap();
    assert_eq!(rx.recv_timeout(WAIT).unwrap().1, b"1");
    drop(sub);
    a.publish("LF4_X", b"2").unwrap();
    a.publish("LF4_X", b"3").unwrap();
    // Once the probe has seen "3", "2" and "3" have been dispatched (LCM keeps order).
    for want in [b"1", b"2", b"3"] {
        assert_eq!(probe.recv_timeout(WAIT).unwrap().1, want);
    }
    // Nothing more reached the dropped handler, and the bus freed it (with its sender).
    assert_eq!(rx.recv_timeout(WAIT), Err(RecvTimeoutError::Disconnected));
}

#[test]
fn udpm_typed_garbage_is_counted_and_later_messages_still_flow() {
    let url = udpm(7765);
    let (a, b) = (unlimited(&url), unlimited(&url));
    let stats = ChannelStats::new();
    let (tx, rx) = mpsc::channel();
    let _s = b
        .subscribe_msg::<Contingency, _>("LF5_CONTINGENCY", Arc::clone(&stats), move |m| {
            let _ = tx.send(m.msg);
        })
        .unwrap();
    let good = Contingency {
        header: Header {
            utime: 7,
            ..Default::default()
        },
        p_contingent: 0.75,
        ..Default::default()
    };
    let bytes = good.encode().unwrap();
    a.publish("LF5_CONTINGENCY", &bytes[..bytes.len() - 1])
        .unwrap(); // truncated
    a.publish("LF5_CONTINGENCY", b"not an lcm message").unwrap(); // wrong fingerprint
    a.publish_msg("LF5_CONTINGENCY", &good).unwrap();
    assert_eq!(rx.recv_timeout(WAIT).unwrap(), good);
    let c = stats.counters("LF5_CONTINGENCY");
    assert_eq!((c.received, c.decode_errors), (3, 2));
    let reports = stats.decode_reports();
    assert_eq!(reports.len(), 1);
    assert!(matches!(
        reports[0].last.kind,
        lcmtypes::DecodeErrorKind::Fingerprint { .. }
    ));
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
fn memq_a_panicking_handler_is_counted_and_keeps_its_subscription() {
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
    bus.publish("P", b"boom").unwrap();
    bus.publish("P", b"after").unwrap();
    assert_eq!(rx.recv_timeout(WAIT).unwrap(), b"after");
    assert_eq!(bus.handler_panics(), 1);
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
