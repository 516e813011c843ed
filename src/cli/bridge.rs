//! `selfother bridge --from URL --to URL [--channel REGEX]`: every message on one bus whose
//! channel matches is published, unchanged, on the other, both ways, without echo loops (see
//! `bus::bridge`). Typically LCM multicast on the robot's subnet <-> Zenoh to other machines:
//!
//! ```text
//! selfother bridge --from 'udpm://239.255.76.67:7667?ttl=0' --to zenoh://198.18.0.1:7447
//! ```
//!
//! Every second it publishes its `ACTOR_STATUS` (actor `bridge`) on both sides: messages in
//! and out, and in `detail` each direction's forwarded, echoes suppressed and dropped (publishes
//! the destination refused). The same counts go to stderr when it stops (SIGINT, SIGTERM,
//! `--duration`).

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use bus::bridge::{Bridge, Counts, Direction};
use lcmtypes::selfother::{ActorStatus, Header};
use lcmtypes::Message;

/// How often the bridge reports its counters.
const STATUS_PERIOD: Duration = Duration::from_secs(1);

#[derive(clap::Args)]
pub struct Args {
    /// One bus (`udpm://…`, `zenoh://…`, …).
    #[arg(long, value_name = "URL")]
    from: String,
    /// The other bus.
    #[arg(long, value_name = "URL")]
    to: String,
    /// Bridge only channels matching this regular expression (whole name).
    #[arg(long, value_name = "REGEX", default_value = ".*")]
    channel: String,
    /// Stop after this many seconds.
    #[arg(long, value_name = "SECS")]
    duration: Option<f64>,
}

fn detail(from: &str, to: &str, forward: Counts, back: Counts) -> String {
    let one = |a: &str, b: &str, c: Counts| {
        format!(
            "{a} -> {b}: forwarded {}, echoes {}, dropped {}",
            c.forwarded, c.echoes, c.failed
        )
    };
    format!("{}; {}", one(from, to, forward), one(to, from, back))
}

fn status(seq: i64, detail: String, forward: Counts, back: Counts) -> ActorStatus {
    let utime = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_micros()).unwrap_or(i64::MAX));
    let failed = forward.failed + back.failed;
    ActorStatus {
        header: Header {
            utime,
            seq,
            source: "bridge".to_owned(),
        },
        actor: "bridge".to_owned(),
        pid: std::process::id() as i32,
        state: if failed > 0 {
            ActorStatus::STATE_DEGRADED
        } else {
            ActorStatus::STATE_RUNNING
        },
        last_input_utime: utime,
        messages_in: (forward.forwarded + forward.echoes + back.forwarded + back.echoes) as i64,
        messages_out: (forward.forwarded + back.forwarded) as i64,
        detail,
        ..Default::default()
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let deadline = super::deadline(a.duration)?;
    let stop = super::stop_on_signals()?;
    let open = |url: &str| bus::open(url).with_context(|| format!("opening bus {url}"));
    let (from, to) = (open(&a.from)?, open(&a.to)?);
    let bridge = Bridge::start(Arc::clone(&from), Arc::clone(&to), &a.channel)
        .with_context(|| format!("bridging channels matching {:?}", a.channel))?;
    eprintln!(
        "[bridge] {} <-> {} (channels matching {:?})",
        a.from, a.to, a.channel
    );
    let mut seq = 0;
    let mut next_status = Instant::now();
    while !stop.load(Ordering::Relaxed) && deadline.map_or(true, |d| Instant::now() < d) {
        if Instant::now() >= next_status {
            let (f, b) = (
                bridge.counts(Direction::Forward),
                bridge.counts(Direction::Back),
            );
            let msg = status(seq, detail(&a.from, &a.to, f, b), f, b);
            if let Err(e) = msg
                .encode()
                .map_err(bus::BusError::from)
                .and_then(|bytes| bridge.publish_own(actors::channels::ACTOR_STATUS, &bytes))
            {
                tracing::warn!("bridge: its ACTOR_STATUS did not go out: {e}");
            }
            seq += 1;
            next_status += STATUS_PERIOD;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let (f, b) = (
        bridge.counts(Direction::Forward),
        bridge.counts(Direction::Back),
    );
    drop(bridge);
    eprintln!("[bridge] stopped: {}", detail(&a.from, &a.to, f, b));
    Ok(())
}
