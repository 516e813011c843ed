//! The built-in waving motion. PAL's `wave` keypoints (TIAGO.md) give a start pose and the
//! two ends of a left/right stroke; the arm first moves to the start, then strokes right,
//! left, right, … with minimum-jerk profiles and a random pause (0–3 s by default) before
//! each stroke, so the motion is not periodic. The output is joint *velocities*, the same
//! thing a bus command carries, so the same integrator ([`crate::robot::Robot`]) runs both.

use crate::config::WaveConfig;
use crate::kinematics::ARM;
use crate::rng::Rng;

/// Minimum-jerk position profile s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ clamped to [0, 1].
pub fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

/// Which end of the stroke.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }
}

/// What the wave is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WavePhase {
    /// Moving from the initial pose to the start keypoint.
    Approach,
    /// A stroke towards `Side`.
    Stroke(Side),
    /// Holding still before the next stroke (towards `Side`).
    Pause(Side),
}

#[derive(Debug, Clone, Copy)]
struct Segment {
    from: [f64; 7],
    to: [f64; 7],
    t0: f64,
    duration: f64,
    phase: WavePhase,
}

impl Segment {
    fn end(&self) -> f64 {
        self.t0 + self.duration
    }

    fn at(&self, t: f64) -> [f64; 7] {
        let s = if self.duration > 0.0 {
            min_jerk((t - self.t0) / self.duration)
        } else {
            1.0
        };
        std::array::from_fn(|i| self.from[i] + (self.to[i] - self.from[i]) * s)
    }
}

/// The waving motion generator: a reference trajectory in joint space, read out as velocities.
#[derive(Debug, Clone)]
pub struct Wave {
    start: [f64; 7],
    left: [f64; 7],
    right: [f64; 7],
    stroke_s: f64,
    pause_s: [f64; 2],
    rng: Rng,
    segment: Segment,
}

fn clamp_arm(q: [f64; 7]) -> [f64; 7] {
    std::array::from_fn(|i| ARM[i].clamp(q[i]))
}

impl Wave {
    /// A wave starting at time `t0` from the arm pose `initial`.
    pub fn new(cfg: &WaveConfig, rng: Rng, initial: [f64; 7], t0: f64) -> Self {
        let mid: [f64; 7] = std::array::from_fn(|i| 0.5 * (cfg.left[i] + cfg.right[i]));
        let scale = |end: &[f64; 7]| -> [f64; 7] {
            clamp_arm(std::array::from_fn(|i| {
                mid[i] + cfg.amplitude * (end[i] - mid[i])
            }))
        };
        let start = clamp_arm(cfg.start);
        let initial = clamp_arm(initial);
        let furthest = (0..7)
            .map(|i| (start[i] - initial[i]).abs())
            .fold(0.0, f64::max);
        let duration = if furthest < 1e-9 {
            0.0
        } else {
            // A minimum-jerk move peaks at 1.875 × its mean speed.
            (1.875 * furthest / cfg.approach_speed).max(cfg.stroke_s)
        };
        Self {
            start,
            left: scale(&cfg.left),
            right: scale(&cfg.right),
            // Strokes take time, so `advance` always moves on (even for an unchecked config).
            stroke_s: cfg.stroke_s.max(1e-3),
            pause_s: cfg.pause_s,
            rng,
            segment: Segment {
                from: initial,
                to: start,
                t0,
                duration,
                phase: WavePhase::Approach,
            },
        }
    }

    fn end_of(&self, side: Side) -> [f64; 7] {
        match side {
            Side::Left => self.left,
            Side::Right => self.right,
        }
    }

    fn advance(&mut self, t: f64) {
        while t >= self.segment.end() {
            let s = self.segment;
            let here = s.to;
            self.segment = match s.phase {
                WavePhase::Approach => Segment {
                    from: here,
                    to: self.right,
                    t0: s.end(),
                    duration: self.stroke_s,
                    phase: WavePhase::Stroke(Side::Right),
                },
                WavePhase::Stroke(side) => Segment {
                    from: here,
                    to: here,
                    t0: s.end(),
                    duration: self.rng.range(self.pause_s),
                    phase: WavePhase::Pause(side.other()),
                },
                WavePhase::Pause(side) => Segment {
                    from: here,
                    to: self.end_of(side),
                    t0: s.end(),
                    duration: self.stroke_s,
                    phase: WavePhase::Stroke(side),
                },
            };
        }
    }

