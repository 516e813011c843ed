//! `selfother log-info`: summarise an LCM event log.
//!
//! Per channel: events, payload bytes, rate, first and last timestamp, the message types seen
//! (by fingerprint, from [`lcmtypes::TYPES`]; `unknown 0x…` otherwise) and how many messages
//! of a known type fail to decode as it. For the whole log: duration from the earliest to the
//! latest timestamp, the byte ranges a damaged log had to skip and a truncated final event.
//! A table for people; `--json` prints one JSON object for programs.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::Context;
use eventlog::{Item, LogReader};
use serde::Serialize;

#[derive(clap::Args)]
pub struct Args {
    /// The log file to summarise.
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// The whole summary, as `--json` prints it.
#[derive(Debug, Serialize)]
struct Report {
    file: String,
    /// Bytes in the log.
    file_bytes: u64,
    /// Intact events.
    events: u64,
    /// Payload bytes of the intact events.
    data_bytes: u64,
    /// The earliest and latest timestamps, µs since the Unix epoch.
    first_timestamp_us: Option<u64>,
    last_timestamp_us: Option<u64>,
    duration_s: f64,
    channels: Vec<ChannelReport>,
    skipped: Vec<SkippedReport>,
    skipped_bytes: u64,
    truncated: Option<TruncatedReport>,
}

#[derive(Debug, Serialize)]
struct ChannelReport {
    channel: String,
    events: u64,
    bytes: u64,
    /// Events per second between this channel's first and last event (`null` with fewer
    /// than two events or no time between them).
    rate_hz: Option<f64>,
    first_timestamp_us: u64,
    last_timestamp_us: u64,
    types: Vec<TypeReport>,
    decode_errors: u64,
    first_decode_error: Option<String>,
}

#[derive(Debug, Serialize)]
struct TypeReport {
    /// `package.name_t`, `unknown 0x…`, or `no fingerprint` for payloads under 8 bytes.
    name: String,
    /// `0x` and 16 hex digits (a string: JSON numbers lose u64 precision).
    fingerprint: Option<String>,
    known: bool,
    events: u64,
    decode_errors: u64,
}

#[derive(Debug, Serialize)]
struct SkippedReport {
    offset: u64,
    len: u64,
    reason: String,
}

#[derive(Debug, Serialize)]
struct TruncatedReport {
    offset: u64,
    len: u64,
}

/// What is being counted for one channel.
#[derive(Default)]
struct ChannelTally {
    events: u64,
    bytes: u64,
    first_us: u64,
    last_us: u64,
    /// Keyed by fingerprint (`None`: too short to have one).
    types: BTreeMap<Option<u64>, (u64, u64)>,
    first_decode_error: Option<String>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let report = summarise(&args.file)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", table(&report));
    }
    Ok(())
}

fn summarise(path: &std::path::Path) -> anyhow::Result<Report> {
    let mut reader = LogReader::open(path)?;
    let mut tallies: BTreeMap<String, ChannelTally> = BTreeMap::new();
    let mut skipped = Vec::new();
    let mut truncated = None;
    while let Some(item) = reader
        .next_item()
        .with_context(|| format!("reading {}", path.display()))?
    {
        match item {
            Item::Event { event, .. } => {
                let ts = event.timestamp_us;
                let tally = tallies
                    .entry(event.channel)
                    .or_insert_with(|| ChannelTally {
                        first_us: ts,
                        last_us: ts,
                        ..Default::default()
                    });
                tally.events += 1;
                tally.bytes += event.data.len() as u64;
                tally.first_us = tally.first_us.min(ts);
                tally.last_us = tally.last_us.max(ts);
                let fingerprint = lcmtypes::peek_fingerprint(&event.data);
                let counts = tally.types.entry(fingerprint).or_default();
                counts.0 += 1;
                if let Some(t) = fingerprint.and_then(lcmtypes::type_by_fingerprint) {
                    if let Err(e) = (t.validate)(&event.data) {
                        counts.1 += 1;
                        tally
                            .first_decode_error
                            .get_or_insert_with(|| e.to_string());
                    }
                }
            }
            Item::Skipped(s) => skipped.push(SkippedReport {
                offset: s.offset,
                len: s.len,
                reason: s.reason.to_string(),
            }),
            Item::Truncated(t) => {
                truncated = Some(TruncatedReport {
                    offset: t.offset,
                    len: t.len,
                })
            }
        }
    }
    let channels: Vec<ChannelReport> = tallies.into_iter().map(channel_report).collect();
    let first = channels.iter().map(|c| c.first_timestamp_us).min();
    let last = channels.iter().map(|c| c.last_timestamp_us).max();
    Ok(Report {
        file: path.display().to_string(),
        file_bytes: reader.offset(),
        events: channels.iter().map(|c| c.events).sum(),
        data_bytes: channels.iter().map(|c| c.bytes).sum(),
        first_timestamp_us: first,
        last_timestamp_us: last,
        duration_s: first.zip(last).map_or(0.0, |(f, l)| (l - f) as f64 / 1e6),
        skipped_bytes: skipped.iter().map(|s| s.len).sum(),
        channels,
        skipped,
        truncated,
    })
}

