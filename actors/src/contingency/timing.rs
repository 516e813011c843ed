//! Temporal contingency: does what I see move *when* I move — within a frame — or later, or
//! unrelated to my motion? The cue that tells a mirror from another agent (issue 11): the
//! reflection of my arm moves with it, another robot or a person imitating me follows by
//! hundreds of milliseconds (a reaction time) or not at all.
//!
//! Over a sliding window of camera frames, u(t) is my arm's speed |q̇| (from the joint states)
//! and y(t) the seen motion (the flow's magnitude over moving pixels, [`seen_motion`]). Both
//! are speeds, so the cue needs no forward model and holds in a mirror: a reflection reverses
//! the image's directions, not its speeds. For each lag k·Δ (Δ = `lag_step_s`, k = 0..=K) the
//! seen motion is regressed on my speed that long ago, y(t) = a + b u(t − kΔ) + ε with Gaussian
//! ε; the profile log-likelihood gain of that model over "unrelated" (b = 0) is
//!
//! ```text
//!   ΔLL(k) = −(n_eff / 2) ln(1 − r(k)²)        for r(k) > 0 (0 otherwise: speeds that
//!                                               fall when mine rise are not caused by me)
//! ```
//!
//! with r(k) the Pearson correlation and n_eff the effective number of independent frames
//! (Bartlett: n / (1 + 2 Σ_j ρ_u(j) ρ_y(j)), since both speeds are smooth over many frames and
//! would otherwise count each stroke thirty times). Three hypotheses share the prior: H_self,
//! "it moves with me" (lags up to `self_lag_s`: the camera's frame and perception's flow between
//! two frames), prior 1/2; H_lag, "it follows me late" (the longer lags, uniform), 1/4; H_none,
//! "unrelated" (ΔLL = 0), 1/4. The output is the posterior
//!
//! ```text
//!   p_timing = ½ m_self / (½ m_self + ¼ m_lag + ¼),   m_H = mean over H's lags of exp(ΔLL(k))
//! ```
//!
//! which is ½ when the window says nothing (nothing moves, or my arm is still), near 1 when
//! the seen motion follows mine within a frame and near 0 when it follows later. Nothing here is
//! fitted to trials: the lags are the camera's, the rest is the regression's likelihood.
//!
//! Pure: time comes in as the samples' `utime`.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

/// Why the timing cue (or the tracker) refused its configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimingError {
    #[error("`{field}` is out of range")]
    Config { field: &'static str },
}

/// The window and lags of the temporal-contingency cue.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TimingConfig {
    /// Use the cue: p(contingent) = p_classifier × p_timing. `false` is the paper's classifier
    /// alone. Default true.
    pub enabled: bool,
    /// Frames in the last this many seconds are correlated. Default 3 (two or three strokes).
    pub window_s: f64,
    /// Lags up to this, s. Default 1 (longer than any reaction time).
    pub max_lag_s: f64,
    /// The lag grid, s. Default 1/30 (one camera frame).
    pub lag_step_s: f64,
    /// Lags up to this count as "moves with me", s. Default 0.04: within a frame of the
    /// 30 Hz camera (the flow of frame n is the motion between frames n − 1 and n).
    pub self_lag_s: f64,
    /// Fewer frames in the window than this: no estimate (p_timing ½). Default 15.
    pub min_frames: usize,
}

impl Default for TimingConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            window_s: 3.0,
            max_lag_s: 1.0,
            lag_step_s: 1.0 / 30.0,
            self_lag_s: 0.04,
            min_frames: 15,
        }
    }
}

impl TimingConfig {
    /// Positive window and step, a lag range that holds the self lags, at least 4 frames.
    pub fn validate(&self) -> Result<(), TimingError> {
        let bad = |field| Err(TimingError::Config { field });
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.window_s) {
            return bad("window_s");
        }
        if !pos(self.lag_step_s) {
            return bad("lag_step_s");
        }
        if !(self.self_lag_s.is_finite() && self.self_lag_s >= 0.0) {
            return bad("self_lag_s");
        }
        if !(self.max_lag_s.is_finite() && self.max_lag_s > self.self_lag_s + self.lag_step_s) {
            return bad("max_lag_s");
        }
        if self.min_frames < 4 {
            return bad("min_frames");
        }
        Ok(())
    }

    /// K: lags 0..=K steps.
    fn max_lag(&self) -> usize {
        (self.max_lag_s / self.lag_step_s).round() as usize
    }

    /// Lags 0..=S steps are H_self's.
    fn max_self_lag(&self) -> usize {
        (self.self_lag_s / self.lag_step_s + 1e-9).floor() as usize
    }
}

