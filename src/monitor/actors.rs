//! Each actor as its `ACTOR_STATUS` heartbeats show it: the latest status, when it came, the
//! rates between the last two, restarts (a new pid), and whether it has gone silent.

use std::time::Duration;

use lcmtypes::selfother::ActorStatus;

/// What the monitor makes of an actor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Health {
    Starting,
    Running,
    /// Running, but it reports errors or missing inputs.
    Degraded,
    /// It said it is stopping; silence after that is expected.
    Stopped,
    /// No heartbeat for longer than the monitor's `stale` time.
    Stale,
    /// A state code this build does not know.
    Unknown(i8),
}

impl Health {
    pub fn name(self) -> &'static str {
        match self {
            Health::Starting => "starting",
            Health::Running => "running",
            Health::Degraded => "degraded",
            Health::Stopped => "stopped",
            Health::Stale => "STALE",
            Health::Unknown(_) => "unknown",
        }
    }
}

/// What a heartbeat changed about an actor the monitor knew.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Change {
    /// A new process (pid) under the same name on the same host.
    Restarted { old_pid: i32, new_pid: i32 },
    /// It was stale and speaks again.
    Back,
}

/// One actor (one name on one host).
#[derive(Debug, Clone)]
pub struct ActorRow {
    pub status: ActorStatus,
    /// When its last heartbeat arrived (since the monitor started).
    pub seen: Duration,
    pub restarts: u32,
    /// Messages in and out per second between its last two heartbeats (`None` until there
    /// are two of the same process).
    pub rates: Option<(f64, f64)>,
    /// Whether the monitor already said it went stale (one event per silence).
    pub(super) stale_said: bool,
}

impl ActorRow {
    pub fn new(status: ActorStatus, at: Duration) -> Self {
        Self {
            status,
            seen: at,
            restarts: 0,
            rates: None,
            stale_said: false,
        }
    }

    /// Its next heartbeat, arrived at `at`.
    pub fn update(&mut self, status: ActorStatus, at: Duration) -> Option<Change> {
        let old = &self.status;
        let restarted = status.pid != old.pid;
        let dt = at.saturating_sub(self.seen).as_secs_f64();
        self.rates = (!restarted
            && dt > 0.0
            && status.messages_in >= old.messages_in
            && status.messages_out >= old.messages_out)
            .then(|| {
                (
                    (status.messages_in - old.messages_in) as f64 / dt,
                    (status.messages_out - old.messages_out) as f64 / dt,
                )
            });
        let change = if restarted {
            self.restarts += 1;
            Some(Change::Restarted {
                old_pid: old.pid,
                new_pid: status.pid,
            })
        } else if self.stale_said {
            Some(Change::Back)
        } else {
            None
        };
        self.stale_said = false;
        self.status = status;
        self.seen = at;
        change
    }

    /// Its health at `now`: stale once its heartbeat is more than `stale_after` late (unless
    /// it said it was stopping), otherwise the state it reports.
    pub fn health(&self, now: Duration, stale_after: Duration) -> Health {
        let state = match self.status.state {
            ActorStatus::STATE_STARTING => Health::Starting,
            ActorStatus::STATE_RUNNING => Health::Running,
            ActorStatus::STATE_DEGRADED => Health::Degraded,
            ActorStatus::STATE_STOPPING => return Health::Stopped,
            other => Health::Unknown(other),
        };
        if now.saturating_sub(self.seen) > stale_after {
            Health::Stale
        } else {
            state
        }
    }

    /// Messages it dropped (decoded but unusable) or that newer ones superseded, over its
    /// channels.
    pub fn dropped(&self) -> i64 {
        self.status
            .channels
            .iter()
            .map(|c| c.dropped + c.superseded)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(pid: i32, state: i8, messages_in: i64) -> ActorStatus {
        ActorStatus {
            actor: "perception".into(),
            host: "robot".into(),
            pid,
            state,
            messages_in,
            messages_out: messages_in / 2,
            ..Default::default()
        }
    }

    const S: fn(u64) -> Duration = Duration::from_secs;

    #[test]
    fn rates_come_from_two_heartbeats_of_one_process() {
        let mut a = ActorRow::new(status(7, ActorStatus::STATE_RUNNING, 100), S(1));
        assert_eq!(a.rates, None);
        assert_eq!(
            a.update(status(7, ActorStatus::STATE_RUNNING, 160), S(3)),
            None
        );
        assert_eq!(a.rates, Some((30.0, 15.0)));
        // A new pid: a restart, its counters start again, no rate across the two processes.
        assert_eq!(
            a.update(status(9, ActorStatus::STATE_STARTING, 0), S(4)),
            Some(Change::Restarted {
                old_pid: 7,
                new_pid: 9
            })
        );
        assert_eq!((a.restarts, a.rates), (1, None));
    }

    #[test]
    fn silence_is_stale_unless_it_said_goodbye() {
        let stale = Duration::from_secs(3);
        let mut a = ActorRow::new(status(7, ActorStatus::STATE_DEGRADED, 1), S(10));
        assert_eq!(a.health(S(12), stale), Health::Degraded);
        assert_eq!(a.health(S(14), stale), Health::Stale);
        a.stale_said = true;
        assert_eq!(
            a.update(status(7, ActorStatus::STATE_RUNNING, 2), S(15)),
            Some(Change::Back)
        );
        assert_eq!(a.health(S(15), stale), Health::Running);
        a.update(status(7, ActorStatus::STATE_STOPPING, 3), S(16));
        assert_eq!(a.health(S(100), stale), Health::Stopped);
        a.update(status(7, 42, 3), S(101));
        assert_eq!(a.health(S(101), stale), Health::Unknown(42));
    }
}
