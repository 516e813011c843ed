//! The Rust side of the transport benchmark, through `bus::open` — the LCM backend's handle
//! thread and handler dispatch, as actors use them. `benches/lcm_peer.c` does the same with
//! liblcm from C; `benches/README.md` describes the design both follow.
//!
//! Every payload starts with a 24-byte big-endian header: a run tag (so strays from other
//! processes on the port are ignored), the sequence number, and the send time in ns since a
//! process-local epoch on the monotonic clock.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use anyhow::Context;
use bus::{BusExt, ChannelStats, TypedReceived};
use lcmtypes::selfother::Image;

use super::codec;

/// The channel of the latency measurement.
pub const LAT_CHANNEL: &str = "BENCH_LAT";
/// The channel of the typed (image message) latency measurement.
pub const TYPED_CHANNEL: &str = "BENCH_TYPED";
/// The channel of the throughput measurement.
pub const TPUT_CHANNEL: &str = "BENCH_TPUT";
/// Bytes of the payload header: tag, sequence number, send time.
pub const HEADER_BYTES: usize = 24;
/// How long the latency loop waits for one message before counting it lost.
const LAT_TIMEOUT: Duration = Duration::from_secs(1);
/// How long a full throughput window may stall before its messages count as lost.
const WINDOW_TIMEOUT: Duration = Duration::from_millis(100);
/// How long the throughput run waits for the last messages.
const DRAIN_TIMEOUT: Duration = Duration::from_millis(200);

/// Raw latency results: one publish→handler latency per message received, in ns.
#[derive(Debug, Clone, Default)]
pub struct Latency {
    pub samples_ns: Vec<u64>,
    /// Messages not received within a second.
    pub lost: u64,
}

/// Raw throughput results.
#[derive(Debug, Clone, Copy, Default)]
pub struct Throughput {
    pub sent: u64,
    pub received: u64,
    /// From the first publish to the last message handled.
    pub elapsed_ns: u64,
}

/// A run tag: the process id, the payload size and the kind of measurement.
fn tag(size: usize, kind: u64) -> u64 {
    (u64::from(std::process::id()) << 32) ^ size as u64 ^ kind
}

/// A payload of `size` bytes with the tag in place (the pattern matches the C peer's).
fn payload(size: usize, tag: u64) -> anyhow::Result<Vec<u8>> {
    anyhow::ensure!(
        size >= HEADER_BYTES,
        "payload must be at least {HEADER_BYTES} bytes"
    );
    let mut buf: Vec<u8> = (0..size)
        .map(|i| i.wrapping_mul(31).wrapping_add(7) as u8)
        .collect();
    buf[..8].copy_from_slice(&tag.to_be_bytes());
    Ok(buf)
}

/// The header of a received payload: tag, sequence number, send time.
fn header(data: &[u8]) -> Option<(u64, u64, u64)> {
    let word = |i: usize| -> Option<u64> {
        Some(u64::from_be_bytes(data.get(i..i + 8)?.try_into().ok()?))
    };
    Some((word(0)?, word(8)?, word(16)?))
}

fn stamp(buf: &mut [u8], seq: u64, sent_ns: u64) {
    buf[8..16].copy_from_slice(&seq.to_be_bytes());
    buf[16..24].copy_from_slice(&sent_ns.to_be_bytes());
}

/// State shared by the handler (on the bus's thread) and the publishing thread.
struct Shared<T> {
    state: Mutex<T>,
    cv: Condvar,
    /// Whether the publishing thread waits on `cv`; read and written with `state` locked.
    /// The handler signals only then: std's `Condvar::notify_one` makes a system call even
    /// with no waiter (glibc's `pthread_cond_signal` does not), and the harness's own cost
    /// must be the same on both sides (the C peer does the same).
    waiting: AtomicBool,
}

impl<T> Shared<T> {
    fn new(state: T) -> Arc<Self> {
        Arc::new(Self {
            state: Mutex::new(state),
            cv: Condvar::new(),
            waiting: AtomicBool::new(false),
        })
    }

    fn lock(&self) -> MutexGuard<'_, T> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Waits for a notification or `timeout`; returns the guard and whether it timed out.
    fn wait<'a>(&self, guard: MutexGuard<'a, T>, timeout: Duration) -> (MutexGuard<'a, T>, bool) {
        self.waiting.store(true, Ordering::Relaxed);
        let (g, r) = self
            .cv
            .wait_timeout(guard, timeout)
            .unwrap_or_else(|p| p.into_inner());
        self.waiting.store(false, Ordering::Relaxed);
        (g, r.timed_out())
    }

    /// Wakes the publishing thread if it waits. Call with `state` locked.
    fn notify(&self) {
        if self.waiting.load(Ordering::Relaxed) {
            self.cv.notify_one();
        }
    }
}

#[derive(Default)]
struct LatState {
    last_seq: Option<u64>,
    last_latency_ns: u64,
}

impl Shared<LatState> {
    /// Called by a handler: message `seq` arrived `latency_ns` after it was sent.
    fn arrived(&self, seq: u64, latency_ns: u64) {
        let mut st = self.lock();
        st.last_seq = Some(seq);
        st.last_latency_ns = latency_ns;
        self.notify();
    }

