//! The learning state machine (paper Alg. 1 lines 30-38 and Sec. 2.2; DESIGN.md, "Learning
//! trigger"), with the evidence of Sec. 2.3.4 inside it.
//!
//! ```text
//! Observing --outlier--> Collecting --N_s samples or timeout--> Training --trained(q)-->
//!   Evaluating --eval_time, error small--> Accumulating --p_self held--> Decided
//! ```
//!
//! - **Observing**: any observation while there is no model yet, or a visual sample with
//!   |e_v| > outlier_bound, is an outlier and starts collecting.
//! - **Collecting**: a sample (s_p, s_v) is kept when p(cont) > delta, until N_s samples or
//!   `collect_timeout` s. Fewer than `min_samples` → **outcome 1**: other, nothing contingent
//!   to learn from. Otherwise the machine emits [`Request::Train`] with the samples.
//! - **Training**: the caller trains the forward model (an external event) and reports
//!   [`Learning::trained`] with the fit error. A fit error above `fit_ratio_bound` (if set)
//!   times the samples' spread, or samples that do not spread at all → **outcome 2**.
//! - **Evaluating**: for `eval_time` s, and until `eval_min_samples` contingent frames
//!   (p(cont) > delta, as the training samples) showed the hand (at most `eval_timeout` s), the
//!   live visual error is watched (|e_v|, or under the mixture the distance to the nearest
//!   learnt view); its median above `error_bound` (or no such frame at all) →
//!   **outcome 2**: a model was learnt but does not predict what is seen.
//! - **Accumulating**: the evidence (L, p_norm, p_self) accumulates from a fresh start; p_self
//!   held above the self threshold → **outcome 3**: self; held below the other threshold →
//!   other. Outliers here are surprises that lower p_self; they restart learning only with
//!   `relearn` (Alg. 1's loop, where every outlier does).
//!
//! Time is the observations' `utime` (µs); the trial starts at the first observation, and the
//! time to decision is measured from there.

use serde::{Deserialize, Serialize};

use super::accumulator::{Evidence, EvidenceSample};
use super::config::{EvidenceConfig, Likelihood};
use super::verdict::{Decider, Verdict};
use super::EvidenceError;
use crate::forward_model::Mixture;
use crate::robust::median;

/// One training sample: Qx (joints, Alg. 1 line 33: s_p) and Qy (s_v).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub joints: [f64; 7],
    pub s_v: [f64; 2],
}

/// What the machine sees at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Time stamp, µs.
    pub utime: i64,
    /// s_p: joint encoders (or the belief mu), rad.
    pub s_p: [f64; 7],
    /// s_v, if something moves in the image.
    pub s_v: Option<[f64; 2]>,
    /// e_v = s_v − g(mu), if there is a forward model and an s_v.
    pub e_v: Option<[f64; 2]>,
    /// The forward model's variance at mu (otherwise the configured Sigma_v is used).
    pub variance: Option<f64>,
    /// The forward model's whole mixture at mu, if there is a model (for
    /// [`Likelihood::Mixture`]).
    pub mixture: Option<Mixture>,
    /// p(cont) from the contingency classifier.
    pub p_cont: f64,
}

/// The machine's phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    Observing,
    Collecting,
    Training,
    Evaluating,
    Accumulating,
    Decided,
}

impl Phase {
    /// The phase's name in lower case ("collecting", …), as reports print it.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Observing => "observing",
            Phase::Collecting => "collecting",
            Phase::Training => "training",
            Phase::Evaluating => "evaluating",
            Phase::Accumulating => "accumulating",
            Phase::Decided => "decided",
        }
    }

    /// Learning (collecting samples, training): what the paper's Fig. 6 shades.
    pub fn is_learning(self) -> bool {
        matches!(self, Phase::Collecting | Phase::Training)
    }
}

/// Why the verdict is what it is (the paper's three outcomes, Sec. 2.2, and which check of
/// each fired).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    /// Outcome 1: no (or too few) contingent samples to learn from.
    NoContingentSamples,
    /// Outcome 2: the trained model's fit leaves too much of the samples' spread unexplained
    /// (`fit_ratio_bound`).
    FitErrorHigh,
    /// Outcome 2: the model was learnt, but its live error while evaluating stays above
    /// `error_bound`.
    LiveErrorHigh,
    /// Outcome 2: while evaluating, no contingent frame showed the hand (`eval_timeout`).
    HandNeverSeen,
    /// Outcome 2: the forward model did not train (it failed, or no model came back).
    TrainingFailed,
    /// Outcome 3: the model predicts well and p_self was held above the self threshold.
    EvidenceHigh,
    /// The model predicted, but p_self was held below the other threshold.
    EvidenceLow,
}

