//! The Zenoh backend: `zenoh…` buses (cargo feature `zenoh`), across machines and networks
//! that do not carry multicast.
//!
//! Channel `C` travels as the key `selfother/<robot>/C` (`keys.rs`) with the same LCM-encoded
//! bytes as payload, so a bridge to LCM is a copy. [`url`] tells what a URL configures; [`qos`]
//! how each channel travels.
//!
//! Threads: Zenoh runs its own tokio runtime. Opening and closing a session block on it
//! (and panic on the tokio current-thread runtime actix runs each arbiter on), so the bus
//! opens and closes its session on a plain thread of its own; publishing and declaring
//! subscribers do not, and are allowed from any thread, actors included. Zenoh's callbacks
//! only queue what arrives: one delivery thread per bus runs every handler in arrival order,
//! so a handler may publish (and block on a congested link) without stalling Zenoh's
//! receive path. Dropping a [`Subscription`] stops delivery at once: once the drop returns the
//! handler is not called again (off the delivery thread, the drop waits for a call in
//! progress to end) and it is freed.
//!
//! A session receives its own publications when it subscribes to them, as an LCM udpm bus
//! does; two buses in one process, or in two, hear each other through the links their URLs
//! configure (a client through its router).

mod keys;
pub mod qos;
mod router;
pub mod url;

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::thread::{self, JoinHandle, ThreadId};
use std::time::{Duration, Instant};

use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::Wait;

pub use self::qos::{ChannelQos, FrameCongestion};
pub use self::router::Router;
pub use self::url::{Mode, ZenohUrl};
use crate::handler::{subscribe_through_any, AnyHandler};
use crate::{Bus, BusError, BusUrl, ChannelPattern, Received, Subscription};

/// How often [`Bus::wait_for_subscribers`] asks Zenoh again.
const MATCHING_POLL: Duration = Duration::from_millis(5);

/// How long a subscription's [`ZenohBus::sync`] waits for the answer.
const SYNC_TIMEOUT: Duration = Duration::from_secs(2);

/// One [`Bus::subscribe`] as the delivery thread sees it.
struct SubCell {
    pattern: ChannelPattern,
    /// Cleared when the subscription is dropped; checked before every call.
    alive: AtomicBool,
    /// `None` once freed. Held during a call, so a drop off the delivery thread waits for it.
    handler: Mutex<Option<AnyHandler>>,
}

