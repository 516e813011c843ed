//! Writing a log.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use crate::format::{Header, HEADER_LEN};
use crate::{EventLogError, DEFAULT_MAX_DATA_LEN, MAX_CHANNEL_LEN};

/// Writes events to a log, numbering them 0, 1, 2 … in the order written (as liblcm's
/// `lcm_eventlog_write_event` does). Refuses what a reader would reject: empty channels,
/// channels longer than [`MAX_CHANNEL_LEN`] or holding a NUL, data longer than
/// [`DEFAULT_MAX_DATA_LEN`]. Call [`LogWriter::flush`] or [`LogWriter::into_inner`] at the
/// end: dropping a buffered writer flushes it but swallows the error.
#[derive(Debug)]
pub struct LogWriter<W: Write> {
    out: W,
    next_number: u64,
    bytes_written: u64,
}

impl LogWriter<BufWriter<File>> {
    /// Creates (or truncates) the log file at `path`.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, EventLogError> {
        let path = path.as_ref();
        let file = File::create(path).map_err(|source| EventLogError::Open {
            path: path.to_owned(),
            source,
        })?;
        Ok(Self::new(BufWriter::with_capacity(256 * 1024, file)))
    }
}

impl<W: Write> LogWriter<W> {
    /// A writer whose first event gets number 0.
    pub fn new(out: W) -> Self {
        Self {
            out,
            next_number: 0,
            bytes_written: 0,
        }
    }

    /// Appends one event and returns the number it was given. On an I/O error the log may
    /// end with part of this event (a reader reports it as truncated).
    pub fn write(
        &mut self,
        timestamp_us: u64,
        channel: &str,
        data: &[u8],
    ) -> Result<u64, EventLogError> {
        check_channel(channel)?;
        let data_len = u32::try_from(data.len())
            .ok()
            .filter(|&n| n <= DEFAULT_MAX_DATA_LEN)
            .ok_or_else(|| EventLogError::DataTooLong {
                channel: channel.to_owned(),
                len: data.len(),
                max: DEFAULT_MAX_DATA_LEN,
            })?;
        let number = self.next_number;
        let header = Header {
            number,
            timestamp_us,
            channel_len: channel.len() as u32,
            data_len,
        };
        self.out.write_all(&header.encode())?;
        self.out.write_all(channel.as_bytes())?;
        self.out.write_all(data)?;
        self.next_number += 1;
        self.bytes_written += (HEADER_LEN + channel.len() + data.len()) as u64;
        Ok(number)
    }

    /// How many events have been written.
    pub fn events_written(&self) -> u64 {
        self.next_number
    }

    /// How many bytes have been written, headers included.
    pub fn bytes_written(&self) -> u64 {
        self.bytes_written
    }

    /// Flushes the underlying writer.
    pub fn flush(&mut self) -> Result<(), EventLogError> {
        Ok(self.out.flush()?)
    }

    /// Flushes and returns the underlying writer.
    pub fn into_inner(mut self) -> Result<W, EventLogError> {
        self.out.flush()?;
        Ok(self.out)
    }
}

fn check_channel(channel: &str) -> Result<(), EventLogError> {
    let reason = if channel.is_empty() {
        "it is empty".to_owned()
    } else if channel.len() > MAX_CHANNEL_LEN as usize {
        format!(
            "it is {} bytes long, more than the {MAX_CHANNEL_LEN} an event log holds",
            channel.len()
        )
    } else if channel.contains('\0') {
        "it holds a NUL byte".to_owned()
    } else {
        return Ok(());
    };
    Err(EventLogError::BadChannel {
        channel: channel.to_owned(),
        reason,
    })
}