/// What the window says.
#[derive(Debug, Clone, PartialEq)]
pub struct TimingEstimate {
    /// P(the seen motion moves with mine), the posterior of H_self.
    pub p_timing: f64,
    /// The lag of the highest correlation, s.
    pub best_lag_s: f64,
    /// r at that lag.
    pub r_best: f64,
    /// The highest r among H_self's lags.
    pub r_self: f64,
    /// Effective independent frames.
    pub n_eff: f64,
    /// Frames in the window.
    pub frames: usize,
    /// r(k) for k = 0..=K.
    pub profile: Vec<f64>,
}

/// The seen motion of one frame: the mean flow's magnitude over moving pixels times the
/// fraction of pixels that move (pixels per frame, per pixel of the image) — how much moves,
/// and how fast.
pub fn seen_motion(moving_fraction: f64, mean_flow: [f64; 2]) -> f64 {
    moving_fraction * mean_flow[0].hypot(mean_flow[1])
}

/// Pearson's r of two equally long series; 0 when either is constant.
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 2 {
        return 0.0;
    }
    let mean = |v: &[f64]| v[..n].iter().sum::<f64>() / n as f64;
    let (ma, mb) = (mean(a), mean(b));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (da, db) = (a[i] - ma, b[i] - mb);
        sab += da * db;
        saa += da * da;
        sbb += db * db;
    }
    if saa <= 1e-18 || sbb <= 1e-18 {
        return 0.0;
    }
    (sab / (saa * sbb).sqrt()).clamp(-1.0, 1.0)
}

/// Bartlett's effective sample size of the correlation of two autocorrelated series:
/// n / (1 + 2 Σ_{j=1}^{J} ρ_a(j) ρ_b(j)), the sum stopped at the first non-positive term or
/// at J = n/4; at least 3 and at most n.
pub fn effective_samples(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 4 {
        return n as f64;
    }
    let mut sum = 0.0;
    for j in 1..=n / 4 {
        let term = correlation(&a[..n - j], &a[j..n]) * correlation(&b[..n - j], &b[j..n]);
        if term <= 0.0 {
            break;
        }
        sum += term;
    }
    (n as f64 / (1.0 + 2.0 * sum)).clamp(3.0_f64.min(n as f64), n as f64)
}

/// ΔLL of a positive linear relation with correlation `r` over `n_eff` independent samples
/// (see the module doc).
pub fn log_likelihood_gain(r: f64, n_eff: f64) -> f64 {
    if r <= 0.0 {
        return 0.0;
    }
    -0.5 * n_eff * (1.0 - r * r).max(1e-12).ln()
}

/// The posterior of H_self from the profile r(k), k = 0..=K, H_self holding lags 0..=`s`.
pub fn posterior_self(profile: &[f64], n_eff: f64, s: usize) -> f64 {
    let s = s.min(profile.len().saturating_sub(2));
    let gains: Vec<f64> = profile
        .iter()
        .map(|&r| log_likelihood_gain(r, n_eff))
        .collect();
    // Scaled by the largest exponent (and H_none's 0) so nothing overflows.
    let top = gains.iter().copied().fold(0.0, f64::max);
    let mean_exp = |g: &[f64]| g.iter().map(|x| (x - top).exp()).sum::<f64>() / g.len() as f64;
    let m_self = 0.5 * mean_exp(&gains[..=s]);
    let m_lag = 0.25 * mean_exp(&gains[s + 1..]);
    let m_none = 0.25 * (-top).exp();
    m_self / (m_self + m_lag + m_none)
}

/// The cue's state: my recent speeds and the recent frames' seen motion.
#[derive(Debug, Clone)]
pub struct Timing {
    cfg: TimingConfig,
    /// (utime, |q̇|), oldest first.
    speeds: VecDeque<(i64, f64)>,
    /// (utime, y), oldest first.
    seen: VecDeque<(i64, f64)>,
}

