//! The LCM backend: `udpm://`, `memq://` and `file://` buses through FFI to liblcm.
//!
//! Each [`LcmBus`] owns one `lcm_t` and one handle thread that calls `lcm_handle_timeout`
//! (50 ms) in a loop and so runs every handler. Publishing is allowed from any thread (liblcm
//! is internally synchronized; publishes to a `file://…?mode=w` log are serialized here, as
//! liblcm's log writer is not). Subscribing is allowed from any thread, handlers included.
//! Dropping a [`Subscription`] stops delivery at once: once the drop returns the handler is
//! not called again (off the handle thread, the drop waits for a call in progress to end).
//! The `lcm_unsubscribe` itself and freeing the handler happen on the handle thread between
//! two dispatches, because liblcm mishandles an unsubscribe during a dispatch (see [`ffi`]).
//! Dropping the bus stops its thread (within one 50 ms wait) and destroys the `lcm_t`.
//!
//! A [`Bus::subscribe_bytes`] handler borrows each payload from liblcm's receive buffer (no
//! copy; typed subscriptions and actors use it); a [`Bus::subscribe`] handler gets a
//! [`crate::Received`] whose payload is copied once per message, shared by all of them.
//!
//! Patterns are regular expressions matched against the whole channel name: the bus checks
//! them with the `regex` crate (as the in-process bus does) and hands them to liblcm as
//! `(PATTERN)`, which liblcm anchors as `^(PATTERN)$` and matches with GLib's PCRE engine.
//! The two agree on the syntax channel patterns use (`CAM_.*`, `A|B`, `[0-9]+`, `\d`).
//!
//! Each subscription queues at most [`LcmOptions::queue_capacity`] received messages waiting
//! for its handler (liblcm's default, 30); past that liblcm drops new ones.
//!
//! The handle thread starts receiving at the first subscription, so a `file://` log being
//! read is not replayed into the void before anyone listens. Subscriptions made after that
//! may miss the log's beginning (with `speed=0` the replay is quick): subscribe one pattern
//! that covers every channel needed. [`LcmBus::replay_finished`] tells when the log has ended.

mod dispatch;
mod ffi;

use std::collections::HashMap;
use std::ffi::{c_int, c_void, CStr, CString};
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, OnceLock, PoisonError, Weak};
use std::thread::{self, JoinHandle, ThreadId};
use std::time::Duration;

use self::dispatch::{DispatchStats, SubCell};
use self::ffi::{Lcm, SubHandle, MAX_CHANNEL_LEN, MAX_MESSAGE_SIZE};
use crate::handler::{subscribe_through_any, AnyHandler};
use crate::{Bus, BusError, BusUrl, ChannelPattern, Scheme, Subscription};

/// How long one `lcm_handle_timeout` waits; bounds how late the thread notices a stop or an
/// unsubscribe to carry out.
const HANDLE_TIMEOUT_MS: c_int = 50;

/// How long the handle thread pauses after `lcm_handle_timeout` failed, so that a broken
/// receive path cannot spin a core.
const ERROR_BACKOFF: Duration = Duration::from_millis(50);

/// Tuning for [`LcmBus::open_with`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LcmOptions {
    /// How many received messages may wait for one subscription's handler before liblcm
    /// drops new ones; 0 means no limit. liblcm's default is 30.
    pub queue_capacity: u32,
}

impl Default for LcmOptions {
    fn default() -> Self {
        Self { queue_capacity: 30 }
    }
}

/// Which provider a URL names, and for `file://` which way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Udpm,
    Memq,
    FileRead,
    FileWrite,
}

impl Kind {
    fn of(url: &str) -> Result<Self, BusError> {
        let parsed = BusUrl::parse(url)?;
        match parsed.scheme {
            Scheme::Udpm => Ok(Self::Udpm),
            Scheme::Memq => Ok(Self::Memq),
            Scheme::File => {
                // liblcm reads unless the option `mode=w` is given (options are split on '&').
                let writes = parsed
                    .rest
                    .split_once('?')
                    .is_some_and(|(_, opts)| opts.split('&').any(|kv| kv == "mode=w"));
                Ok(if writes {
                    Self::FileWrite
                } else {
                    Self::FileRead
                })
            }
            Scheme::Inproc | Scheme::Zenoh => Err(BusError::BadUrl {
                url: url.to_owned(),
                reason: "not an LCM URL: expected udpm://GROUP:PORT?ttl=0, memq:// or \
                         file:///PATH?mode=r|w"
                    .to_owned(),
            }),
        }
    }

