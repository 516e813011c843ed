//! The evidence of being self as `SELF_EVIDENCE` shows it (Sec. 2.3.4): the latest message per
//! publisher, p_self over the last frames, and the changes of phase and verdict.

use std::collections::VecDeque;
use std::time::Duration;

use actors::actor::evidence::{phase_of, verdict_of};
use actors::evidence::{Phase, Verdict};
use lcmtypes::selfother::SelfEvidence;

/// How many p_self values are kept for the sparkline.
pub const HISTORY: usize = 240;

/// What a `SELF_EVIDENCE` message changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Change {
    /// Its sequence number went back: a new trial (or a restarted evidence actor).
    NewRun,
    Phase(Option<Phase>),
    Verdict(Option<Verdict>),
}

/// One evidence publisher (`header.source`, normally `evidence`).
#[derive(Debug, Clone)]
pub struct EvidenceRow {
    pub last: SelfEvidence,
    /// When it arrived (since the monitor started).
    pub seen: Duration,
    /// p_self of the last [`HISTORY`] messages of this run, oldest first (non-finite ones left out).
    pub p_history: VecDeque<f64>,
}

impl EvidenceRow {
    pub fn new(e: SelfEvidence, at: Duration) -> (Self, Vec<Change>) {
        let mut row = Self {
            last: SelfEvidence::default(),
            seen: at,
            p_history: VecDeque::new(),
        };
        let mut changes = vec![Change::Phase(phase_of(e.phase))];
        if e.verdict != SelfEvidence::VERDICT_UNDECIDED {
            changes.push(Change::Verdict(verdict_of(e.verdict)));
        }
        row.record(e, at);
        (row, changes)
    }

    /// The next message, arrived at `at`.
    pub fn update(&mut self, e: SelfEvidence, at: Duration) -> Vec<Change> {
        let mut changes = Vec::new();
        if e.header.seq < self.last.header.seq {
            changes.push(Change::NewRun);
            self.p_history.clear();
        }
        if e.phase != self.last.phase {
            changes.push(Change::Phase(phase_of(e.phase)));
        }
        if e.verdict != self.last.verdict {
            changes.push(Change::Verdict(verdict_of(e.verdict)));
        }
        self.record(e, at);
        changes
    }

    fn record(&mut self, e: SelfEvidence, at: Duration) {
        if e.p_self.is_finite() {
            if self.p_history.len() == HISTORY {
                self.p_history.pop_front();
            }
            self.p_history.push_back(e.p_self.clamp(0.0, 1.0));
        }
        self.last = e;
        self.seen = at;
    }

    /// Its phase (`None`: a code this build does not know).
    pub fn phase(&self) -> Option<Phase> {
        phase_of(self.last.phase)
    }

    /// Its verdict (`None`: undecided).
    pub fn verdict(&self) -> Option<Verdict> {
        verdict_of(self.last.verdict)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn evidence(seq: i64, phase: i8, p_self: f64, verdict: i8) -> SelfEvidence {
        let mut e = SelfEvidence {
            phase,
            p_self,
            verdict,
            ..Default::default()
        };
        e.header.seq = seq;
        e
    }

    #[test]
    fn phases_and_verdicts_are_changes_and_p_self_a_history() {
        let t = Duration::from_secs(1);
        let (mut row, first) =
            EvidenceRow::new(evidence(0, SelfEvidence::PHASE_OBSERVING, 0.5, 0), t);
        assert_eq!(first, [Change::Phase(Some(Phase::Observing))]);
        let acc = SelfEvidence::PHASE_ACCUMULATING;
        assert_eq!(
            row.update(evidence(1, acc, 0.7, 0), t),
            [Change::Phase(Some(Phase::Accumulating))]
        );
        assert!(row.update(evidence(2, acc, f64::NAN, 0), t).is_empty());
        assert_eq!(
            row.update(evidence(3, SelfEvidence::PHASE_DECIDED, 0.95, 1), t),
            [
                Change::Phase(Some(Phase::Decided)),
                Change::Verdict(Some(Verdict::SelfAgent))
            ]
        );
        assert_eq!(row.p_history, [0.5, 0.7, 0.95]);
        assert_eq!(row.verdict(), Some(Verdict::SelfAgent));
        // Back to seq 0: a new run, its history starts again.
        let changes = row.update(evidence(0, SelfEvidence::PHASE_OBSERVING, 0.5, 0), t);
        assert_eq!(changes[0], Change::NewRun);
        assert_eq!(row.p_history, [0.5]);
        assert_eq!(row.verdict(), None);
    }
}
