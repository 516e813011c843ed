//! The in-process bus: no system package, the default.
//!
//! Publishing enqueues and, unless a delivery is under way already, delivers: the publishing
//! thread calls the matching handlers itself, for its message and for every one published
//! meanwhile, oldest first. One delivery runs at a time, so handlers are called one at a time
//! and in publish order, as a delivery thread would call them, and a single-threaded run is
//! deterministic; but no thread has to be woken per message (a message in a lock-step frame
//! crosses the bus in a function call, not two context switches). Handlers may publish and
//! subscribe: that is queued and done by the same delivery once the handler returns. A
//! handler that panics is logged and unsubscribed; the others go on. On request
//! ([`InprocBus::account_delivery`]) the bus sums the CPU time its deliveries take.

use std::collections::{HashMap, VecDeque};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock, PoisonError, Weak};
use std::time::Duration;

use crate::{Bus, BusError, ChannelPattern, Handler, Received, Subscription};

struct Subscriber {
    id: u64,
    pattern: ChannelPattern,
    handler: Handler,
}

enum Job {
    Deliver(Received),
    Subscribe(Box<Subscriber>),
    Unsubscribe(u64),
}

/// What is waiting, and whether some thread is delivering it.
#[derive(Default)]
struct Queue {
    jobs: VecDeque<Job>,
    delivering: bool,
}

#[derive(Default)]
struct Shared {
    queue: Mutex<Queue>,
    /// Only the delivering thread locks it.
    subscribers: Mutex<Vec<Subscriber>>,
    /// Whether deliveries are timed ([`InprocBus::account_delivery`]).
    account: AtomicBool,
    /// CPU time spent delivering, ns.
    busy_ns: AtomicU64,
}

/// The CPU time the calling thread has run, ns (`clock_gettime(CLOCK_THREAD_CPUTIME_ID)`);
/// `None` where the clock cannot be read.
fn thread_cpu_ns() -> Option<u64> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec for the call's duration, and the clock id is
    // a constant every Linux has; on failure `ts` is not read.
    if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } != 0 {
        return None;
    }
    Some(u64::try_from(ts.tv_sec).ok()? * 1_000_000_000 + u64::try_from(ts.tv_nsec).ok()?)
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Shared {
    /// Queues `job`; delivers it and what else is queued, unless a delivery is under way.
    fn submit(&self, job: Job) {
        {
            let mut queue = lock(&self.queue);
            queue.jobs.push_back(job);
            if queue.delivering {
                return;
            }
            queue.delivering = true;
        }
        let started = self
            .account
            .load(Ordering::Relaxed)
            .then(thread_cpu_ns)
            .flatten();
        let mut subscribers = lock(&self.subscribers);
        loop {
            let job = {
                let mut queue = lock(&self.queue);
                match queue.jobs.pop_front() {
                    Some(job) => job,
                    None => {
                        queue.delivering = false;
                        break;
                    }
                }
            };
            match job {
                Job::Subscribe(s) => subscribers.push(*s),
                Job::Unsubscribe(id) => subscribers.retain(|s| s.id != id),
                Job::Deliver(msg) => deliver(&mut subscribers, &msg),
            }
        }
        drop(subscribers);
        if let Some(t0) = started {
            let t1 = thread_cpu_ns().unwrap_or(t0);
            self.busy_ns
                .fetch_add(t1.saturating_sub(t0), Ordering::Relaxed);
        }
    }
}

/// Calls every handler whose pattern matches `msg`; one that panics is dropped.
fn deliver(subscribers: &mut Vec<Subscriber>, msg: &Received) {
    let mut panicked = Vec::new();
    for s in subscribers.iter_mut() {
        if s.pattern.matches(&msg.channel) {
            // A handler's state is its own: after a panic it is dropped, never called again.
            if catch_unwind(AssertUnwindSafe(|| (s.handler)(msg))).is_err() {
                panicked.push(s.id);
            }
        }
    }
    if !panicked.is_empty() {
        tracing::error!(
            channel = &*msg.channel,
            "{} handler(s) panicked on a message of this channel; unsubscribed",
            panicked.len()
        );
        subscribers.retain(|s| !panicked.contains(&s.id));
    }
}

/// The in-process bus. Open it with [`crate::open`]`("inproc")` or [`InprocBus::named`].
pub struct InprocBus {
    url: String,
    shared: Arc<Shared>,
    next_id: AtomicU64,
}

fn registry() -> &'static Mutex<HashMap<String, Weak<InprocBus>>> {
    static REGISTRY: OnceLock<Mutex<HashMap<String, Weak<InprocBus>>>> = OnceLock::new();
    REGISTRY.get_or_init(Default::default)
}

impl InprocBus {
    /// A new, private in-process bus.
    pub fn new(url: &str) -> Arc<Self> {
        Arc::new(Self {
            url: url.to_owned(),
            shared: Arc::default(),
            next_id: AtomicU64::new(0),
        })
    }

