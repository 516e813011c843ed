//! `ARM_VELOCITY_CMD` to the arm, checked the same way at every edge: the seven arm joints
//! picked by name, non-finite values refused, velocities capped per joint, and — where the
//! edge turns the velocity into a position step (the ROS bridge: q + a·dt) — the target kept
//! inside the position limits. Commands that answer a joint state too old to act on are
//! refused too ([`check_age`]).

use lcmtypes::selfother::JointVelocityCmd;
use tiago::ARM;

/// Why a command is not obeyed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rejection {
    #[error("the command names joint '{0}', which is not an arm joint")]
    UnknownJoint(String),
    #[error("the command names joint '{0}' twice")]
    Repeated(String),
    #[error("the command's velocity for {joint} is {value}")]
    NonFinite { joint: &'static str, value: f64 },
    #[error("the command answers a joint state {age_s:.3} s older than the newest")]
    TooOld { age_s: f64 },
}

impl Rejection {
    /// A short name for counters and logs.
    pub fn kind(&self) -> &'static str {
        match self {
            Rejection::UnknownJoint(_) => "unknown joint",
            Rejection::Repeated(_) => "repeated joint",
            Rejection::NonFinite { .. } => "non-finite",
            Rejection::TooOld { .. } => "too old",
        }
    }
}

/// The arm velocities (arm_1 … arm_7) a command asks for; joints it does not name get 0.
pub fn arm_velocities(cmd: &JointVelocityCmd) -> Result<[f64; 7], Rejection> {
    let mut v = [0.0; 7];
    let mut seen = [false; 7];
    for (name, &value) in cmd.name.iter().zip(&cmd.velocity) {
        let i = ARM
            .iter()
            .position(|j| j.name == name)
            .ok_or_else(|| Rejection::UnknownJoint(name.clone()))?;
        if std::mem::replace(&mut seen[i], true) {
            return Err(Rejection::Repeated(name.clone()));
        }
        if !value.is_finite() {
            return Err(Rejection::NonFinite {
                joint: ARM[i].name,
                value,
            });
        }
        v[i] = value;
    }
    Ok(v)
}

/// What an edge lets a command do to the arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmLimits {
    /// |a_i| at most this, rad/s.
    pub max_velocity: [f64; 7],
    /// A position target stays in [lower, upper], rad.
    pub position: [(f64, f64); 7],
}

impl ArmLimits {
    /// The URDF's velocity and position limits (what the simulated joints obey).
    pub fn urdf() -> Self {
        Self {
            max_velocity: ARM.map(|j| j.max_velocity),
            position: ARM.map(|j| (j.lower, j.upper)),
        }
    }

    /// What a real TIAGo is commanded within: the URDF's velocity limits and at most
    /// `velocity_cap` rad/s, positions inside the `safety_controller`'s soft limits (the URDF
    /// limits less 0.07 rad).
    pub fn tiago(velocity_cap: f64) -> Self {
        let cap = velocity_cap.abs();
        Self {
            max_velocity: ARM.map(|j| j.max_velocity.min(cap)),
            position: ARM.map(|j| j.soft_limits()),
        }
    }

    /// `v` with each value capped at its joint's limit, and how many were capped.
    pub fn cap_velocity(&self, v: [f64; 7]) -> ([f64; 7], usize) {
        let mut clamped = 0;
        let capped = std::array::from_fn(|i| {
            let max = self.max_velocity[i];
            let c = v[i].clamp(-max, max);
            clamped += usize::from(c != v[i]);
            c
        });
        (capped, clamped)
    }

    /// `q` with each value inside its joint's position limits, and how many were moved.
    pub fn clamp_position(&self, q: [f64; 7]) -> ([f64; 7], usize) {
        let mut clamped = 0;
        let inside = std::array::from_fn(|i| {
            let (lo, hi) = self.position[i];
            let c = q[i].clamp(lo, hi);
            clamped += usize::from(c != q[i]);
            c
        });
        (inside, clamped)
    }
}

/// A command that passed the checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmCommand {
    /// a, capped, rad/s.
    pub velocity: [f64; 7],
    /// Values the caps changed.
    pub clamped: usize,
}

/// Checks `cmd` and caps its velocities within `limits`.
pub fn check(cmd: &JointVelocityCmd, limits: &ArmLimits) -> Result<ArmCommand, Rejection> {
    let (velocity, clamped) = limits.cap_velocity(arm_velocities(cmd)?);
    Ok(ArmCommand { velocity, clamped })
}

/// Refuses a command stamped (`header.utime`, the joint state it answers) more than
/// `max_age_us` before `newest_state_utime`, the newest joint state the edge has.
pub fn check_age(
    cmd_utime: i64,
    newest_state_utime: i64,
    max_age_us: i64,
) -> Result<(), Rejection> {
    let age = newest_state_utime.saturating_sub(cmd_utime);
    if age > max_age_us {
        return Err(Rejection::TooOld {
            age_s: age as f64 * 1e-6,
        });
    }
    Ok(())
}

