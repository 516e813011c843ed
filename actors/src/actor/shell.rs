//! The one actix actor that runs any [`Node`]: bus messages arrive in its mailbox (the bus
//! handler only takes a reference to the bytes and `do_send`s it, so the bus thread never
//! waits and a camera frame on the in-process bus is never copied), the
//! node handles them one at a time in arrival order, and the shell publishes the outputs,
//! counts everything per channel and publishes an `ACTOR_STATUS` heartbeat.
//!
//! Under [`Mailbox::Newest`] a channel of [`Node::LATEST_ONLY`] (the camera) does not queue:
//! the bus handler puts the bytes into the channel's one slot and sends the actor a wake-up
//! only when the slot was empty; a frame that finds the slot full replaces the waiting one,
//! which is counted as `superseded`.
//!
//! The heartbeat's period is wall-clock time — it is the one clock a shell reads — but its
//! `header.utime` is the last input's stamp, so nothing downstream computes on it.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicI64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use actix::{Actor, ActorContext, Addr, AsyncContext, Context, Handler, Message as ActixMessage};
use bus::{Bus, BusError, Bytes, Received, Subscription};
use lcmtypes::selfother::{ActorStatus, ChannelCounters};
use lcmtypes::{peek_header, Message};

use super::node::{header, Mailbox, Node, NodeError, Outbox};
use crate::channels::ACTOR_STATUS;

/// How often the heartbeat goes out by default.
pub const HEARTBEAT: Duration = Duration::from_secs(1);

/// One message from the bus: its bytes, or a wake-up to take them from a newest-wins slot.
struct Input {
    channel: Arc<str>,
    data: Payload,
}

enum Payload {
    Bytes(Bytes),
    Slot(Arc<Slot>),
}

/// The one waiting message of a newest-wins channel, and how many it replaced.
#[derive(Default)]
struct Slot {
    waiting: Mutex<Option<Bytes>>,
    superseded: AtomicI64,
}

impl Slot {
    /// Puts `data` in; true when the slot was empty (the actor needs a wake-up).
    fn put(&self, data: &Bytes) -> bool {
        let mut waiting = self.waiting.lock().unwrap_or_else(|p| p.into_inner());
        let was_empty = waiting.is_none();
        if !was_empty {
            self.superseded.fetch_add(1, Ordering::Relaxed);
        }
        *waiting = Some(data.clone());
        was_empty
    }

    fn take(&self) -> Option<Bytes> {
        self.waiting
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take()
    }
}

impl ActixMessage for Input {
    type Result = ();
}

/// Asks the shell for its status now (what the heartbeat would say).
pub struct GetStatus;

impl ActixMessage for GetStatus {
    type Result = ActorStatus;
}

/// Stops the actor (it publishes a last `STATE_STOPPING` status).
pub struct Stop;

impl ActixMessage for Stop {
    type Result = ();
}

/// Totals over every channel.
#[derive(Debug, Default, Clone, Copy)]
struct Totals {
    received: i64,
    published: i64,
    decode_errors: i64,
    dropped: i64,
}

/// The shell around node `N`.
pub struct NodeActor<N: Node> {
    node: N,
    bus: Arc<dyn Bus>,
    channels: BTreeMap<String, ChannelCounters>,
    totals: Totals,
    last_input_utime: i64,
    status_seq: i64,
    host: String,
    heartbeat: Duration,
    last_error: Option<String>,
    /// The newest-wins channels' slots.
    slots: Vec<(Arc<str>, Arc<Slot>)>,
}

/// A running node: its address and its subscriptions (dropping the handle unsubscribes).
pub struct NodeHandle<N: Node> {
    pub addr: Addr<NodeActor<N>>,
    _subscriptions: Vec<Subscription>,
}

/// Starts `node` on `bus` in the current actix system, subscribed to its inputs, with a
/// heartbeat every `heartbeat`, queuing its inputs as `mailbox` says.
/// This machine's name, as every `ACTOR_STATUS` reports it (empty where the kernel does not
/// say).
pub fn hostname() -> &'static str {
    static HOST: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HOST.get_or_init(|| {
        std::fs::read_to_string("/proc/sys/kernel/hostname")
            .map(|h| h.trim().to_owned())
            .unwrap_or_default()
    })
}

