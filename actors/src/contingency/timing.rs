//! Temporal contingency: does what I see move *when* I move — within a frame — or later, or
//! unrelated to my motion? The cue that tells a mirror from another agent (issue 11): the
//! reflection of my arm moves with it, another robot or a person imitating me follows by
//! hundreds of milliseconds (a reaction time) or not at all.
//!
//! The camera frames are cut into consecutive blocks of `window_s` seconds. In a block, u(t)
//! is my arm's speed |q̇| (from the joint states) and y(t) the seen motion (the flow's
//! magnitude over moving pixels, [`seen_motion`]). Both are speeds, so the cue needs no
//! forward model and holds in a mirror: a reflection reverses the image's directions, not its
//! speeds. For each lag k·Δ (Δ = `lag_step_s`, k = 0..=K) the seen motion is regressed on my
//! speed that long ago, over every block of the last `memory_s` seconds and the current one:
//! y(t) = a_b + b u(t − kΔ) + ε, an offset a_b per block (what else moves in view may change)
//! and one gain b for them all (the reflection's scale is the mirror's geometry), Gaussian ε.
//! The log Bayes factor of that model over "unrelated" (b = 0) is Jeffreys' approximation
//! for a correlation ([`log_factor`]),
//!
//! ```text
//!   G(k) = −((N − 4) / 2) ln(1 − r(k)²) − ½ ln((2N − 1) / π),
//!   r(k) = Σ_b S_uy,b(k) / √(Σ_b S_uu,b(k) Σ_b S_yy,b)
//! ```
//!
//! with S the blocks' centred sums of products (the within-block correlation, pooled), r(k) ≤ 0
//! counted as 0 (speeds that fall when mine rise are not caused by me), and N = Σ_b n_b − (B − 1)
//! the blocks' effective numbers of independent frames (Bartlett: n / (1 + 2 Σ_j ρ_u(j) ρ_y(j)),
//! since both speeds are smooth over many frames and would otherwise count each stroke thirty
//! times) less one for each of the B blocks' own offsets beyond the first. For many samples
//! G is BIC's −(N/2) ln(1 − r²) − ½ ln N up to a constant; for a few it is what BIC is not:
//! four or fewer independent samples are no evidence however well they correlate (a region a
//! person crosses in a second sees one or two strokes). A block in which my arm or the seen
//! motion does not vary says nothing and counts for nothing; a block holds at least
//! `min_frames` frames.
//!
//! A sequential test: the reflection's r stays high block after block, so G grows with every
//! block at the lags of a frame (an imitator's at its reaction time); an unrelated mover's
//! chance alignment — a high correlation in one block, at some lag — is diluted by the blocks
//! around it, which may count against it, and the Occam term pulls "unrelated" ahead. Three
//! hypotheses share the prior: H_self, "it moves with me" (lags up to `self_lag_s`: the
//! camera's frame and perception's flow between two frames), prior 1/2; H_lag, "it follows me
//! late" (the longer lags, uniform), 1/4; H_none, "unrelated" (G = 0), 1/4. The output is the
//! posterior
//!
//! ```text
//!   p_timing = ½ m_self / (½ m_self + ¼ m_lag + ¼),   m_H = mean over H's lags of exp(G(k))
//! ```
//!
//! which is ½ while nothing has been seen (nothing moves, or my arm is still), tends to 1 when
//! the seen motion keeps following mine within a frame and falls when it follows later or not
//! at all. Nothing here is fitted to trials: the lags are the camera's, the rest is the
//! regression's likelihood.
//!
//! Pure: time comes in as the samples' `utime`.

use std::collections::VecDeque;
use std::f64::consts::PI;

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
    /// The blocks' length: frames of this many seconds are correlated together. Default 3
    /// (two or three strokes).
    pub window_s: f64,
    /// Blocks that ended longer ago than this are forgotten, s: a scene that changes (a mirror
    /// taken away) is noticed within it. Default 60 (longer than a trial).
    pub memory_s: f64,
    /// Lags up to this, s. Default 1 (longer than any reaction time).
    pub max_lag_s: f64,
    /// The lag grid, s. Default 1/30 (one camera frame).
    pub lag_step_s: f64,
    /// Lags up to this count as "moves with me", s. Default 0.04: within a frame of the
    /// 30 Hz camera (the flow of frame n is the motion between frames n − 1 and n).
    pub self_lag_s: f64,
    /// A block with fewer frames than this counts for nothing. Default 15.
    pub min_frames: usize,
}

