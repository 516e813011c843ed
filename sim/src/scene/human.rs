//! A person facing the robot who imitates its waving, as a mirror would: when our hand starts
//! a stroke sideways (its sideways speed passes a threshold in a new direction), the person,
//! after a reaction delay drawn per stroke (150–400 ms by default), makes a minimum-jerk
//! stroke of their own hand the same way, of their own duration and with a jittered end.
//! Their raised hand is the one on the same side of the room as ours, like a reflection.

use crate::config::HumanConfig;
use crate::material::palette;
use crate::model::human::{Arm, Person};
use crate::motion::min_jerk;
use crate::rng::Rng;
use crate::shape::Primitive;
use nalgebra::{Isometry3, Point3, Vector3};
use std::collections::VecDeque;
use std::ops::Range;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Stroke {
    from: Point3<f64>,
    to: Point3<f64>,
    t0: f64,
    duration: f64,
}

/// The imitating person.
#[derive(Debug, Clone)]
pub struct Imitator {
    pub person: Person,
    /// The waving arm.
    pub arm: Arm,
    cfg: HumanConfig,
    centre: Point3<f64>,
    hand: Point3<f64>,
    stroke: Option<Stroke>,
    /// Strokes seen but not yet answered: (start time, sideways direction ±1 in world y).
    pending: VecDeque<(f64, f64)>,
    last_y: Option<f64>,
    direction: f64,
    still_for: f64,
    t: f64,
    rng: Rng,
}

impl Imitator {
    pub fn new(cfg: &HumanConfig, rng: &mut Rng) -> Self {
        let distance = rng.range(cfg.distance);
        let lateral = rng.range(cfg.lateral);
        let height = rng.range(cfg.height);
        let person = Person {
            place: Isometry3::new(
                Vector3::new(distance, lateral, 0.0),
                Vector3::z() * std::f64::consts::PI,
            ),
            height,
            shirt: palette::SHIRT,
        };
        // Facing −x, the person's left is the world's −y: the side our arm is on.
        let arm = Arm::Left;
        let s = person.s();
        let shoulder = person.shoulder(arm);
        let centre = shoulder + person.dir(0.25 * s, arm.sign() * 0.14 * s, 0.18 * s);
        Self {
            person,
            arm,
            cfg: *cfg,
            centre,
            hand: centre,
            stroke: None,
            pending: VecDeque::new(),
            last_y: None,
            direction: 0.0,
            still_for: 0.0,
            t: 0.0,
            rng: Rng::stream(rng.next_u64(), "human"),
        }
    }

    /// The palm's centre now (the hand's truth point).
    pub fn hand(&self) -> Point3<f64> {
        self.hand + self.tremor()
    }

    fn tremor(&self) -> Vector3<f64> {
        let w = std::f64::consts::TAU * 8.5 * self.t;
        Vector3::new(0.0, 0.0015 * w.sin(), 0.001 * (1.3 * w).cos())
    }

    /// Advances one tick of `dt` ending at time `t`, watching our hand at `ours` (world).
    pub fn step(&mut self, t: f64, dt: f64, ours: &Point3<f64>) {
        self.t = t;
        if let Some(y0) = self.last_y {
            let vy = (ours.y - y0) / dt;
            let dir = if vy.abs() > self.cfg.onset_speed {
                vy.signum()
            } else {
                0.0
            };
            if dir == 0.0 {
                self.still_for += dt;
                if self.still_for > 0.5 {
                    self.direction = 0.0;
                }
            } else {
                self.still_for = 0.0;
                if dir != self.direction {
                    self.direction = dir;
                    let delay = self.rng.range(self.cfg.reaction_s);
                    self.pending.push_back((t + delay, dir));
                }
            }
        }
        self.last_y = Some(ours.y);
        while let Some(&(start, dir)) = self.pending.front() {
            if start > t {
                break;
            }
            self.pending.pop_front();
            let j = self.cfg.jitter;
            let jitter = Vector3::new(
                self.rng.range([-j, j]),
                self.rng.range([-j, j]),
                self.rng.range([-j, j]),
            );
            self.stroke = Some(Stroke {
                from: self.hand,
                to: self.centre + Vector3::y() * (dir * self.cfg.amplitude) + jitter,
                t0: start,
                duration: self.rng.range(self.cfg.stroke_s),
            });
        }
        if let Some(s) = self.stroke {
            let k = min_jerk((t - s.t0) / s.duration);
            self.hand = s.from + (s.to - s.from) * k;
        }
    }

    /// The solids that do not move: trunk, legs, the hanging arm.
    pub fn body(&self, out: &mut Vec<Primitive>) {
        self.person.trunk(out);
        self.person.legs(0.0, [0.05, 0.05], out);
        let other = match self.arm {
            Arm::Left => Arm::Right,
            Arm::Right => Arm::Left,
        };
        self.person.arm(&self.person.hanging(other, 0.05), out);
    }

    /// The waving arm's solids; returns the hand's solids (indices in `out`) and the palm's centre (the truth
    /// point: where the hand is drawn, even if it was out of reach).
    pub fn waving_arm(&self, out: &mut Vec<Primitive>) -> (Range<usize>, Point3<f64>) {
        let pose = self.person.raised(self.arm, &self.hand());
        (self.person.arm(&pose, out), self.person.palm_centre(&pose))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Our hand: still, then a 1 s minimum-jerk stroke of 0.1 m to −y starting at 1 s.
    fn our_hand(t: f64) -> Point3<f64> {
        Point3::new(0.2, -0.45 - 0.1 * min_jerk(t - 1.0), 1.0)
    }

    #[test]
    fn follows_our_stroke_after_a_reaction_delay_the_same_way() {
        let cfg = HumanConfig::default();
        let dt = 1.0 / 150.0;
        let mut h = Imitator::new(&cfg, &mut Rng::new(3));
        let start = h.hand();
        let mut moved_at = None;
        let mut ours_at = None;
        for k in 1..600 {
            let t = f64::from(k) * dt;
            let ours = our_hand(t);
            h.step(t, dt, &ours);
            if ours_at.is_none() && (ours - our_hand(0.0)).norm() > 1e-3 {
                ours_at = Some(t);
            }
            if moved_at.is_none() && (h.hand() - start).y.abs() > 3e-3 {
                moved_at = Some(t);
            }
        }
        let (ours_at, moved_at) = (ours_at.unwrap(), moved_at.unwrap());
        let lag = moved_at - ours_at;
        assert!(
            lag > cfg.reaction_s[0] && lag < cfg.reaction_s[1] + 0.5,
            "lag {lag}"
        );
        // Moved the same way in the world (−y), by about the amplitude.
        let d = h.hand() - start;
        assert!(d.y < -cfg.amplitude + 2.0 * cfg.jitter + 0.01, "{d:?}");
        // Seeded: the same seed gives the same person and motion.
        let mut a = Imitator::new(&cfg, &mut Rng::new(3));
        let mut b = Imitator::new(&cfg, &mut Rng::new(3));
        let mut c = Imitator::new(&cfg, &mut Rng::new(4));
        for k in 1..400 {
            let t = f64::from(k) * dt;
            a.step(t, dt, &our_hand(t));
            b.step(t, dt, &our_hand(t));
            c.step(t, dt, &our_hand(t));
        }
        assert_eq!(a.hand(), b.hand());
        assert_ne!(a.hand(), c.hand());
    }
}
