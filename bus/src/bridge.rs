//! A bridge between two buses: every message on one whose channel matches the pattern is
//! published, unchanged, on the other, both ways (LCM <-> Zenoh, or any two backends).
//!
//! No echo loops: a bus hears its own publications (LCM udpm loops multicast back, a Zenoh
//! session delivers to its own subscribers), so what the bridge publishes on a side would come
//! back and be sent across again. Before publishing on a side the bridge writes the message's
//! (channel, payload hash) into that side's [`Echoes`]; a message arriving from that side that
//! matches one is its own echo and is consumed, not forwarded. A backend that does not echo
//! leaves the entry waiting; the oldest of at most [`ECHO_MEMORY`] are forgotten.
//!
//! Counters per direction ([`Direction`]): messages forwarded, echoes suppressed, and
//! publishes the destination refused (dropped, with the reason logged, rate-limited by
//! `tracing`'s subscriber). Nothing else is lost silently.

use std::collections::hash_map::DefaultHasher;
use std::collections::{HashMap, VecDeque};
use std::hash::{Hash, Hasher};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use crate::{Bus, BusError, Subscription};

/// How many unanswered echo entries a side keeps before forgetting the oldest.
pub const ECHO_MEMORY: usize = 4096;

/// Which way a message went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// From the first bus (`--from`) to the second (`--to`).
    Forward,
    /// From the second bus to the first.
    Back,
}

/// The messages a side is expected to echo back, as (channel, payload) hashes. Both
/// [`Echoes::expect`] and [`Echoes::take`] take constant time (amortized).
#[derive(Debug, Default)]
pub struct Echoes {
    inner: Mutex<EchoSet>,
}

/// Entries, one per [`Echoes::expect`], numbered in order. Taking or forgetting one removes
/// the oldest of its fingerprint, so the entries owed of a fingerprint are always its newest:
/// an entry is owed if its number is at least the oldest owed of its fingerprint.
#[derive(Debug, Default)]
struct EchoSet {
    /// The numbers of the entries owed, per fingerprint, oldest first; no empty queue.
    owed: HashMap<u64, VecDeque<u64>>,
    /// How many entries are owed (the queues' lengths added up).
    len: usize,
    /// (number, fingerprint) of every entry, oldest first, including entries already taken:
    /// those are dropped when forgetting reaches them, or all at once when they have made the
    /// queue longer than twice [`ECHO_MEMORY`].
    order: VecDeque<(u64, u64)>,
    next: u64,
}

fn fingerprint(channel: &str, data: &[u8]) -> u64 {
    let mut h = DefaultHasher::new();
    channel.hash(&mut h);
    data.hash(&mut h);
    h.finish()
}

impl Echoes {
    /// Remembers that (channel, data) is about to be published on this side.
    pub fn expect(&self, channel: &str, data: &[u8]) {
        let key = fingerprint(channel, data);
        let mut set = self.inner.lock().unwrap_or_else(PoisonError::into_inner);
        set.push(key);
    }

    /// Whether (channel, data) is an echo this side owes; consumes it if so.
    pub fn take(&self, channel: &str, data: &[u8]) -> bool {
        let key = fingerprint(channel, data);
        let mut set = self.inner.lock().unwrap_or_else(PoisonError::into_inner);
        set.remove_oldest(key)
    }
}

impl EchoSet {
    /// Adds an entry for `key`, forgetting the oldest owed ones past [`ECHO_MEMORY`].
    fn push(&mut self, key: u64) {
        let number = self.next;
        self.next += 1;
        self.owed.entry(key).or_default().push_back(number);
        self.len += 1;
        self.order.push_back((number, key));
        while self.len > ECHO_MEMORY {
            let Some((number, key)) = self.order.pop_front() else {
                break;
            };
            if self.is_owed(number, key) {
                self.remove_oldest(key);
            }
        }
        // Mostly taken entries (behind an old one still owed): keep the owed, at most half.
        if self.order.len() > 2 * ECHO_MEMORY {
            let order = std::mem::take(&mut self.order);
            self.order = order
                .into_iter()
                .filter(|&(number, key)| self.is_owed(number, key))
                .collect();
        }
    }

    fn is_owed(&self, number: u64, key: u64) -> bool {
        self.owed
            .get(&key)
            .and_then(VecDeque::front)
            .is_some_and(|&oldest| oldest <= number)
    }