    /// Publishes `warmup + count` messages with `publish(seq)`, each only after the
    /// previous one arrived (or a second passed), and keeps the latencies of the last `count`.
    fn run(
        &self,
        count: u64,
        warmup: u64,
        mut publish: impl FnMut(u64) -> anyhow::Result<()>,
    ) -> anyhow::Result<Latency> {
        let mut out = Latency {
            samples_ns: Vec::with_capacity(count as usize),
            lost: 0,
        };
        for i in 0..warmup + count {
            publish(i)?;
            let deadline = Instant::now() + LAT_TIMEOUT;
            let mut st = self.lock();
            let mut ok = true;
            while st.last_seq != Some(i) && ok {
                let left = deadline.saturating_duration_since(Instant::now());
                let (g, timed_out) = self.wait(st, left);
                st = g;
                ok = !timed_out || st.last_seq == Some(i);
            }
            let l = st.last_latency_ns;
            drop(st);
            if i >= warmup {
                if ok {
                    out.samples_ns.push(l);
                } else {
                    out.lost += 1;
                }
            }
        }
        Ok(out)
    }
}

/// Publishes `warmup + count` messages of `size` bytes on `publisher`, each only after the
/// previous one was handled on `subscriber` (the same bus, two sessions, a bridge between…),
/// and records publish→handler latencies of the last `count`.
pub fn latency(
    publisher: &dyn bus::Bus,
    subscriber: &dyn bus::Bus,
    size: usize,
    count: u64,
    warmup: u64,
) -> anyhow::Result<Latency> {
    let url = publisher.url().to_owned();
    let epoch = Instant::now();
    let tag = tag(size, 0x4c41_5400_0000_0000);
    let shared = Shared::new(LatState::default());
    let sub = {
        let shared = Arc::clone(&shared);
        subscriber.subscribe_bytes(
            LAT_CHANNEL,
            Box::new(move |_: &Arc<str>, data: &[u8]| {
                let t = epoch.elapsed().as_nanos() as u64;
                if let Some((got_tag, seq, sent)) = header(data) {
                    if got_tag == tag {
                        shared.arrived(seq, t.saturating_sub(sent));
                    }
                }
            }),
        )?
    };
    heard(publisher, LAT_CHANNEL)?;
    let mut buf = payload(size, tag)?;
    let out = shared.run(count, warmup, |seq| {
        stamp(&mut buf, seq, epoch.elapsed().as_nanos() as u64);
        publisher
            .publish(LAT_CHANNEL, &buf)
            .with_context(|| format!("publishing on {url}"))
    })?;
    drop(sub);
    Ok(out)
}

/// As [`latency`] on one bus, but for the image message as actors send it: `BusExt::publish_msg` of a
/// `selfother::Image` (the send time in `header.utime`, the sequence number in `header.seq`,
/// the run tag in `header.source`) and `BusExt::subscribe_msg`, so encoding and decoding are
/// inside the measured time.
pub fn typed_latency(url: &str, count: u64, warmup: u64) -> anyhow::Result<Latency> {
    let bus = bus::open(url)?;
    let epoch = Instant::now();
    let source = format!("bench-{}", std::process::id());
    let shared = Shared::new(LatState::default());
    let sub = {
        let shared = Arc::clone(&shared);
        let source = source.clone();
        bus.subscribe_msg(
            TYPED_CHANNEL,
            ChannelStats::new(),
            move |m: TypedReceived<Image>| {
                let t = epoch.elapsed().as_nanos() as u64;
                let h = &m.msg.header;
                if h.source == source {
                    shared.arrived(h.seq as u64, t.saturating_sub(h.utime as u64));
                }
            },
        )?
    };
    let mut img = codec::image();
    img.header.source = source;
    let out = shared.run(count, warmup, |seq| {
        img.header.seq = seq as i64;
        img.header.utime = epoch.elapsed().as_nanos() as i64;
        bus.publish_msg(TYPED_CHANNEL, &img)
            .with_context(|| format!("publishing on {url}"))
    })?;
    drop(sub);
    Ok(out)
}

/// Waits until the subscriber of `channel` hears `publisher` (a Zenoh subscription takes a
/// moment to reach another session).
fn heard(publisher: &dyn bus::Bus, channel: &str) -> anyhow::Result<()> {
    anyhow::ensure!(
        publisher.wait_for_subscribers(channel, Duration::from_secs(10))?,
        "no subscriber of {channel} reached {}",
        publisher.url()
    );
    Ok(())
}

