//! Proprioception for the actors: the arm's seven joints out of a `JOINT_STATE`, and the
//! recent history that pairs each camera frame with the joint state stamped just before it.

use std::collections::VecDeque;

use lcmtypes::selfother::JointState;
use tiago::ARM;

use super::NodeError;

/// The arm's joints at one instant (arm_1 … arm_7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmJoints {
    pub utime: i64,
    /// s_p, rad.
    pub position: [f64; 7],
    /// rad/s.
    pub velocity: [f64; 7],
}

/// The arm's joints in a joint state, found by name (the message may list more joints, in
/// any order). Missing arm joints, arrays shorter than the names, or non-finite values are
/// rejected.
pub fn arm_joints(js: &JointState) -> Result<ArmJoints, NodeError> {
    let mut position = [0.0; 7];
    let mut velocity = [0.0; 7];
    for (i, joint) in ARM.iter().enumerate() {
        let k = js
            .name
            .iter()
            .position(|n| n == joint.name)
            .ok_or_else(|| NodeError::rejected(format!("JOINT_STATE lacks {}", joint.name)))?;
        let (Some(&p), Some(&v)) = (js.position.get(k), js.velocity.get(k)) else {
            return Err(NodeError::rejected(format!(
                "JOINT_STATE has no position or velocity for {}",
                joint.name
            )));
        };
        if !(p.is_finite() && v.is_finite()) {
            return Err(NodeError::rejected(format!(
                "JOINT_STATE {} is not finite (position {p}, velocity {v})",
                joint.name
            )));
        }
        position[i] = p;
        velocity[i] = v;
    }
    Ok(ArmJoints {
        utime: js.header.utime,
        position,
        velocity,
    })
}

/// The newest joint states, oldest first, for pairing with camera frames.
#[derive(Debug, Clone)]
pub struct JointHistory {
    states: VecDeque<ArmJoints>,
    capacity: usize,
}

impl Default for JointHistory {
    /// Five seconds of 50 Hz joint states.
    fn default() -> Self {
        Self::with_capacity(256)
    }
}

impl JointHistory {
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            states: VecDeque::with_capacity(capacity),
            capacity: capacity.max(1),
        }
    }

    /// Adds a joint state; one stamped before the newest is out of order and rejected.
    pub fn push(&mut self, j: ArmJoints) -> Result<(), NodeError> {
        if let Some(last) = self.states.back() {
            if j.utime < last.utime {
                return Err(NodeError::rejected(format!(
                    "JOINT_STATE went back in time ({} µs after {} µs)",
                    j.utime, last.utime
                )));
            }
        }
        if self.states.len() == self.capacity {
            self.states.pop_front();
        }
        self.states.push_back(j);
        Ok(())
    }

    /// The newest joint state stamped strictly before `utime` (a frame's stamp): the one the
    /// frame goes with, whatever arrived after it.
    pub fn before(&self, utime: i64) -> Option<&ArmJoints> {
        self.states.iter().rev().find(|j| j.utime < utime)
    }

    /// The newest joint state.
    pub fn latest(&self) -> Option<&ArmJoints> {
        self.states.back()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcmtypes::selfother::Header;

    fn state(utime: i64, first: f64) -> JointState {
        let names: Vec<String> = std::iter::once("head_1_joint".to_owned())
            .chain(ARM.iter().rev().map(|j| j.name.to_owned()))
            .collect();
        let mut position = vec![9.0];
        position.extend((0..7).rev().map(|i| first + i as f64));
        JointState {
            header: Header {
                utime,
                ..Default::default()
            },
            num_joints: 8,
            velocity: position.iter().map(|p| -p).collect(),
            effort: vec![0.0; 8],
            name: names,
            position,
        }
    }

    #[test]
    fn arm_joints_by_name_in_any_order() {
        let j = arm_joints(&state(5, 0.5)).unwrap();
        assert_eq!(j.position, [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5]);
        assert_eq!(j.velocity[6], -6.5);
        assert_eq!(j.utime, 5);
    }

    #[test]
    fn missing_or_nan_joints_are_rejected() {
        let mut s = state(0, 0.0);
        s.position[3] = f64::NAN;
        assert!(matches!(arm_joints(&s), Err(NodeError::Rejected(_))));
        let mut s = state(0, 0.0);
        s.name[2] = "torso_lift_joint".into();
        assert!(matches!(arm_joints(&s), Err(NodeError::Rejected(_))));
        let mut s = state(0, 0.0);
        s.velocity.truncate(3);
        assert!(matches!(arm_joints(&s), Err(NodeError::Rejected(_))));
    }

    #[test]
    fn a_frame_goes_with_the_state_strictly_before_it() {
        let mut h = JointHistory::with_capacity(3);
        for t in [10, 20, 30, 40] {
            h.push(arm_joints(&state(t, t as f64)).unwrap()).unwrap();
        }
        assert_eq!(h.before(30).map(|j| j.utime), Some(20));
        assert_eq!(h.before(31).map(|j| j.utime), Some(30));
        assert_eq!(h.before(20), None, "10 fell out of the capacity");
        assert_eq!(h.latest().map(|j| j.utime), Some(40));
        assert!(h.push(arm_joints(&state(39, 0.0)).unwrap()).is_err());
    }
}
