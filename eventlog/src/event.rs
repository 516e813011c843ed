use std::fmt;

/// One logged message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Event {
    /// Its position in the log as the writer numbered it (0, 1, 2 …).
    pub number: u64,
    /// When it was received, in µs since the Unix epoch.
    pub timestamp_us: u64,
    /// The channel it was published on.
    pub channel: String,
    /// The payload (for LCM messages: fingerprint, then fields).
    pub data: Vec<u8>,
}

/// What [`crate::LogReader`] yields. The items of a log cover it exactly: each starts where
/// the previous one ended, the first at offset 0, the last ending at the end of the log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Item {
    /// An intact event that starts at byte `offset` of the log.
    Event { offset: u64, event: Event },
    /// Bytes that hold no readable event; reading went on after them.
    Skipped(Skipped),
    /// The log ends inside an event; this is the last item.
    Truncated(Truncated),
}

/// A damaged byte range the reader skipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Skipped {
    /// Where the range starts, in bytes from the start of the log.
    pub offset: u64,
    /// How many bytes it holds.
    pub len: u64,
    /// Why no event could be read at `offset`.
    pub reason: SkipReason,
}

/// A final event cut short by the end of the log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Truncated {
    /// Where the cut event starts.
    pub offset: u64,
    /// How many of its bytes are present.
    pub len: u64,
}

/// Why the bytes at a position are not an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkipReason {
    /// They do not start with the sync word.
    BadSync,
    /// The header's channel length is 0 or more than [`crate::MAX_CHANNEL_LEN`].
    BadChannelLength(u32),
    /// The header's data length is more than the reader's bound.
    BadDataLength(u32),
    /// The channel name holds a NUL byte or is not UTF-8.
    BadChannelName,
    /// The lengths run over the start of a later event: the header is damaged.
    Overlap,
    /// The lengths run past the end of the log, but a later event follows: the header is
    /// damaged.
    PastEnd,
}

impl fmt::Display for SkipReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BadSync => write!(f, "no sync word"),
            Self::BadChannelLength(n) => write!(f, "impossible channel length {n}"),
            Self::BadDataLength(n) => write!(f, "impossible data length {n}"),
            Self::BadChannelName => write!(f, "channel name is not UTF-8 without NUL"),
            Self::Overlap => write!(f, "event lengths overlap the next event"),
            Self::PastEnd => write!(f, "event lengths run past the end of the log"),
        }
    }
}

impl fmt::Display for Skipped {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} bytes at offset {} ({})",
            self.len, self.offset, self.reason
        )
    }
}
