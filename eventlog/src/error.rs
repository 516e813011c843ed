use std::path::PathBuf;

use thiserror::Error;

/// What can go wrong reading or writing an event log. The I/O cause is the error's
/// `source()`, not part of its message. Damage inside a log is not an error:
/// the reader reports it as [`crate::Item::Skipped`] and [`crate::Item::Truncated`].
#[derive(Debug, Error)]
pub enum EventLogError {
    /// A log file could not be opened or created.
    #[error("cannot open event log {path}")]
    Open {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Reading or writing the underlying stream failed.
    #[error("event log I/O failed")]
    Io(#[from] std::io::Error),
    /// A channel name an event log cannot hold.
    #[error("cannot log channel {channel:?}: {reason}")]
    BadChannel { channel: String, reason: String },
    /// An event whose data is longer than the writer's bound.
    #[error("cannot log {len} bytes on channel {channel:?}: more than the {max}-byte maximum")]
    DataTooLong {
        channel: String,
        len: usize,
        max: u32,
    },
}
