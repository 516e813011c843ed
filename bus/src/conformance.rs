//! What every bus backend must do, as checks a backend's tests call with a publishing and a
//! subscribing bus (the same bus for in-process, two buses on one URL for LCM). Each check
//! panics with a message when the backend misbehaves: this module is test support.
//!
//! Channel names start with the caller's `prefix`, so checks running in parallel on a shared
//! network bus cannot hear each other.

use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::Duration;

use lcmtypes::selfother::{Contingency, Header};
use lcmtypes::{DecodeErrorKind, Message};

use crate::{Bus, BusExt, ChannelStats, Received, Subscription};

/// How long a check waits for a message that must come.
pub const WAIT: Duration = Duration::from_secs(10);

/// Waits until `channel`'s subscribers hear `publisher` (a Zenoh subscription reaches the
/// publishing session a moment after it is declared); panics if they never do.
fn heard(publisher: &dyn Bus, channel: &str) {
    assert!(
        publisher
            .wait_for_subscribers(channel, WAIT)
            .expect("asking for subscribers"),
        "no subscriber of {channel} reached the publisher"
    );
}

/// Every check below, in turn.
pub fn all(publisher: &dyn Bus, subscriber: &dyn Bus, prefix: &str) {
    delivers_in_order(publisher, subscriber, prefix);
    patterns_match_whole_names(publisher, subscriber, prefix);
    dropping_the_subscription_stops_delivery(publisher, subscriber, prefix);
    typed_garbage_is_counted(publisher, subscriber, prefix);
    subscribe_bytes_sees_what_was_published(publisher, subscriber, prefix);
}

/// Subscribes to `pattern` and forwards every (channel, payload) to the returned receiver.
pub fn collect(bus: &dyn Bus, pattern: &str) -> (Subscription, Receiver<(String, Vec<u8>)>) {
    let (tx, rx) = mpsc::channel();
    let sub = bus
        .subscribe(
            pattern,
            Box::new(move |m: &Received| {
                let _ = tx.send((m.channel.to_string(), m.data.to_vec()));
            }),
        )
        .expect("subscribing");
    (sub, rx)
}

/// Subscribes to `pattern` with [`Bus::subscribe_bytes`] and forwards a copy of every
/// (channel, payload) to the returned receiver.
pub fn collect_bytes(bus: &dyn Bus, pattern: &str) -> (Subscription, Receiver<(String, Vec<u8>)>) {
    let (tx, rx) = mpsc::channel();
    let sub = bus
        .subscribe_bytes(
            pattern,
            Box::new(move |channel: &Arc<str>, data: &[u8]| {
                let _ = tx.send((channel.to_string(), data.to_vec()));
            }),
        )
        .expect("subscribing");
    (sub, rx)
}

/// Borrowing subscriptions ([`Bus::subscribe_bytes`]) see exactly the bytes published — empty,
/// small, fragment-sized and a 921,600-byte frame — alongside an owning one on the same
/// channel, and dropping one stops delivery to it.
///
/// Where the transport may lose a datagram (udpm; its URL needs `recv_buf_size=4194304`)
/// the frame is published again until one arrives whole.
pub fn subscribe_bytes_sees_what_was_published(
    publisher: &dyn Bus,
    subscriber: &dyn Bus,
    prefix: &str,
) {
    let channel = format!("{prefix}BYTES");
    // Borrowing, owning, borrowing: every mix of the two on one message.
    let (first, first_rx) = collect_bytes(subscriber, &channel);
    let (_owned, owned_rx) = collect(subscriber, &channel);
    let (_second, second_rx) = collect_bytes(subscriber, &channel);
    let all = [&first_rx, &owned_rx, &second_rx];
    let next = |rx: &Receiver<(String, Vec<u8>)>, what: &str| {
        let (c, data) = rx
            .recv_timeout(WAIT)
            .unwrap_or_else(|e| panic!("{what} never arrived: {e}"));
        assert_eq!(c, channel, "{what}");
        data
    };

    heard(publisher, &channel);
    let fragment: Vec<u8> = (0..70_000u32).map(|i| (i % 253) as u8).collect();
    for payload in [&b""[..], b"x", b"hello bytes", &fragment] {
        publisher.publish(&channel, payload).expect("publishing");
        for rx in all {
            assert!(
                next(rx, "a small payload") == payload,
                "a payload of {} bytes arrived changed",
                payload.len()
            );
        }
    }

    // frame(k)[0] == k, so a late copy of an earlier attempt is recognized.
    let frame =
        |attempt: u8| -> Vec<u8> { (0..921_600u32).map(|i| (i % 251) as u8 ^ attempt).collect() };
    let arrived = (0..10u8).find_map(|attempt| {
        publisher
            .publish(&channel, &frame(attempt))
            .expect("publishing");
        first_rx.recv_timeout(Duration::from_secs(3)).ok()
    });
    let (c, data) = arrived.expect("no 921,600-byte frame arrived in 10 attempts");
    assert_eq!(c, channel);
    assert_eq!(data.len(), 921_600);
    assert!(data == frame(data[0]), "the frame arrived changed");
    for rx in [&owned_rx, &second_rx] {
        // The same message reached every subscription of the bus.
        assert!(next(rx, "the frame") == data, "the frame arrived changed");
    }

    drop(first);
    publisher.publish(&channel, b"after").expect("publishing");
    for rx in [&owned_rx, &second_rx] {
        // Skipping late copies of lost frame attempts.
        while next(rx, "the last message") != b"after" {}
    }
    // The dropped handler got nothing more, and the bus freed it (with its sender).
    while let Ok((_, data)) = first_rx.recv_timeout(WAIT) {
        assert_eq!(data.len(), 921_600, "a message after the drop");
    }
    assert_eq!(
        first_rx.recv_timeout(WAIT),
        Err(RecvTimeoutError::Disconnected)
    );
}

