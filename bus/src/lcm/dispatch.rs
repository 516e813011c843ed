//! What runs on an [`super::LcmBus`]'s handle thread when liblcm dispatches a message: the C
//! callback, and the per-subscription state it reaches through liblcm's `userdata`.
//!
//! The payload is copied once into an `Arc<[u8]>` per message, however many subscriptions
//! match it, and channel names are interned per handle thread, so a message costs one
//! allocation. Nothing unwinds into liblcm: a panicking handler is caught, counted, logged
//! (the 1st, 2nd, 4th … time) and its subscription keeps going.

use std::cell::RefCell;
use std::collections::HashSet;
use std::ffi::{c_char, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use super::ffi::lcm_recv_buf_t;
use crate::{Handler, Received};

/// How many distinct channel names a handle thread remembers before starting over.
const MAX_INTERNED_CHANNELS: usize = 1024;

/// Counters shared by a bus and all of its subscriptions.
#[derive(Debug, Default)]
pub(super) struct DispatchStats {
    /// Calls of a handler that panicked.
    pub(super) handler_panics: AtomicU64,
}

/// One subscription as liblcm's callback sees it (its `userdata`).
pub(super) struct SubCell {
    /// Cleared when the [`crate::Subscription`] is dropped; the handler is not called after.
    active: AtomicBool,
    /// Locked by the handle thread around each call, and by a dropping thread while it
    /// clears `active`, so that no call starts or is still running once the drop returns.
    handler: Mutex<Handler>,
    pattern: Box<str>,
    stats: Arc<DispatchStats>,
}

impl SubCell {
    pub(super) fn new(pattern: &str, handler: Handler, stats: Arc<DispatchStats>) -> Self {
        Self {
            active: AtomicBool::new(true),
            handler: Mutex::new(handler),
            pattern: pattern.into(),
            stats,
        }
    }

    /// Stops delivery to this subscription. Off the handle thread this waits for a running
    /// call of the handler to return; on it (from inside a handler) it cannot wait, and need
    /// not: no other call can be running there.
    pub(super) fn deactivate(&self, on_handle_thread: bool) {
        if on_handle_thread {
            self.active.store(false, Ordering::Release);
        } else {
            let _running = self.handler.lock().unwrap_or_else(PoisonError::into_inner);
            self.active.store(false, Ordering::Release);
        }
    }
}

/// The message being dispatched and the interned channel names of one handle thread.
#[derive(Default)]
struct DispatchCache {
    /// Set on handle threads only: they forget each message once it is dispatched, so a
    /// receive buffer reused at the same address is never mistaken for the previous message.
    /// (liblcm's udpm self test dispatches on the subscribing thread; that gets no cache.)
    enabled: bool,
    /// The receive buffer of the message being dispatched, and what was made of it.
    current: Option<(*const lcm_recv_buf_t, Received)>,
    channels: HashSet<Arc<str>>,
}

thread_local! {
    static CACHE: RefCell<DispatchCache> = RefCell::default();
}

impl DispatchCache {
    /// The [`Received`] for `rbuf` on `channel`, built once per dispatched message.
    ///
    /// # Safety
    /// `rbuf` and `channel` are what liblcm passed to the running callback.
    unsafe fn received(&mut self, rbuf: *const lcm_recv_buf_t, channel: *const c_char) -> Received {
        if let Some((ptr, msg)) = &self.current {
            if *ptr == rbuf {
                return msg.clone();
            }
        }
        // SAFETY: liblcm passes a valid NUL-terminated channel and a receive buffer whose
        // `data` holds `data_size` bytes, both alive for the duration of the callback.
        let (name, data) = unsafe {
            let rbuf = &*rbuf;
            let data: &[u8] = if rbuf.data.is_null() || rbuf.data_size == 0 {
                &[]
            } else {
                std::slice::from_raw_parts(rbuf.data.cast::<u8>(), rbuf.data_size as usize)
            };
            (CStr::from_ptr(channel).to_bytes(), data)
        };
        if !self.enabled {
            return Received {
                channel: String::from_utf8_lossy(name).into(),
                data: Arc::from(data),
            };
        }
        let msg = Received {
            channel: self.intern(name),
            data: Arc::from(data),
        };
        self.current = Some((rbuf, msg.clone()));
        msg
    }

    fn intern(&mut self, name: &[u8]) -> Arc<str> {
        let name = String::from_utf8_lossy(name);
        if let Some(known) = self.channels.get(name.as_ref()) {
            return Arc::clone(known);
        }
        if self.channels.len() >= MAX_INTERNED_CHANNELS {
            self.channels.clear();
        }
        let interned: Arc<str> = Arc::from(name.as_ref());
        self.channels.insert(Arc::clone(&interned));
        interned
    }
}

/// Marks the calling thread as a handle thread (see [`DispatchCache::enabled`]).
pub(super) fn enter_handle_thread() {
    CACHE.with(|c| c.borrow_mut().enabled = true);
}

/// Forgets the message just dispatched. The handle thread calls this after every
/// `lcm_handle_timeout`, before liblcm can reuse the receive buffer for another message.
pub(super) fn message_done() {
    CACHE.with(|c| c.borrow_mut().current = None);
}

/// The handler liblcm calls for every subscription: `user` is that subscription's
/// [`SubCell`].
///
/// # Safety
/// Called by liblcm only, with the `userdata` given to `lcm_subscribe`, which points to a
/// live `SubCell` (the bus frees cells only when no dispatch is running).
pub(super) unsafe extern "C" fn on_message(
    rbuf: *const lcm_recv_buf_t,
    channel: *const c_char,
    user: *mut c_void,
) {
    // Our own code below does not panic; this only keeps a surprise from unwinding into C.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: see the function's contract.
        let cell = unsafe { &*user.cast_const().cast::<SubCell>() };
        if !cell.active.load(Ordering::Acquire) {
            return;
        }
        // SAFETY: `rbuf` and `channel` come straight from liblcm.
        let msg = CACHE.with(|c| unsafe { c.borrow_mut().received(rbuf, channel) });
        let mut handler = cell.handler.lock().unwrap_or_else(PoisonError::into_inner);
        if !cell.active.load(Ordering::Acquire) {
            return; // dropped while we waited for the lock
        }
        if catch_unwind(AssertUnwindSafe(|| handler(&msg))).is_err() {
            let n = cell.stats.handler_panics.fetch_add(1, Ordering::Relaxed) + 1;
            if n.is_power_of_two() {
                tracing::error!(
                    pattern = &*cell.pattern,
                    channel = &*msg.channel,
                    count = n,
                    "an LCM subscription handler panicked; the message was dropped and the \
                     subscription continues"
                );
            }
        }
    }));
}