pub fn spawn<N: Node>(
    bus: Arc<dyn Bus>,
    node: N,
    heartbeat: Duration,
    mailbox: Mailbox,
) -> Result<NodeHandle<N>, BusError> {
    let host = hostname().to_owned();
    let slots: Vec<(Arc<str>, Arc<Slot>)> = match mailbox {
        Mailbox::Every => Vec::new(),
        Mailbox::Newest => N::LATEST_ONLY
            .iter()
            .map(|&c| (Arc::from(c), Arc::new(Slot::default())))
            .collect(),
    };
    let addr = NodeActor {
        node,
        bus: Arc::clone(&bus),
        channels: BTreeMap::new(),
        totals: Totals::default(),
        last_input_utime: 0,
        status_seq: 0,
        host,
        heartbeat,
        last_error: None,
        slots: slots.clone(),
    }
    .start();
    let subscriptions = N::INPUTS
        .iter()
        .map(|channel| {
            let addr = addr.clone();
            let slot = slots
                .iter()
                .find(|(c, _)| &**c == *channel)
                .map(|(_, s)| Arc::clone(s));
            bus.subscribe(
                channel,
                Box::new(move |r: &Received| {
                    let data = match &slot {
                        None => Payload::Bytes(r.data.clone()),
                        Some(slot) if slot.put(&r.data) => Payload::Slot(Arc::clone(slot)),
                        // A wake-up is on its way already: it will take these bytes.
                        Some(_) => return,
                    };
                    addr.do_send(Input {
                        channel: Arc::clone(&r.channel),
                        data,
                    })
                }),
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(NodeHandle {
        addr,
        _subscriptions: subscriptions,
    })
}

impl<N: Node> NodeActor<N> {
    fn counters(&mut self, channel: &str) -> &mut ChannelCounters {
        self.channels
            .entry(channel.to_owned())
            .or_insert_with(|| ChannelCounters {
                channel: channel.to_owned(),
                ..Default::default()
            })
    }

    fn publish(&mut self, out: &mut Outbox) {
        let outputs: Vec<_> = out.drain().collect();
        for (channel, bytes) in outputs {
            match self.bus.publish_owned(channel, bytes) {
                Ok(()) => {
                    self.counters(channel).published += 1;
                    self.totals.published += 1;
                }
                Err(e) => self.complain(channel, &format!("cannot publish: {e}")),
            }
        }
    }

    /// Logs a problem, rate-limited to powers of two per kind.
    fn complain(&mut self, channel: &str, why: &str) {
        let errors = self.totals.decode_errors + self.totals.dropped;
        if errors.count_ones() <= 1 {
            tracing::warn!(actor = N::NAME, channel, errors, "{why}");
        }
        self.last_error = Some(format!("{channel}: {why}"));
    }

    fn status(&self, state: i8) -> ActorStatus {
        let mut channels: Vec<ChannelCounters> = self.channels.values().cloned().collect();
        for (channel, slot) in &self.slots {
            if let Some(c) = channels.iter_mut().find(|c| *c.channel == **channel) {
                c.superseded = slot.superseded.load(Ordering::Relaxed);
            }
        }
        let t = self.totals;
        let mut detail = self.node.detail();
        if let Some(e) = &self.last_error {
            if !detail.is_empty() {
                detail.push_str("; ");
            }
            detail.push_str("last error ");
            detail.push_str(e);
        }
        ActorStatus {
            header: header(N::NAME, self.last_input_utime, self.status_seq),
            actor: N::NAME.to_owned(),
            host: self.host.clone(),
            pid: std::process::id() as i32,
            state,
            last_input_utime: self.last_input_utime,
            messages_in: t.received,
            messages_out: t.published,
            decode_errors: t.decode_errors,
            num_channels: channels.len() as i32,
            channels,
            detail,
        }
    }

    fn state(&self) -> i8 {
        if self.totals.decode_errors + self.totals.dropped > 0 {
            ActorStatus::STATE_DEGRADED
        } else {
            ActorStatus::STATE_RUNNING
        }
    }

    fn publish_status(&mut self, state: i8) {
        let status = self.status(state);
        self.status_seq += 1;
        match status.encode() {
            Ok(bytes) => match self.bus.publish(ACTOR_STATUS, &bytes) {
                Ok(()) => self.counters(ACTOR_STATUS).published += 1,
                Err(e) => tracing::warn!(actor = N::NAME, "cannot publish ACTOR_STATUS: {e}"),
            },
            Err(e) => tracing::error!(actor = N::NAME, "cannot encode ACTOR_STATUS: {e}"),
        }
    }
}

impl<N: Node> Actor for NodeActor<N> {
    type Context = Context<Self>;

    fn started(&mut self, ctx: &mut Context<Self>) {
        self.publish_status(ActorStatus::STATE_STARTING);
        ctx.run_interval(self.heartbeat, |act, _| {
            let state = act.state();
            act.publish_status(state);
        });
    }

    fn stopped(&mut self, _: &mut Context<Self>) {
        self.publish_status(ActorStatus::STATE_STOPPING);
    }
}

impl<N: Node> Handler<Input> for NodeActor<N> {
    type Result = ();

    fn handle(&mut self, input: Input, _: &mut Context<Self>) {
        let channel = &*input.channel;
        let data = match input.data {
            Payload::Bytes(data) => data,
            Payload::Slot(slot) => match slot.take() {
                Some(data) => data,
                None => return,
            },
        };
        self.counters(channel).received += 1;
        self.totals.received += 1;
        let mut out = Outbox::new(N::OUTPUTS);
        let result = self.node.handle(channel, &data, &mut out);
        match result {
            Ok(()) => {
                if let Some((utime, _)) = peek_header(&data) {
                    self.last_input_utime = utime;
                }
            }
            Err(NodeError::Decode(e)) => {
                self.counters(channel).decode_errors += 1;
                self.totals.decode_errors += 1;
                self.complain(channel, &format!("undecodable message: {e}"));
            }
            Err(e) => {
                self.counters(channel).dropped += 1;
                self.totals.dropped += 1;
                self.complain(channel, &format!("dropped a message: {e}"));
            }
        }
        self.publish(&mut out);
    }
}

impl<N: Node> Handler<GetStatus> for NodeActor<N> {
    type Result = actix::MessageResult<GetStatus>;

    fn handle(&mut self, _: GetStatus, _: &mut Context<Self>) -> Self::Result {
        actix::MessageResult(self.status(self.state()))
    }
}

impl<N: Node> Handler<Stop> for NodeActor<N> {
    type Result = ();

    fn handle(&mut self, _: Stop, ctx: &mut Context<Self>) {
        ctx.stop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bus::InprocBus;
    use lcmtypes::selfother::Header;

    /// Handles a `Header` on `IN` slowly and remembers its seq.
    struct Slow {
        seen: Arc<Mutex<Vec<i64>>>,
    }

    impl Node for Slow {
        const NAME: &'static str = "slow";
        const INPUTS: &'static [&'static str] = &["IN"];
        const OUTPUTS: &'static [&'static str] = &[];
        const LATEST_ONLY: &'static [&'static str] = &["IN"];

        fn handle(&mut self, _: &str, data: &[u8], _: &mut Outbox) -> Result<(), NodeError> {
            std::thread::sleep(Duration::from_millis(20));
            self.seen.lock().unwrap().push(Header::decode(data)?.seq);
            Ok(())
        }
    }

    /// Publishes seq 0..20 back to back to a slow node; what it handled, and its status.
    fn run(mailbox: Mailbox) -> (Vec<i64>, ActorStatus) {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let node = Slow {
            seen: Arc::clone(&seen),
        };
        let watched = Arc::clone(&seen);
        let status = actix::System::new().block_on(async move {
            let bus: Arc<dyn Bus> = InprocBus::new("inproc://shell-test");
            let handle = spawn(Arc::clone(&bus), node, Duration::from_secs(60), mailbox).unwrap();
            for seq in 0..20 {
                let h = Header {
                    seq,
                    ..Default::default()
                };
                bus.publish("IN", &h.encode().unwrap()).unwrap();
            }
            // Until the last message is handled; then the status (asked before, it could
            // predate the handling: the actor runs on this thread between the two).
            while watched.lock().unwrap().last() != Some(&19) {
                actix::clock::sleep(Duration::from_millis(10)).await;
            }
            handle.addr.send(GetStatus).await.unwrap()
        });
        let seen = std::mem::take(&mut *seen.lock().unwrap());
        (seen, status)
    }

    fn input(status: &ActorStatus) -> &ChannelCounters {
        status.channels.iter().find(|c| c.channel == "IN").unwrap()
    }

    #[test]
    fn every_message_in_order_by_default() {
        let (seen, status) = run(Mailbox::Every);
        assert_eq!(seen, (0..20).collect::<Vec<_>>());
        assert_eq!(input(&status).superseded, 0);
        assert_eq!(status.messages_in, 20);
    }

    #[test]
    fn a_slow_node_skips_to_the_newest_and_counts_what_it_skipped() {
        let (seen, status) = run(Mailbox::Newest);
        assert!(seen.len() < 20, "{seen:?}");
        assert!(seen.windows(2).all(|w| w[0] < w[1]), "{seen:?}");
        assert_eq!(seen.last(), Some(&19));
        let c = input(&status);
        assert_eq!(c.received as usize, seen.len());
        assert_eq!(c.received + c.superseded, 20, "{c:?}");
    }
}