    /// Removes the oldest entry owed for `key`; whether there was one.
    fn remove_oldest(&mut self, key: u64) -> bool {
        let Some(numbers) = self.owed.get_mut(&key) else {
            return false;
        };
        numbers.pop_front();
        if numbers.is_empty() {
            self.owed.remove(&key);
        }
        self.len -= 1;
        true
    }
}

/// One direction's counters.
#[derive(Debug, Default)]
pub struct Counters {
    pub forwarded: AtomicU64,
    pub echoes: AtomicU64,
    pub failed: AtomicU64,
}

/// A snapshot of one direction's counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub forwarded: u64,
    pub echoes: u64,
    pub failed: u64,
}

impl Counters {
    fn snapshot(&self) -> Counts {
        Counts {
            forwarded: self.forwarded.load(Ordering::Relaxed),
            echoes: self.echoes.load(Ordering::Relaxed),
            failed: self.failed.load(Ordering::Relaxed),
        }
    }
}

/// A side of the bridge: its bus and the echoes it owes.
struct Side {
    bus: Arc<dyn Bus>,
    echoes: Echoes,
}

/// A running bridge; dropping it stops forwarding.
pub struct Bridge {
    sides: [Arc<Side>; 2],
    counters: Arc<[Counters; 2]>,
    _subscriptions: [Subscription; 2],
}

impl Bridge {
    /// Forwards every message whose channel matches `pattern` from `from` to `to` and back.
    pub fn start(from: Arc<dyn Bus>, to: Arc<dyn Bus>, pattern: &str) -> Result<Self, BusError> {
        let sides = [from, to].map(|bus| {
            Arc::new(Side {
                bus,
                echoes: Echoes::default(),
            })
        });
        let counters: Arc<[Counters; 2]> = Arc::default();
        let forward = |src: usize, dst: usize| -> Result<Subscription, BusError> {
            let (source, dest) = (Arc::clone(&sides[src]), Arc::clone(&sides[dst]));
            let counters = Arc::clone(&counters);
            sides[src].bus.subscribe_bytes(
                pattern,
                Box::new(move |channel: &Arc<str>, data: &[u8]| {
                    let c = &counters[src];
                    if source.echoes.take(channel, data) {
                        c.echoes.fetch_add(1, Ordering::Relaxed);
                        return;
                    }
                    dest.echoes.expect(channel, data);
                    match dest.bus.publish(channel, data) {
                        Ok(()) => c.forwarded.fetch_add(1, Ordering::Relaxed),
                        Err(e) => {
                            // It will not come back: the entry would only wait to be forgotten.
                            dest.echoes.take(channel, data);
                            tracing::warn!("bridge: dropped a message on {channel}: {e}");
                            c.failed.fetch_add(1, Ordering::Relaxed)
                        }
                    };
                }),
            )
        };
        let subscriptions = [forward(0, 1)?, forward(1, 0)?];
        Ok(Self {
            sides,
            counters,
            _subscriptions: subscriptions,
        })
    }

    /// The counters of one direction.
    pub fn counts(&self, direction: Direction) -> Counts {
        self.counters[direction as usize].snapshot()
    }

