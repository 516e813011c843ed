//! A person walking to and fro along a straight path across the room (by default behind the
//! robot, so the camera sees them in the mirror), swinging legs and arms, waiting a random
//! while at each end, each crossing at its own speed.

use crate::config::PasserConfig;
use crate::material::palette;
use crate::model::human::{Arm, Person};
use crate::rng::Rng;
use crate::shape::Primitive;
use nalgebra::{Isometry3, Point3, Vector3};
use std::ops::Range;

/// The walker.
#[derive(Debug, Clone)]
pub struct Passer {
    cfg: PasserConfig,
    height: f64,
    y: f64,
    /// +1 walking towards +y, −1 towards −y.
    heading: f64,
    speed: f64,
    /// Waiting until this time (None: walking).
    waiting_until: Option<f64>,
    /// Gait phase, rad.
    phase: f64,
    rng: Rng,
}

impl Passer {
    pub fn new(cfg: &PasserConfig, rng: &mut Rng) -> Self {
        let mut rng = Rng::stream(rng.next_u64(), "passer");
        let first_wait = rng.range(cfg.pause_s);
        Self {
            cfg: *cfg,
            height: rng.range(cfg.height),
            y: -cfg.half_length,
            heading: 1.0,
            speed: rng.range(cfg.speed),
            waiting_until: Some(first_wait),
            phase: 0.0,
            rng,
        }
    }

    /// Advances one tick of `dt` ending at time `t`.
    pub fn step(&mut self, t: f64, dt: f64) {
        if let Some(until) = self.waiting_until {
            if t < until {
                return;
            }
            self.waiting_until = None;
        }
        self.y += self.heading * self.speed * dt;
        // One gait cycle (two steps) per ~1.4 m.
        self.phase += std::f64::consts::TAU * self.speed / 1.4 * dt;
        if self.y.abs() >= self.cfg.half_length {
            self.y = self.y.clamp(-self.cfg.half_length, self.cfg.half_length);
            self.heading = -self.heading;
            self.speed = self.rng.range(self.cfg.speed);
            self.waiting_until = Some(t + self.rng.range(self.cfg.pause_s));
        }
    }

    /// Whether the walker is on the move.
    pub fn walking(&self) -> bool {
        self.waiting_until.is_none()
    }

    pub fn person(&self) -> Person {
        let yaw = self.heading * std::f64::consts::FRAC_PI_2;
        let bob = if self.walking() {
            0.015 * (2.0 * self.phase).cos()
        } else {
            0.0
        };
        Person {
            place: Isometry3::new(
                Vector3::new(self.cfg.path_x, self.y, bob),
                Vector3::z() * yaw,
            ),
            height: self.height,
            shirt: palette::SHIRT_RED,
        }
    }

    /// All the walker's solids (a fixed number, whatever the pose); returns the two hands'
    /// solids (indices in `out`) and their truth points (the palms' centres).
    pub fn solids(&self, out: &mut Vec<Primitive>) -> [(Range<usize>, Point3<f64>); 2] {
        let p = self.person();
        let (swing, knees) = if self.walking() {
            let s = self.phase.sin();
            (
                0.35 * s,
                [
                    0.5 * (self.phase + 1.2).sin().max(0.0),
                    0.5 * (self.phase + 1.2 + std::f64::consts::PI).sin().max(0.0),
                ],
            )
        } else {
            (0.0, [0.05, 0.05])
        };
        p.trunk(out);
        p.legs(swing, knees, out);
        // Arms swing against the legs on the same side.
        [(Arm::Left, -swing), (Arm::Right, swing)].map(|(arm, a)| {
            let pose = p.hanging(arm, 0.8 * a);
            let palm = p.arm(&pose, out);
            (palm, p.palm_centre(&pose))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walks_across_waits_and_comes_back() {
        let cfg = PasserConfig::default();
        let mut p = Passer::new(&cfg, &mut Rng::new(2));
        let dt = 0.01;
        let mut ys = Vec::new();
        let mut n = None;
        for k in 1..3000 {
            p.step(f64::from(k) * dt, dt);
            ys.push(p.y);
            let mut out = Vec::new();
            p.solids(&mut out);
            assert_eq!(
                *n.get_or_insert(out.len()),
                out.len(),
                "fixed number of solids"
            );
        }
        let max = ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let min = ys.iter().cloned().fold(f64::INFINITY, f64::min);
        assert_eq!(max, cfg.half_length);
        assert_eq!(min, -cfg.half_length);
        assert!(ys.windows(2).any(|w| w[1] > w[0]) && ys.windows(2).any(|w| w[1] < w[0]));
    }
}
