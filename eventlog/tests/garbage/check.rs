//! What the log reader must do with any input. Shared by the garbage test and the
//! `eventlog_read` fuzz target in `fuzz/` (which includes this file by path).
//!
//! For any bytes `log`, reading yields items that
//! - tile the log: the first starts at 0, each starts where the previous ended, the last ends
//!   at the end, `Truncated` only comes last, and no item is empty;
//! - deliver events that are what the bytes at their offsets say, each a *valid* event
//!   (sync word, channel length in `1..=MAX_CHANNEL_LEN`, data length within the default bound,
//!   channel UTF-8 without NUL, the whole event inside the log);
//! - deliver every *clean* event — a valid event at `s` with no 0xED byte (the sync word's
//!   first) anywhere in it after `s` — at `s`, unless a delivered event swallows it (starts
//!   before `s` and ends after it); a delivered event that holds the start of another valid
//!   event must end on the sync word or at the end of the log (its lengths cannot be told
//!   from damage: the format has no checksum);
//! - are the same however the stream hands out its bytes.
//!
//! A test that knows which events of a log are intact (their bytes untouched, no 0xED in
//! them after the sync word) therefore knows they are clean and delivered unless swallowed.

use std::io::{self, Read};

use eventlog::{Item, LogReader, DEFAULT_MAX_DATA_LEN, HEADER_LEN, MAX_CHANNEL_LEN, SYNC};

/// A valid event found by [`valid_event_at`]: where it starts and how long it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Span {
    pub offset: usize,
    pub len: usize,
}

fn be32(b: &[u8], at: usize) -> u32 {
    u32::from_be_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

fn be64(b: &[u8], at: usize) -> u64 {
    u64::from_be_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

/// The valid event at `s`, if there is one (the reader's rules, written out independently).
pub fn valid_event_at(log: &[u8], s: usize) -> Option<Span> {
    if log.get(s) != Some(&SYNC.to_be_bytes()[0]) {
        return None; // the common case, quickly
    }
    let h = log.get(s..s + HEADER_LEN)?;
    if be32(h, 0) != SYNC {
        return None;
    }
    let channel_len = be32(h, 20);
    let data_len = be32(h, 24);
    if channel_len == 0 || channel_len > MAX_CHANNEL_LEN || data_len > DEFAULT_MAX_DATA_LEN {
        return None;
    }
    let len = HEADER_LEN + channel_len as usize + data_len as usize;
    let channel = log.get(s + HEADER_LEN..s + HEADER_LEN + channel_len as usize)?;
    if s + len > log.len() || channel.contains(&0) || std::str::from_utf8(channel).is_err() {
        return None;
    }
    Some(Span { offset: s, len })
}

/// The clean events of `log`: valid, and no 0xED byte in them after their first.
pub fn clean_events(log: &[u8]) -> Vec<Span> {
    (0..log.len())
        .filter_map(|s| valid_event_at(log, s))
        .filter(|e| !log[e.offset + 1..e.offset + e.len].contains(&SYNC.to_be_bytes()[0]))
        .collect()
}

/// Hands out at most `chunk` bytes per `read`.
pub struct Trickle<'a> {
    pub data: &'a [u8],
    pub chunk: usize,
}

impl Read for Trickle<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = buf.len().min(self.chunk).min(self.data.len());
        buf[..n].copy_from_slice(&self.data[..n]);
        self.data = &self.data[n..];
        Ok(n)
    }
}

/// Reads every item of `src`; reading bytes from memory cannot fail.
pub fn read_items(src: impl Read) -> Result<Vec<Item>, String> {
    LogReader::new(src)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| format!("reading from memory failed: {e}"))
}

/// Offset and length of an item.
pub fn extent(item: &Item) -> (u64, u64) {
    match item {
        Item::Event { offset, event } => (
            *offset,
            (HEADER_LEN + event.channel.len() + event.data.len()) as u64,
        ),
        Item::Skipped(s) => (s.offset, s.len),
        Item::Truncated(t) => (t.offset, t.len),
    }
}

/// Reads `log` (whole, and `chunk` bytes per read) and checks the invariants of the module
/// documentation. Returns the items.
pub fn check(log: &[u8], chunk: usize) -> Result<Vec<Item>, String> {
    let items = read_items(log)?;
    let trickled = read_items(Trickle {
        data: log,
        chunk: chunk.max(1),
    })?;
    if trickled != items {
        return Err(format!("reading {chunk} bytes at a time gives other items"));
    }
    check_items(log, &items)?;
    Ok(items)
}

/// The invariants of the module documentation for `items` read from `log`.
pub fn check_items(log: &[u8], items: &[Item]) -> Result<(), String> {
    let mut at = 0u64;
    for (i, item) in items.iter().enumerate() {
        let (offset, len) = extent(item);
        if offset != at || len == 0 {
            return Err(format!(
                "item {i} at {offset} (+{len}) does not follow on at {at}: {item:?}"
            ));
        }
        at += len;
        if at > log.len() as u64 {
            return Err(format!("item {i} ends at {at}, past the end of the log"));
        }
        if matches!(item, Item::Truncated(_)) && i + 1 != items.len() {
            return Err(format!("Truncated item {i} is not the last"));
        }
        if let Item::Event { event, .. } = item {
            let s = offset as usize;
            if valid_event_at(log, s)
                != Some(Span {
                    offset: s,
                    len: len as usize,
                })
            {
                return Err(format!(
                    "event {i} at {s} is not a valid event of that length"
                ));
            }
            let channel_end = s + HEADER_LEN + event.channel.len();
            if be64(log, s + 4) != event.number
                || be64(log, s + 12) != event.timestamp_us
                || &log[s + HEADER_LEN..channel_end] != event.channel.as_bytes()
                || log[channel_end..s + len as usize] != event.data[..]
            {
                return Err(format!("event {i} at {s} differs from the bytes there"));
            }
        }
    }
    if at != log.len() as u64 {
        return Err(format!("the items end at {at}, the log at {}", log.len()));
    }
    check_delivery(log, items)
}

/// Clean events are delivered unless swallowed; swallowing events end on a sync word.
fn check_delivery(log: &[u8], items: &[Item]) -> Result<(), String> {
    let events: Vec<(usize, usize)> = items
        .iter()
        .filter(|i| matches!(i, Item::Event { .. }))
        .map(|i| {
            let (o, l) = extent(i);
            (o as usize, l as usize)
        })
        .collect();
    let sync = SYNC.to_be_bytes();
    for &(o, l) in &events {
        let next = &log[o + l..(o + l + 4).min(log.len())];
        let holds_another = (o + 1..o + l).any(|s| valid_event_at(log, s).is_some());
        if holds_another && next != &sync[..next.len()] {
            return Err(format!(
                "the event at {o} (+{l}) holds another valid event but is not followed by sync"
            ));
        }
    }
    for c in clean_events(log) {
        let delivered = events.contains(&(c.offset, c.len));
        let swallowed = events
            .iter()
            .any(|&(o, l)| o < c.offset && c.offset < o + l);
        if !delivered && !swallowed {
            return Err(format!(
                "the clean event at {} (+{}) was not delivered",
                c.offset, c.len
            ));
        }
    }
    Ok(())
}