/// Publishes `count` messages of `size` bytes at `hz` (paced by the clock, not by arrivals)
/// and counts those that arrive: a camera stream on an idle link.
pub fn paced(
    publisher: &dyn bus::Bus,
    subscriber: &dyn bus::Bus,
    size: usize,
    hz: f64,
    count: u64,
) -> anyhow::Result<Throughput> {
    let epoch = Instant::now();
    let tag = tag(size, 0x5041_4345_0000_0000);
    let (shared, sub) = count_arrivals(publisher, subscriber, tag, epoch)?;
    let mut buf = payload(size, tag)?;
    let period = Duration::from_secs_f64(1.0 / hz);
    let t0 = Instant::now();
    for seq in 0..count {
        let due = t0 + period * seq as u32;
        std::thread::sleep(due.saturating_duration_since(Instant::now()));
        stamp(&mut buf, seq, epoch.elapsed().as_nanos() as u64);
        publisher.publish(TPUT_CHANNEL, &buf)?;
    }
    std::thread::sleep(Duration::from_secs(1));
    let st = shared.lock();
    let out = Throughput {
        sent: count,
        received: st.received,
        elapsed_ns: t0.elapsed().as_nanos() as u64,
    };
    drop(st);
    drop(sub);
    Ok(out)
}

#[derive(Default)]
struct TputState {
    received: u64,
    /// One past the highest sequence number received.
    next_expected: u64,
    last_recv_ns: u64,
}

/// Subscribes to [`TPUT_CHANNEL`] on `subscriber`, counting the arrivals tagged `tag` (and
/// noting the highest sequence number and, on `epoch`'s clock, the time of the last), and
/// waits until `publisher` is heard.
fn count_arrivals(
    publisher: &dyn bus::Bus,
    subscriber: &dyn bus::Bus,
    tag: u64,
    epoch: Instant,
) -> anyhow::Result<(Arc<Shared<TputState>>, bus::Subscription)> {
    let shared = Shared::new(TputState::default());
    let sub = {
        let shared = Arc::clone(&shared);
        subscriber.subscribe_bytes(
            TPUT_CHANNEL,
            Box::new(move |_: &Arc<str>, data: &[u8]| {
                let t = epoch.elapsed().as_nanos() as u64;
                let Some((got_tag, seq, _)) = header(data) else {
                    return;
                };
                if got_tag != tag {
                    return;
                }
                let mut st = shared.lock();
                st.received += 1;
                st.next_expected = st.next_expected.max(seq + 1);
                st.last_recv_ns = t;
                shared.notify();
            }),
        )?
    };
    heard(publisher, TPUT_CHANNEL)?;
    Ok((shared, sub))
}

/// Publishes `count` messages of `size` bytes on `publisher`, keeping at most `window` in
/// flight (published but not yet handled on `subscriber`), and counts what arrives.
pub fn throughput(
    publisher: &dyn bus::Bus,
    subscriber: &dyn bus::Bus,
    size: usize,
    count: u64,
    window: u64,
) -> anyhow::Result<Throughput> {
    anyhow::ensure!(window >= 1, "the window must be at least 1");
    let url = publisher.url().to_owned();
    let epoch = Instant::now();
    let tag = tag(size, 0x5450_5554_0000_0000);
    let (shared, sub) = count_arrivals(publisher, subscriber, tag, epoch)?;
    let mut buf = payload(size, tag)?;
    // Messages below this sequence number count as done (received or lost).
    let mut floor = 0u64;
    let t0 = epoch.elapsed().as_nanos() as u64;
    for seq in 0..count {
        let mut st = shared.lock();
        while seq - st.next_expected.max(floor).min(seq) >= window {
            let (g, timed_out) = shared.wait(st, WINDOW_TIMEOUT);
            st = g;
            if timed_out {
                floor = seq;
            }
        }
        drop(st);
        stamp(&mut buf, seq, epoch.elapsed().as_nanos() as u64);
        publisher
            .publish(TPUT_CHANNEL, &buf)
            .with_context(|| format!("publishing on {url}"))?;
    }
    let mut st = shared.lock();
    while st.next_expected < count {
        let (g, timed_out) = shared.wait(st, DRAIN_TIMEOUT);
        st = g;
        if timed_out {
            break;
        }
    }
    let out = Throughput {
        sent: count,
        received: st.received,
        elapsed_ns: if st.received > 0 {
            st.last_recv_ns.saturating_sub(t0)
        } else {
            0
        },
    };
    drop(st);
    drop(sub);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_round_trips_and_short_payloads_are_ignored() {
        let mut buf = payload(100, 0xabcd).unwrap();
        stamp(&mut buf, 7, 123_456);
        assert_eq!(header(&buf), Some((0xabcd, 7, 123_456)));
        assert_eq!(header(&buf[..23]), None);
        assert!(payload(23, 1).is_err());
    }

    #[test]
    fn inproc_latency_and_throughput_receive_everything() {
        let bus = bus::open("inproc://bench-lat-test").unwrap();
        let lat = latency(&*bus, &*bus, 100, 50, 5).unwrap();
        assert_eq!((lat.samples_ns.len(), lat.lost), (50, 0));
        let lat = typed_latency("inproc://bench-typed-test", 5, 1).unwrap();
        assert_eq!((lat.samples_ns.len(), lat.lost), (5, 0));
        let t = throughput(&*bus, &*bus, 1000, 200, 4).unwrap();
        assert_eq!((t.sent, t.received), (200, 200));
    }
}
