//! The contingency actor (Sec. 2.3.3): `VISUAL_FEATURES` n and the joint state before frame
//! n → `CONTINGENCY` n, p(the motion seen is caused by my own action).

use lcmtypes::selfother::{Contingency, JointState, VisualFeatures};
use lcmtypes::Message;

use super::joints::{arm_joints, JointHistory};
use super::node::{header, Node, NodeError, Outbox};
use crate::channels::{CONTINGENCY, JOINT_STATE, VISUAL_FEATURES};
use crate::contingency::{ContingencyModel, Features};
use crate::nn::activation::sigmoid;

/// Runs the classifier on every frame's features.
pub struct ContingencyNode {
    model: ContingencyModel,
    joints: JointHistory,
}

impl ContingencyNode {
    pub fn new(model: ContingencyModel) -> Self {
        Self {
            model,
            joints: JointHistory::default(),
        }
    }

    /// p(contingent) for one frame's features. Before any joint state the arm's motion is
    /// unknown: nothing is contingent (p = 0).
    pub fn contingency(&self, v: &VisualFeatures) -> Result<Contingency, NodeError> {
        if !(v.histogram.iter().all(|h| h.is_finite())) {
            return Err(NodeError::rejected(
                "VISUAL_FEATURES histogram is not finite",
            ));
        }
        let h = header(ContingencyNode::NAME, v.header.utime, v.header.seq);
        let (logit, p) = match self.joints.before(v.header.utime) {
            Some(j) => {
                let f = Features {
                    velocity: j.velocity,
                    histogram: v.histogram,
                    mu: j.position,
                };
                let logit = self.model.logit(&f);
                (logit, sigmoid(logit))
            }
            None => (f64::NEG_INFINITY, 0.0),
        };
        Ok(Contingency {
            header: h,
            features_utime: v.header.utime,
            logit,
            p_contingent: p,
        })
    }
}

impl Node for ContingencyNode {
    const NAME: &'static str = "contingency";
    const INPUTS: &'static [&'static str] = &[JOINT_STATE, VISUAL_FEATURES];
    const OUTPUTS: &'static [&'static str] = &[CONTINGENCY];

    fn handle(&mut self, channel: &str, data: &[u8], out: &mut Outbox) -> Result<(), NodeError> {
        if channel == JOINT_STATE {
            return self.joints.push(arm_joints(&JointState::decode(data)?)?);
        }
        let c = self.contingency(&VisualFeatures::decode(data)?)?;
        out.publish(CONTINGENCY, &c)
    }
}
