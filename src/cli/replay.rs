//! `selfother replay`: publish the events of an LCM event log onto a bus.
//!
//! Events go out in log order with their original spacing divided by `--speed`, paced on the
//! monotonic clock from the first event published (a clock source). A timestamp that goes
//! backwards, or jumps further than an `Instant` reaches, restarts the pacing at that event.
//! `--fast` publishes back to back; on `udpm` it still pauses 50 µs plus 4 ns per byte after
//! each message (at most 20,000 messages or about 250 MB a second), so that receivers on the
//! host can drain their socket buffers and LCM's 30-message subscription queues; slow
//! receivers need `--speed` instead.
//!
//! A damaged log is replayed as far as it can be read: every skipped byte range and a
//! truncated final event are reported as warnings with their offsets, and the replay
//! still succeeds.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use bus::{BusError, BusUrl, ChannelPattern, Scheme};
use eventlog::{Item, LogReader};

use super::record::DEFAULT_BUS;

#[derive(clap::Args)]
pub struct Args {
    /// The log file to replay.
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// Playback speed: 2 plays twice as fast as recorded, 0.5 at half speed.
    #[arg(long, default_value_t = 1.0, conflicts_with = "fast")]
    speed: f64,
    /// Publish as fast as possible (on udpm with a pause of 50 µs + 4 ns a byte after each
    /// message, so receivers on the host keep up).
    #[arg(long)]
    fast: bool,
    /// The bus to publish on (`udpm://GROUP:PORT?ttl=0`, `inproc`, …).
    #[arg(long, default_value = DEFAULT_BUS)]
    bus: String,
    /// Replay only channels matching this regular expression (whole name).
    #[arg(long, value_name = "REGEX", default_value = ".*")]
    channel: String,
}

/// When each event is due.
enum Pacing {
    /// Original spacing divided by `speed`, from the anchor event on.
    Scaled {
        speed: f64,
        anchor: Option<(u64, Instant)>,
        previous_us: u64,
    },
    /// Back to back, with an optional pause per message on multicast.
    Fast { throttle: bool },
}

impl Pacing {
    /// Waits until the event stamped `timestamp_us` is due.
    fn wait_for(&mut self, timestamp_us: u64) {
        let Pacing::Scaled {
            speed,
            anchor,
            previous_us,
        } = self
        else {
            return;
        };
        if anchor.is_none() || timestamp_us < *previous_us {
            *anchor = Some((timestamp_us, Instant::now()));
        }
        *previous_us = timestamp_us;
        let (t0, start) = anchor.expect("set above");
        let offset = Duration::try_from_secs_f64((timestamp_us - t0) as f64 / 1e6 / *speed);
        match offset.ok().and_then(|o| start.checked_add(o)) {
            Some(due) => {
                let now = Instant::now();
                if due > now {
                    std::thread::sleep(due - now);
                }
            }
            // A gap too long to represent: start the pacing again here.
            None => *anchor = Some((timestamp_us, Instant::now())),
        }
    }

    /// Pauses after a message of `len` bytes, if this pacing does.
    fn after(&self, len: usize) {
        if let Pacing::Fast { throttle: true } = self {
            std::thread::sleep(Duration::from_micros(50) + Duration::from_nanos(len as u64 * 4));
        }
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if !(args.speed.is_finite() && args.speed > 0.0) {
        bail!("--speed must be a positive number, not {}", args.speed);
    }
    let filter = ChannelPattern::new(&args.channel)?;
    let mut pacing = if args.fast {
        let throttle = BusUrl::parse(&args.bus).is_ok_and(|u| u.scheme == Scheme::Udpm);
        Pacing::Fast { throttle }
    } else {
        Pacing::Scaled {
            speed: args.speed,
            anchor: None,
            previous_us: 0,
        }
    };
    let reader = LogReader::open(&args.file)?;
    let bus = bus::open(&args.bus).with_context(|| format!("opening bus {}", args.bus))?;

    let (mut published, mut filtered, mut refused, mut bytes) = (0u64, 0u64, 0u64, 0u64);
    let (mut skipped_ranges, mut skipped_bytes) = (0u64, 0u64);
    let mut truncated = None;
    for item in reader {
        match item.with_context(|| format!("reading {}", args.file.display()))? {
            Item::Event { offset, event } => {
                if !filter.matches(&event.channel) {
                    filtered += 1;
                    continue;
                }
                pacing.wait_for(event.timestamp_us);
                match bus.publish(&event.channel, &event.data) {
                    Ok(()) => {
                        published += 1;
                        bytes += event.data.len() as u64;
                    }
                    Err(e @ BusError::BadChannel { .. }) => {
                        refused += 1;
                        eprintln!(
                            "warning: event {} at offset {offset} not published: {e}",
                            event.number
                        );
                    }
                    Err(e) => {
                        return Err(e).with_context(|| {
                            format!("publishing event {} (offset {offset})", event.number)
                        })
                    }
                }
                pacing.after(event.data.len());
            }
            Item::Skipped(s) => {
                skipped_ranges += 1;
                skipped_bytes += s.len;
                eprintln!("warning: {}: skipped {s}", args.file.display());
            }
            Item::Truncated(t) => {
                eprintln!(
                    "warning: {}: truncated final event at offset {} ({} bytes)",
                    args.file.display(),
                    t.offset,
                    t.len
                );
                truncated = Some(t);
            }
        }
    }
    let mut summary = format!(
        "replayed {published} events ({bytes} bytes) from {} onto {}",
        args.file.display(),
        bus.url()
    );
    if filtered > 0 {
        summary += &format!("; {filtered} events filtered out");
    }
    if refused > 0 {
        summary += &format!("; {refused} events refused by the bus");
    }
    summary += &format!("; {skipped_ranges} skipped ranges ({skipped_bytes} bytes)");
    if let Some(t) = truncated {
        summary += &format!("; truncated final event at offset {}", t.offset);
    }
    eprintln!("{summary}");
    Ok(())
}