    /// What to check when `lcm_create` refuses a URL of this kind.
    fn open_hint(self) -> &'static str {
        match self {
            Self::Udpm => {
                "liblcm refused it (its reason is on stderr): udpm needs a multicast group and \
                 port such as udpm://239.255.76.67:7667?ttl=0, with only the options ttl and \
                 recv_buf_size"
            }
            Self::Memq => "liblcm refused it (its reason is on stderr): memq takes no options",
            Self::FileRead => {
                "liblcm could not read it (its reason is on stderr): reading (mode=r, the \
                 default) needs an existing LCM log with at least one event"
            }
            Self::FileWrite => {
                "liblcm could not create the log (its reason is on stderr): mode=w needs a \
                 writable directory"
            }
        }
    }
}

/// An LCM bus: one `lcm_t` and its handle thread. Open it with [`crate::open`] or
/// [`LcmBus::open`]; dropping it stops the thread and destroys the `lcm_t`.
pub struct LcmBus {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

/// A live subscription as the bus keeps it.
struct Registered {
    sub: SubHandle,
    cell: CellPtr,
}

/// A [`SubCell`] handed to liblcm as `userdata`; freed only by the bus.
struct CellPtr(NonNull<SubCell>);

// SAFETY: `SubCell` is `Sync` (atomics and a `Mutex` around a `Send` handler), and the pointer
// is freed by exactly one owner (see `Shared`).
unsafe impl Send for CellPtr {}

impl CellPtr {
    fn new(cell: SubCell) -> Self {
        Self(NonNull::from(Box::leak(Box::new(cell))))
    }

    fn as_user(&self) -> *mut c_void {
        self.0.as_ptr().cast()
    }

    fn cell(&self) -> &SubCell {
        // SAFETY: a `CellPtr` is freed only by `free`, which consumes it.
        unsafe { self.0.as_ref() }
    }

    /// Frees the cell and its handler.
    ///
    /// # Safety
    /// liblcm must no longer be able to call the handler: the subscription has been
    /// unsubscribed (or never made) and no dispatch that started before is running.
    unsafe fn free(self) {
        // SAFETY: the pointer came from `Box::leak` in `new`; the caller's contract.
        drop(unsafe { Box::from_raw(self.0.as_ptr()) });
    }
}

/// What the handle thread does next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// No subscription yet (or a `mode=w` log): nothing to receive.
    Idle,
    /// Calling `lcm_handle_timeout`.
    Receiving,
    /// The log being read has ended.
    Finished,
}

struct Control {
    stop: bool,
    phase: Phase,
    /// Subscriptions dropped, for the handle thread to unsubscribe and free.
    retired: Vec<Registered>,
}