impl Default for TimingConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            window_s: 3.0,
            memory_s: 60.0,
            max_lag_s: 1.0,
            lag_step_s: 1.0 / 30.0,
            self_lag_s: 0.04,
            min_frames: 15,
        }
    }
}

impl TimingConfig {
    /// Positive block, memory and step, a lag range that holds the self lags, at least 4
    /// frames.
    pub fn validate(&self) -> Result<(), TimingError> {
        let bad = |field| Err(TimingError::Config { field });
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.window_s) {
            return bad("window_s");
        }
        if !(pos(self.memory_s) && self.memory_s >= self.window_s) {
            return bad("memory_s");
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

/// What the blocks say.
#[derive(Debug, Clone, PartialEq)]
pub struct TimingEstimate {
    /// P(the seen motion moves with mine), the posterior of H_self.
    pub p_timing: f64,
    /// The lag of the most evidence, s.
    pub best_lag_s: f64,
    /// The pooled r at that lag …
    pub r_best: f64,
    /// … and the highest among H_self's lags.
    pub r_self: f64,
    /// r(k) for k = 0..=K, pooled over the blocks.
    pub profile: Vec<f64>,
    /// G(k) for k = 0..=K, the log Bayes factors.
    pub log_factor: Vec<f64>,
    /// N: effective independent frames …
    pub n_eff: f64,
    /// … frames …
    pub frames: usize,
    /// … and blocks counted (the current one included once it holds `min_frames` frames).
    pub blocks: usize,
}

/// One closed (or the current) block: its centred sums of products.
#[derive(Debug, Clone, PartialEq)]
struct Block {
    /// When its newest frame was, µs.
    end_utime: i64,
    /// Frames in it, and its effective independent frames.
    frames: usize,
    n_eff: f64,
    /// Σ (u_k − ū_k)(y − ȳ) and Σ (u_k − ū_k)² for k = 0..=K, and Σ (y − ȳ)².
    s_uy: Vec<f64>,
    s_uu: Vec<f64>,
    s_yy: f64,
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

/// The log Bayes factor G of a positive linear relation with correlation `r` over `n`
/// independent samples: Jeffreys' approximation for a correlation under a uniform prior on
/// it (Jeffreys 1961, §5.5; Wetzels & Wagenmakers 2012, eq. 8),
///
/// ```text
///   G = −((n − 4) / 2) ln(1 − r²) − ½ ln((2n − 1) / π)
/// ```
///
/// For large n it is BIC's −(n/2) ln(1 − r²) − ½ ln n but for a constant; for a handful of
/// samples it is what BIC is not: with four or fewer samples even r = 1 is no evidence (two
/// smooth ramps over a second correlate almost perfectly by chance). r ≤ 0 counts as 0.
pub fn log_factor(r: f64, n: f64) -> f64 {
    let r = r.max(0.0);
    let n = n.max(1.0);
    -0.5 * (n - 4.0) * (1.0 - r * r).max(1e-12).ln() - 0.5 * ((2.0 * n - 1.0) / PI).ln()
}

/// The posterior of H_self from the log Bayes factors G(k), k = 0..=K, H_self holding lags
/// 0..=`s`.
pub fn posterior_self(log_factor: &[f64], s: usize) -> f64 {
    let s = s.min(log_factor.len().saturating_sub(2));
    // Scaled by the largest exponent (and H_none's 0) so nothing overflows.
    let top = log_factor.iter().copied().fold(0.0, f64::max);
    let mean_exp = |g: &[f64]| g.iter().map(|x| (x - top).exp()).sum::<f64>() / g.len() as f64;
    let m_self = 0.5 * mean_exp(&log_factor[..=s]);
    let m_lag = 0.25 * mean_exp(&log_factor[s + 1..]);
    let m_none = 0.25 * (-top).exp();
    m_self / (m_self + m_lag + m_none)
}

/// The cue's state: my recent speeds, the current block's frames and the closed blocks'
/// evidence.
#[derive(Debug, Clone)]
pub struct Timing {
    cfg: TimingConfig,
    /// (utime, |q̇|), oldest first.
    speeds: VecDeque<(i64, f64)>,
    /// The current block's frames, (utime, y), oldest first.
    seen: VecDeque<(i64, f64)>,
    /// The closed blocks that counted, oldest first.
    blocks: VecDeque<Block>,
}

impl Timing {
    pub fn new(cfg: TimingConfig) -> Result<Self, TimingError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            speeds: VecDeque::new(),
            seen: VecDeque::new(),
            blocks: VecDeque::new(),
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

    /// The seen motion `y` of the frame at `utime`, then the estimate (`None` while no block
    /// has counted). A frame `window_s` or more after the current block's first closes that
    /// block and starts the next.
    pub fn push_seen(&mut self, utime: i64, y: f64) -> Option<TimingEstimate> {
        self.observe(utime, y);
        self.estimate()
    }

    /// [`Timing::push_seen`] without the estimate (for many cues of which few are read).
    pub fn observe(&mut self, utime: i64, y: f64) {
        if y.is_finite() && self.seen.back().map_or(true, |&(t, _)| utime >= t) {
            let block_us = (self.cfg.window_s * 1e6) as i64;
            if self
                .seen
                .front()
                .is_some_and(|&(t, _)| utime - t >= block_us)
            {
                if let Some(block) = self.current_block() {
                    self.blocks.push_back(block);
                }
                self.seen.clear();
            }
            self.seen.push_back((utime, y));
            let memory_us = (self.cfg.memory_s * 1e6) as i64;
            while self
                .blocks
                .front()
                .is_some_and(|b| utime - b.end_utime > memory_us)
            {
                self.blocks.pop_front();
            }
            self.forget_speeds_before(utime - self.horizon_us());
        }
    }

    /// The current block's evidence, if it holds `min_frames` frames with my speed known at
    /// every lag and both speeds vary in it. A frame's cues call this for every track and
    /// cell: the lagged speeds are walked to in a copy of the speeds (no ring to wrap
    /// around) and summed from one buffer, lag after lag.
    fn current_block(&self) -> Option<Block> {
        let k_max = self.cfg.max_lag();
        let step_us = self.cfg.lag_step_s * 1e6;
        let lag_us = |k: usize| (k as f64 * step_us) as i64;
        // Frames whose partner speed exists at every lag: at the largest, then at every other.
        let oldest = self.speeds.front().map(|&(t, _)| t);
        let counted: Vec<(i64, f64)> = self
            .seen
            .iter()
            .filter(|&&(t, _)| oldest.is_some_and(|o| o < t - lag_us(k_max)))
            .copied()
            .collect();
        if counted.len() < self.cfg.min_frames {
            return None;
        }
        let n = counted.len() as f64;
        let speeds: Vec<(i64, f64)> = self.speeds.iter().copied().collect();
        // The frames are in time order, so are their lagged times at each lag.
        let lagged = |k: usize, u: &mut Vec<f64>| {
            speeds_before(&speeds, counted.iter().map(|&(t, _)| t - lag_us(k)), u)
        };
        let y: Vec<f64> = counted.iter().map(|&(_, v)| v).collect();
        let y_mean = y.iter().sum::<f64>() / n;
        let yc: Vec<f64> = y.iter().map(|v| v - y_mean).collect();
        let s_yy = yc.iter().map(|a| a * a).sum::<f64>();
        let (mut s_uu, mut s_uy) = (Vec::with_capacity(k_max + 1), Vec::with_capacity(k_max + 1));
        let mut u = Vec::with_capacity(counted.len());
        for k in 0..=k_max {
            lagged(k, &mut u)?;
            let u_mean = u.iter().sum::<f64>() / n;
            let centred = || u.iter().map(|v| v - u_mean);
            s_uu.push(centred().map(|a| a * a).sum::<f64>());
            s_uy.push(centred().zip(&yc).map(|(a, b)| a * b).sum::<f64>());
        }
        if s_yy <= 1e-18 || s_uu.iter().all(|&s| s <= 1e-18) {
            return None;
        }
        // Bartlett's n at the lag of the block's highest correlation.
        let varies = |uu: f64, yy: f64| uu > 1e-18 && yy > 1e-18;
        let best = argmax(&pearson(&s_uy, &s_uu, s_yy, varies));
        lagged(best, &mut u)?;
        Some(Block {
            end_utime: self.seen.back().map_or(0, |&(t, _)| t),
            frames: counted.len(),
            n_eff: effective_samples(&u, &y),
            s_uy,
            s_uu,
            s_yy,
        })
    }

    /// The estimate now: the closed blocks and the current one, pooled.
    pub fn estimate(&self) -> Option<TimingEstimate> {
        let current = self.current_block();
        let k = self.cfg.max_lag() + 1;
        let (mut s_uy, mut s_uu, mut s_yy) = (vec![0.0; k], vec![0.0; k], 0.0);
        let (mut n_eff, mut frames, mut blocks) = (0.0, 0, 0);
        for b in self.blocks.iter().chain(current.as_ref()) {
            for i in 0..k {
                s_uy[i] += b.s_uy[i];
                s_uu[i] += b.s_uu[i];
            }
            s_yy += b.s_yy;
            n_eff += b.n_eff;
            frames += b.frames;
            blocks += 1;
        }
        if blocks == 0 {
            return None;
        }
        // My speed may not vary at every lag (it starts moving within the block).
        let profile = pearson(&s_uy, &s_uu, s_yy, |uu, yy| uu * yy > 1e-36);
        // One degree of freedom per block's own offset beyond the first (the correlation of
        // one block already estimates its mean).
        let n_eff = (n_eff - (blocks - 1) as f64).max(1.0);
        let log_factor: Vec<f64> = profile.iter().map(|&r| log_factor(r, n_eff)).collect();
        let s = self.cfg.max_self_lag();
        let best = argmax(&profile);
        Some(TimingEstimate {
            p_timing: posterior_self(&log_factor, s),
            best_lag_s: best as f64 * self.cfg.lag_step_s,
            r_best: profile[best],
            r_self: profile[..=s]
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max),
            profile,
            log_factor,
            n_eff,
            frames,
            blocks,
        })
    }
}

/// The newest of `speeds` (time order) stamped before each of `times` (increasing), as a frame
/// pairs with the joint state before it, into `out`: one walk through the speeds. `None` once
/// a time has no speed before it.
fn speeds_before(
    speeds: &[(i64, f64)],
    times: impl Iterator<Item = i64>,
    out: &mut Vec<f64>,
) -> Option<()> {
    out.clear();
    let mut i = 0;
    for x in times {
        while speeds.get(i).is_some_and(|&(t, _)| t < x) {
            i += 1;
        }
        out.push(speeds[i.checked_sub(1)?].1);
    }
    Some(())
}

/// r(k) from centred sums: S_uy(k) / √(S_uu(k) S_yy), 0 where `varies(S_uu(k), S_yy)` says
/// a series does not vary.
fn pearson(s_uy: &[f64], s_uu: &[f64], s_yy: f64, varies: impl Fn(f64, f64) -> bool) -> Vec<f64> {
    s_uy.iter()
        .zip(s_uu)
        .map(|(&uy, &uu)| {
            if varies(uu, s_yy) {
                (uy / (uu * s_yy).sqrt()).clamp(-1.0, 1.0)
            } else {
                0.0
            }
        })
        .collect()
}

/// The index of the highest value (the first of equals).
fn argmax(v: &[f64]) -> usize {
    v.iter()
        .copied()
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |b, (k, r)| if r > b.1 { (k, r) } else { b },
        )
        .0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Minimum-jerk-like strokes of 1 s with uneven pauses: my speed at time t.
    fn my_speed(t: f64) -> f64 {
        waver(0)(t)
    }

    /// The speed of a waver whose strokes of 1 s start after pauses of 0–1.5 s drawn by
    /// `seed` (xorshift), over 120 s.
    fn waver(seed: u64) -> impl Fn(f64) -> f64 {
        let mut x = 0x9E37_79B9_7F4A_7C15 ^ seed.wrapping_mul(0x2545_F491_4F6C_DD1D);
        let mut starts = Vec::new();
        let mut t = 0.2;
        while t < 120.0 {
            starts.push(t);
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            t += 1.0 + 1.5 * (x >> 11) as f64 / (1u64 << 53) as f64;
        }
        move |t: f64| {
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
    }

    /// `seconds` of joint states at 50 Hz (my speed `mine(t)`) and frames at 30 Hz whose seen
    /// motion is `seen(t)`: the estimate after every frame.
    fn frames(
        seconds: f64,
        mine: impl Fn(f64) -> f64,
        seen: impl Fn(f64) -> f64,
    ) -> Vec<Option<TimingEstimate>> {
        let mut timing = Timing::new(TimingConfig::default()).unwrap();
        let (mut tj, mut tf) = (0.0, 0.0);
        let mut out = Vec::new();
        while tf < seconds {
            while tj <= tf {
                timing.push_speed((tj * 1e6) as i64, mine(tj));
                tj += 0.02;
            }
            out.push(timing.push_seen((tf * 1e6) as i64, seen(tf)));
            tf += 1.0 / 30.0;
        }
        out
    }

    /// 13 s of my strokes and a seen motion `seen(t)`: the last estimate.
    fn run(seen: impl Fn(f64) -> f64) -> TimingEstimate {
        frames(13.0, my_speed, seen)
            .into_iter()
            .flatten()
            .last()
            .expect("an estimate")
    }

    #[test]
    fn a_reflection_moves_with_me() {
        // Seen a little later than the joint state (the flow between two frames), scaled.
        let e = run(|t| 0.4 * my_speed(t - 0.01));
        assert!(e.best_lag_s < 0.04, "{e:?}");
        assert!(e.r_self > 0.95, "{e:?}");
        assert!(e.p_timing > 0.99, "{e:?}");
        assert_eq!(e.blocks, 5, "four closed blocks of 3 s and the current one");
    }

    #[test]
    fn an_imitator_follows_late() {
        for delay in [0.1, 0.3, 0.5] {
            let e = run(|t| 0.4 * my_speed(t - delay));
            assert!((e.best_lag_s - delay).abs() < 0.04, "delay {delay}: {e:?}");
            assert!(e.p_timing < 0.01, "delay {delay}: {e:?}");
        }
    }

    #[test]
    fn unrelated_motion_is_not_mine_and_stillness_says_nothing() {
        // Other wavers with strokes of their own, as long and as fast as mine: the hardest
        // unrelated movers (one block of chance alignment looks like me). Pooled over the
        // blocks, their evidence falls below the prior and far below a reflection's.
        let at = |e: &[Option<TimingEstimate>], s: f64| {
            e[(s * 30.0) as usize - 1]
                .as_ref()
                .map_or(0.5, |e| e.p_timing)
        };
        let (mut early, mut late) = (0.0, 0.0);
        for seed in 1..=8 {
            let e = frames(60.0, my_speed, |t| 0.4 * waver(seed)(t));
            assert!(at(&e, 60.0) < 0.75, "seed {seed}: {}", at(&e, 60.0));
            early += at(&e, 6.0) / 8.0;
            late += at(&e, 60.0) / 8.0;
        }
        assert!(
            late < 0.3 && late < early,
            "mean p_timing {early} at 6 s, {late} at 60 s"
        );
        // Nothing moves, or only the other while my arm rests: no evidence either way.
        assert!(frames(13.0, my_speed, |_| 0.0).iter().all(Option::is_none));
        assert!(frames(13.0, |_| 0.0, my_speed).iter().all(Option::is_none));
    }

    #[test]
    fn a_changed_scene_is_noticed_within_the_memory() {
        // My reflection for 30 s, then (the mirror taken away) another waver for 90 s.
        let other = waver(3);
        let seen = |t: f64| {
            if t < 30.0 {
                my_speed(t - 0.01)
            } else {
                other(t)
            }
        };
        let e = frames(120.0, my_speed, seen);
        let at = |s: f64| e[(s * 30.0) as usize - 1].as_ref().unwrap();
        assert!(at(30.0).p_timing > 0.99);
        // The reflection's blocks leave the memory: at 75 s those after 15 s remain, at 120 s none.
        assert!(at(75.0).p_timing > 0.5, "{:?}", at(75.0));
        let last = at(120.0);
        assert!(last.p_timing < 0.3, "{last:?}");
        assert!(last.blocks <= 21, "60 s of blocks of 3 s: {}", last.blocks);
    }

    #[test]
    fn the_posterior_weighs_lags_by_their_evidence() {
        // No evidence at any lag: the prior, ½.
        assert!((posterior_self(&[0.0; 31], 1) - 0.5).abs() < 1e-12);
        // Evidence at lag 0 against nothing elsewhere.
        let mut g = vec![-1.0; 31];
        g[0] = 8.0;
        let high = posterior_self(&g, 1);
        assert!(high > 0.99, "{high}");
        // The same at lag 10.
        g.swap(0, 10);
        assert!(posterior_self(&g, 1) < 0.05);
        // Evidence against every relation: unrelated.
        assert!(posterior_self(&[-5.0; 31], 1) < 0.02);
        // More independent samples, more certainty: and a weak correlation over few samples is
        // evidence against a relation (the Occam factor); four or fewer samples prove nothing,
        // however well they correlate.
        assert!(log_factor(0.6, 30.0) > log_factor(0.6, 5.0));
        assert!(log_factor(0.2, 5.0) < 0.0);
        assert!(log_factor(0.999, 4.0) < 0.0 && log_factor(0.999, 3.0) < 0.0);
        // Negative correlations explain nothing.
        assert_eq!(log_factor(-0.9, 50.0), log_factor(0.0, 50.0));
        // Known answer: r = 0.6, n = 20: BF10 = 10.08 (sqrt(39/π)^-1 · 0.64^-8).
        assert!((log_factor(0.6, 20.0) - 10.08f64.ln()).abs() < 1e-3);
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
        assert!(bad(TimingConfig { memory_s: 2.0, ..d }));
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