    /// The reference pose at time `t` (times must not go backwards).
    pub fn reference(&mut self, t: f64) -> [f64; 7] {
        self.advance(t);
        self.segment.at(t)
    }

    /// What the wave is doing at the last time asked.
    pub fn phase(&self) -> WavePhase {
        self.segment.phase
    }

    /// The start keypoint (after clamping to the joint limits).
    pub fn start(&self) -> [f64; 7] {
        self.start
    }

    /// The stroke ends (scaled by the amplitude, clamped to the joint limits).
    pub fn ends(&self) -> ([f64; 7], [f64; 7]) {
        (self.left, self.right)
    }

    /// Joint velocities that bring the arm from `q` (its true position at time `t`) onto the
    /// reference at `t + dt`.
    pub fn velocity(&mut self, t: f64, dt: f64, q: &[f64; 7]) -> [f64; 7] {
        let target = self.reference(t + dt);
        std::array::from_fn(|i| (target[i] - q[i]) / dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_jerk_is_smooth_and_monotone() {
        assert_eq!(min_jerk(0.0), 0.0);
        assert_eq!(min_jerk(1.0), 1.0);
        assert_eq!(min_jerk(-1.0), 0.0);
        assert_eq!(min_jerk(2.0), 1.0);
        assert!((min_jerk(0.5) - 0.5).abs() < 1e-12);
        let xs: Vec<f64> = (0..=100).map(|i| min_jerk(f64::from(i) / 100.0)).collect();
        assert!(xs.windows(2).all(|w| w[1] >= w[0]));
        // Zero velocity at both ends.
        assert!(min_jerk(1e-4) < 1e-10 && 1.0 - min_jerk(1.0 - 1e-4) < 1e-10);
    }

    fn run(seed: u64) -> Vec<(f64, WavePhase)> {
        let cfg = WaveConfig::default();
        let mut w = Wave::new(&cfg, Rng::new(seed), cfg.start, 0.0);
        let mut out = Vec::new();
        let mut last = None;
        for k in 0..3000 {
            let t = f64::from(k) * 0.01;
            w.reference(t);
            if last != Some(w.phase()) {
                out.push((t, w.phase()));
                last = Some(w.phase());
            }
        }
        out
    }

    #[test]
    fn strokes_alternate_with_seeded_pauses() {
        let a = run(1);
        assert_eq!(a, run(1));
        assert_ne!(a, run(2));
        let strokes: Vec<Side> = a
            .iter()
            .filter_map(|(_, p)| match p {
                WavePhase::Stroke(s) => Some(*s),
                _ => None,
            })
            .collect();
        assert!(strokes.len() >= 6, "{a:?}");
        assert_eq!(strokes[0], Side::Right);
        assert!(strokes.windows(2).all(|w| w[0] != w[1]));
        // Every pause lasts 0–3 s.
        for w in a.windows(2) {
            if let WavePhase::Pause(_) = w[0].1 {
                let d = w[1].0 - w[0].0;
                assert!((0.0..=3.01).contains(&d), "{d}");
            }
        }
    }

    #[test]
    fn velocities_track_the_reference() {
        let cfg = WaveConfig::default();
        let initial = [0.5, -0.5, -2.5, 1.5, -1.0, 0.0, -1.5];
        let mut w = Wave::new(&cfg, Rng::new(5), initial, 0.0);
        let dt = 1.0 / 150.0;
        let mut q = initial;
        for k in 0..3000 {
            let t = f64::from(k) * dt;
            let v = w.velocity(t, dt, &q);
            for i in 0..7 {
                q[i] += v[i] * dt;
            }
            let r = w.reference(t + dt);
            assert!((0..7).all(|i| (q[i] - r[i]).abs() < 1e-9));
            // The approach respects its speed bound (minimum jerk peaks at 1.875 × mean).
            if w.phase() == WavePhase::Approach {
                assert!(
                    v.iter().all(|x| x.abs() <= cfg.approach_speed + 1e-6),
                    "{v:?}"
                );
            }
        }
    }
}