/// The state a bus shares with its handle thread and its subscriptions.
///
/// Ownership of the [`SubCell`]s: a cell is in `subs` while subscribed, in
/// `control.retired` once its [`Subscription`] is dropped; the handle thread unsubscribes and
/// frees retired cells between dispatches, and `Drop` frees whatever is left after the thread
/// has ended (the thread holds an `Arc<Shared>`, so `Drop` never runs while it dispatches).
struct Shared {
    lcm: Lcm,
    url: String,
    kind: Kind,
    options: LcmOptions,
    handle_thread: OnceLock<ThreadId>,
    subs: Mutex<HashMap<u64, Registered>>,
    next_id: AtomicU64,
    control: Mutex<Control>,
    wake: Condvar,
    /// Serializes publishes to a `mode=w` log (liblcm's log writer is not thread-safe).
    write_lock: Mutex<()>,
    stats: Arc<DispatchStats>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl LcmBus {
    /// Opens the LCM bus `url` (`udpm://…`, `memq://`, `file://…`) with default options.
    pub fn open(url: &str) -> Result<Self, BusError> {
        Self::open_with(url, LcmOptions::default())
    }

    /// Opens the LCM bus `url` with `options`.
    pub fn open_with(url: &str, options: LcmOptions) -> Result<Self, BusError> {
        let kind = Kind::of(url)?;
        let c_url = CString::new(url).map_err(|_| BusError::BadUrl {
            url: url.to_owned(),
            reason: "contains a NUL byte".to_owned(),
        })?;
        let lcm = Lcm::create(&c_url).ok_or_else(|| BusError::Open {
            url: url.to_owned(),
            reason: kind.open_hint().to_owned(),
        })?;
        let shared = Arc::new(Shared {
            lcm,
            url: url.to_owned(),
            kind,
            options,
            handle_thread: OnceLock::new(),
            subs: Mutex::default(),
            next_id: AtomicU64::new(0),
            control: Mutex::new(Control {
                stop: false,
                phase: Phase::Idle,
                retired: Vec::new(),
            }),
            wake: Condvar::new(),
            write_lock: Mutex::new(()),
            stats: Arc::default(),
        });
        let for_thread = Arc::clone(&shared);
        let thread = thread::Builder::new()
            .name("lcm-handle".into())
            .spawn(move || handle_loop(for_thread))
            .map_err(|e| BusError::Open {
                url: url.to_owned(),
                reason: format!("cannot start the handle thread: {e}"),
            })?;
        // Set before `open` returns, so before any subscription can ask.
        let _ = shared.handle_thread.set(thread.thread().id());
        Ok(Self {
            shared,
            thread: Some(thread),
        })
    }

    /// How many handler calls have panicked on this bus (each panic is caught; the message
    /// is dropped and the subscription continues).
    pub fn handler_panics(&self) -> u64 {
        self.shared.stats.handler_panics.load(Ordering::Relaxed)
    }

    /// Whether this bus reads a `file://` log that has been replayed to its end. Always
    /// `false` for other buses.
    pub fn replay_finished(&self) -> bool {
        lock(&self.shared.control).phase == Phase::Finished
    }

    /// Waits up to `timeout` for [`LcmBus::replay_finished`]; returns whether it is.
    pub fn wait_replay_finished(&self, timeout: Duration) -> bool {
        let control = lock(&self.shared.control);
        let (control, _) = self
            .shared
            .wake
            .wait_timeout_while(control, timeout, |c| c.phase != Phase::Finished)
            .unwrap_or_else(PoisonError::into_inner);
        control.phase == Phase::Finished
    }
}

impl Drop for LcmBus {
    fn drop(&mut self) {
        lock(&self.shared.control).stop = true;
        self.shared.wake.notify_all();
        if let Some(thread) = self.thread.take() {
            // Dropped from inside one of its own handlers: the thread ends by itself once the
            // handler returns, and destroys the `lcm_t` then.
            if thread.thread().id() != thread::current().id() {
                let _ = thread.join();
            }
        }
    }
}

/// Checks a channel name for publishing and NUL-terminates it on the stack.
fn channel_cstr<'b>(
    channel: &str,
    buf: &'b mut [u8; MAX_CHANNEL_LEN + 1],
) -> Result<&'b CStr, BusError> {
    let bad = |reason: String| BusError::BadChannel {
        channel: channel.to_owned(),
        reason,
    };
    let bytes = channel.as_bytes();
    if bytes.is_empty() {
        return Err(bad("LCM channel names cannot be empty".to_owned()));
    }
    if bytes.len() > MAX_CHANNEL_LEN {
        return Err(bad(format!(
            "{} bytes long; LCM carries at most {MAX_CHANNEL_LEN}",
            bytes.len()
        )));
    }
    if bytes.contains(&0) {
        return Err(bad("contains a NUL byte".to_owned()));
    }
    buf[..bytes.len()].copy_from_slice(bytes);
    buf[bytes.len()] = 0;
    CStr::from_bytes_with_nul(&buf[..=bytes.len()]).map_err(|e| bad(e.to_string()))
}

