//! Our simulated TIAGo's joints: commanded arm velocities integrated at the physics rate,
//! within the URDF's velocity and position limits, with a dead-man timeout and encoder noise
//! on what the robot reports. Bad commands never panic: they are rejected or clamped, counted
//! in [`RobotStats`] and reported in the returned [`CommandOutcome`].

use crate::config::RobotConfig;
use crate::kinematics::{Configuration, ARM, HEAD, TORSO};
use crate::rng::Rng;

/// Names of the joints in a [`JointReading`], in order.
pub const JOINT_NAMES: [&str; 10] = [
    ARM[0].name,
    ARM[1].name,
    ARM[2].name,
    ARM[3].name,
    ARM[4].name,
    ARM[5].name,
    ARM[6].name,
    TORSO.name,
    HEAD[0].name,
    HEAD[1].name,
];

/// Why a command was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// A value was NaN or infinite (the first such joint).
    NonFinite { joint: usize },
    /// Not one value per arm joint.
    WrongLength { got: usize },
}

/// What happened to one command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandOutcome {
    /// In force from now; `clamped` values exceeded their joint's velocity limit.
    Applied { clamped: usize },
    /// Dropped; the previous command stays in force until the dead-man timeout.
    Rejected(Rejection),
}

/// Counters since the robot was made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RobotStats {
    pub ticks: u64,
    pub commands: u64,
    pub applied: u64,
    pub rejected_non_finite: u64,
    pub rejected_length: u64,
    /// Command values clamped to a velocity limit.
    pub clamped_values: u64,
    /// Joint-ticks on which a position limit stopped a joint.
    pub limit_stops: u64,
    /// Times the dead-man timeout stopped the arm.
    pub timeouts: u64,
}

/// What one tick did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepReport {
    /// Joints stopped at a position limit this tick.
    pub limit_stops: usize,
    /// The dead-man timeout stopped the arm on this tick.
    pub timed_out: bool,
}

/// What the robot reports (`JOINT_STATE`): joints in [`JOINT_NAMES`] order, with noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointReading {
    pub position: [f64; 10],
    pub velocity: [f64; 10],
}

impl JointReading {
    /// The `JOINT_STATE` message.
    pub fn to_lcm(&self, header: lcmtypes::selfother::Header) -> lcmtypes::selfother::JointState {
        lcmtypes::selfother::JointState {
            header,
            num_joints: JOINT_NAMES.len() as i32,
            name: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            position: self.position.to_vec(),
            velocity: self.velocity.to_vec(),
            effort: vec![0.0; JOINT_NAMES.len()],
        }
    }
}

/// The joint integrator.
#[derive(Debug, Clone)]
pub struct Robot {
    q: Configuration,
    /// The command in force (clamped to the velocity limits).
    command: [f64; 7],
    /// The velocity applied on the last tick (zero where a limit or the timeout stopped it).
    applied: [f64; 7],
    /// Ticks since the last applied command.
    since_command: u64,
    stopped: bool,
    dt: f64,
    /// The dead-man timeout in ticks.
    timeout_ticks: u64,
    encoder_noise: f64,
    velocity_noise: f64,
    rng: Rng,
    stats: RobotStats,
}

impl Robot {
    /// A robot at `initial` (clamped into the limits), ticking every `dt` seconds.
    pub fn new(initial: Configuration, cfg: &RobotConfig, dt: f64, rng: Rng) -> Self {
        let q = Configuration {
            torso: TORSO.clamp(initial.torso),
            arm: std::array::from_fn(|i| ARM[i].clamp(initial.arm[i])),
            head: std::array::from_fn(|i| HEAD[i].clamp(initial.head[i])),
        };
        Self {
            q,
            command: [0.0; 7],
            applied: [0.0; 7],
            since_command: 0,
            stopped: true,
            dt,
            timeout_ticks: (cfg.command_timeout / dt).round().max(1.0) as u64,
            encoder_noise: cfg.encoder_noise,
            velocity_noise: cfg.velocity_noise,
            rng,
            stats: RobotStats::default(),
        }
    }

    /// Commands arm velocities (rad/s, arm_1 … arm_7). NaN/inf or a wrong length rejects
    /// the whole command; values beyond a joint's velocity limit (e.g. ±1e9) are clamped.
    pub fn command(&mut self, velocity: &[f64]) -> CommandOutcome {
        self.stats.commands += 1;
        if velocity.len() != 7 {
            self.stats.rejected_length += 1;
            return CommandOutcome::Rejected(Rejection::WrongLength {
                got: velocity.len(),
            });
        }
        if let Some(joint) = velocity.iter().position(|v| !v.is_finite()) {
            self.stats.rejected_non_finite += 1;
            return CommandOutcome::Rejected(Rejection::NonFinite { joint });
        }
        let mut clamped = 0;
        for (i, v) in velocity.iter().enumerate() {
            let max = ARM[i].max_velocity;
            let c = v.clamp(-max, max);
            clamped += usize::from(c != *v);
            self.command[i] = c;
        }
        self.stats.applied += 1;
        self.stats.clamped_values += clamped as u64;
        self.since_command = 0;
        self.stopped = false;
        CommandOutcome::Applied { clamped }
    }

