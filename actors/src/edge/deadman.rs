//! The dead-man timer of an edge: when no valid command has come for `timeout` while the arm
//! was being commanded, the edge holds the arm where it is — once — and then stays silent
//! until the next valid command. Time is the edge's own clock, passed in (µs).

/// The dead-man timer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Deadman {
    timeout_us: i64,
    /// When the last valid command was obeyed; `None` once held (or before any command).
    last_command: Option<i64>,
    /// Times the timer fired.
    fired: u64,
}

impl Deadman {
    /// A timer that fires `timeout_us` after the last valid command.
    pub fn new(timeout_us: i64) -> Self {
        Self {
            timeout_us: timeout_us.max(0),
            last_command: None,
            fired: 0,
        }
    }

    /// A valid command was obeyed at `now_us`: the arm is moving on commands.
    pub fn commanded(&mut self, now_us: i64) {
        self.last_command = Some(now_us);
    }

    /// Whether the arm must be held now: true exactly once per silence longer than the
    /// timeout; false before the first command and after the hold.
    pub fn expired(&mut self, now_us: i64) -> bool {
        match self.last_command {
            Some(t) if now_us.saturating_sub(t) > self.timeout_us => {
                self.last_command = None;
                self.fired += 1;
                true
            }
            _ => false,
        }
    }

    /// Whether commands are in force (a command came and the timer has not fired since).
    pub fn armed(&self) -> bool {
        self.last_command.is_some()
    }

    /// Times the timer has fired.
    pub fn fired(&self) -> u64 {
        self.fired
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fires_once_per_silence() {
        let mut d = Deadman::new(300_000);
        assert!(!d.expired(10_000_000), "nothing to stop before any command");
        d.commanded(1_000_000);
        assert!(d.armed());
        assert!(!d.expired(1_300_000), "exactly the timeout is not past it");
        assert!(d.expired(1_300_001));
        assert!(!d.armed());
        assert!(!d.expired(5_000_000), "held once, then silence");
        d.commanded(6_000_000);
        d.commanded(6_200_000);
        assert!(!d.expired(6_450_000), "each command restarts the timer");
        assert!(d.expired(6_600_000));
        assert_eq!(d.fired(), 2);
    }
}