enum Job {
    Deliver(Arc<SubCell>, Received),
    Stop,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A Zenoh bus: one session and one delivery thread. Open it with [`crate::open`] or
/// [`ZenohBus::open`]; dropping it stops the thread and closes the session.
pub struct ZenohBus {
    url: String,
    prefix: String,
    frames: FrameCongestion,
    session: Option<zenoh::Session>,
    publishers: Mutex<HashMap<String, Arc<Publisher<'static>>>>,
    queue: Mutex<mpsc::Sender<Job>>,
    delivery: Option<JoinHandle<()>>,
    delivery_thread: ThreadId,
}

/// Runs `f` on a plain thread of its own and waits for it: Zenoh's blocking calls panic on a
/// tokio current-thread runtime, which the caller may be on.
fn off_runtime<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Option<T> {
    thread::Builder::new()
        .name("zenoh-session".into())
        .spawn(f)
        .ok()?
        .join()
        .ok()
}

/// Opens a Zenoh session for `config` on a plain thread.
fn open_session(url: &str, config: zenoh::Config) -> Result<zenoh::Session, BusError> {
    let open_err = |reason: String| BusError::Open {
        url: url.to_owned(),
        reason,
    };
    off_runtime(move || zenoh::open(config).wait().map_err(|e| e.to_string()))
        .ok_or_else(|| open_err("the thread opening the Zenoh session panicked".to_owned()))?
        .map_err(open_err)
}

/// Closes `session` on a plain thread (also the last clone's drop blocks on Zenoh's runtime).
fn close_session(session: zenoh::Session) {
    let _ = off_runtime(move || {
        if let Err(e) = session.close().wait() {
            tracing::warn!("closing the Zenoh session: {e}");
        }
    });
}

impl ZenohBus {
    /// Opens the bus `url` names (`zenoh`, `zenoh://HOST:PORT`, `zenoh://?…`: see [`url`]).
    pub fn open(url: &str) -> Result<Self, BusError> {
        let parsed = BusUrl::parse(url)?;
        let zurl = ZenohUrl::parse(url, &parsed.rest)?;
        if zurl.mode == Mode::Client {
            tracing::info!(
                "Zenoh client of {}: waiting for a router there",
                zurl.connect.join(", ")
            );
        }
        let session = open_session(url, zurl.config(url)?)?;
        let (tx, rx) = mpsc::channel();
        let delivery = thread::Builder::new()
            .name("zenoh-bus".into())
            .spawn(move || deliver(rx))
            .map_err(|e| BusError::Open {
                url: url.to_owned(),
                reason: format!("cannot start the delivery thread: {e}"),
            })?;
        tracing::debug!(url, zid = %session.zid(), "Zenoh bus open");
        Ok(Self {
            url: url.to_owned(),
            prefix: zurl.key_prefix(),
            frames: zurl.frames,
            delivery_thread: delivery.thread().id(),
            session: Some(session),
            publishers: Mutex::default(),
            queue: Mutex::new(tx),
            delivery: Some(delivery),
        })
    }

    fn session(&self) -> Result<&zenoh::Session, BusError> {
        self.session.as_ref().ok_or(BusError::Closed)
    }

    /// The publisher of `channel`, declared with the channel's [`ChannelQos`] at first use.
    fn publisher(&self, channel: &str) -> Result<Arc<Publisher<'static>>, BusError> {
        let mut publishers = lock(&self.publishers);
        if let Some(p) = publishers.get(channel) {
            return Ok(Arc::clone(p));
        }
        let key = keys::key_of(&self.prefix, channel)?;
        let qos = ChannelQos::of(channel);
        let publisher = self
            .session()?
            .declare_publisher(key)
            .congestion_control(qos.congestion_control(self.frames))
            .priority(qos.priority())
            .express(qos.express())
            .wait()
            .map_err(|e| BusError::Publish {
                channel: channel.to_owned(),
                reason: format!("Zenoh refused the publisher: {e}"),
            })?;
        let publisher = Arc::new(publisher);
        publishers.insert(channel.to_owned(), Arc::clone(&publisher));
        Ok(publisher)
    }

    fn subscribe_any(&self, pattern: &str, handler: AnyHandler) -> Result<Subscription, BusError> {
        let pattern = ChannelPattern::new(pattern)?;
        let exprs = keys::key_exprs_for(&self.prefix, &pattern);
        let cell = Arc::new(SubCell {
            pattern,
            alive: AtomicBool::new(true),
            handler: Mutex::new(Some(handler)),
        });
        let session = self.session()?;
        let mut declared: Vec<Subscriber<()>> = Vec::with_capacity(exprs.len());
        for expr in exprs {
            let queue = lock(&self.queue).clone();
            let cell = Arc::clone(&cell);
            let prefix = self.prefix.clone();
            let subscriber = session
                .declare_subscriber(expr)
                .callback(move |sample| {
                    let Some(channel) = keys::channel_of(&prefix, sample.key_expr().as_str())
                    else {
                        return;
                    };
                    if !cell.pattern.matches(channel) {
                        return;
                    }
                    let received = Received {
                        channel: channel.into(),
                        data: sample.payload().to_bytes().into_owned().into(),
                    };
                    // The bus may be closing; then nobody is listening any more.
                    let _ = queue.send(Job::Deliver(Arc::clone(&cell), received));
                })
                .wait()
                .map_err(|e| BusError::Open {
                    url: self.url.clone(),
                    reason: format!("Zenoh refused the subscriber: {e}"),
                })?;
            declared.push(subscriber);
        }
        self.sync();
        let delivery_thread = self.delivery_thread;
        Ok(Subscription::new(move || {
            cell.alive.store(false, Ordering::SeqCst);
            // Undeclared: Zenoh calls the callbacks no more (one running may still queue).
            drop(declared);
            if thread::current().id() != delivery_thread {
                // Waits for a call in progress, then frees the handler.
                lock(&cell.handler).take();
            }
            // On the delivery thread (a handler dropping a subscription) the handler is freed
            // with the cell, once the call in progress and the queued messages are done.
        }))
    }
}

