//! Reading a log, with resynchronisation after damage.
//!
//! At each position the reader expects an event. A header *validates* when it starts with the
//! sync word, its channel length is in `1..=MAX_CHANNEL_LEN`, its data length is within the
//! bound, its channel name is UTF-8 without NUL, and the whole event lies inside the log.
//! An event that validates is delivered when the next bytes are the sync word (or the end of
//! the log), or when no other event that validates starts inside it; otherwise its lengths
//! are taken to be damaged, it is skipped and reading goes on at the event inside it.
//!
//! When nothing validates at a position, the reader scans forward byte by byte for the next
//! sync word whose header validates and reports the bytes in between as [`Skipped`]. When
//! the log ends inside an event and no event that validates follows it, that event is
//! [`Truncated`] and reading ends.
//!
//! liblcm's reader (`lcm_eventlog_read_next_event`, 1.3.1 as shipped by Debian) also scans
//! for the sync word and rejects channel lengths outside `1..1000` and negative data
//! lengths, and it also wants the sync word or the end of the file after each event — but
//! at the first event that fails any of that it stops, dropping the rest of the log.
//!
//! There is no checksum in the format: damage inside a payload cannot be seen, and a damaged
//! length that happens to end exactly on a later sync word swallows the events in between.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use crate::buffer::Window;
use crate::format::{u32_at, Header, HEADER_LEN, SYNC};
use crate::{
    Event, EventLogError, Item, SkipReason, Skipped, Truncated, DEFAULT_MAX_DATA_LEN,
    MAX_CHANNEL_LEN, MAX_DATA_LEN_LIMIT,
};

const SYNC_BYTES: [u8; 4] = SYNC.to_be_bytes();

/// Reads [`Item`]s from an event log. An iterator of `Result<Item, EventLogError>`; the only
/// errors are I/O errors of the underlying stream, after which iteration ends.
#[derive(Debug)]
pub struct LogReader<R> {
    window: Window<R>,
    pos: u64,
    max_data_len: u32,
    done: bool,
}

/// What the bytes at one position are.
enum Parse {
    /// A header that validates and the whole event, which ends at `end`.
    Event { header: Header, end: u64 },
    /// A plausible start of an event that the log cuts short.
    Truncated,
    /// Not an event.
    Invalid(SkipReason),
}

/// Which candidates a resynchronisation scan stops at.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Accept {
    /// Only whole events that validate.
    Whole,
    /// Also the plausible start of a truncated final event.
    WholeOrTruncated,
}

impl LogReader<File> {
    /// Opens the log file at `path`.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, EventLogError> {
        let path = path.as_ref();
        let file = File::open(path).map_err(|source| EventLogError::Open {
            path: path.to_owned(),
            source,
        })?;
        Ok(Self::new(file))
    }
}

impl<R: Read> LogReader<R> {
    /// Reads a log from `src` (no need to wrap it in a `BufReader`: reads are chunked).
    pub fn new(src: R) -> Self {
        Self {
            window: Window::new(src),
            pos: 0,
            max_data_len: DEFAULT_MAX_DATA_LEN,
            done: false,
        }
    }

    /// Sets the largest data length a header may claim (default [`DEFAULT_MAX_DATA_LEN`],
    /// at most [`MAX_DATA_LEN_LIMIT`]); longer claims are treated as damage.
    pub fn with_max_data_len(mut self, max: u32) -> Self {
        self.max_data_len = max.min(MAX_DATA_LEN_LIMIT);
        self
    }

    /// The offset of the next item.
    pub fn offset(&self) -> u64 {
        self.pos
    }

    /// The next item, or `None` at the end of the log.
    pub fn next_item(&mut self) -> Result<Option<Item>, EventLogError> {
        if self.done {
            return Ok(None);
        }
        let result = self.step();
        if !matches!(result, Ok(Some(_))) {
            self.done = true;
        }
        result
    }

    fn step(&mut self) -> Result<Option<Item>, EventLogError> {
        let p = self.pos;
        self.window.release(p);
        self.window.fill(p + 1)?;
        if self.window.end() <= p {
            return Ok(None);
        }
        match self.parse_at(p)? {
            Parse::Event { header, end } => {
                let event = self.event_at(p, &header);
                if !self.followed_by_sync(end)? {
                    if let Some(q) = self.scan(p + 1, Some(end), Accept::Whole)? {
                        return Ok(Some(self.skip_to(p, q, SkipReason::Overlap)));
                    }
                }
                self.pos = end;
                Ok(Some(Item::Event { offset: p, event }))
            }
            Parse::Invalid(reason) => match self.scan(p + 1, None, Accept::WholeOrTruncated)? {
                Some(q) => Ok(Some(self.skip_to(p, q, reason))),
                None => {
                    let q = self.window.end();
                    Ok(Some(self.skip_to(p, q, reason)))
                }
            },
            Parse::Truncated => match self.scan(p + 1, None, Accept::Whole)? {
                Some(q) => Ok(Some(self.skip_to(p, q, SkipReason::PastEnd))),
                None => {
                    let end = self.window.end();
                    self.pos = end;
                    self.done = true;
                    Ok(Some(Item::Truncated(Truncated {
                        offset: p,
                        len: end - p,
                    })))
                }
            },
        }
    }

