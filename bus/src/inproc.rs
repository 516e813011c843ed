//! The in-process bus: no system package, the default.
//!
//! Publishing enqueues; one delivery thread per bus calls the matching handlers in publish
//! order. Handlers may publish (no re-entrancy: they only enqueue). Messages are delivered in
//! the order they were published, so a single-threaded run is deterministic.

use std::collections::HashMap;
use std::sync::mpsc;
use std::sync::{Arc, Mutex, OnceLock, Weak};
use std::thread;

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

/// The in-process bus. Open it with [`crate::open`]`("inproc")` or [`InprocBus::named`].
pub struct InprocBus {
    url: String,
    queue: Mutex<mpsc::Sender<Job>>,
    next_id: std::sync::atomic::AtomicU64,
}

fn registry() -> &'static Mutex<HashMap<String, Weak<InprocBus>>> {
    static REGISTRY: OnceLock<Mutex<HashMap<String, Weak<InprocBus>>>> = OnceLock::new();
    REGISTRY.get_or_init(Default::default)
}

impl InprocBus {
    /// A new, private in-process bus.
    pub fn new(url: &str) -> Arc<Self> {
        let (tx, rx) = mpsc::channel::<Job>();
        thread::Builder::new()
            .name("inproc-bus".into())
            .spawn(move || deliver(rx))
            .expect("spawning the in-process bus thread");
        Arc::new(Self {
            url: url.to_owned(),
            queue: Mutex::new(tx),
            next_id: Default::default(),
        })
    }

    /// The in-process bus called `name` (`""` is the default one): every `open` of
    /// `inproc://NAME` in this process while it is alive returns the same bus.
    pub fn named(name: &str) -> Arc<dyn Bus> {
        let mut reg = registry().lock().unwrap_or_else(|p| p.into_inner());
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

    fn send(&self, job: Job) -> Result<(), BusError> {
        self.queue
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .send(job)
            .map_err(|_| BusError::Closed)
    }
}

fn deliver(rx: mpsc::Receiver<Job>) {
    let mut subscribers: Vec<Box<Subscriber>> = Vec::new();
    for job in rx {
        match job {
            Job::Subscribe(s) => subscribers.push(s),
            Job::Unsubscribe(id) => subscribers.retain(|s| s.id != id),
            Job::Deliver(msg) => {
                for s in subscribers.iter_mut() {
                    if s.pattern.matches(&msg.channel) {
                        (s.handler)(&msg);
                    }
                }
            }
        }
    }
}

impl Bus for InprocBus {
    fn publish(&self, channel: &str, data: &[u8]) -> Result<(), BusError> {
        self.publish_owned(channel, data.to_vec())
    }

    fn publish_owned(&self, channel: &str, data: Vec<u8>) -> Result<(), BusError> {
        self.send(Job::Deliver(Received {
            channel: channel.into(),
            data: data.into(),
        }))
    }

    fn subscribe(&self, pattern: &str, handler: Handler) -> Result<Subscription, BusError> {
        let pattern = ChannelPattern::new(pattern)?;
        let id = self
            .next_id
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.send(Job::Subscribe(Box::new(Subscriber {
            id,
            pattern,
            handler,
        })))?;
        let queue = self.queue.lock().unwrap_or_else(|p| p.into_inner()).clone();
        Ok(Subscription::new(move || {
            // The bus may already be gone; then there is nothing to unsubscribe from.
            let _ = queue.send(Job::Unsubscribe(id));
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

    #[test]
    fn handlers_may_publish() {
        let bus = InprocBus::new("inproc");
        let echo = Arc::clone(&bus);
        let _sub = bus
            .subscribe(
                "PING",
                Box::new(move |m: &Received| {
                    echo.publish("PONG", &m.data).unwrap();
                }),
            )
            .unwrap();
        let (_p, rx) = collect(&*bus, "PONG");
        bus.publish("PING", b"hi").unwrap();
        assert_eq!(rx.recv_timeout(WAIT).unwrap().1, b"hi");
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