/// Messages of many sizes arrive intact and in publish order.
pub fn delivers_in_order(publisher: &dyn Bus, subscriber: &dyn Bus, prefix: &str) {
    let channel = format!("{prefix}ORDER");
    let (_sub, rx) = collect(subscriber, &channel);
    heard(publisher, &channel);
    for i in 0..50u8 {
        publisher
            .publish(&channel, &vec![i; usize::from(i) + 1])
            .expect("publishing");
    }
    for i in 0..50u8 {
        let (c, data) = rx
            .recv_timeout(WAIT)
            .unwrap_or_else(|e| panic!("message {i} never arrived: {e}"));
        assert_eq!(c, channel);
        assert_eq!(data, vec![i; usize::from(i) + 1], "message {i}");
    }
}

/// Patterns match whole channel names: `P_CAM.*`, `P_A|P_B`, `P_N\d+`.
pub fn patterns_match_whole_names(publisher: &dyn Bus, subscriber: &dyn Bus, prefix: &str) {
    let p = prefix;
    let (_cam, cam) = collect(subscriber, &format!("{p}CAM.*"));
    let (_ab, ab) = collect(subscriber, &format!("{p}A|{p}B"));
    let (_n, numbered) = collect(subscriber, &format!(r"{p}N\d+"));
    for name in ["CAM_RGB", "A", "B", "N12"] {
        heard(publisher, &format!("{p}{name}"));
    }
    // Non-matching channels go first: were they delivered, they would arrive first.
    for name in ["IMU", "AB", "CAM_RGB", "A", "CAM_DEPTH", "B", "Nx", "N12"] {
        let channel = format!("{p}{name}");
        publisher
            .publish(&channel, channel.as_bytes())
            .expect("publishing");
    }
    publisher
        .publish(&format!("X_{p}CAM"), b"no")
        .expect("publishing");
    for want in ["CAM_RGB", "CAM_DEPTH"] {
        let want = format!("{p}{want}");
        assert_eq!(
            cam.recv_timeout(WAIT).unwrap(),
            (want.clone(), want.into_bytes())
        );
    }
    for want in ["A", "B"] {
        assert_eq!(ab.recv_timeout(WAIT).unwrap().0, format!("{p}{want}"));
    }
    assert_eq!(numbered.recv_timeout(WAIT).unwrap().0, format!("{p}N12"));
    // A last message on every subscription proves nothing else was queued before it.
    for (name, rx) in [("CAM_END", &cam), ("A", &ab), ("N0", &numbered)] {
        let channel = format!("{p}{name}");
        publisher.publish(&channel, b"end").expect("publishing");
        assert_eq!(
            rx.recv_timeout(WAIT).unwrap().0,
            channel,
            "an unexpected message"
        );
    }
}

/// Dropping a subscription stops delivery to it and frees its handler.
pub fn dropping_the_subscription_stops_delivery(
    publisher: &dyn Bus,
    subscriber: &dyn Bus,
    prefix: &str,
) {
    let channel = format!("{prefix}DROP");
    // The probe is there from the start, so it sees every message, in order.
    let (_probe, probe) = collect(subscriber, &channel);
    let (sub, rx) = collect(subscriber, &channel);
    heard(publisher, &channel);
    publisher.publish(&channel, b"1").unwrap();
    assert_eq!(rx.recv_timeout(WAIT).unwrap().1, b"1");
    drop(sub);
    publisher.publish(&channel, b"2").unwrap();
    publisher.publish(&channel, b"3").unwrap();
    for want in [b"1", b"2", b"3"] {
        assert_eq!(probe.recv_timeout(WAIT).unwrap().1, want);
    }
    // Nothing more reached the dropped handler, and the bus freed it (with its sender).
    assert_eq!(rx.recv_timeout(WAIT), Err(RecvTimeoutError::Disconnected));
}

/// Messages that do not decode are counted per channel and dropped; later ones still flow.
pub fn typed_garbage_is_counted(publisher: &dyn Bus, subscriber: &dyn Bus, prefix: &str) {
    let channel = format!("{prefix}CONTINGENCY");
    let stats = ChannelStats::new();
    let (tx, rx) = mpsc::channel();
    let _s = subscriber
        .subscribe_msg::<Contingency, _>(&channel, Arc::clone(&stats), move |m| {
            let _ = tx.send(m.msg);
        })
        .unwrap();
    heard(publisher, &channel);
    let good = Contingency {
        header: Header {
            utime: 7,
            ..Default::default()
        },
        p_contingent: 0.75,
        ..Default::default()
    };
    let bytes = good.encode().unwrap();
    publisher
        .publish(&channel, &bytes[..bytes.len() - 1])
        .unwrap(); // truncated
    publisher.publish(&channel, b"not an lcm message").unwrap(); // wrong fingerprint
    publisher.publish_msg(&channel, &good).unwrap();
    assert_eq!(rx.recv_timeout(WAIT).unwrap(), good);
    let c = stats.counters(&channel);
    assert_eq!((c.received, c.decode_errors), (3, 2));
    let reports = stats.decode_reports();
    assert_eq!(reports.len(), 1);
    assert!(matches!(
        reports[0].last.kind,
        DecodeErrorKind::Fingerprint { .. }
    ));
}