    /// Publishes the bridge's own message (its heartbeat) on both sides without forwarding
    /// it across.
    pub fn publish_own(&self, channel: &str, data: &[u8]) -> Result<(), BusError> {
        for side in &self.sides {
            side.echoes.expect(channel, data);
            if let Err(e) = side.bus.publish(channel, data) {
                side.echoes.take(channel, data);
                return Err(e);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conformance::{collect, WAIT};
    use crate::InprocBus;
    use std::time::Duration;

    #[test]
    fn messages_cross_both_ways_once() {
        let (a, b): (Arc<dyn Bus>, Arc<dyn Bus>) = (InprocBus::new("a"), InprocBus::new("b"));
        let bridge = Bridge::start(Arc::clone(&a), Arc::clone(&b), "X|Y").unwrap();
        let (_on_a, a_rx) = collect(&*a, ".*");
        let (_on_b, b_rx) = collect(&*b, ".*");
        a.publish("X", b"from a").unwrap();
        b.publish("Y", b"from b").unwrap();
        a.publish("Z", b"not bridged").unwrap();
        // Each side sees its own message and the other's, exactly once.
        let mut on_a: Vec<_> = (0..3).map(|_| a_rx.recv_timeout(WAIT).unwrap()).collect();
        let mut on_b: Vec<_> = (0..2).map(|_| b_rx.recv_timeout(WAIT).unwrap()).collect();
        on_a.sort();
        on_b.sort();
        let m = |c: &str, d: &[u8]| (c.to_owned(), d.to_vec());
        assert_eq!(
            on_a,
            [m("X", b"from a"), m("Y", b"from b"), m("Z", b"not bridged")]
        );
        assert_eq!(on_b, [m("X", b"from a"), m("Y", b"from b")]);
        for rx in [&a_rx, &b_rx] {
            assert!(
                rx.recv_timeout(Duration::from_millis(300)).is_err(),
                "an echo"
            );
        }
        let one = Counts {
            forwarded: 1,
            echoes: 1,
            failed: 0,
        };
        assert_eq!(bridge.counts(Direction::Forward), one);
        assert_eq!(bridge.counts(Direction::Back), one);
    }

    #[test]
    fn own_messages_reach_both_sides_and_do_not_cross() {
        let (a, b): (Arc<dyn Bus>, Arc<dyn Bus>) = (InprocBus::new("a"), InprocBus::new("b"));
        let bridge = Bridge::start(Arc::clone(&a), Arc::clone(&b), ".*").unwrap();
        let (_on_a, a_rx) = collect(&*a, ".*");
        let (_on_b, b_rx) = collect(&*b, ".*");
        bridge.publish_own("ACTOR_STATUS", b"me").unwrap();
        for rx in [&a_rx, &b_rx] {
            assert_eq!(rx.recv_timeout(WAIT).unwrap().1, b"me");
            assert!(rx.recv_timeout(Duration::from_millis(300)).is_err());
        }
        assert_eq!(bridge.counts(Direction::Forward).forwarded, 0);
    }

    #[test]
    fn echoes_are_forgotten_oldest_first() {
        let echoes = Echoes::default();
        echoes.expect("C", b"first");
        for i in 0..ECHO_MEMORY {
            echoes.expect("C", &i.to_le_bytes());
        }
        assert!(!echoes.take("C", b"first"), "the oldest is forgotten");
        assert!(echoes.take("C", &0usize.to_le_bytes()));
        assert!(!echoes.take("C", &0usize.to_le_bytes()), "consumed");
        echoes.expect("C", b"twice");
        echoes.expect("C", b"twice");
        assert!(echoes.take("C", b"twice") && echoes.take("C", b"twice"));
        assert!(!echoes.take("C", b"twice"));
        assert!(
            !echoes.take("D", &1usize.to_le_bytes()),
            "the channel counts"
        );
    }

    #[test]
    fn the_memory_bound_counts_what_is_owed() {
        let echoes = Echoes::default();
        let n = |i: usize| i.to_le_bytes();
        // Answered echoes take no room: an unanswered one outlives many times the bound.
        echoes.expect("C", b"old");
        for i in 0..3 * ECHO_MEMORY {
            echoes.expect("C", &n(i));
            assert!(echoes.take("C", &n(i)));
        }
        let set = echoes.inner.lock().unwrap();
        assert!(
            set.order.len() <= 2 * ECHO_MEMORY,
            "taken entries are dropped"
        );
        drop(set);
        // Exactly ECHO_MEMORY owed entries are kept; one more forgets the oldest.
        for i in 1..ECHO_MEMORY {
            echoes.expect("C", &n(i));
        }
        assert_eq!(echoes.inner.lock().unwrap().len, ECHO_MEMORY);
        echoes.expect("C", &n(ECHO_MEMORY));
        assert!(!echoes.take("C", b"old"), "forgotten at the bound");
        assert!(echoes.take("C", &n(1)), "the next oldest is kept");
        // Of two equal entries, taking consumes the older; forgetting reaches the next one.
        let echoes = Echoes::default();
        echoes.expect("C", b"twice");
        echoes.expect("C", b"other");
        echoes.expect("C", b"twice");
        assert!(echoes.take("C", b"twice"));
        for i in 0..ECHO_MEMORY - 1 {
            echoes.expect("D", &n(i));
        }
        assert!(!echoes.take("C", b"other"), "forgotten");
        assert!(echoes.take("C", b"twice"), "the newer one is still owed");
        echoes.expect("C", b"twice");
        echoes.expect("C", b"twice");
        for i in 0..ECHO_MEMORY - 1 {
            echoes.expect("E", &n(i));
        }
        assert!(echoes.take("C", b"twice"), "one of two is forgotten");
        assert!(!echoes.take("C", b"twice"));
    }
}
