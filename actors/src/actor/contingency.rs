//! The contingency actor (Sec. 2.3.3): `VISUAL_FEATURES` n and the joint state before frame
//! n → `CONTINGENCY` n, p(the motion seen is caused by my own action): the classifier's p
//! times the timing cue's ([`crate::contingency::timing`]: does the seen motion move with
//! mine, within a frame?).

use lcmtypes::selfother::{Contingency, JointState, VisualFeatures};
use lcmtypes::Message;

use super::joints::{arm_joints, JointHistory};
use super::node::{header, Node, NodeError, Outbox};
use crate::channels::{CONTINGENCY, JOINT_STATE, VISUAL_FEATURES};
use crate::contingency::timing::{seen_motion, TimingError};
use crate::contingency::{ContingencyModel, Features, Timing, TimingConfig};
use crate::nn::activation::sigmoid;

/// Runs the classifier and the timing cue on every frame's features.
pub struct ContingencyNode {
    model: ContingencyModel,
    joints: JointHistory,
    timing: Timing,
}

/// |v|, the arm's speed in joint space.
fn speed(v: &[f64; 7]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

impl ContingencyNode {
    pub fn new(model: ContingencyModel, timing: TimingConfig) -> Result<Self, TimingError> {
        Ok(Self {
            model,
            joints: JointHistory::default(),
            timing: Timing::new(timing)?,
        })
    }

    /// p(contingent) for one frame's features (which enter the timing cue's window). Before
    /// any joint state the arm's motion is unknown: nothing is contingent (p = 0).
    pub fn contingency(&mut self, v: &VisualFeatures) -> Result<Contingency, NodeError> {
        if !(v.histogram.iter().all(|h| h.is_finite())
            && v.mean_flow.iter().all(|f| f.is_finite())
            && v.moving_fraction.is_finite())
        {
            return Err(NodeError::rejected(
                "VISUAL_FEATURES histogram or flow is not finite",
            ));
        }
        let h = header(ContingencyNode::NAME, v.header.utime, v.header.seq);
        let timing = self.timing.push_seen(
            v.header.utime,
            seen_motion(v.moving_fraction, v.mean_flow),
        );
        let (logit, p_classifier) = match self.joints.before(v.header.utime) {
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
        let p_timing = timing.as_ref().map_or(0.5, |t| t.p_timing);
        let p_contingent = if self.timing.config().enabled {
            p_classifier * p_timing
        } else {
            p_classifier
        };
        Ok(Contingency {
            header: h,
            features_utime: v.header.utime,
            logit,
            p_classifier,
            has_timing: timing.is_some(),
            p_timing,
            best_lag_s: timing.as_ref().map_or(0.0, |t| t.best_lag_s),
            r_best: timing.as_ref().map_or(0.0, |t| t.r_best),
            r_self: timing.as_ref().map_or(0.0, |t| t.r_self),
            p_contingent,
        })
    }
}

impl Node for ContingencyNode {
    const NAME: &'static str = "contingency";
    const INPUTS: &'static [&'static str] = &[JOINT_STATE, VISUAL_FEATURES];
    const OUTPUTS: &'static [&'static str] = &[CONTINGENCY];

    fn handle(&mut self, channel: &str, data: &[u8], out: &mut Outbox) -> Result<(), NodeError> {
        if channel == JOINT_STATE {
            let j = arm_joints(&JointState::decode(data)?)?;
            self.joints.push(j)?;
            self.timing.push_speed(j.utime, speed(&j.velocity));
            return Ok(());
        }
        let c = self.contingency(&VisualFeatures::decode(data)?)?;
        out.publish(CONTINGENCY, &c)
    }
}