    /// Advances one tick.
    pub fn step(&mut self) -> StepReport {
        let mut report = StepReport::default();
        self.stats.ticks += 1;
        if !self.stopped && self.since_command >= self.timeout_ticks {
            self.stopped = true;
            self.command = [0.0; 7];
            self.stats.timeouts += 1;
            report.timed_out = true;
        }
        for (i, joint) in ARM.iter().enumerate() {
            let v = if self.stopped { 0.0 } else { self.command[i] };
            let next = self.q.arm[i] + v * self.dt;
            let clamped = joint.clamp(next);
            if clamped != next {
                report.limit_stops += 1;
            }
            self.applied[i] = (clamped - self.q.arm[i]) / self.dt;
            self.q.arm[i] = clamped;
        }
        self.stats.limit_stops += report.limit_stops as u64;
        self.since_command = self.since_command.saturating_add(1);
        report
    }

    /// The true joints (no noise).
    pub fn configuration(&self) -> &Configuration {
        &self.q
    }

    /// The arm's true velocity on the last tick, rad/s.
    pub fn velocity(&self) -> [f64; 7] {
        self.applied
    }

    /// The tick length, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    pub fn stats(&self) -> RobotStats {
        self.stats
    }

    /// What the encoders report: true joints plus seeded Gaussian noise.
    pub fn read(&mut self) -> JointReading {
        let q = &self.q;
        let truth: [f64; 10] = [
            q.arm[0], q.arm[1], q.arm[2], q.arm[3], q.arm[4], q.arm[5], q.arm[6], q.torso,
            q.head[0], q.head[1],
        ];
        let mut v = [0.0; 10];
        v[..7].copy_from_slice(&self.applied);
        let (sp, sv) = (self.encoder_noise, self.velocity_noise);
        JointReading {
            position: std::array::from_fn(|i| truth[i] + sp * self.rng.gaussian()),
            velocity: std::array::from_fn(|i| v[i] + sv * self.rng.gaussian()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::WAVE_START;

    fn robot() -> Robot {
        let cfg = RobotConfig {
            encoder_noise: 0.0,
            velocity_noise: 0.0,
            ..Default::default()
        };
        let initial = Configuration {
            torso: 0.15,
            arm: WAVE_START,
            head: [0.0, 0.0],
        };
        Robot::new(initial, &cfg, 1.0 / 150.0, Rng::new(1))
    }

    fn within_limits(r: &Robot) -> bool {
        r.configuration()
            .arm
            .iter()
            .zip(ARM)
            .all(|(q, j)| (j.lower..=j.upper).contains(q))
    }

    #[test]
    fn absurd_commands_are_rejected_or_clamped_and_limits_hold() {
        let mut r = robot();
        let before = *r.configuration();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut v = [0.1; 7];
            v[3] = bad;
            assert_eq!(
                r.command(&v),
                CommandOutcome::Rejected(Rejection::NonFinite { joint: 3 })
            );
            r.step();
        }
        assert_eq!(
            *r.configuration(),
            before,
            "rejected commands moved the arm"
        );
        assert_eq!(
            r.command(&[0.0; 6]),
            CommandOutcome::Rejected(Rejection::WrongLength { got: 6 })
        );
        // ±1e9 rad/s: clamped to each joint's velocity limit, and the position limits hold.
        let huge = [1e9, -1e9, 1e9, -1e9, 1e9, -1e9, 1e9];
        assert_eq!(r.command(&huge), CommandOutcome::Applied { clamped: 7 });
        let mut stops = 0;
        for _ in 0..600 {
            r.command(&huge);
            stops += r.step().limit_stops;
            assert!(within_limits(&r));
            for (v, j) in r.velocity().iter().zip(ARM) {
                assert!(v.abs() <= j.max_velocity + 1e-9, "{v}");
            }
        }
        assert!(stops > 0);
        for (i, (q, j)) in r.configuration().arm.iter().zip(ARM).enumerate() {
            let end = if i % 2 == 0 { j.upper } else { j.lower };
            assert_eq!(*q, end, "joint {i}");
        }
        let s = r.stats();
        assert_eq!(s.rejected_non_finite, 3);
        assert_eq!(s.rejected_length, 1);
        assert_eq!(s.clamped_values, 7 * 601);
        assert!(s.limit_stops > 0);
    }

    #[test]
    fn integrates_and_stops_on_the_dead_man_timeout() {
        let mut r = robot();
        let q0 = r.configuration().arm[0];
        r.command(&[0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        for _ in 0..30 {
            r.step();
        }
        let q1 = r.configuration().arm[0];
        assert!((q1 - q0 - 0.3 * 30.0 / 150.0).abs() < 1e-12);
        // No further commands: stops after 0.5 s (75 ticks) in total.
        let mut timed_out_at = None;
        for k in 30..200 {
            if r.step().timed_out {
                timed_out_at = Some(k);
            }
        }
        assert_eq!(timed_out_at, Some(75));
        assert_eq!(r.velocity(), [0.0; 7]);
        assert_eq!(r.stats().timeouts, 1);
        let q2 = r.configuration().arm[0];
        assert!((q2 - q0 - 0.3 * 75.0 / 150.0).abs() < 1e-12);
    }

    #[test]
    fn encoder_noise_is_seeded() {
        let cfg = RobotConfig::default();
        let mk = |seed| Robot::new(Configuration::default(), &cfg, 0.01, Rng::new(seed));
        let (mut a, mut b, mut c) = (mk(1), mk(1), mk(2));
        let (ra, rb, rc) = (a.read(), b.read(), c.read());
        assert_eq!(ra, rb);
        assert_ne!(ra, rc);
        let truth = a.configuration().arm;
        for (p, q) in ra.position.iter().zip(truth) {
            assert!((p - q).abs() < 10.0 * cfg.encoder_noise);
        }
        assert_ne!(ra.position[0], truth[0]);
        let msg = ra.to_lcm(Default::default());
        assert_eq!(msg.num_joints, 10);
        assert_eq!(msg.name[7], "torso_lift_joint");
    }
}
