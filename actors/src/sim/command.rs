//! `ARM_VELOCITY_CMD` to the arm's seven joint velocities.

use lcmtypes::selfother::JointVelocityCmd;
use sim::kinematics::ARM;

/// Why a command could not be turned into arm velocities.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CommandError {
    #[error("the command names joint '{0}', which is not an arm joint")]
    UnknownJoint(String),
    #[error("the command names joint '{0}' twice")]
    Repeated(String),
}

/// The arm velocities (arm_1 … arm_7) a command asks for; joints it does not name get 0.
/// Values are passed on as they are: the robot rejects non-finite ones and clamps the rest.
pub fn arm_velocities(cmd: &JointVelocityCmd) -> Result<[f64; 7], CommandError> {
    let mut v = [0.0; 7];
    let mut seen = [false; 7];
    for (name, &value) in cmd.name.iter().zip(&cmd.velocity) {
        let i = ARM
            .iter()
            .position(|j| j.name == name)
            .ok_or_else(|| CommandError::UnknownJoint(name.clone()))?;
        if std::mem::replace(&mut seen[i], true) {
            return Err(CommandError::Repeated(name.clone()));
        }
        v[i] = value;
    }
    Ok(v)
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
    fn unknown_and_repeated_joints_are_errors() {
        let mut cmd = arm_command(Default::default(), 0, [0.0; 7]);
        cmd.name[2] = "head_1_joint".into();
        assert_eq!(
            arm_velocities(&cmd),
            Err(CommandError::UnknownJoint("head_1_joint".into()))
        );
        cmd.name[2] = "arm_1_joint".into();
        assert_eq!(
            arm_velocities(&cmd),
            Err(CommandError::Repeated("arm_1_joint".into()))
        );
    }
}
