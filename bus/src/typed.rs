//! Typed helpers: publish and subscribe [`lcmtypes::Message`]s, with per-channel counters.
//!
//! A message that does not decode (unknown fingerprint, truncated, bad lengths, invalid
//! UTF-8) is counted on its channel and dropped; the subscription keeps going. Errors are
//! reported through `tracing` rate-limited by count — the 1st, 2nd, 4th, 8th … error of a
//! channel — so a flood of garbage cannot flood the log, and no clock is read.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use lcmtypes::{DecodeError, Message};

use crate::{Bus, BusError, Subscription};

/// A decoded message and the channel it came on.
#[derive(Debug, Clone)]
pub struct TypedReceived<M> {
    pub channel: Arc<str>,
    pub msg: M,
}

/// Counters of one channel.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ChannelCounters {
    pub received: u64,
    pub published: u64,
    pub decode_errors: u64,
}

/// The latest decode error of a channel, with how many there have been.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecodeReport {
    pub channel: String,
    pub count: u64,
    pub last: DecodeError,
}

/// Per-channel message and error counters, shared by an actor's subscriptions.
#[derive(Debug, Default)]
pub struct ChannelStats {
    inner: Mutex<BTreeMap<String, (ChannelCounters, Option<DecodeError>)>>,
}

impl ChannelStats {
    pub fn new() -> Arc<Self> {
        Arc::default()
    }

    fn with<R>(
        &self,
        channel: &str,
        f: impl FnOnce(&mut (ChannelCounters, Option<DecodeError>)) -> R,
    ) -> R {
        let mut map = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        if !map.contains_key(channel) {
            map.insert(channel.to_owned(), Default::default());
        }
        f(map.get_mut(channel).expect("inserted above"))
    }

    /// Counts a message received and decoded on `channel`.
    pub fn received(&self, channel: &str) {
        self.with(channel, |(c, _)| c.received += 1);
    }

    /// Counts a message published on `channel`.
    pub fn published(&self, channel: &str) {
        self.with(channel, |(c, _)| c.published += 1);
    }

    /// Counts a message on `channel` that did not decode, and reports it if it is the 1st,
    /// 2nd, 4th, 8th … such error there.
    pub fn decode_error(&self, channel: &str, error: DecodeError) {
        let n = self.with(channel, |(c, last)| {
            c.received += 1;
            c.decode_errors += 1;
            *last = Some(error.clone());
            c.decode_errors
        });
        if n.is_power_of_two() {
            tracing::warn!(
                channel,
                count = n,
                "dropped a message that does not decode: {error}"
            );
        }
    }

    /// The counters of `channel` (zero if nothing was seen there).
    pub fn counters(&self, channel: &str) -> ChannelCounters {
        let map = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        map.get(channel).map(|e| e.0.clone()).unwrap_or_default()
    }

    /// Every channel's counters, by channel name.
    pub fn snapshot(&self) -> Vec<(String, ChannelCounters)> {
        let map = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        map.iter().map(|(k, v)| (k.clone(), v.0.clone())).collect()
    }

    /// The last decode error of every channel that had one.
    pub fn decode_reports(&self) -> Vec<DecodeReport> {
        let map = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        map.iter()
            .filter_map(|(k, (c, last))| {
                last.clone().map(|last| DecodeReport {
                    channel: k.clone(),
                    count: c.decode_errors,
                    last,
                })
            })
            .collect()
    }
}

/// Typed publish and subscribe on any [`Bus`].
pub trait BusExt: Bus {
    /// Encodes `msg` and publishes it on `channel`.
    fn publish_msg<M: Message>(&self, channel: &str, msg: &M) -> Result<(), BusError> {
        self.publish_owned(channel, msg.encode()?)
    }

    /// Decodes every message on channels matching `pattern` as `M` and calls `handler` with
    /// it; messages that do not decode are counted in `stats` and dropped. Decoding reads
    /// the payload where the bus holds it ([`Bus::subscribe_bytes`]), so the only copy is
    /// into the message.
    fn subscribe_msg<M, F>(
        &self,
        pattern: &str,
        stats: Arc<ChannelStats>,
        mut handler: F,
    ) -> Result<Subscription, BusError>
    where
        M: Message + Send + 'static,
        F: FnMut(TypedReceived<M>) + Send + 'static,
    {
        self.subscribe_bytes(
            pattern,
            Box::new(
                move |channel: &Arc<str>, data: &[u8]| match M::decode(data) {
                    Ok(msg) => {
                        stats.received(channel);
                        handler(TypedReceived {
                            channel: Arc::clone(channel),
                            msg,
                        });
                    }
                    Err(e) => stats.decode_error(channel, e),
                },
            ),
        )
    }
}

impl<B: Bus + ?Sized> BusExt for B {}
