//! The one actix actor that runs any [`Node`]: bus messages arrive in its mailbox (the bus
//! handler only copies the bytes and `do_send`s them, so the bus thread never waits), the
//! node handles them one at a time in arrival order, and the shell publishes the outputs,
//! counts everything per channel and publishes an `ACTOR_STATUS` heartbeat.
//!
//! The heartbeat's period is wall-clock time — it is the one clock a shell reads — but its
//! `header.utime` is the last input's stamp, so nothing downstream computes on it.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use actix::{Actor, ActorContext, Addr, AsyncContext, Context, Handler, Message as ActixMessage};
use bus::{Bus, BusError, Subscription};
use lcmtypes::selfother::{ActorStatus, ChannelCounters};
use lcmtypes::{peek_header, Message};

use super::node::{header, Node, NodeError, Outbox};
use crate::channels::ACTOR_STATUS;

/// How often the heartbeat goes out by default.
pub const HEARTBEAT: Duration = Duration::from_secs(1);

/// One message from the bus.
struct Input {
    channel: Arc<str>,
    data: Vec<u8>,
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
}

/// A running node: its address and its subscriptions (dropping the handle unsubscribes).
pub struct NodeHandle<N: Node> {
    pub addr: Addr<NodeActor<N>>,
    _subscriptions: Vec<Subscription>,
}

/// Starts `node` on `bus` in the current actix system, subscribed to its inputs, with a
/// heartbeat every `heartbeat`.
pub fn spawn<N: Node>(
    bus: Arc<dyn Bus>,
    node: N,
    heartbeat: Duration,
) -> Result<NodeHandle<N>, BusError> {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_owned())
        .unwrap_or_default();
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
    }
    .start();
    let subscriptions = N::INPUTS
        .iter()
        .map(|channel| {
            let addr = addr.clone();
            bus.subscribe_bytes(
                channel,
                Box::new(move |channel: &Arc<str>, data: &[u8]| {
                    addr.do_send(Input {
                        channel: Arc::clone(channel),
                        data: data.to_vec(),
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
            match self.bus.publish(channel, &bytes) {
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
        let channels: Vec<ChannelCounters> = self.channels.values().cloned().collect();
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
        self.counters(channel).received += 1;
        self.totals.received += 1;
        let mut out = Outbox::new(N::OUTPUTS);
        let result = self.node.handle(channel, &input.data, &mut out);
        match result {
            Ok(()) => {
                if let Some((utime, _)) = peek_header(&input.data) {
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