impl Bus for LcmBus {
    fn publish(&self, channel: &str, data: &[u8]) -> Result<(), BusError> {
        let mut buf = [0u8; MAX_CHANNEL_LEN + 1];
        let c_channel = channel_cstr(channel, &mut buf)?;
        let failed = |reason: String| BusError::Publish {
            channel: channel.to_owned(),
            reason,
        };
        if data.len() > MAX_MESSAGE_SIZE {
            return Err(failed(format!(
                "the message is {} bytes; LCM carries at most {MAX_MESSAGE_SIZE}",
                data.len()
            )));
        }
        let status = match self.shared.kind {
            Kind::FileRead => {
                return Err(failed(format!(
                    "'{}' is a log opened for reading; record with file:///PATH?mode=w",
                    self.shared.url
                )))
            }
            Kind::FileWrite => {
                let _serialized = lock(&self.shared.write_lock);
                self.shared.lcm.publish(c_channel, data)
            }
            Kind::Udpm | Kind::Memq => self.shared.lcm.publish(c_channel, data),
        };
        if status == 0 {
            Ok(())
        } else {
            Err(failed(format!(
                "liblcm returned {status} (last OS error: {})",
                std::io::Error::last_os_error()
            )))
        }
    }

    subscribe_through_any!();

    fn url(&self) -> &str {
        &self.shared.url
    }
}

impl LcmBus {
    /// [`Bus::subscribe`] and [`Bus::subscribe_bytes`]: checks the pattern, registers the
    /// handler with liblcm and starts receiving.
    fn subscribe_any(&self, pattern: &str, handler: AnyHandler) -> Result<Subscription, BusError> {
        let shared = &self.shared;
        let bad = |reason: String| BusError::BadPattern {
            pattern: pattern.to_owned(),
            reason,
        };
        // A regular expression by itself, not only once wrapped (ChannelPattern checks), so
        // that wrapping it cannot change its meaning.
        ChannelPattern::new(pattern)?;
        let c_pattern = CString::new(format!("({pattern})"))
            .map_err(|_| bad("contains a NUL byte".to_owned()))?;

        // For udpm this sets up receiving (socket, group membership, self test) now, so a
        // message published after `subscribe` returns is not missed, and reports if it fails.
        if shared.kind == Kind::Udpm && shared.lcm.fileno() < 0 {
            return Err(BusError::Open {
                url: shared.url.clone(),
                reason: "liblcm cannot receive on it (details on stderr): check that the port \
                         can be shared (SO_REUSEADDR) and that multicast reaches this host (for \
                         loopback only: ttl=0 and a route for 224.0.0.0/4 on lo)"
                    .to_owned(),
            });
        }

        let cell = CellPtr::new(SubCell::new(pattern, handler, Arc::clone(&shared.stats)));
        // SAFETY: the cell stays alive until the handle thread (or `Shared::drop`) frees it
        // after unsubscribing with no dispatch running.
        let sub = unsafe {
            shared
                .lcm
                .subscribe(&c_pattern, dispatch::on_message, cell.as_user())
        };
        let Some(sub) = sub else {
            // SAFETY: liblcm refused the subscription, so it never saw the cell.
            unsafe { cell.free() };
            return Err(bad(
                "liblcm refused it as a GLib regular expression (details on stderr)".to_owned(),
            ));
        };
        let capacity = c_int::try_from(shared.options.queue_capacity).unwrap_or(c_int::MAX);
        shared.lcm.set_queue_capacity(&sub, capacity);

        let id = shared.next_id.fetch_add(1, Ordering::Relaxed);
        lock(&shared.subs).insert(id, Registered { sub, cell });
        {
            let mut control = lock(&shared.control);
            if control.phase == Phase::Idle && shared.kind != Kind::FileWrite {
                control.phase = Phase::Receiving;
            }
        }
        shared.wake.notify_all();

        let weak: Weak<Shared> = Arc::downgrade(shared);
        Ok(Subscription::new(move || {
            // The bus may be gone; then it has freed the subscription already.
            if let Some(shared) = weak.upgrade() {
                let registered = lock(&shared.subs).remove(&id);
                if let Some(registered) = registered {
                    shared.retire(registered);
                }
            }
        }))
    }
}

impl Shared {
    fn on_handle_thread(&self) -> bool {
        self.handle_thread.get() == Some(&thread::current().id())
    }

    /// Stops delivery to a subscription now and leaves unsubscribing and freeing it to the
    /// handle thread.
    fn retire(&self, registered: Registered) {
        registered.cell.cell().deactivate(self.on_handle_thread());
        lock(&self.control).retired.push(registered);
        self.wake.notify_all();
    }

