//! Buses chosen by URL.
//!
//! One small trait, [`Bus`]: publish bytes on a channel, subscribe to a channel or a pattern
//! (a regular expression matched against the whole channel name, as LCM does). Typed helpers
//! ([`BusExt`]) encode and decode [`lcmtypes::Message`]s on top, counting decode errors per
//! channel ([`ChannelStats`]) and reporting them rate-limited. [`actor`] delivers into actix
//! actors with `Recipient::do_send`, so no actor runtime ever blocks on bus I/O.
//!
//! Backends, picked by [`open`] from a URL:
//! - `inproc` / `inproc://NAME` — in-process, no system package, the default;
//! - `udpm://GROUP:PORT?ttl=0`, `memq://`, `file:///PATH?mode=r` — LCM through FFI to liblcm
//!   (cargo feature `lcm`);
//! - `zenoh`, `zenoh://HOST:PORT`, `zenoh://?mode=…&connect=…&listen=…&config=FILE` — Zenoh
//!   sessions across machines (cargo feature `zenoh`; see [`zenoh::url`]).

pub mod actor;
pub mod bridge;
pub mod conformance;
mod error;
#[cfg(any(feature = "lcm", feature = "zenoh"))]
mod handler;
mod inproc;
#[cfg(feature = "lcm")]
mod lcm;
mod pattern;
mod typed;
mod url;
#[cfg(feature = "zenoh")]
pub mod zenoh;

use std::sync::Arc;
use std::time::Duration;

pub use bytes::Bytes;
pub use error::BusError;
pub use inproc::InprocBus;
#[cfg(feature = "lcm")]
pub use lcm::{LcmBus, LcmOptions};
pub use pattern::ChannelPattern;
pub use typed::{BusExt, ChannelStats, DecodeReport, TypedReceived};
pub use url::{BusUrl, Scheme};
#[cfg(feature = "zenoh")]
pub use zenoh::ZenohBus;

/// One message as it arrives from a bus.
#[derive(Debug, Clone)]
pub struct Received {
    /// The channel it was published on.
    pub channel: Arc<str>,
    /// The payload: an LCM-encoded message (fingerprint first), or any bytes. Cloning it
    /// shares the bytes: the in-process bus hands every subscriber the publisher's buffer.
    pub data: Bytes,
}

/// A subscriber's callback. It runs on the thread that delivers (the in-process bus: the
/// publisher's; LCM, Zenoh: the bus's own): keep it short, hand work on
/// (an actix `do_send`, a channel send) rather than doing it there.
pub type Handler = Box<dyn FnMut(&Received) + Send + 'static>;

/// A subscriber's callback that borrows the payload (channel, bytes) instead of receiving an
/// owned [`Received`]: a backend that holds the bytes in its own buffer (LCM) hands them over
/// without copying. The slice is valid only during the call; copy what must outlive it. It
/// runs where a [`Handler`] runs.
pub type BytesHandler = Box<dyn FnMut(&Arc<str>, &[u8]) + Send + 'static>;

/// A bus: publish bytes, subscribe to channels. Shared between threads as `Arc<dyn Bus>`.
pub trait Bus: Send + Sync {
    /// Publishes `data` on `channel`.
    fn publish(&self, channel: &str, data: &[u8]) -> Result<(), BusError>;

    /// Publishes `data`, which the bus may keep instead of copying (the in-process bus passes
    /// the buffer itself to the subscribers; a camera frame is then never copied between the
    /// simulator and perception). The default goes through [`Bus::publish`].
    fn publish_owned(&self, channel: &str, data: Vec<u8>) -> Result<(), BusError> {
        self.publish(channel, &data)
    }

    /// Calls `handler` for every message whose channel matches `pattern` (a regular expression
    /// matched against the whole channel name). Delivery stops when the returned
    /// [`Subscription`] is dropped.
    fn subscribe(&self, pattern: &str, handler: Handler) -> Result<Subscription, BusError>;

    /// Like [`Bus::subscribe`], but `handler` borrows each payload, which saves a backend
    /// that receives into its own buffer a copy per message (decoders need only a slice).
    /// The default goes through [`Bus::subscribe`].
    fn subscribe_bytes(
        &self,
        pattern: &str,
        mut handler: BytesHandler,
    ) -> Result<Subscription, BusError> {
        self.subscribe(
            pattern,
            Box::new(move |r: &Received| handler(&r.channel, &r.data)),
        )
    }

