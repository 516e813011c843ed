//! Another TIAGo facing ours. It either waves on its own — the built-in wave with its own seed,
//! so its random pauses are its own, through the same joint integrator as ours — or copies our
//! arm's joints on every tick, as they were `copy_delay_s` ago (zero delay, the default: the
//! paper's perfect-synchrony case).

use crate::config::{OtherRobotConfig, RobotConfig, WaveConfig};
use crate::kinematics::{forward, Configuration};
use crate::model::tiago;
use crate::motion::Wave;
use crate::rng::Rng;
use crate::robot::Robot;
use crate::shape::Primitive;
use nalgebra::{Isometry3, Point3, Vector3};
use std::collections::VecDeque;
use std::ops::Range;

/// How the other robot's arm moves.
#[derive(Debug, Clone)]
pub enum Drive {
    /// Its own wave, integrated like ours.
    Wave { wave: Box<Wave>, robot: Box<Robot> },
    /// Our arm's joints, every tick, `delay_ticks` physics ticks late.
    Copy {
        delay_ticks: usize,
        /// Our arm on the last `delay_ticks + 1` ticks, oldest first (fewer at the start: the
        /// oldest, our initial arm, is held until the history is full).
        history: VecDeque<[f64; 7]>,
    },
}

/// The other TIAGo.
#[derive(Debug, Clone)]
pub struct OtherRobot {
    /// Its base_footprint in the world.
    pub place: Isometry3<f64>,
    pub q: Configuration,
    pub drive: Drive,
}

impl OtherRobot {
    /// Drawn from `cfg`; waving with `wave` if `copy` is false, else copying our arm
    /// `cfg.copy_delay_s` late.
    pub fn new(
        cfg: &OtherRobotConfig,
        wave: &WaveConfig,
        copy: bool,
        dt: f64,
        our_arm: [f64; 7],
        rng: &mut Rng,
    ) -> Self {
        let distance = rng.range(cfg.distance);
        let lateral = rng.range(cfg.lateral);
        let yaw = std::f64::consts::PI + rng.range(cfg.yaw_deg).to_radians();
        let torso = rng.range(cfg.torso);
        let place = Isometry3::new(Vector3::new(distance, lateral, 0.0), Vector3::z() * yaw);
        let q = Configuration {
            torso,
            arm: if copy { our_arm } else { wave.start },
            head: [0.0, 0.0],
        };
        let drive = if copy {
            let delay_ticks = (cfg.copy_delay_s / dt).round() as usize;
            let mut history = VecDeque::with_capacity(delay_ticks + 1);
            history.push_back(our_arm);
            Drive::Copy {
                delay_ticks,
                history,
            }
        } else {
            let quiet = RobotConfig {
                encoder_noise: 0.0,
                velocity_noise: 0.0,
                ..RobotConfig::default()
            };
            let seed = rng.next_u64();
            Drive::Wave {
                wave: Box::new(Wave::new(wave, Rng::stream(seed, "other-wave"), q.arm, 0.0)),
                robot: Box::new(Robot::new(q, &quiet, dt, Rng::stream(seed, "other-robot"))),
            }
        };
        Self { place, q, drive }
    }

    /// Advances one tick ending at time `t + dt`; `ours` is our arm now.
    pub fn step(&mut self, t: f64, ours: &[f64; 7]) {
        match &mut self.drive {
            Drive::Copy {
                delay_ticks,
                history,
            } => {
                if history.len() > *delay_ticks {
                    history.pop_front();
                }
                history.push_back(*ours);
                self.q.arm = history[0];
            }
            Drive::Wave { wave, robot } => {
                let v = wave.velocity(t, robot.dt(), &robot.configuration().arm);
                robot.command(&v);
                robot.step();
                self.q.arm = robot.configuration().arm;
            }
        }
    }

    /// Body solids (static while it waves).
    pub fn body(&self, out: &mut Vec<Primitive>) {
        tiago::body(&forward(&self.q), &self.place, false, out);
    }

    /// Arm solids; returns the hand's solids (indices in `out`) and its truth point.
    pub fn arm(&self, out: &mut Vec<Primitive>) -> (Range<usize>, Point3<f64>) {
        let f = forward(&self.q);
        let hand = tiago::arm(&f, &self.place, out);
        (hand, tiago::hand_point(&f, &self.place))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Our arm on tick k (k = 0: the initial arm).
    fn ours(k: usize) -> [f64; 7] {
        std::array::from_fn(|j| 0.01 * k as f64 + j as f64)
    }

    /// The copying robot's arm after each of `ticks` ticks, with `delay_s` at 100 Hz.
    fn copied(delay_s: f64, ticks: usize) -> Vec<[f64; 7]> {
        let cfg = OtherRobotConfig {
            copy_delay_s: delay_s,
            ..OtherRobotConfig::default()
        };
        let dt = 0.01;
        let mut r = OtherRobot::new(
            &cfg,
            &WaveConfig::default(),
            true,
            dt,
            ours(0),
            &mut Rng::new(1),
        );
        assert_eq!(r.q.arm, ours(0));
        (1..=ticks)
            .map(|k| {
                r.step((k - 1) as f64 * dt, &ours(k));
                r.q.arm
            })
            .collect()
    }

    #[test]
    fn the_copy_is_our_arm_delay_seconds_earlier_holding_the_first_until_then() {
        // Zero delay: our arm of the same tick, as before the delay existed.
        let now = copied(0.0, 50);
        assert!((1..=50).all(|k| now[k - 1] == ours(k)));
        // 0.2 s at 100 Hz is 20 ticks; 0.234 s rounds to 23.
        for (delay, n) in [(0.2, 20usize), (0.234, 23)] {
            let late = copied(delay, 60);
            for k in 1..=60usize {
                let want = ours(k.saturating_sub(n));
                assert_eq!(late[k - 1], want, "delay {delay} s, tick {k}");
            }
        }
    }

    #[test]
    fn the_delay_draws_nothing_from_the_scene_stream() {
        let place = |delay_s| {
            let cfg = OtherRobotConfig {
                copy_delay_s: delay_s,
                ..OtherRobotConfig::default()
            };
            let mut rng = Rng::new(4);
            let r = OtherRobot::new(&cfg, &WaveConfig::default(), true, 0.01, ours(0), &mut rng);
            (r.place, r.q.torso, rng.next_u64())
        };
        assert_eq!(place(0.0), place(0.5));
    }
}
