//! The monitor's picture of a running system, built from what it hears on the bus: every
//! message counts for its channel; `ACTOR_STATUS` updates an actor, `SELF_EVIDENCE` the
//! evidence; a silence longer than `stale_after` makes an actor stale. Pure: times are passed
//! in (since the monitor started), so it is tested without a bus or a clock.

use std::collections::{BTreeMap, VecDeque};
use std::fmt;
use std::time::Duration;

use actors::channels::{ACTOR_STATUS, SELF_EVIDENCE};
use actors::evidence::{Phase, Verdict};
use lcmtypes::selfother::{ActorStatus, SelfEvidence};
use lcmtypes::Message;

use super::actors::{ActorRow, Change as ActorChange, Health};
use super::channels::ChannelRow;
use super::evidence::{Change as EvidenceChange, EvidenceRow};

/// How the monitor judges what it hears.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// An actor whose heartbeat is later than this is stale.
    pub stale_after: Duration,
    /// Channel rates are taken over this window.
    pub window: Duration,
    /// How many events are kept.
    pub events: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            stale_after: Duration::from_secs(3),
            window: Duration::from_secs(2),
            events: 200,
        }
    }
}

/// An actor: its name and the host it reports.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct ActorKey {
    pub actor: String,
    pub host: String,
}

impl fmt::Display for ActorKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.host.is_empty() {
            write!(f, "{}", self.actor)
        } else {
            write!(f, "{}@{}", self.actor, self.host)
        }
    }
}

/// Something that happened, worth a line.
#[derive(Debug, Clone, PartialEq)]
pub enum What {
    ActorSeen(ActorKey),
    Restarted {
        actor: ActorKey,
        old_pid: i32,
        new_pid: i32,
    },
    Stale(ActorKey),
    Back(ActorKey),
    Stopped(ActorKey),
    /// A `SELF_EVIDENCE` publisher's phase, verdict or run changed.
    Evidence {
        source: String,
        change: EvidenceChange,
    },
    /// A message on `ACTOR_STATUS` or `SELF_EVIDENCE` that does not decode.
    Undecodable {
        channel: String,
        error: String,
    },
}

impl fmt::Display for What {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            What::ActorSeen(a) => write!(f, "{a} is up"),
            What::Restarted {
                actor,
                old_pid,
                new_pid,
            } => write!(f, "{actor} restarted (pid {old_pid} -> {new_pid})"),
            What::Stale(a) => write!(f, "{a} went silent (stale)"),
            What::Back(a) => write!(f, "{a} is back"),
            What::Stopped(a) => write!(f, "{a} stopped"),
            What::Evidence { source, change } => match change {
                EvidenceChange::NewRun => write!(f, "{source}: a new run"),
                EvidenceChange::Phase(p) => {
                    write!(f, "{source}: phase {}", p.map_or("unknown", Phase::name))
                }
                EvidenceChange::Verdict(v) => {
                    write!(f, "{source}: verdict {}", Verdict::name_of(*v))
                }
            },
            What::Undecodable { channel, error } => write!(f, "undecodable {channel}: {error}"),
        }
    }
}

/// An event and when the monitor saw it (since it started).
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    pub at: Duration,
    pub what: What,
}

/// Everything the monitor knows.
#[derive(Debug, Clone)]
pub struct Monitor {
    pub settings: Settings,
    pub actors: BTreeMap<ActorKey, ActorRow>,
    pub channels: BTreeMap<String, ChannelRow>,
    /// By `header.source`.
    pub evidence: BTreeMap<String, EvidenceRow>,
    /// The newest last.
    pub events: VecDeque<Event>,
    pub messages: u64,
    pub bytes: u64,
    /// `ACTOR_STATUS` and `SELF_EVIDENCE` messages that did not decode.
    pub undecodable: u64,
    /// The time of the last message or tick.
    pub now: Duration,
}

impl Monitor {
    pub fn new(settings: Settings) -> Self {
        Self {
            settings,
            actors: BTreeMap::new(),
            channels: BTreeMap::new(),
            evidence: BTreeMap::new(),
            events: VecDeque::new(),
            messages: 0,
            bytes: 0,
            undecodable: 0,
            now: Duration::ZERO,
        }
    }

