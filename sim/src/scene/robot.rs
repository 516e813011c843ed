//! Another TIAGo facing ours. It either waves on its own — the built-in wave with its own seed,
//! so its random pauses are its own, through the same joint integrator as ours — or copies our
//! arm's joints on every tick (zero delay: the paper's perfect-synchrony case).

use crate::config::{OtherRobotConfig, RobotConfig, WaveConfig};
use crate::kinematics::{forward, Configuration};
use crate::model::tiago;
use crate::motion::Wave;
use crate::rng::Rng;
use crate::robot::Robot;
use crate::shape::Primitive;
use nalgebra::{Isometry3, Point3, Vector3};
use std::ops::Range;

/// How the other robot's arm moves.
#[derive(Debug, Clone)]
pub enum Drive {
    /// Its own wave, integrated like ours.
    Wave { wave: Box<Wave>, robot: Box<Robot> },
    /// Our arm's joints, every tick.
    Copy,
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
    /// Drawn from `cfg`; waving with `wave` if `copy` is false.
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
            Drive::Copy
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
            Drive::Copy => self.q.arm = *ours,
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