impl Reason {
    /// Every reason, in the order of the learning machine's checks.
    pub const ALL: [Reason; 7] = [
        Reason::NoContingentSamples,
        Reason::FitErrorHigh,
        Reason::LiveErrorHigh,
        Reason::HandNeverSeen,
        Reason::TrainingFailed,
        Reason::EvidenceHigh,
        Reason::EvidenceLow,
    ];

    /// The paper's outcome (Sec. 2.2): 1 nothing contingent, 2 a model that does not predict,
    /// 3 a model that predicts and the evidence decided.
    pub fn outcome(self) -> u8 {
        match self {
            Reason::NoContingentSamples => 1,
            Reason::FitErrorHigh
            | Reason::LiveErrorHigh
            | Reason::HandNeverSeen
            | Reason::TrainingFailed => 2,
            Reason::EvidenceHigh | Reason::EvidenceLow => 3,
        }
    }

    /// A short name for tables and JSON ("fit_error_high", …).
    pub fn name(self) -> &'static str {
        match self {
            Reason::NoContingentSamples => "no_contingent_samples",
            Reason::FitErrorHigh => "fit_error_high",
            Reason::LiveErrorHigh => "live_error_high",
            Reason::HandNeverSeen => "hand_never_seen",
            Reason::TrainingFailed => "training_failed",
            Reason::EvidenceHigh => "evidence_high",
            Reason::EvidenceLow => "evidence_low",
        }
    }

    /// In words, with its outcome.
    pub fn text(self) -> &'static str {
        match self {
            Reason::NoContingentSamples => "outcome 1: too few contingent samples to learn from",
            Reason::FitErrorHigh => {
                "outcome 2: the forward model's fit leaves too much of where the hand went unexplained"
            }
            Reason::LiveErrorHigh => {
                "outcome 2: the learnt forward model does not predict what is seen"
            }
            Reason::HandNeverSeen => {
                "outcome 2: no contingent frame showed the hand while the model was evaluated"
            }
            Reason::TrainingFailed => "outcome 2: the forward model failed to train",
            Reason::EvidenceHigh => {
                "outcome 3: the forward model predicts what is seen (p_self held high)"
            }
            Reason::EvidenceLow => "the forward model's predictions fail (p_self held low)",
        }
    }
}

/// The decision and when it came.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    pub verdict: Verdict,
    pub reason: Reason,
    /// When it was decided, µs.
    pub utime: i64,
    /// Seconds from the first observation to the decision.
    pub time_to_decision: f64,
}

/// What the caller must do.
#[derive(Debug, Clone, PartialEq)]
pub enum Request {
    /// Train the forward model on these samples, then call [`Learning::trained`].
    Train(Vec<Sample>),
}

/// The state as `SELF_EVIDENCE` reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    pub phase: Phase,
    /// The latest evidence update, once accumulating.
    pub last: Option<EvidenceSample>,
    pub p_self: f64,
    /// Contingent samples collected so far in this collection.
    pub samples: usize,
    pub decision: Option<Decision>,
}

/// The learning state machine with its evidence.
#[derive(Debug, Clone)]
pub struct Learning {
    cfg: EvidenceConfig,
    phase: Phase,
    start: Option<i64>,
    phase_start: i64,
    samples: Vec<Sample>,
    /// The rms distance of the last training set's s_v from their mean.
    spread: f64,
    /// |e_v| of the frames seen while evaluating.
    eval_errors: Vec<f64>,
    evidence: Evidence,
    decider: Decider,
    last: Option<EvidenceSample>,
    last_utime: Option<i64>,
    decision: Option<Decision>,
}

/// A kernel with less weight than this is not a view the model learnt (for the evaluation's
/// error under the mixture).
pub const MIN_KERNEL_WEIGHT: f64 = 0.1;

fn secs(us: i64) -> f64 {
    us as f64 * 1e-6
}

fn norm(e: &[f64; 2]) -> f64 {
    e[0].hypot(e[1])
}

/// The rms distance of the samples' s_v from their mean (0 for no samples).
fn spread(samples: &[Sample]) -> f64 {
    if samples.is_empty() {
        return 0.0;
    }
    let n = samples.len() as f64;
    let mean = samples
        .iter()
        .fold([0.0; 2], |m, s| [m[0] + s.s_v[0] / n, m[1] + s.s_v[1] / n]);
    let ms = samples
        .iter()
        .map(|s| (s.s_v[0] - mean[0]).powi(2) + (s.s_v[1] - mean[1]).powi(2))
        .sum::<f64>()
        / n;
    ms.sqrt()
}

