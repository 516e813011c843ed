//! Parameters of the evidence accumulation (paper Sec. 2.3.4, Alg. 1 lines 25-29) and of the
//! learning state machine (Alg. 1 lines 30-38), with documented defaults. Image quantities
//! are in normalised units (pixels / 640 horizontally, / 480 vertically).

use serde::{Deserialize, Serialize};

use super::EvidenceError;

/// Where p_norm is computed (see the module doc of [`super::accumulator`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NormSpace {
    /// p_norm = (L − LOGMIN)/(LOGMAX − LOGMIN): LOGMIN/LOGMAX are log-evidence bounds.
    Log,
    /// p_norm = (exp(L) − LOGMIN)/(LOGMAX − LOGMIN), the paper's formula taken literally:
    /// LOGMIN/LOGMAX are likelihood (density) bounds.
    Linear,
}

/// What L_i scores s_v against (see [`super::likelihood`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Likelihood {
    /// N(s_v; g(mu), Sigma_v): the most probable kernel only (the paper's L_i).
    Kernel,
    /// The MDN's whole mixture p(s_v | mu).
    Mixture,
}

/// How L accumulates the per-sample log-evidence x_i = L_i + ln p(cont).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Accumulation {
    /// L ← L + w (x_i − L), w = 1 − exp(−Δt/tau) (see [`super::accumulator`]).
    LeakyMean,
    /// L ← L + x_i: the paper's running sum (Alg. 1 line 26).
    Sum,
}

/// Which blob is s_v, the seen hand the machine learns from and scores.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BlobChoice {
    /// The largest moving blob (perception's s_v; the paper's).
    Largest,
    /// Of the tracked blobs seen in the frame, the one most likely moved by me (the highest
    /// p(cont) of its own: the classifier's times its region's timing cue), if that is above
    /// delta; else no s_v. With two agents in view, the other's blob is not learnt as mine.
    Contingent,
    /// `largest` until two agents have been in view at once (blobs further apart than
    /// `two_agents_spread` in `two_agents_frames` frames, [`super::agents`]), `contingent`
    /// from then on.
    Auto,
}

