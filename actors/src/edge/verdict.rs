//! An edge that ends a trial a while after the verdict (`--stop-after-verdict`) watches
//! `SELF_EVIDENCE` for the first message that carries one.

use std::sync::atomic::{AtomicI64, Ordering};
use std::sync::Arc;

use bus::{Bus, BusError, BusExt, ChannelStats, Subscription};
use lcmtypes::selfother::SelfEvidence;

use crate::channels::SELF_EVIDENCE;

/// The stamp of the first `SELF_EVIDENCE` with a verdict, as it arrives.
pub struct FirstVerdict {
    /// `i64::MAX` until one comes (an atomic has no `Option`).
    at: Arc<AtomicI64>,
    _subscription: Subscription,
}

impl FirstVerdict {
    /// Watches `bus`, counting in `stats`.
    pub fn watch(bus: &dyn Bus, stats: Arc<ChannelStats>) -> Result<Self, BusError> {
        let at = Arc::new(AtomicI64::new(i64::MAX));
        let seen = Arc::clone(&at);
        let subscription =
            bus.subscribe_msg::<SelfEvidence, _>(SELF_EVIDENCE, stats, move |m| {
                if m.msg.verdict != SelfEvidence::VERDICT_UNDECIDED {
                    seen.fetch_min(m.msg.header.utime, Ordering::Relaxed);
                }
            })?;
        Ok(Self {
            at,
            _subscription: subscription,
        })
    }

    /// The verdict's `header.utime`, once there is one.
    pub fn at(&self) -> Option<i64> {
        Some(self.at.load(Ordering::Relaxed)).filter(|&t| t != i64::MAX)
    }

    /// Whether `tail_s` seconds have passed since the verdict, at stamp `now`.
    pub fn long_ago(&self, now: i64, tail_s: f64) -> bool {
        self.at()
            .is_some_and(|at| now >= at.saturating_add((tail_s.max(0.0) * 1e6) as i64))
    }
}