fn channel_report((channel, t): (String, ChannelTally)) -> ChannelReport {
    let span_s = (t.last_us - t.first_us) as f64 / 1e6;
    let types = t
        .types
        .iter()
        .map(|(fp, &(events, decode_errors))| {
            let known = fp.and_then(lcmtypes::type_by_fingerprint);
            TypeReport {
                name: match (fp, known) {
                    (_, Some(k)) => k.name.to_owned(),
                    (Some(fp), None) => format!("unknown 0x{fp:016x}"),
                    (None, None) => "no fingerprint".to_owned(),
                },
                fingerprint: fp.map(|fp| format!("0x{fp:016x}")),
                known: known.is_some(),
                events,
                decode_errors,
            }
        })
        .collect::<Vec<_>>();
    ChannelReport {
        rate_hz: (t.events >= 2 && span_s > 0.0).then(|| (t.events - 1) as f64 / span_s),
        decode_errors: types.iter().map(|t| t.decode_errors).sum(),
        channel,
        events: t.events,
        bytes: t.bytes,
        first_timestamp_us: t.first_us,
        last_timestamp_us: t.last_us,
        types,
        first_decode_error: t.first_decode_error,
    }
}

/// How many types a table row names; the rest are counted.
const TYPES_SHOWN: usize = 3;

/// A channel's types for the table: the most frequent first, at most [`TYPES_SHOWN`] named.
fn type_summary(types: &[TypeReport]) -> String {
    if let [only] = types {
        return only.name.clone();
    }
    let mut sorted: Vec<&TypeReport> = types.iter().collect();
    sorted.sort_by(|a, b| b.events.cmp(&a.events).then_with(|| a.name.cmp(&b.name)));
    let mut parts: Vec<String> = sorted
        .iter()
        .take(TYPES_SHOWN)
        .map(|t| format!("{} ({})", t.name, t.events))
        .collect();
    let rest = &sorted[sorted.len().min(TYPES_SHOWN)..];
    if !rest.is_empty() {
        let events: u64 = rest.iter().map(|t| t.events).sum();
        parts.push(format!("{} more types ({events})", rest.len()));
    }
    parts.join(", ")
}

/// The report as a table for people.
fn table(r: &Report) -> String {
    let mut out = format!("log       {} ({} bytes)\n", r.file, r.file_bytes);
    out += &format!(
        "events    {} ({} bytes of data) on {} channels\n",
        r.events,
        r.data_bytes,
        r.channels.len()
    );
    if let (Some(first), Some(last)) = (r.first_timestamp_us, r.last_timestamp_us) {
        out += &format!(
            "duration  {:.3} s (timestamps {first} .. {last} µs)\n",
            r.duration_s
        );
    }
    if !r.channels.is_empty() {
        let header = [
            "CHANNEL",
            "EVENTS",
            "BYTES",
            "RATE_HZ",
            "DECODE_ERRORS",
            "TYPES",
        ];
        let rows: Vec<[String; 6]> = r
            .channels
            .iter()
            .map(|c| {
                let types = type_summary(&c.types);
                [
                    c.channel.clone(),
                    c.events.to_string(),
                    c.bytes.to_string(),
                    c.rate_hz.map_or("-".to_owned(), |hz| format!("{hz:.2}")),
                    c.decode_errors.to_string(),
                    types,
                ]
            })
            .collect();
        let mut widths = header.map(str::len);
        for row in &rows {
            for (w, cell) in widths.iter_mut().zip(row) {
                *w = (*w).max(cell.chars().count());
            }
        }
        out += "\n";
        let line = |cells: [&str; 6]| {
            let mut s = String::new();
            for (i, (cell, w)) in cells.iter().zip(widths).enumerate() {
                if i == 5 {
                    s += cell;
                } else if i == 0 {
                    s += &format!("{cell:<w$}  ");
                } else {
                    s += &format!("{cell:>w$}  ");
                }
            }
            s.trim_end().to_owned() + "\n"
        };
        out += &line(header);
        for row in &rows {
            out += &line(row.each_ref().map(String::as_str));
        }
        for c in r.channels.iter().filter(|c| c.first_decode_error.is_some()) {
            out += &format!(
                "  {}: first decode error: {}\n",
                c.channel,
                c.first_decode_error.as_deref().unwrap_or_default()
            );
        }
    }
    if !r.skipped.is_empty() {
        out += &format!(
            "\nskipped   {} ranges ({} bytes)\n",
            r.skipped.len(),
            r.skipped_bytes
        );
        for s in &r.skipped {
            out += &format!("  offset {}: {} bytes ({})\n", s.offset, s.len, s.reason);
        }
    }
    if let Some(t) = &r.truncated {
        out += &format!(
            "truncated final event at offset {} ({} bytes present)\n",
            t.offset, t.len
        );
    }
    out
}
