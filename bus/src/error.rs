use thiserror::Error;

/// What can go wrong on a bus.
#[derive(Debug, Error)]
pub enum BusError {
    /// The URL does not name a bus.
    #[error("bad bus URL '{url}': {reason}")]
    BadUrl { url: String, reason: String },
    /// The URL names a backend this binary was built without.
    #[error(
        "bus URL '{url}' needs the '{feature}' backend, but this binary was built without it \
         (rebuild with `--features {feature}`)"
    )]
    NotBuilt { url: String, feature: &'static str },
    /// A subscription pattern is not a valid regular expression.
    #[error("bad channel pattern '{pattern}': {reason}")]
    BadPattern { pattern: String, reason: String },
    /// A channel name LCM cannot carry (empty, too long, or with a NUL byte).
    #[error("bad channel name '{channel}': {reason}")]
    BadChannel { channel: String, reason: String },
    /// The backend failed to open.
    #[error("cannot open bus '{url}': {reason}")]
    Open { url: String, reason: String },
    /// The backend refused or failed a publish.
    #[error("publish on '{channel}' failed: {reason}")]
    Publish { channel: String, reason: String },
    /// The bus has been shut down.
    #[error("the bus is closed")]
    Closed,
    /// A message could not be encoded for publishing.
    #[error(transparent)]
    Encode(#[from] lcmtypes::EncodeError),
}