impl Learning {
    /// A machine in `Observing`, no model yet.
    pub fn new(cfg: EvidenceConfig) -> Result<Self, EvidenceError> {
        cfg.validate()?;
        let decider = Decider::new(
            cfg.self_threshold,
            cfg.other_threshold,
            cfg.hold,
            cfg.hold_samples,
        );
        Ok(Self {
            evidence: Evidence::new(cfg.clone()),
            decider,
            cfg,
            phase: Phase::Observing,
            start: None,
            phase_start: 0,
            samples: Vec::new(),
            spread: 0.0,
            eval_errors: Vec::new(),
            last: None,
            last_utime: None,
            decision: None,
        })
    }

    /// The configuration it runs with.
    pub fn config(&self) -> &EvidenceConfig {
        &self.cfg
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The decision, once made.
    pub fn decision(&self) -> Option<Decision> {
        self.decision
    }

    /// A snapshot for reporting.
    pub fn status(&self) -> Status {
        Status {
            phase: self.phase,
            last: self.last,
            p_self: self.evidence.p_self(),
            samples: self.samples.len(),
            decision: self.decision,
        }
    }

    fn enter(&mut self, phase: Phase, utime: i64) {
        self.phase = phase;
        self.phase_start = utime;
    }

    fn decide(&mut self, verdict: Verdict, reason: Reason, utime: i64) {
        let start = self.start.unwrap_or(utime);
        self.decision = Some(Decision {
            verdict,
            reason,
            utime,
            time_to_decision: secs(utime - start),
        });
        self.enter(Phase::Decided, utime);
    }

    fn check(o: &Observation) -> Result<(), EvidenceError> {
        let bad = |field| Err(EvidenceError::NonFinite { field });
        if !o.s_p.iter().all(|v| v.is_finite()) {
            return bad("s_p");
        }
        if o.s_v.is_some_and(|v| !v.iter().all(|x| x.is_finite())) {
            return bad("s_v");
        }
        if o.e_v.is_some_and(|v| !v.iter().all(|x| x.is_finite())) {
            return bad("e_v");
        }
        if o.variance.is_some_and(|v| !(v.is_finite() && v > 0.0)) {
            return bad("variance");
        }
        if o.mixture.is_some_and(|m| {
            let finite = m
                .means
                .iter()
                .flatten()
                .chain(&m.log_sigma)
                .all(|v| v.is_finite());
            !(finite && m.pi.iter().all(|p| (0.0..=1.0).contains(p)))
        }) {
            return bad("mixture");
        }
        if !(o.p_cont.is_finite() && (0.0..=1.0).contains(&o.p_cont)) {
            return bad("p_cont");
        }
        Ok(())
    }

    /// Feeds one observation. Returns a request when the caller must train. Bad input (NaN,
    /// p_cont outside [0, 1], time going backwards) is an error and changes nothing.
    pub fn tick(&mut self, o: &Observation) -> Result<Option<Request>, EvidenceError> {
        Self::check(o)?;
        if let Some(prev) = self.last_utime {
            if o.utime < prev {
                return Err(EvidenceError::TimeWentBackwards {
                    previous: prev,
                    utime: o.utime,
                });
            }
        }
        self.last_utime = Some(o.utime);
        self.start.get_or_insert(o.utime);
        // Time in the current phase (meaningful in Collecting and Evaluating).
        let elapsed = secs(o.utime - self.phase_start);
        match self.phase {
            Phase::Observing => {
                // Without a model every moment is an outlier (nothing is predicted), so
                // collecting starts at once, seen or not: a scene where nothing moves ends
                // in outcome 1 at the collection timeout instead of waiting forever.
                let outlier = o.e_v.map_or(true, |e| norm(&e) > self.cfg.outlier_bound);
                if outlier {
                    self.samples.clear();
                    self.enter(Phase::Collecting, o.utime);
                    return Ok(self.collect(o, 0.0));
                }
                Ok(None)
            }
            Phase::Collecting => Ok(self.collect(o, elapsed)),
            Phase::Training | Phase::Decided => Ok(None),
            Phase::Evaluating => {
                // Judged on contingent frames, as it was trained on them: a flicker seen while
                // the arm is still says nothing of the model.
                if let Some(e) = self.visual_error(o).filter(|_| o.p_cont > self.cfg.delta) {
                    self.eval_errors.push(e);
                }
                let seen_enough = self.eval_errors.len() >= self.cfg.eval_min_samples;
                if (elapsed >= self.cfg.eval_time && seen_enough)
                    || elapsed >= self.cfg.eval_timeout
                {
                    // The median: a few frames where perception's blob is the forearm, not
                    // the hand, must not decide whether the model predicts what is seen.
                    match median(&mut self.eval_errors) {
                        None => self.decide(Verdict::Other, Reason::HandNeverSeen, o.utime),
                        Some(e) if e > self.cfg.error_bound => {
                            self.decide(Verdict::Other, Reason::LiveErrorHigh, o.utime)
                        }
                        Some(_) => {
                            self.evidence = Evidence::new(self.cfg.clone());
                            self.enter(Phase::Accumulating, o.utime);
                        }
                    }
                }
                Ok(None)
            }
            Phase::Accumulating => {
                if self.cfg.relearn && o.e_v.is_some_and(|e| norm(&e) > self.cfg.outlier_bound) {
                    self.samples.clear();
                    self.enter(Phase::Collecting, o.utime);
                    return Ok(self.collect(o, 0.0));
                }
                let t = secs(o.utime);
                let sample = match (self.cfg.likelihood, o.s_v, o.mixture, o.e_v) {
                    (Likelihood::Mixture, Some(s_v), Some(m), _) => {
                        Some(self.evidence.update_mixture(t, &s_v, &m, o.p_cont))
                    }
                    (_, _, _, Some(e)) => {
                        let var = o.variance.unwrap_or(self.cfg.sigma_v);
                        Some(self.evidence.update(t, &e, var, o.p_cont))
                    }
                    _ => None,
                };
                if let Some(s) = sample {
                    self.last = Some(s);
                    match self.decider.observe(secs(o.utime), s.p_self) {
                        Some(Verdict::SelfAgent) => {
                            self.decide(Verdict::SelfAgent, Reason::EvidenceHigh, o.utime)
                        }
                        Some(Verdict::Other) => {
                            self.decide(Verdict::Other, Reason::EvidenceLow, o.utime)
                        }
                        None => {}
                    }
                }
                Ok(None)
            }
        }
    }

    /// The visual error the evaluation judges: |s_v − g(mu)| against the most probable kernel
    /// or, scoring under the whole mixture, the distance to the nearest kernel mean that has a
    /// weight of at least [`MIN_KERNEL_WEIGHT`] (the nearest view of the arm the model learnt).
    fn visual_error(&self, o: &Observation) -> Option<f64> {
        match (self.cfg.likelihood, o.s_v, o.mixture) {
            (Likelihood::Mixture, Some(s_v), Some(m)) => {
                m.pi.iter()
                    .zip(&m.means)
                    .filter(|(pi, _)| **pi >= MIN_KERNEL_WEIGHT)
                    .map(|(_, mean)| norm(&[s_v[0] - mean[0], s_v[1] - mean[1]]))
                    .min_by(f64::total_cmp)
                    .or_else(|| o.e_v.map(|e| norm(&e)))
            }
            _ => o.e_v.map(|e| norm(&e)),
        }
    }

    /// Collecting (Alg. 1 lines 31-37): keep contingent samples; stop at N_s or timeout.
    fn collect(&mut self, o: &Observation, elapsed: f64) -> Option<Request> {
        if let Some(s_v) = o.s_v {
            if o.p_cont > self.cfg.delta {
                self.samples.push(Sample { joints: o.s_p, s_v });
            }
        }
        if self.samples.len() < self.cfg.n_samples && elapsed < self.cfg.collect_timeout {
            return None;
        }
        if self.samples.len() < self.cfg.min_samples {
            self.decide(Verdict::Other, Reason::NoContingentSamples, o.utime);
            return None;
        }
        self.enter(Phase::Training, o.utime);
        self.spread = spread(&self.samples);
        Some(Request::Train(std::mem::take(&mut self.samples)))
    }

    /// The forward model was trained at `utime` µs with fit error `fit_error` (median |ŝ − s_v|
    /// on the samples, normalised units), or failed to train (`None`: outcome 2). Only valid
    /// in `Training`. Outcome 2 unless the fit error is below `fit_ratio_bound` times the
    /// samples' spread (without the bound: unless the samples spread at all).
    pub fn trained(&mut self, utime: i64, fit_error: Option<f64>) -> Result<(), EvidenceError> {
        if self.phase != Phase::Training {
            return Err(EvidenceError::NotTraining { phase: self.phase });
        }
        let Some(fit_error) = fit_error else {
            self.decide(Verdict::Other, Reason::TrainingFailed, utime);
            return Ok(());
        };
        if !fit_error.is_finite() || fit_error < 0.0 {
            return Err(EvidenceError::NonFinite { field: "fit_error" });
        }
        let unexplained = match self.cfg.fit_ratio_bound {
            Some(bound) => fit_error >= bound * self.spread,
            // A hand that never moved (samples within a thousandth of a pixel) cannot be told
            // from anything else, however well it is fitted.
            None => self.spread <= 1e-6,
        };
        if unexplained {
            self.decide(Verdict::Other, Reason::FitErrorHigh, utime);
        } else {
            self.eval_errors.clear();
            self.enter(Phase::Evaluating, utime);
        }
        Ok(())
    }
}
