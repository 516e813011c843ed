//! LCM event logs: the file format `lcm-logger` writes and `lcm-logplayer` and Python's
//! `lcm.EventLog` read.
//!
//! A log is a sequence of events. Each is a 28-byte big-endian header — sync word
//! `0xEDA1DA01` (u32), event number (u64), timestamp in µs since the Unix epoch (u64), channel
//! length (u32), data length (u32) — then the channel name (no NUL) and the data.
//!
//! [`LogWriter`] writes events to any [`std::io::Write`], numbering them 0, 1, 2 … as liblcm
//! does. [`LogReader`] reads from any [`std::io::Read`] and yields [`Item`]s: every intact
//! event, and for a damaged log the byte ranges it had to skip ([`Skipped`]) and a truncated
//! final event ([`Truncated`]). After damage it resynchronises on the next sync word whose
//! header validates, where liblcm's own reader stops at the first bad header.
//!
//! ```
//! use eventlog::{Item, LogReader, LogWriter};
//! let mut w = LogWriter::new(Vec::new());
//! w.write(1_000_000, "CHANNEL", b"payload").unwrap();
//! let bytes = w.into_inner().unwrap();
//! let items: Vec<Item> = LogReader::new(&bytes[..]).collect::<Result<_, _>>().unwrap();
//! let Item::Event { offset, event } = &items[0] else { panic!() };
//! assert_eq!((*offset, event.number, event.channel.as_str()), (0, 0, "CHANNEL"));
//! ```

mod buffer;
mod error;
mod event;
mod format;
mod reader;
mod writer;

pub use error::EventLogError;
pub use event::{Event, Item, SkipReason, Skipped, Truncated};
pub use format::{DEFAULT_MAX_DATA_LEN, HEADER_LEN, MAX_CHANNEL_LEN, MAX_DATA_LEN_LIMIT, SYNC};
pub use reader::LogReader;
pub use writer::LogWriter;