/// Every parameter of [`super::Evidence`] and [`super::Learning`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvidenceConfig {
    /// Sigma_v of L_i (isotropic), normalised units², when the observation does not carry the
    /// model's own variance. Default 0.0025 (a standard deviation of 0.05, 32 px across).
    pub sigma_v: f64,
    /// Floor on any Sigma_v used in L_i, so a collapsed MDN kernel cannot make L_i explode.
    /// Default 1e-4 (a standard deviation of 6 px).
    pub sigma_v_floor: f64,
    /// What L_i scores s_v against. Default `mixture` (README, "Where we depart").
    pub likelihood: Likelihood,
    /// Which blob is s_v. Default `auto`: the paper's largest blob while one agent is in
    /// view, the most contingent one once two are; `contingent` throughout lost robot
    /// trials on the `dev` split (19 of 20 against 20: one region's timing reached chance
    /// contingency), `largest` throughout learns the person's blob in `mirror+human`
    /// (README, "Two agents at once").
    pub blob: BlobChoice,
    /// With `blob = "auto"`: seen blobs further apart than this, normalised units, are two
    /// agents. Default 0.25 (160 px across). On the `dev` split (20 trials each) it never
    /// fired in the mirror, robot, sync or static trials — one arm's blobs stay together —
    /// and fired in 8 of 20 human ones (a person's two hands move apart), which still
    /// ended "other".
    pub two_agents_spread: f64,
    /// … in this many frames of the trial. Default 15 (half a second at 30 Hz).
    pub two_agents_frames: usize,
    /// epsilon: the probability that s_v is not the hand but anything in the image (the
    /// outlier process of [`super::likelihood::with_outliers`]); 0 is the paper's
    /// Gaussian. Default 0.05: L_i ≥ ln 0.05 ≈ −3.
    pub outlier_probability: f64,
    /// p(cont) is clamped to at least this before ln p(cont) (ln 0 = −∞). Default 1e-6: a
    /// hand seen moving while the classifier is sure the motion is not ours costs up to 13.8,
    /// more than a good prediction earns (≈ 7): what the position alone cannot tell (an
    /// imitator's hand near where ours would be) the timing of the motion can.
    pub p_cont_floor: f64,
    /// How L accumulates. Default `leaky_mean` (README, "Where we depart").
    pub accumulation: Accumulation,
    /// Time constant of the leaky accumulation of L, s. Default 1.
    pub tau: f64,
    /// At most this much time, s, between two visual samples counts towards forgetting: while
    /// nothing is seen (the arm pauses) the evidence is kept, not decayed, so the first sample
    /// after a pause weighs like any other. Default 0.1 (3 frames at 30 Hz).
    pub max_gap: f64,
    /// How p_norm reads LOGMIN/LOGMAX. Default `log`.
    pub norm_space: NormSpace,
    /// LOGMIN (Alg. 1 line 28). Default 0: in log space, a mean log-evidence of 0 is a
    /// visual error of about 2.9 sigma per axis at the default Sigma_v.
    pub log_min: f64,
    /// LOGMAX (Alg. 1 line 28). Default 4: about the log-density of a perfect prediction at
    /// the default Sigma_v (−ln(2π · 0.0025) ≈ 4.15), less a little ln p(cont).
    pub log_max: f64,
    /// p_self before any evidence. Default 0.5: undecided, so that neither verdict can be
    /// reached without evidence (Alg. 1 starts from L = 0; a start at 0 would be "other"
    /// before the first sample).
    pub p_self_prior: f64,
    /// K, the smoothing ("Kalman") gain of p_self per visual sample. Default 0.05.
    pub k: f64,
    /// p_self at or above this, held for `hold` seconds, decides "self". Default 0.8.
    pub self_threshold: f64,
    /// p_self at or below this, held for `hold` seconds, decides "other". Default 0.2.
    pub other_threshold: f64,
    /// Minimum time a threshold must be held, s. Default 2.
    pub hold: f64,
    /// … and minimum number of visual samples it must be held over (p_self only moves when
    /// the hand is seen). Default 15 (half a second of seen motion at 30 Hz).
    pub hold_samples: usize,
    /// A visual error |e_v| above this is an outlier and starts learning (Alg. 1 line 30).
    /// Default 0.1 (64 px across). Without a model every visual sample is an outlier.
    pub outlier_bound: f64,
    /// Outliers while accumulating start learning again, as in Alg. 1, where every outlier
    /// does. Default false: the model is learnt once, and later outliers are surprises that
    /// lower p_self (a person walking through would otherwise restart the trial).
    pub relearn: bool,
    /// delta: a sample is contingent when p(cont) > delta (Alg. 1 line 32). Default 0.5.
    pub delta: f64,
    /// N_s: collect this many contingent samples, then train (Alg. 1 line 31). Default 200.
    pub n_samples: usize,
    /// Or stop collecting after this long, s (paper Sec. 3.1). Default 20.
    pub collect_timeout: f64,
    /// Fewer contingent samples than this count as "no contingent samples" (outcome 1): an MDN
    /// with 4 kernels cannot be fitted to a handful. Default 20.
    pub min_samples: usize,
    /// After training, the visual error is watched this long, s, before evidence accumulates.
    /// Default 2.
    pub eval_time: f64,
    /// … and until this many contingent frames (p(cont) > delta) with a visual error were
    /// seen (the arm may be pausing between goals when the model arrives, and nothing is seen
    /// while it does). Default 10.
    pub eval_min_samples: usize,
    /// … but no longer than this, s: a model whose hand is never seen is outcome 2.
    /// Default 10.
    pub eval_timeout: f64,
    /// Outcome 2 when the training fit error (the median |g(s_p) − s_v| over the training
    /// samples) exceeds this fraction of the samples' spread (the rms distance of s_v from
    /// their mean): how much of where the hand went the model leaves unexplained, whatever
    /// the hand's size in the image. Default none: the bound (0.22, measured on the simulator:
    /// the own hand 0.07–0.18, another agent's 0.22–0.45) rejected oblique mirrors with
    /// another robot's trials, and since the timing cue pools its evidence over the trial
    /// another agent's samples rarely reach the training (README, "Experiments"). Without it,
    /// only a training set that does not spread at all is outcome 2 here.
    pub fit_ratio_bound: Option<f64>,
    /// Outcome 2 when the median live |e_v| while evaluating exceeds this. Default 0.05 (32 px
    /// across): the live error includes the belief's lag and perception's wrong blobs.
    pub error_bound: f64,
}