    /// The in-process bus called `name` (`""` is the default one): every `open` of
    /// `inproc://NAME` in this process while it is alive returns the same bus.
    pub fn named(name: &str) -> Arc<dyn Bus> {
        let mut reg = lock(registry());
        reg.retain(|_, bus| bus.strong_count() > 0);
        if let Some(bus) = reg.get(name).and_then(Weak::upgrade) {
            return bus;
        }
        let url = if name.is_empty() {
            "inproc".to_owned()
        } else {
            format!("inproc://{name}")
        };
        let bus = Self::new(&url);
        reg.insert(name.to_owned(), Arc::downgrade(&bus));
        bus
    }

    /// From now on, sums the CPU time of every delivery (two reads of the thread's CPU clock
    /// each): see [`InprocBus::delivery_time`].
    pub fn account_delivery(&self) {
        self.shared.account.store(true, Ordering::Relaxed);
    }

    /// The CPU time deliveries took since [`InprocBus::account_delivery`] (zero without it),
    /// on whichever threads published: the bus's own cost (matching patterns, calling
    /// handlers, and what the handlers do, such as waking an actor's thread).
    pub fn delivery_time(&self) -> Duration {
        Duration::from_nanos(self.shared.busy_ns.load(Ordering::Relaxed))
    }
}

impl Bus for InprocBus {
    fn publish(&self, channel: &str, data: &[u8]) -> Result<(), BusError> {
        self.publish_owned(channel, data.to_vec())
    }

    fn publish_owned(&self, channel: &str, data: Vec<u8>) -> Result<(), BusError> {
        self.shared.submit(Job::Deliver(Received {
            channel: channel.into(),
            data: data.into(),
        }));
        Ok(())
    }

    fn subscribe(&self, pattern: &str, handler: Handler) -> Result<Subscription, BusError> {
        let pattern = ChannelPattern::new(pattern)?;
        let id = self.next_id.fetch_add(1, Ordering::Relaxed);
        self.shared.submit(Job::Subscribe(Box::new(Subscriber {
            id,
            pattern,
            handler,
        })));
        let shared = Arc::downgrade(&self.shared);
        Ok(Subscription::new(move || {
            // The bus may already be gone; then there is nothing to unsubscribe from.
            if let Some(shared) = shared.upgrade() {
                shared.submit(Job::Unsubscribe(id));
            }
        }))
    }

    fn url(&self) -> &str {
        &self.url
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conformance::{self, collect, WAIT};

    #[test]
    fn conforms() {
        let bus = InprocBus::new("inproc");
        conformance::all(&*bus, &*bus, "");
    }

    /// A handler that publishes on `to` what it gets on `from`.
    fn echo(bus: &Arc<InprocBus>, from: &str, to: &'static str) -> Subscription {
        let echo = Arc::clone(bus);
        bus.subscribe(
            from,
            Box::new(move |m: &Received| {
                echo.publish(to, &m.data).unwrap();
            }),
        )
        .unwrap()
    }

    #[test]
    fn handlers_may_publish() {
        let bus = InprocBus::new("inproc");
        let _sub = echo(&bus, "PING", "PONG");
        let (_p, rx) = collect(&*bus, "PONG");
        bus.publish("PING", b"hi").unwrap();
        assert_eq!(rx.recv_timeout(WAIT).unwrap().1, b"hi");
    }

    #[test]
    fn what_a_handler_publishes_comes_after_what_was_published_before() {
        let bus = InprocBus::new("inproc");
        let _sub = echo(&bus, "A", "B");
        let (_all, rx) = collect(&*bus, ".*");
        bus.publish("A", b"1").unwrap();
        bus.publish("A", b"2").unwrap();
        let got: Vec<(String, Vec<u8>)> = (0..4).map(|_| rx.recv_timeout(WAIT).unwrap()).collect();
        let got: Vec<(&str, &[u8])> = got.iter().map(|(c, d)| (&c[..], &d[..])).collect();
        assert_eq!(
            got,
            [("A", &b"1"[..]), ("B", b"1"), ("A", b"2"), ("B", b"2")]
        );
    }

    #[test]
    fn a_handler_that_panics_is_dropped_and_the_others_go_on() {
        let bus = InprocBus::new("inproc");
        let _bad = bus
            .subscribe("C", Box::new(|_: &Received| panic!("a broken handler")))
            .unwrap();
        let (_good, rx) = collect(&*bus, "C");
        bus.account_delivery();
        bus.publish("C", b"x").unwrap();
        bus.publish("C", b"y").unwrap();
        assert_eq!(rx.recv_timeout(WAIT).unwrap().1, b"x");
        assert_eq!(rx.recv_timeout(WAIT).unwrap().1, b"y");
        assert!(bus.delivery_time() > Duration::ZERO);
    }

    #[test]
    fn named_buses_are_shared_while_alive() {
        let a = InprocBus::named("shared-test");
        let b = InprocBus::named("shared-test");
        let (_s, rx) = collect(&*b, "C");
        a.publish("C", b"x").unwrap();
        assert_eq!(rx.recv_timeout(WAIT).unwrap().1, b"x");
        assert_eq!(a.url(), "inproc://shared-test");
    }
}