    /// Unsubscribes and frees retired subscriptions.
    ///
    /// # Safety
    /// No `lcm_handle` may be running on this bus.
    unsafe fn bury(&self, retired: Vec<Registered>) {
        for Registered { sub, cell } in retired {
            // SAFETY: no dispatch is running (the caller's contract), so liblcm frees the
            // subscription now and cannot call the handler again.
            unsafe {
                self.lcm.unsubscribe(sub);
                cell.free();
            }
        }
    }
}

impl Drop for Shared {
    fn drop(&mut self) {
        // The handle thread has ended (it held an `Arc<Shared>`), so nothing dispatches.
        let mut left: Vec<Registered> = lock(&self.subs).drain().map(|(_, r)| r).collect();
        left.append(&mut lock(&self.control).retired);
        // SAFETY: no `lcm_handle` is running (see above).
        unsafe { self.bury(left) };
    }
}

/// The handle thread: receives and dispatches, and carries out unsubscribes between
/// dispatches, until the bus is dropped.
fn handle_loop(shared: Arc<Shared>) {
    dispatch::enter_handle_thread();
    let mut errors: u64 = 0;
    loop {
        let (phase, retired) = {
            let mut control = lock(&shared.control);
            while !control.stop && control.phase != Phase::Receiving && control.retired.is_empty() {
                control = shared
                    .wake
                    .wait(control)
                    .unwrap_or_else(PoisonError::into_inner);
            }
            if control.stop {
                break;
            }
            (control.phase, std::mem::take(&mut control.retired))
        };
        // SAFETY: this thread is the only one that calls `lcm_handle`, and it is not in it.
        // Dropping handlers here may drop the last `LcmBus`, which only flags `stop`.
        unsafe { shared.bury(retired) };
        if phase != Phase::Receiving {
            continue;
        }
        // SAFETY: only this thread calls it, never from inside a handler (handlers cannot
        // reach the `Lcm`).
        let status = unsafe { shared.lcm.handle_timeout(HANDLE_TIMEOUT_MS) };
        dispatch::message_done();
        if status >= 0 {
            continue;
        }
        if shared.kind == Kind::FileRead {
            // liblcm's log reader returns -1 from now on: the replay is over.
            tracing::debug!(url = %shared.url, "LCM log replay finished");
            lock(&shared.control).phase = Phase::Finished;
            shared.wake.notify_all();
            continue;
        }
        errors += 1;
        if errors.is_power_of_two() {
            tracing::warn!(
                url = %shared.url,
                count = errors,
                "lcm_handle_timeout failed (liblcm's reason is on stderr); retrying"
            );
        }
        let control = lock(&shared.control);
        let _ = shared
            .wake
            .wait_timeout_while(control, ERROR_BACKOFF, |c| !c.stop)
            .unwrap_or_else(PoisonError::into_inner);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kind_follows_the_url() {
        assert_eq!(
            Kind::of("udpm://239.255.76.67:7667?ttl=0").unwrap(),
            Kind::Udpm
        );
        assert_eq!(Kind::of("memq://").unwrap(), Kind::Memq);
        assert_eq!(Kind::of("file:///tmp/a.lcm").unwrap(), Kind::FileRead);
        assert_eq!(
            Kind::of("file:///tmp/a.lcm?mode=r&speed=0").unwrap(),
            Kind::FileRead
        );
        assert_eq!(
            Kind::of("file:///tmp/a.lcm?speed=0&mode=w").unwrap(),
            Kind::FileWrite
        );
        assert!(matches!(
            Kind::of("inproc://x"),
            Err(BusError::BadUrl { .. })
        ));
        assert!(matches!(Kind::of("tcp://x"), Err(BusError::BadUrl { .. })));
    }

    #[test]
    fn channel_names_are_nul_terminated_on_the_stack() {
        let mut buf = [0xffu8; MAX_CHANNEL_LEN + 1];
        assert_eq!(
            channel_cstr("CAM", &mut buf).unwrap().to_bytes_with_nul(),
            b"CAM\0"
        );
        let longest = "C".repeat(MAX_CHANNEL_LEN);
        assert_eq!(
            channel_cstr(&longest, &mut buf).unwrap().to_bytes(),
            longest.as_bytes()
        );
        for bad in ["", "A\0", &"C".repeat(MAX_CHANNEL_LEN + 1)] {
            assert!(matches!(
                channel_cstr(bad, &mut buf),
                Err(BusError::BadChannel { .. })
            ));
        }
    }
}