impl Default for EvidenceConfig {
    fn default() -> Self {
        Self {
            sigma_v: 0.0025,
            sigma_v_floor: 1e-4,
            likelihood: Likelihood::Mixture,
            blob: BlobChoice::Auto,
            two_agents_spread: 0.25,
            two_agents_frames: 15,
            outlier_probability: 0.05,
            p_cont_floor: 1e-6,
            accumulation: Accumulation::LeakyMean,
            tau: 1.0,
            max_gap: 0.1,
            norm_space: NormSpace::Log,
            log_min: 0.0,
            log_max: 4.0,
            p_self_prior: 0.5,
            k: 0.05,
            self_threshold: 0.8,
            other_threshold: 0.2,
            hold: 2.0,
            hold_samples: 15,
            outlier_bound: 0.1,
            relearn: false,
            delta: 0.5,
            n_samples: 200,
            collect_timeout: 20.0,
            min_samples: 20,
            eval_time: 2.0,
            eval_min_samples: 10,
            eval_timeout: 10.0,
            fit_ratio_bound: None,
            error_bound: 0.05,
        }
    }
}

impl EvidenceConfig {
    /// Checks ranges: variances, tau, bounds positive; LOGMIN < LOGMAX; 0 < K ≤ 1;
    /// 0 ≤ other_threshold < self_threshold ≤ 1; 0 ≤ delta < 1; N_s ≥ 1.
    pub fn validate(&self) -> Result<(), EvidenceError> {
        let bad = |field: &'static str| Err(EvidenceError::Config { field });
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        for (field, v) in [
            ("sigma_v", self.sigma_v),
            ("sigma_v_floor", self.sigma_v_floor),
            ("p_cont_floor", self.p_cont_floor),
            ("tau", self.tau),
            ("max_gap", self.max_gap),
            ("outlier_bound", self.outlier_bound),
            ("collect_timeout", self.collect_timeout),
            ("error_bound", self.error_bound),
            ("two_agents_spread", self.two_agents_spread),
        ] {
            if !pos(v) {
                return bad(field);
            }
        }
        if self.fit_ratio_bound.is_some_and(|v| !pos(v)) {
            return bad("fit_ratio_bound");
        }
        if !(self.eval_timeout.is_finite() && self.eval_timeout >= self.eval_time) {
            return bad("eval_timeout");
        }
        for (field, v) in [("hold", self.hold), ("eval_time", self.eval_time)] {
            if !nonneg(v) {
                return bad(field);
            }
        }
        if !(self.log_min.is_finite() && self.log_max.is_finite() && self.log_min < self.log_max) {
            return bad("log_min");
        }
        if !(nonneg(self.p_self_prior) && self.p_self_prior <= 1.0) {
            return bad("p_self_prior");
        }
        if !(pos(self.k) && self.k <= 1.0) {
            return bad("k");
        }
        if !(nonneg(self.other_threshold)
            && self.other_threshold < self.self_threshold
            && self.self_threshold <= 1.0)
        {
            return bad("self_threshold");
        }
        if !(nonneg(self.delta) && self.delta < 1.0) {
            return bad("delta");
        }
        if self.n_samples == 0 {
            return bad("n_samples");
        }
        if self.two_agents_frames == 0 {
            return bad("two_agents_frames");
        }
        if !(nonneg(self.outlier_probability) && self.outlier_probability < 1.0) {
            return bad("outlier_probability");
        }
        if self.p_cont_floor >= 1.0 {
            return bad("p_cont_floor");
        }
        Ok(())
    }
}
