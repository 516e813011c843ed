//! The decision on p_self (DESIGN.md, "Evidence"): p_self at or above the self threshold, or at
//! or below the other threshold, held for a minimum time and over a minimum number of visual
//! samples, gives a verdict; the time it took is reported. (The paper's "recognized(p_self)"
//! of Alg. 1 line 3.) The count matters because p_self moves only when the hand is seen: two
//! samples either side of a pause would otherwise "hold" a threshold that nothing tested.

use serde::{Deserialize, Serialize};

/// Is that me?
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Verdict {
    #[serde(rename = "self")]
    SelfAgent,
    #[serde(rename = "other")]
    Other,
}

impl Verdict {
    /// "self" or "other"; with [`Verdict::name_of`], "undecided" for no verdict.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::SelfAgent => "self",
            Verdict::Other => "other",
        }
    }

    /// The name of a verdict that may not have come: "undecided" for `None`.
    pub fn name_of(v: Option<Verdict>) -> &'static str {
        v.map_or("undecided", Verdict::name)
    }
}

/// Watches p_self against two thresholds held for `hold` seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct Decider {
    self_threshold: f64,
    other_threshold: f64,
    hold: f64,
    hold_samples: usize,
    /// When p_self crossed the threshold, and how many samples it has stayed there since.
    above_since: Option<(f64, usize)>,
    below_since: Option<(f64, usize)>,
}

impl Decider {
    /// A decider; thresholds are assumed validated (other < self).
    pub fn new(self_threshold: f64, other_threshold: f64, hold: f64, hold_samples: usize) -> Self {
        Self {
            self_threshold,
            other_threshold,
            hold,
            hold_samples,
            above_since: None,
            below_since: None,
        }
    }

    /// Feeds p_self at time `t` s; returns the verdict once a threshold has been held for
    /// `hold` seconds (measured between samples: the first sample past the threshold starts
    /// the clock) and by `hold_samples` samples (counting the first).
    pub fn observe(&mut self, t: f64, p_self: f64) -> Option<Verdict> {
        let held = |since: &mut Option<(f64, usize)>, hold: f64, samples: usize| {
            let (t0, n) = since.get_or_insert((t, 0));
            *n += 1;
            t - *t0 >= hold && *n >= samples
        };
        if p_self >= self.self_threshold {
            self.below_since = None;
            held(&mut self.above_since, self.hold, self.hold_samples).then_some(Verdict::SelfAgent)
        } else if p_self <= self.other_threshold {
            self.above_since = None;
            held(&mut self.below_since, self.hold, self.hold_samples).then_some(Verdict::Other)
        } else {
            self.above_since = None;
            self.below_since = None;
            None
        }
    }
}