    fn skip_to(&mut self, p: u64, q: u64, reason: SkipReason) -> Item {
        self.pos = q;
        Item::Skipped(Skipped {
            offset: p,
            len: q - p,
            reason,
        })
    }

    /// What the bytes at `p` are. Reads at most the event's claimed extent.
    fn parse_at(&mut self, p: u64) -> Result<Parse, EventLogError> {
        let header_end = p + HEADER_LEN as u64;
        self.window.fill(header_end)?;
        let h = self.window.get(p, header_end);
        let n = h.len().min(4);
        if h[..n] != SYNC_BYTES[..n] {
            return Ok(Parse::Invalid(SkipReason::BadSync));
        }
        if h.len() >= 24 {
            let channel_len = u32_at(h, 20);
            if channel_len == 0 || channel_len > MAX_CHANNEL_LEN {
                return Ok(Parse::Invalid(SkipReason::BadChannelLength(channel_len)));
            }
        }
        if h.len() >= 28 {
            let data_len = u32_at(h, 24);
            if data_len > self.max_data_len {
                return Ok(Parse::Invalid(SkipReason::BadDataLength(data_len)));
            }
        }
        let Ok(h) = <&[u8; HEADER_LEN]>::try_from(h) else {
            return Ok(Parse::Truncated);
        };
        let header = Header::decode(h);
        let channel_end = header_end + u64::from(header.channel_len);
        self.window.fill(channel_end)?;
        let channel = self.window.get(header_end, channel_end);
        let complete = channel.len() as u64 == u64::from(header.channel_len);
        if channel.contains(&0) {
            return Ok(Parse::Invalid(SkipReason::BadChannelName));
        }
        if let Err(e) = std::str::from_utf8(channel) {
            // An incomplete last character is fine only where the log is cut short.
            if e.error_len().is_some() || complete {
                return Ok(Parse::Invalid(SkipReason::BadChannelName));
            }
        }
        if !complete {
            return Ok(Parse::Truncated);
        }
        let end = channel_end + u64::from(header.data_len);
        self.window.fill(end)?;
        if self.window.end() < end {
            return Ok(Parse::Truncated);
        }
        Ok(Parse::Event { header, end })
    }

    /// The event at `p`, whose header and bytes [`Self::parse_at`] has checked.
    fn event_at(&self, p: u64, header: &Header) -> Event {
        let channel_start = p + HEADER_LEN as u64;
        let data_start = channel_start + u64::from(header.channel_len);
        let data_end = data_start + u64::from(header.data_len);
        let channel = self.window.get(channel_start, data_start);
        Event {
            number: header.number,
            timestamp_us: header.timestamp_us,
            channel: String::from_utf8_lossy(channel).into_owned(),
            data: self.window.get(data_start, data_end).to_vec(),
        }
    }

    /// Whether the bytes at `end` are the sync word, the start of it cut by the end of the
    /// log, or nothing at all.
    fn followed_by_sync(&mut self, end: u64) -> Result<bool, EventLogError> {
        self.window.fill(end + 4)?;
        let next = self.window.get(end, end + 4);
        Ok(next == &SYNC_BYTES[..next.len()])
    }

    /// The first position at or after `from` (and before `limit`) where a candidate starts.
    fn scan(
        &mut self,
        from: u64,
        limit: Option<u64>,
        accept: Accept,
    ) -> Result<Option<u64>, EventLogError> {
        let mut q = from;
        loop {
            if limit.is_some_and(|l| q >= l) {
                return Ok(None);
            }
            self.window.fill(q + 1)?;
            let available = self.window.end();
            if q >= available {
                return Ok(None);
            }
            let stop = limit.map_or(available, |l| l.min(available));
            let found = self
                .window
                .get(q, stop)
                .iter()
                .position(|&b| b == SYNC_BYTES[0]);
            let Some(i) = found else {
                q = stop;
                if limit.is_none() {
                    self.window.release(q);
                }
                continue;
            };
            q += i as u64;
            match self.parse_at(q)? {
                Parse::Event { .. } => return Ok(Some(q)),
                Parse::Truncated if accept == Accept::WholeOrTruncated => return Ok(Some(q)),
                _ => {
                    q += 1;
                    if limit.is_none() {
                        self.window.release(q);
                    }
                }
            }
        }
    }

    /// Bytes the reader holds in memory (for tests of the allocation bound).
    #[cfg(test)]
    pub(crate) fn buffer_capacity(&self) -> usize {
        self.window.capacity()
    }
}

impl<R: Read> Iterator for LogReader<R> {
    type Item = Result<Item, EventLogError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.next_item().transpose()
    }
}

#[cfg(test)]
mod tests;