impl Timing {
    pub fn new(cfg: TimingConfig) -> Result<Self, TimingError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            speeds: VecDeque::new(),
            seen: VecDeque::new(),
        })
    }

    pub fn config(&self) -> &TimingConfig {
        &self.cfg
    }

    fn horizon_us(&self) -> i64 {
        ((self.cfg.window_s + self.cfg.max_lag_s + self.cfg.lag_step_s) * 1e6) as i64
    }

    /// My arm's speed |q̇| at `utime` (a joint state). Out-of-order or non-finite samples are
    /// ignored. Speeds are forgotten relative to the frames ([`Timing::push_seen`]), so the
    /// estimate does not depend on how far the joint states run ahead of the frames (in real
    /// time perception lags, in a replay it may not); here only what no frame within twice
    /// the horizon could need.
    pub fn push_speed(&mut self, utime: i64, speed: f64) {
        if !speed.is_finite() || self.speeds.back().is_some_and(|&(t, _)| utime < t) {
            return;
        }
        self.speeds.push_back((utime, speed));
        self.forget_speeds_before(utime - 2 * self.horizon_us());
    }

    fn forget_speeds_before(&mut self, oldest: i64) {
        // The newest speed before `oldest` is still the one in force at `oldest`.
        while self.speeds.get(1).is_some_and(|&(t, _)| t < oldest) {
            self.speeds.pop_front();
        }
    }

    /// The newest speed stamped before `utime` (as a frame pairs with the joint state before
    /// it).
    fn speed_before(&self, utime: i64) -> Option<f64> {
        let i = self.speeds.partition_point(|&(t, _)| t < utime);
        i.checked_sub(1).map(|i| self.speeds[i].1)
    }

    /// The seen motion `y` of the frame at `utime`, then the window's estimate (`None` while
    /// the window holds fewer than `min_frames` frames with my speed known at every lag).
    pub fn push_seen(&mut self, utime: i64, y: f64) -> Option<TimingEstimate> {
        if y.is_finite() && self.seen.back().map_or(true, |&(t, _)| utime >= t) {
            self.seen.push_back((utime, y));
            let oldest = utime - (self.cfg.window_s * 1e6) as i64;
            while self.seen.front().is_some_and(|&(t, _)| t <= oldest) {
                self.seen.pop_front();
            }
            self.forget_speeds_before(utime - self.horizon_us());
        }
        self.estimate()
    }

    /// The window's estimate now.
    pub fn estimate(&self) -> Option<TimingEstimate> {
        let k_max = self.cfg.max_lag();
        let step_us = self.cfg.lag_step_s * 1e6;
        // Frames whose partner speed exists at every lag.
        let mut y = Vec::with_capacity(self.seen.len());
        let mut u: Vec<Vec<f64>> = vec![Vec::with_capacity(self.seen.len()); k_max + 1];
        for &(t, v) in &self.seen {
            let lagged: Option<Vec<f64>> = (0..=k_max)
                .map(|k| self.speed_before(t - (k as f64 * step_us) as i64))
                .collect();
            if let Some(lagged) = lagged {
                y.push(v);
                for (k, s) in lagged.into_iter().enumerate() {
                    u[k].push(s);
                }
            }
        }
        if y.len() < self.cfg.min_frames {
            return None;
        }
        let profile: Vec<f64> = u.iter().map(|uk| correlation(uk, &y)).collect();
        let (best, r_best) =
            profile
                .iter()
                .copied()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |b, (k, r)| if r > b.1 { (k, r) } else { b },
                );
        let s = self.cfg.max_self_lag();
        let r_self = profile[..=s]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let n_eff = effective_samples(&u[best], &y);
        Some(TimingEstimate {
            p_timing: posterior_self(&profile, n_eff, s),
            best_lag_s: best as f64 * self.cfg.lag_step_s,
            r_best,
            r_self,
            n_eff,
            frames: y.len(),
            profile,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Minimum-jerk-like strokes of 1 s with uneven pauses: my speed at time t.
    fn my_speed(t: f64) -> f64 {
        let starts = [0.2, 1.7, 3.9, 5.1, 7.6, 8.9, 10.8, 12.0];
        starts
            .iter()
            .map(|&s| {
                let tau = t - s;
                if (0.0..1.0).contains(&tau) {
                    30.0 * tau * tau * (1.0 - tau) * (1.0 - tau)
                } else {
                    0.0
                }
            })
            .sum()
    }

    /// 13 s of joint states at 50 Hz and frames at 30 Hz whose seen motion is `seen(t)`.
    fn run(seen: impl Fn(f64) -> f64) -> TimingEstimate {
        let mut timing = Timing::new(TimingConfig::default()).unwrap();
        let mut last = None;
        let (mut tj, mut tf) = (0.0, 0.0);
        while tf < 13.0 {
            while tj <= tf {
                timing.push_speed((tj * 1e6) as i64, my_speed(tj));
                tj += 0.02;
            }
            last = timing.push_seen((tf * 1e6) as i64, seen(tf)).or(last);
            tf += 1.0 / 30.0;
        }
        last.expect("an estimate")
    }

    #[test]
    fn a_reflection_moves_with_me() {
        // Seen a little later than the joint state (the flow between two frames), scaled.
        let e = run(|t| 0.4 * my_speed(t - 0.01));
        assert!(e.best_lag_s < 0.04, "{e:?}");
        assert!(e.r_self > 0.95, "{e:?}");
        assert!(e.p_timing > 0.95, "{e:?}");
    }

    #[test]
    fn an_imitator_follows_late() {
        for delay in [0.1, 0.3, 0.5] {
            let e = run(|t| 0.4 * my_speed(t - delay));
            assert!((e.best_lag_s - delay).abs() < 0.04, "delay {delay}: {e:?}");
            assert!(e.p_timing < 0.05, "delay {delay}: {e:?}");
        }
    }

    #[test]
    fn unrelated_motion_is_not_mine_and_stillness_says_nothing() {
        // Another waver, its own strokes.
        let other = |t: f64| 0.4 * my_speed(13.0 - t);
        let e = run(other);
        assert!(e.p_timing < 0.5, "{e:?}");
        // Nothing moves: no evidence either way.
        let e = run(|_| 0.0);
        assert_eq!(e.profile.iter().copied().fold(0.0, f64::max), 0.0);
        assert!((e.p_timing - 0.5).abs() < 1e-12, "{e:?}");
    }

    #[test]
    fn the_posterior_weighs_lags_by_their_likelihood() {
        // A flat profile: every hypothesis explains the data as well: the prior, ½.
        assert!((posterior_self(&[0.0; 31], 10.0, 1) - 0.5).abs() < 1e-12);
        // A peak at lag 0 against nothing elsewhere.
        let mut p = vec![0.0; 31];
        p[0] = 0.9;
        let high = posterior_self(&p, 10.0, 1);
        assert!(high > 0.99, "{high}");
        // The same peak at lag 10.
        p.swap(0, 10);
        assert!(posterior_self(&p, 10.0, 1) < 0.05);
        // More independent samples, more certainty.
        let mut p = vec![0.2; 31];
        p[0] = 0.4;
        assert!(posterior_self(&p, 30.0, 1) > posterior_self(&p, 5.0, 1));
        // Negative correlations explain nothing.
        assert_eq!(log_likelihood_gain(-0.9, 50.0), 0.0);
        assert!((log_likelihood_gain(0.6, 2.0) - -(0.64f64).ln()).abs() < 1e-12);
    }

    #[test]
    fn smooth_series_count_fewer_independent_samples() {
        let smooth: Vec<f64> = (0..90).map(|i| (i as f64 / 10.0).sin()).collect();
        // White noise (xorshift): nearly every frame its own sample.
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let rough: Vec<f64> = (0..90)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                if x >> 63 == 1 {
                    1.0
                } else {
                    -1.0
                }
            })
            .collect();
        let (ns, nr) = (
            effective_samples(&smooth, &smooth),
            effective_samples(&rough, &rough),
        );
        assert!(ns < 20.0 && nr > 2.0 * ns, "smooth {ns}, rough {nr}");
        assert_eq!(correlation(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]), 0.0);
        assert!((correlation(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.5]) - 0.9986).abs() < 1e-3);
    }

    #[test]
    fn joint_states_running_ahead_of_the_frames_change_nothing() {
        // The same stamps, the joint states pushed in time (lock-step) or 2 s ahead of the
        // frames (a slow perception): the same estimates.
        let run = |ahead: f64| {
            let mut timing = Timing::new(TimingConfig::default()).unwrap();
            let (mut tj, mut tf) = (0.0, 0.0);
            let mut out = Vec::new();
            while tf < 10.0 {
                while tj <= tf + ahead {
                    timing.push_speed((tj * 1e6) as i64, my_speed(tj));
                    tj += 0.02;
                }
                let e = timing.push_seen((tf * 1e6) as i64, 0.4 * my_speed(tf - 0.01));
                out.push(e.map(|e| e.p_timing.to_bits()));
                tf += 1.0 / 30.0;
            }
            out
        };
        assert_eq!(run(0.0), run(2.0));
    }

    #[test]
    fn bad_config_and_samples_are_refused() {
        let bad = |c: TimingConfig| Timing::new(c).is_err();
        let d = TimingConfig::default();
        assert!(bad(TimingConfig { window_s: 0.0, ..d }));
        assert!(bad(TimingConfig {
            max_lag_s: 0.05,
            ..d
        }));
        assert!(bad(TimingConfig {
            lag_step_s: f64::NAN,
            ..d
        }));
        assert!(bad(TimingConfig { min_frames: 2, ..d }));
        let mut t = Timing::new(d).unwrap();
        t.push_speed(2_000_000, 1.0);
        t.push_speed(1_000_000, 1.0);
        t.push_speed(3_000_000, f64::NAN);
        assert_eq!(t.speeds.len(), 1);
        assert!(t.push_seen(2_500_000, f64::INFINITY).is_none());
        assert!(t.seen.is_empty());
    }
}
