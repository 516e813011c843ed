//! The decision on p_self (DESIGN.md, "Evidence"): p_self at or above the self threshold, or at
//! or below the other threshold, held for a minimum time, gives a verdict; the time it took is
//! reported. (The paper's "recognized(p_self)" of Alg. 1 line 3.)

use serde::{Deserialize, Serialize};

/// Is that me?
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Verdict {
    SelfAgent,
    Other,
}

/// Watches p_self against two thresholds held for `hold` seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct Decider {
    self_threshold: f64,
    other_threshold: f64,
    hold: f64,
    above_since: Option<f64>,
    below_since: Option<f64>,
}

impl Decider {
    /// A decider; thresholds are assumed validated (other < self).
    pub fn new(self_threshold: f64, other_threshold: f64, hold: f64) -> Self {
        Self {
            self_threshold,
            other_threshold,
            hold,
            above_since: None,
            below_since: None,
        }
    }

    /// Feeds p_self at time `t` s; returns the verdict once a threshold has been held for
    /// `hold` seconds (measured between samples: the first sample past the threshold starts
    /// the clock).
    pub fn observe(&mut self, t: f64, p_self: f64) -> Option<Verdict> {
        if p_self >= self.self_threshold {
            let since = *self.above_since.get_or_insert(t);
            self.below_since = None;
            (t - since >= self.hold).then_some(Verdict::SelfAgent)
        } else if p_self <= self.other_threshold {
            let since = *self.below_since.get_or_insert(t);
            self.above_since = None;
            (t - since >= self.hold).then_some(Verdict::Other)
        } else {
            self.above_since = None;
            self.below_since = None;
            None
        }
    }
}