    /// Waits until a subscription matching `channel` can hear what this bus publishes on it,
    /// at most `timeout`; whether one can. Where subscriptions take effect at once (in-process,
    /// LCM) this returns `true` at once; a Zenoh subscription declared on another session
    /// reaches this one a moment later, and what is published before is not delivered to it.
    fn wait_for_subscribers(&self, channel: &str, timeout: Duration) -> Result<bool, BusError> {
        let _ = (channel, timeout);
        Ok(true)
    }

    /// The URL this bus was opened from.
    fn url(&self) -> &str;
}

/// Keeps a subscription alive; dropping it unsubscribes.
#[must_use = "dropping a Subscription unsubscribes"]
pub struct Subscription {
    cancel: Option<Box<dyn FnOnce() + Send>>,
}

impl Subscription {
    /// A subscription that runs `cancel` when dropped.
    pub fn new(cancel: impl FnOnce() + Send + 'static) -> Self {
        Self {
            cancel: Some(Box::new(cancel)),
        }
    }

    /// Keeps the subscription for the life of the bus.
    pub fn forget(mut self) {
        self.cancel = None;
    }
}

impl Drop for Subscription {
    fn drop(&mut self) {
        if let Some(cancel) = self.cancel.take() {
            cancel();
        }
    }
}

impl std::fmt::Debug for Subscription {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Subscription")
            .field("active", &self.cancel.is_some())
            .finish()
    }
}

/// Checks that `url` names a bus this binary can open (without opening it): a known scheme,
/// and its backend built in.
pub fn check_url(url: &str) -> Result<BusUrl, BusError> {
    let parsed = BusUrl::parse(url)?;
    match parsed.scheme {
        Scheme::Inproc => Ok(parsed),
        Scheme::Udpm | Scheme::Memq | Scheme::File if cfg!(feature = "lcm") => Ok(parsed),
        Scheme::Udpm | Scheme::Memq | Scheme::File => Err(BusError::NotBuilt {
            url: url.to_owned(),
            feature: "lcm",
        }),
        Scheme::Zenoh if cfg!(feature = "zenoh") => Ok(parsed),
        Scheme::Zenoh => Err(BusError::NotBuilt {
            url: url.to_owned(),
            feature: "zenoh",
        }),
    }
}

/// Opens the bus a URL names. See the crate documentation for the schemes.
pub fn open(url: &str) -> Result<Arc<dyn Bus>, BusError> {
    let parsed = check_url(url)?;
    match parsed.scheme {
        Scheme::Inproc => Ok(InprocBus::named(&parsed.rest)),
        Scheme::Zenoh => open_zenoh(&parsed),
        Scheme::Udpm | Scheme::Memq | Scheme::File => open_lcm(&parsed),
    }
}

#[cfg(feature = "zenoh")]
fn open_zenoh(url: &BusUrl) -> Result<Arc<dyn Bus>, BusError> {
    Ok(Arc::new(ZenohBus::open(&url.original)?))
}

#[cfg(not(feature = "zenoh"))]
fn open_zenoh(url: &BusUrl) -> Result<Arc<dyn Bus>, BusError> {
    Err(BusError::NotBuilt {
        url: url.original.clone(),
        feature: "zenoh",
    })
}

#[cfg(feature = "lcm")]
fn open_lcm(url: &BusUrl) -> Result<Arc<dyn Bus>, BusError> {
    Ok(Arc::new(LcmBus::open(&url.original)?))
}

#[cfg(not(feature = "lcm"))]
fn open_lcm(url: &BusUrl) -> Result<Arc<dyn Bus>, BusError> {
    // check_url already refused it; the same error, should a caller come here directly.
    Err(BusError::NotBuilt {
        url: url.original.clone(),
        feature: "lcm",
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_url_knows_what_this_build_has() {
        assert!(check_url("inproc://x").is_ok());
        let zenoh = check_url("zenoh");
        if cfg!(feature = "zenoh") {
            assert!(zenoh.is_ok());
        } else {
            let e = zenoh.unwrap_err().to_string();
            assert!(e.contains("rebuild with `--features zenoh`"), "{e}");
        }
        let udpm = check_url("udpm://239.255.76.67:7667?ttl=0");
        if cfg!(feature = "lcm") {
            assert!(udpm.is_ok());
        } else {
            let e = udpm.unwrap_err().to_string();
            assert_eq!(
                e,
                "bus URL 'udpm://239.255.76.67:7667?ttl=0' needs the 'lcm' backend, but this \
                 binary was built without it (rebuild with `--features lcm`)"
            );
        }
    }
}