    /// A message on `channel` arrived at `at`.
    pub fn ingest(&mut self, at: Duration, channel: &str, data: &[u8]) {
        self.now = self.now.max(at);
        self.messages += 1;
        self.bytes += data.len() as u64;
        let window = self.settings.window;
        self.channels
            .entry(channel.to_owned())
            .or_insert_with(|| ChannelRow::new(window))
            .push(at, data);
        match channel {
            ACTOR_STATUS => match ActorStatus::decode(data) {
                Ok(s) => self.actor_status(at, s),
                Err(e) => self.undecodable(at, channel, e),
            },
            SELF_EVIDENCE => match SelfEvidence::decode(data) {
                Ok(e) => self.self_evidence(at, e),
                Err(e) => self.undecodable(at, channel, e),
            },
            _ => {}
        }
    }

    /// Time passes: actors silent for longer than `stale_after` become stale (one event each).
    pub fn tick(&mut self, now: Duration) {
        self.now = self.now.max(now);
        let stale_after = self.settings.stale_after;
        let mut gone = Vec::new();
        for (key, row) in &mut self.actors {
            if !row.stale_said && row.health(now, stale_after) == Health::Stale {
                row.stale_said = true;
                gone.push(key.clone());
            }
        }
        for key in gone {
            self.event(now, What::Stale(key));
        }
    }

    fn actor_status(&mut self, at: Duration, s: ActorStatus) {
        let key = ActorKey {
            actor: s.actor.clone(),
            host: s.host.clone(),
        };
        let stopping = s.state == ActorStatus::STATE_STOPPING;
        let what = match self.actors.get_mut(&key) {
            None => {
                self.actors.insert(key.clone(), ActorRow::new(s, at));
                Some(What::ActorSeen(key.clone()))
            }
            Some(row) => {
                let was_stopping = row.status.state == ActorStatus::STATE_STOPPING;
                match row.update(s, at) {
                    Some(ActorChange::Restarted { old_pid, new_pid }) => Some(What::Restarted {
                        actor: key.clone(),
                        old_pid,
                        new_pid,
                    }),
                    Some(ActorChange::Back) => Some(What::Back(key.clone())),
                    None if stopping && !was_stopping => Some(What::Stopped(key.clone())),
                    None => None,
                }
            }
        };
        if let Some(what) = what {
            self.event(at, what);
        }
    }

    fn self_evidence(&mut self, at: Duration, e: SelfEvidence) {
        let source = e.header.source.clone();
        let changes = match self.evidence.get_mut(&source) {
            Some(row) => row.update(e, at),
            None => {
                let (row, changes) = EvidenceRow::new(e, at);
                self.evidence.insert(source.clone(), row);
                changes
            }
        };
        for change in changes {
            let source = source.clone();
            self.event(at, What::Evidence { source, change });
        }
    }

    fn undecodable(&mut self, at: Duration, channel: &str, error: lcmtypes::DecodeError) {
        self.undecodable += 1;
        let channel = channel.to_owned();
        let error = error.to_string();
        self.event(at, What::Undecodable { channel, error });
    }

    fn event(&mut self, at: Duration, what: What) {
        if self.events.len() >= self.settings.events.max(1) {
            self.events.pop_front();
        }
        self.events.push_back(Event { at, what });
    }

