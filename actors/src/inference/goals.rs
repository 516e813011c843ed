//! The left/right goal schedule of the paper's experiments (Sec. 3.1): "the attractors were
//! active for 2 seconds each. Then, the delay between initiating the left and right waving
//! changed every time randomly in the range of 3 seconds", so the motion is not periodic.
//!
//! Our reading: left (2 s), pause U(0, 3) s, right (2 s), pause U(0, 3) s, left, … starting
//! with left at t = 0. During a pause there is no goal (no attractor term). Pauses are drawn
//! from a seeded generator ([`sim::rng::Rng`]), one per pause, in order: the schedule is a pure
//! function of the seed and the time asked for.

use ::sim::rng::Rng;
use serde::{Deserialize, Serialize};

/// Which side the goal is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Side {
    Left,
    Right,
}

/// Durations of the schedule, seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GoalConfig {
    /// How long each goal is active, s. Default 2 (paper Sec. 3.1).
    pub active: f64,
    /// Pauses are drawn uniformly from [pause_min, pause_max], s. Default 0 and 3 (Sec. 3.1).
    pub pause_min: f64,
    pub pause_max: f64,
    /// Once a forward model exists, the goals are image positions, g(stroke end), reached
    /// through the image attractor (the paper's setting), if `true`. Default false: the
    /// joint-space attractor throughout. The image attractor moves the joints along
    /// J⁺ (g(rho) − g(mu)), which spreads the motion over all seven joints, in directions the
    /// left/right wave never explored and where the forward model only extrapolates: on the
    /// mirror scene the hand then left the trained region and the model's error decided the
    /// trial (1 % self over 100 trials). With joint goals the arm goes on waving as it did
    /// while learning, which is what the paper's robot does after training ("continues moving
    /// the hand left and right until it decides").
    pub in_image: bool,
}

impl Default for GoalConfig {
    fn default() -> Self {
        Self {
            in_image: false,
            active: 2.0,
            pause_min: 0.0,
            pause_max: 3.0,
        }
    }
}

/// The schedule: which goal is active at a time (seconds since the schedule's start).
#[derive(Debug, Clone)]
pub struct GoalSchedule {
    cfg: GoalConfig,
    rng: Rng,
    /// Start of the current segment (goal then pause), s.
    seg_start: f64,
    /// Pause that follows the current goal, s.
    pause: f64,
    side: Side,
}

impl GoalSchedule {
    /// A schedule seeded with `seed`, starting with the left goal at t = 0. Durations are
    /// made finite and non-negative (active at least 1 ms) so the schedule always advances.
    pub fn new(cfg: GoalConfig, seed: u64) -> Self {
        let clean = |v: f64| if v.is_finite() { v.max(0.0) } else { 0.0 };
        let cfg = GoalConfig {
            active: clean(cfg.active).max(1e-3),
            pause_min: clean(cfg.pause_min),
            pause_max: clean(cfg.pause_max).max(clean(cfg.pause_min)),
            in_image: cfg.in_image,
        };
        let mut rng = Rng::stream(seed, "inference.goals");
        let pause = rng.range([cfg.pause_min, cfg.pause_max]);
        Self {
            cfg,
            rng,
            seg_start: 0.0,
            pause,
            side: Side::Left,
        }
    }

    /// The active goal at time `t` s, `None` during a pause. Times must not go backwards
    /// past the current segment's start (earlier times give the current segment's answer).
    pub fn at(&mut self, t: f64) -> Option<Side> {
        if !t.is_finite() {
            return None;
        }
        while t >= self.seg_start + self.cfg.active + self.pause {
            self.seg_start += self.cfg.active + self.pause;
            self.pause = self.rng.range([self.cfg.pause_min, self.cfg.pause_max]);
            self.side = match self.side {
                Side::Left => Side::Right,
                Side::Right => Side::Left,
            };
        }
        (t < self.seg_start + self.cfg.active).then_some(self.side)
    }
}