impl ZenohBus {
    /// A query round trip with the nodes this session is linked to. Zenoh handles what a link
    /// carries in order, so once the (empty) answer is back the router has taken in every
    /// declaration made before: a publisher it serves is routed to them from then on.
    fn sync(&self) {
        let Ok(session) = self.session() else {
            return;
        };
        // Not an `@` chunk: those are verbatim, so access control rules on `**` would miss it.
        let key = format!("{}/_sync", self.prefix);
        match session.get(key).timeout(SYNC_TIMEOUT).wait() {
            Ok(replies) => while replies.recv().is_ok() {},
            Err(e) => tracing::debug!("Zenoh sync query: {e}"),
        }
    }
}

/// The delivery thread: runs handlers in arrival order until told to stop.
fn deliver(rx: mpsc::Receiver<Job>) {
    for job in rx {
        let (cell, received) = match job {
            Job::Deliver(cell, received) => (cell, received),
            Job::Stop => return,
        };
        let mut handler = lock(&cell.handler);
        if !cell.alive.load(Ordering::SeqCst) {
            continue;
        }
        match handler.as_mut() {
            Some(AnyHandler::Owned(h)) => h(&received),
            Some(AnyHandler::Bytes(h)) => h(&received.channel, &received.data),
            None => {}
        }
    }
}

impl Bus for ZenohBus {
    fn publish(&self, channel: &str, data: &[u8]) -> Result<(), BusError> {
        self.publish_owned(channel, data.to_vec())
    }

    fn publish_owned(&self, channel: &str, data: Vec<u8>) -> Result<(), BusError> {
        self.publisher(channel)?
            .put(data)
            .wait()
            .map_err(|e| BusError::Publish {
                channel: channel.to_owned(),
                reason: e.to_string(),
            })
    }

    subscribe_through_any!();

    fn wait_for_subscribers(&self, channel: &str, timeout: Duration) -> Result<bool, BusError> {
        let publisher = self.publisher(channel)?;
        let error = |reason: String| BusError::Publish {
            channel: channel.to_owned(),
            reason,
        };
        // Zenoh's matching status blocks on its runtime: on a plain thread, as open and close.
        let poll = move || -> Result<bool, String> {
            let deadline = Instant::now() + timeout;
            loop {
                let matching = publisher
                    .matching_status()
                    .wait()
                    .map_err(|e| format!("Zenoh could not tell who listens: {e}"))?
                    .matching();
                if matching || Instant::now() >= deadline {
                    return Ok(matching);
                }
                thread::sleep(MATCHING_POLL);
            }
        };
        off_runtime(poll)
            .ok_or_else(|| error("the thread asking Zenoh who listens panicked".to_owned()))?
            .map_err(error)
    }

    fn url(&self) -> &str {
        &self.url
    }
}

impl Drop for ZenohBus {
    fn drop(&mut self) {
        let _ = lock(&self.queue).send(Job::Stop);
        if let Some(delivery) = self.delivery.take() {
            if thread::current().id() != self.delivery_thread {
                let _ = delivery.join();
            }
        }
        lock(&self.publishers).clear();
        if let Some(session) = self.session.take() {
            close_session(session);
        }
    }
}