    /// The evidence publisher heard from last.
    pub fn latest_evidence(&self) -> Option<(&str, &EvidenceRow)> {
        self.evidence
            .iter()
            .max_by_key(|(_, row)| row.seen)
            .map(|(source, row)| (source.as_str(), row))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(actor: &str, pid: i32, state: i8) -> Vec<u8> {
        ActorStatus {
            actor: actor.into(),
            host: "robot".into(),
            pid,
            state,
            ..Default::default()
        }
        .encode()
        .unwrap()
    }

    fn secs(s: f64) -> Duration {
        Duration::from_secs_f64(s)
    }

    fn said(m: &Monitor) -> Vec<String> {
        m.events.iter().map(|e| e.what.to_string()).collect()
    }

    #[test]
    fn heartbeats_restarts_silence_and_goodbyes_are_events() {
        let mut m = Monitor::new(Settings::default());
        let running = ActorStatus::STATE_RUNNING;
        m.ingest(secs(0.1), ACTOR_STATUS, &status("perception", 10, running));
        m.ingest(secs(0.2), ACTOR_STATUS, &status("evidence", 11, running));
        m.ingest(secs(1.1), ACTOR_STATUS, &status("perception", 10, running));
        m.tick(secs(3.5));
        // evidence last spoke at 0.2 s: stale after 3 s; perception at 1.1 s: not yet.
        m.tick(secs(3.6));
        m.ingest(secs(4.0), ACTOR_STATUS, &status("perception", 12, running));
        m.ingest(secs(4.5), ACTOR_STATUS, &status("evidence", 11, running));
        m.ingest(
            secs(5.0),
            ACTOR_STATUS,
            &status("evidence", 11, ActorStatus::STATE_STOPPING),
        );
        m.tick(secs(60.0));
        assert_eq!(
            said(&m),
            [
                "perception@robot is up",
                "evidence@robot is up",
                "evidence@robot went silent (stale)",
                "perception@robot restarted (pid 10 -> 12)",
                "evidence@robot is back",
                "evidence@robot stopped",
                "perception@robot went silent (stale)",
            ]
        );
        let key = |actor: &str| ActorKey {
            actor: actor.into(),
            host: "robot".into(),
        };
        let stale = m.settings.stale_after;
        assert_eq!(m.actors[&key("perception")].restarts, 1);
        assert_eq!(
            m.actors[&key("perception")].health(m.now, stale),
            Health::Stale
        );
        assert_eq!(
            m.actors[&key("evidence")].health(m.now, stale),
            Health::Stopped
        );
        assert_eq!(m.messages, 6);
        assert_eq!(m.channels[ACTOR_STATUS].messages, 6);
    }

    #[test]
    fn garbage_is_counted_and_said_and_breaks_nothing() {
        let mut m = Monitor::new(Settings {
            events: 3,
            ..Settings::default()
        });
        for channel in [ACTOR_STATUS, SELF_EVIDENCE, "CAMERA_RGB", ""] {
            m.ingest(secs(1.0), channel, b"\x00not an LCM message");
        }
        m.ingest(secs(1.0), ACTOR_STATUS, &[]);
        m.ingest(secs(1.0), SELF_EVIDENCE, b"\xff");
        assert_eq!((m.messages, m.undecodable), (6, 4));
        assert!(m.actors.is_empty() && m.evidence.is_empty());
        // At most `events` kept, the newest.
        assert_eq!(m.events.len(), 3);
        assert!(
            said(&m)[1].starts_with("undecodable ACTOR_STATUS: "),
            "{:?}",
            said(&m)
        );
        assert!(
            said(&m)[2].starts_with("undecodable SELF_EVIDENCE: "),
            "{:?}",
            said(&m)
        );
        assert_eq!(m.channels["CAMERA_RGB"].type_name, None);
    }

    #[test]
    fn evidence_changes_are_events_per_publisher() {
        let mut m = Monitor::new(Settings::default());
        let e = |source: &str, seq: i64, phase: i8, verdict: i8| {
            let mut e = SelfEvidence {
                phase,
                verdict,
                p_self: 0.9,
                ..Default::default()
            };
            e.header.source = source.into();
            e.header.seq = seq;
            e.encode().unwrap()
        };
        let acc = SelfEvidence::PHASE_ACCUMULATING;
        m.ingest(secs(1.0), SELF_EVIDENCE, &e("evidence", 0, acc, 0));
        m.ingest(secs(2.0), SELF_EVIDENCE, &e("evidence", 1, acc, 1));
        m.ingest(secs(3.0), SELF_EVIDENCE, &e("evidence-b", 0, acc, 2));
        assert_eq!(
            said(&m),
            [
                "evidence: phase accumulating",
                "evidence: verdict self",
                "evidence-b: phase accumulating",
                "evidence-b: verdict other",
            ]
        );
        assert_eq!(m.latest_evidence().unwrap().0, "evidence-b");
    }
}
