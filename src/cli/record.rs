//! `selfother record`: subscribe to a bus and write what arrives to an LCM event log.
//!
//! Each message is logged with the wall-clock time it was received, in µs since the Unix
//! epoch, as lcm-logger does: the recorder is a clock source. Recording stops on SIGINT or
//! SIGTERM (a second one ends the process at once), after `--duration`, or after
//! `--max-events`; the log is then flushed and a one-line summary goes to stderr. While it
//! waits for messages, the log is flushed every 200 ms, so it can be read while recording.

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::{bail, Context};
use eventlog::LogWriter;

/// The bus `record` and `replay` use unless told otherwise: LCM's default group, kept on
/// this host (`ttl=0`).
pub const DEFAULT_BUS: &str = "udpm://239.255.76.67:7667?ttl=0";

/// How long to wait for a message before looking at the clock and the stop flag again.
const POLL: Duration = Duration::from_millis(200);

#[derive(clap::Args)]
pub struct Args {
    /// The bus to record (`udpm://GROUP:PORT?ttl=0`, `inproc`, …).
    #[arg(long, default_value = DEFAULT_BUS)]
    bus: String,
    /// The log file to write (replaced if it exists).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    output: PathBuf,
    /// Record only channels matching this regular expression (whole name).
    #[arg(long, value_name = "REGEX", default_value = ".*")]
    channel: String,
    /// Stop after this many seconds.
    #[arg(long, value_name = "SECS")]
    duration: Option<f64>,
    /// Stop after this many events.
    #[arg(long, value_name = "N")]
    max_events: Option<u64>,
}

/// A message as the subscription hands it to the writing loop.
struct Arrival {
    timestamp_us: u64,
    channel: Arc<str>,
    data: bus::Bytes,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let deadline = super::deadline(args.duration)?;
    let stop = super::stop_on_signals()?;
    let bus = bus::open(&args.bus).with_context(|| format!("opening bus {}", args.bus))?;
    let mut log = LogWriter::create(&args.output)?;

    let (tx, rx) = mpsc::channel::<Arrival>();
    let subscription = bus
        .subscribe(
            &args.channel,
            Box::new(move |m: &bus::Received| {
                let arrival = Arrival {
                    timestamp_us: now_us(),
                    channel: m.channel.clone(),
                    data: m.data.clone(),
                };
                // The loop below has stopped listening once it is done: nothing to do then.
                let _ = tx.send(arrival);
            }),
        )
        .with_context(|| format!("subscribing to {:?} on {}", args.channel, args.bus))?;
    eprintln!(
        "recording {} (channels matching {:?}) to {}",
        bus.url(),
        args.channel,
        args.output.display()
    );

    let mut channels = std::collections::BTreeSet::new();
    let limit = args.max_events.unwrap_or(u64::MAX);
    while log.events_written() < limit && !stop.load(Ordering::Relaxed) {
        let wait = match deadline {
            Some(d) => match d.checked_duration_since(Instant::now()) {
                Some(left) if !left.is_zero() => left.min(POLL),
                _ => break,
            },
            None => POLL,
        };
        match rx.recv_timeout(wait) {
            Ok(m) => {
                log.write(m.timestamp_us, &m.channel, &m.data)
                    .with_context(|| format!("writing {}", args.output.display()))?;
                if !channels.contains(&*m.channel) {
                    channels.insert(m.channel.to_string());
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => log.flush()?,
            Err(mpsc::RecvTimeoutError::Disconnected) => bail!("the bus closed the subscription"),
        }
    }
    drop(subscription);
    log.flush()
        .with_context(|| format!("flushing {}", args.output.display()))?;
    eprintln!(
        "recorded {} events ({} bytes) on {} channels to {}",
        log.events_written(),
        log.bytes_written(),
        channels.len(),
        args.output.display()
    );
    Ok(())
}

/// Now, in µs since the Unix epoch (0 if the clock is set before it).
fn now_us() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_micros()).unwrap_or(u64::MAX))
}
