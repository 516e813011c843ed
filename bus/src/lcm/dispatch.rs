//! What runs on an [`super::LcmBus`]'s handle thread when liblcm dispatches a message: the C
//! callback, and the per-subscription state it reaches through liblcm's `userdata`.
//!
//! A [`crate::BytesHandler`] (what [`crate::BusExt::subscribe_msg`] uses) borrows the
//! payload straight from liblcm's receive buffer: no copy. A [`crate::Handler`] (what actors
//! use: they keep the bytes) gets an owned [`Received`]: the payload is copied once into a
//! shared [`Bytes`] per message, however many
//! such subscriptions match it, and only if one does. Channel names are interned per handle
//! thread, so a message costs at most one allocation. Nothing unwinds into liblcm: a
//! panicking handler is caught, counted, logged (the 1st, 2nd, 4th … time) and its
//! subscription keeps going.

use std::cell::RefCell;
use std::collections::HashSet;
use std::ffi::{c_char, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use super::ffi::lcm_recv_buf_t;
use crate::handler::AnyHandler;
use crate::{Bytes, Received};

/// How many distinct channel names a handle thread remembers before starting over.
const MAX_INTERNED_CHANNELS: usize = 1024;

/// Counters shared by a bus and all of its subscriptions.
#[derive(Debug, Default)]
pub(super) struct DispatchStats {
    /// Calls of a handler that panicked.
    pub(super) handler_panics: AtomicU64,
}

impl AnyHandler {
    /// Calls the handler with the message liblcm is dispatching, catching a panic. Returns
    /// the channel name (for reporting) and whether the handler returned normally.
    ///
    /// # Safety
    /// `rbuf` and `channel` are what liblcm passed to the running callback.
    unsafe fn call(
        &mut self,
        rbuf: *const lcm_recv_buf_t,
        channel: *const c_char,
    ) -> (Arc<str>, bool) {
        // The cache is borrowed only while a message is built, never while a handler runs.
        match self {
            Self::Owned(handler) => {
                // SAFETY: the caller's contract.
                let msg = CACHE.with(|c| unsafe { c.borrow_mut().received(rbuf, channel) });
                let ok = catch_unwind(AssertUnwindSafe(|| handler(&msg))).is_ok();
                (msg.channel, ok)
            }
            Self::Bytes(handler) => {
                // SAFETY: the caller's contract.
                let name = CACHE.with(|c| unsafe { c.borrow_mut().channel(rbuf, channel) });
                // SAFETY: the caller's contract; the slice does not outlive this call.
                let data = unsafe { payload(rbuf) };
                let ok = catch_unwind(AssertUnwindSafe(|| handler(&name, data))).is_ok();
                (name, ok)
            }
        }
    }
}

/// One subscription as liblcm's callback sees it (its `userdata`).
pub(super) struct SubCell {
    /// Cleared when the [`crate::Subscription`] is dropped; the handler is not called after.
    active: AtomicBool,
    /// Locked by the handle thread around each call, and by a dropping thread while it
    /// clears `active`, so that no call starts or is still running once the drop returns.
    handler: Mutex<AnyHandler>,
    pattern: Box<str>,
    stats: Arc<DispatchStats>,
}

impl SubCell {
    pub(super) fn new(pattern: &str, handler: AnyHandler, stats: Arc<DispatchStats>) -> Self {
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

/// The payload of a receive buffer.
///
/// # Safety
/// `rbuf` is what liblcm passed to the running callback; the slice must not be used after
/// the callback returns.
unsafe fn payload<'a>(rbuf: *const lcm_recv_buf_t) -> &'a [u8] {
    // SAFETY: liblcm passes a receive buffer whose `data` holds `data_size` bytes, alive for
    // the duration of the callback (`data` may be null when `data_size` is 0).
    unsafe {
        let rbuf = &*rbuf;
        if rbuf.data.is_null() || rbuf.data_size == 0 {
            &[]
        } else {
            std::slice::from_raw_parts(rbuf.data.cast::<u8>(), rbuf.data_size as usize)
        }
    }
}

/// The message being dispatched, as far as handlers have needed it.
struct Current {
    rbuf: *const lcm_recv_buf_t,
    channel: Arc<str>,
    /// The owned copy of the payload, made for the first [`crate::Handler`] that wants one.
    data: Option<Bytes>,
}

/// The message being dispatched and the interned channel names of one handle thread.
#[derive(Default)]
struct DispatchCache {
    /// Set on handle threads only: they forget each message once it is dispatched, so a
    /// receive buffer reused at the same address is never mistaken for the previous message.
    /// (liblcm's udpm self test dispatches on the subscribing thread; that gets no cache.)
    enabled: bool,
    current: Option<Current>,
    channels: HashSet<Arc<str>>,
}

thread_local! {
    static CACHE: RefCell<DispatchCache> = RefCell::default();
}

impl DispatchCache {
    /// The channel name of the message in `rbuf`, looked up once per dispatched message.
    ///
    /// # Safety
    /// `rbuf` and `channel` are what liblcm passed to the running callback.
    unsafe fn channel(&mut self, rbuf: *const lcm_recv_buf_t, channel: *const c_char) -> Arc<str> {
        if let Some(current) = &self.current {
            if current.rbuf == rbuf {
                return Arc::clone(&current.channel);
            }
        }
        // SAFETY: liblcm passes a valid NUL-terminated channel, alive during the callback.
        let name = unsafe { CStr::from_ptr(channel) }.to_bytes();
        if !self.enabled {
            return String::from_utf8_lossy(name).into();
        }
        let name = self.intern(name);
        self.current = Some(Current {
            rbuf,
            channel: Arc::clone(&name),
            data: None,
        });
        name
    }

    /// The [`Received`] for `rbuf` on `channel`, its payload copied once per dispatched
    /// message.
    ///
    /// # Safety
    /// `rbuf` and `channel` are what liblcm passed to the running callback.
    unsafe fn received(&mut self, rbuf: *const lcm_recv_buf_t, channel: *const c_char) -> Received {
        // SAFETY: the caller's contract.
        let channel = unsafe { self.channel(rbuf, channel) };
        // SAFETY: the caller's contract; the bytes are copied before the callback returns.
        let copy = || Bytes::copy_from_slice(unsafe { payload(rbuf) });
        let data = match &mut self.current {
            Some(current) if current.rbuf == rbuf => current.data.get_or_insert_with(copy).clone(),
            _ => copy(),
        };
        Received { channel, data }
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
        let mut handler = cell.handler.lock().unwrap_or_else(PoisonError::into_inner);
        if !cell.active.load(Ordering::Acquire) {
            return; // dropped while we waited for the lock
        }
        // SAFETY: `rbuf` and `channel` come straight from liblcm.
        let (channel, ok) = unsafe { handler.call(rbuf, channel) };
        if !ok {
            let n = cell.stats.handler_panics.fetch_add(1, Ordering::Relaxed) + 1;
            if n.is_power_of_two() {
                tracing::error!(
                    pattern = &*cell.pattern,
                    channel = &*channel,
                    count = n,
                    "an LCM subscription handler panicked; the message was dropped and the \
                     subscription continues"
                );
            }
        }
    }));
}