/// The position step a velocity command asks for: q + a·dt, inside the limits (and how
/// many joints the limits stopped).
pub fn step_target(q: [f64; 7], a: [f64; 7], dt: f64, limits: &ArmLimits) -> ([f64; 7], usize) {
    limits.clamp_position(std::array::from_fn(|i| q[i] + a[i] * dt))
}

/// A command for the arm (what the inference actor publishes; used by tests and tools).
pub fn arm_command(
    header: lcmtypes::selfother::Header,
    tick: i64,
    velocity: [f64; 7],
) -> JointVelocityCmd {
    JointVelocityCmd {
        header,
        tick,
        num_joints: 7,
        name: ARM.iter().map(|j| j.name.to_owned()).collect(),
        velocity: velocity.to_vec(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn by_name_in_any_order() {
        let mut cmd = arm_command(Default::default(), 3, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        cmd.name.reverse();
        cmd.velocity.reverse();
        assert_eq!(
            arm_velocities(&cmd).unwrap(),
            [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
        );
        cmd.name.truncate(2);
        cmd.velocity.truncate(2);
        cmd.num_joints = 2;
        assert_eq!(
            arm_velocities(&cmd).unwrap(),
            [0.0, 0.0, 0.0, 0.0, 0.0, 6.0, 7.0]
        );
    }

    #[test]
    fn unknown_repeated_and_non_finite_are_refused() {
        let mut cmd = arm_command(Default::default(), 0, [0.0; 7]);
        cmd.name[2] = "head_1_joint".into();
        assert_eq!(
            arm_velocities(&cmd),
            Err(Rejection::UnknownJoint("head_1_joint".into()))
        );
        cmd.name[2] = "arm_1_joint".into();
        assert_eq!(
            arm_velocities(&cmd),
            Err(Rejection::Repeated("arm_1_joint".into()))
        );
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut v = [0.1; 7];
            v[4] = bad;
            let cmd = arm_command(Default::default(), 0, v);
            let err = check(&cmd, &ArmLimits::urdf()).unwrap_err();
            assert!(
                matches!(
                    err,
                    Rejection::NonFinite {
                        joint: "arm_5_joint",
                        ..
                    }
                ),
                "{err}"
            );
        }
    }

    #[test]
    fn velocities_are_capped_by_the_urdf_and_the_user() {
        let cmd = arm_command(
            Default::default(),
            0,
            [1e9, -1e9, 0.1, -0.1, 3.0, 0.0, -2.0],
        );
        let urdf = check(&cmd, &ArmLimits::urdf()).unwrap();
        assert_eq!(
            urdf.velocity,
            [1.95, -1.95, 0.1, -0.1, 1.95, 0.0, -1.76],
            "URDF limits"
        );
        assert_eq!(urdf.clamped, 4);
        let slow = check(&cmd, &ArmLimits::tiago(0.3)).unwrap();
        assert_eq!(slow.velocity, [0.3, -0.3, 0.1, -0.1, 0.3, 0.0, -0.3]);
        assert_eq!(slow.clamped, 4);
        // A negative cap means its magnitude.
        assert_eq!(ArmLimits::tiago(-0.3), ArmLimits::tiago(0.3));
    }

    #[test]
    fn targets_stay_inside_the_soft_limits() {
        let limits = ArmLimits::tiago(1.0);
        // arm_1 is at its URDF lower limit (0) and asked to go further down.
        let q = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let (t, clamped) = step_target(q, [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5], 0.1, &limits);
        assert!(
            (t[0] - 0.07).abs() < 1e-12,
            "0.07 inside the URDF limit: {t:?}"
        );
        assert!((t[6] - 0.05).abs() < 1e-12);
        assert_eq!(clamped, 1);
        for (i, j) in ARM.iter().enumerate() {
            let far = [1e3; 7];
            let (hi, _) = step_target(q, far, 1.0, &limits);
            let (lo, _) = step_target(q, far.map(|v| -v), 1.0, &limits);
            assert!((hi[i] - (j.upper - 0.07)).abs() < 1e-12, "{}", j.name);
            assert!((lo[i] - (j.lower + 0.07)).abs() < 1e-12, "{}", j.name);
        }
    }

    #[test]
    fn commands_answering_old_joint_states_are_refused() {
        assert_eq!(check_age(1_000_000, 1_200_000, 200_000), Ok(()));
        match check_age(1_000_000, 1_200_001, 200_000) {
            Err(Rejection::TooOld { age_s }) => assert!((age_s - 0.200001).abs() < 1e-12),
            other => panic!("{other:?}"),
        }
        // A command ahead of the newest joint state (clock skew) is not old.
        assert_eq!(check_age(2_000_000, 1_000_000, 200_000), Ok(()));
    }
}
