//! What an actor is to its shell: a [`Node`] turns one input message into output messages.

use lcmtypes::selfother::Header;
use lcmtypes::{DecodeError, EncodeError, Message};

/// Why a node could not use a message. The shell counts it and goes on.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The bytes are not the channel's type (counted as a decode error).
    #[error(transparent)]
    Decode(#[from] DecodeError),
    /// The message decoded but its content is unusable: NaN joints, a wrong image size, a
    /// model of the wrong shape (counted as dropped).
    #[error("{0}")]
    Rejected(String),
    /// An output could not be encoded (a bug: array sizes disagree with their length fields).
    #[error(transparent)]
    Encode(#[from] EncodeError),
    /// An output on a channel the node does not declare in [`Node::OUTPUTS`] (a bug: the
    /// declaration is stale); it is not published.
    #[error("{channel} is not one of the node's OUTPUTS; not published")]
    Undeclared { channel: &'static str },
}

impl NodeError {
    /// A rejection with this reason.
    pub fn rejected(why: impl std::fmt::Display) -> Self {
        Self::Rejected(why.to_string())
    }
}

/// The messages one input produced, in publishing order, on declared channels only.
#[derive(Debug)]
pub struct Outbox {
    outputs: &'static [&'static str],
    messages: Vec<(&'static str, Vec<u8>)>,
}

impl Outbox {
    /// An empty outbox for a node that publishes on `outputs` ([`Node::OUTPUTS`]).
    pub fn new(outputs: &'static [&'static str]) -> Self {
        Self {
            outputs,
            messages: Vec::new(),
        }
    }

    /// Encodes `msg` for `channel`, which must be one of the outputs.
    pub fn publish<M: Message>(&mut self, channel: &'static str, msg: &M) -> Result<(), NodeError> {
        if !self.outputs.contains(&channel) {
            return Err(NodeError::Undeclared { channel });
        }
        self.messages.push((channel, msg.encode()?));
        Ok(())
    }

    /// Takes the messages out, oldest first.
    pub fn drain(&mut self) -> std::vec::Drain<'_, (&'static str, Vec<u8>)> {
        self.messages.drain(..)
    }

    /// The messages so far (tests).
    pub fn messages(&self) -> &[(&'static str, Vec<u8>)] {
        &self.messages
    }
}

/// An actor's logic, free of buses, threads and clocks: the shell delivers each message of
/// its [`Node::INPUTS`] channels, in arrival order, and publishes what it puts in the outbox.
pub trait Node: Send + Unpin + 'static {
    /// The actor's name: `header.source` of its messages and `ACTOR_STATUS.actor`.
    const NAME: &'static str;
    /// The channels it listens to.
    const INPUTS: &'static [&'static str];
    /// The channels `handle` publishes on (the shell adds `ACTOR_STATUS`, its heartbeat);
    /// [`Outbox::publish`] refuses any other.
    const OUTPUTS: &'static [&'static str];
    /// The inputs of which only the newest matters when the node falls behind (camera
    /// frames): under [`Mailbox::Newest`] the shell keeps one waiting message per such
    /// channel, replacing it when a newer one comes, and counts what it replaced.
    const LATEST_ONLY: &'static [&'static str] = &[];

    /// Handles one message. On error nothing it published so far for this input is lost:
    /// the shell publishes the outbox either way.
    fn handle(&mut self, channel: &str, data: &[u8], out: &mut Outbox) -> Result<(), NodeError>;

    /// A line for `ACTOR_STATUS.detail` (phase, queue lengths …).
    fn detail(&self) -> String {
        String::new()
    }
}

/// How a shell queues the inputs its node has not handled yet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mailbox {
    /// Every message, in arrival order: the result depends only on the inputs, not on how
    /// fast the node is (lock-step trials, replays that must match bit for bit).
    #[default]
    Every,
    /// On [`Node::LATEST_ONLY`] channels, only the newest waiting message: a node slower than
    /// its camera stays one frame behind instead of falling further behind each frame (real
    /// time: a robot). Which frames are skipped depends on the machine's speed.
    Newest,
}

impl std::str::FromStr for Mailbox {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "every" => Ok(Self::Every),
            "newest" => Ok(Self::Newest),
            _ => Err(format!("`{s}` is not a mailbox: `every` or `newest`")),
        }
    }
}

/// The header of an output that belongs to input stamp (`utime`, `seq`).
pub fn header(source: &str, utime: i64, seq: i64) -> Header {
    Header {
        utime,
        seq,
        source: source.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_undeclared_channel_is_refused() {
        let mut out = Outbox::new(&["A"]);
        let msg = Header::default();
        out.publish("A", &msg).unwrap();
        let e = out.publish("B", &msg).unwrap_err();
        assert!(matches!(e, NodeError::Undeclared { channel: "B" }), "{e}");
        assert_eq!(out.messages().len(), 1);
    }
}
