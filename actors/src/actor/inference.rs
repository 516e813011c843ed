//! The inference actor (Sec. 2.3.1, Alg. 1 lines 8-24): one active-inference step per camera
//! frame n — s_p from the joint state before the frame, s_v from `VISUAL_FEATURES` n, g(mu)
//! and dg/dmu from its own copy of the newest `MDN_MODEL` — published as `BELIEF` n; and on
//! every `JOINT_STATE` tick k an `ARM_VELOCITY_CMD` answering k with the current action a.
//!
//! Goals (Sec. 3.1): the left/right schedule; before a forward model exists the attractor
//! pulls in joint space towards the wave's stroke ends, afterwards in the image towards
//! g(stroke end).
//!
//! Frame n+1 is stepped only once the evidence actor has answered frame n (`SELF_EVIDENCE` n)
//! and, if that answer asked for a training (`TRAINING_SET` n), once the model has come: so a
//! belief never depends on how fast the forward model trains, and a replayed log gives the
//! same beliefs. Frames wait in a bounded queue; when it is full (the evidence actor is
//! silent) the oldest is stepped anyway. The arm is stopped (zero command) when no frame has
//! been stepped for [`STALE_FRAMES_S`] of joint-state time.

use std::collections::VecDeque;

use lcmtypes::selfother::{
    Belief, JointState, JointVelocityCmd, MdnModel, SelfEvidence, TrainingSet, VisualFeatures,
};
use lcmtypes::Message;

use super::joints::{arm_joints, JointHistory};
use super::node::{header, Node, NodeError, Outbox};
use crate::channels::{
    ARM_VELOCITY_CMD, BELIEF, JOINT_STATE, MDN_MODEL, SELF_EVIDENCE, TRAINING_SET, VISUAL_FEATURES,
};
use crate::edge::command::arm_command;
use crate::forward_model::Mdn;
use crate::inference::{
    ActiveInference, Goal, GoalConfig, GoalSchedule, InferenceConfig, InferenceError, Sensation,
    Side,
};
use tiago::wave::{LEFT as WAVE_LEFT, RIGHT as WAVE_RIGHT};

/// Frames held while waiting for the evidence actor (3 s at 30 Hz).
pub const MAX_HELD_FRAMES: usize = 90;
/// Without a stepped frame for this long (joint-state time, s), the arm is commanded to stop.
pub const STALE_FRAMES_S: f64 = 0.5;
/// The frame period assumed for the first step, s.
const FIRST_DT: f64 = 1.0 / 30.0;

/// The forward model in use and what it makes of the goals.
struct Model {
    mdn: Mdn,
    version: i32,
    /// g(stroke end): the image goals, left then right.
    goals: [[f64; 2]; 2],
}

/// Active inference on the bus.
pub struct InferenceNode {
    cfg: InferenceConfig,
    schedule: GoalSchedule,
    ai: Option<ActiveInference>,
    model: Option<Model>,
    joints: JointHistory,
    held: VecDeque<VisualFeatures>,
    /// The newest frame the evidence actor answered.
    answered: Option<i64>,
    /// A training requested at this frame whose model has not come yet.
    awaiting_model: Option<i64>,
    first_utime: Option<i64>,
    /// The seq of the last frame stepped.
    last_stepped: Option<i64>,
    last_frame_utime: Option<i64>,
    steps: u64,
    forced: u64,
    /// [`GoalConfig::in_image`].
    goals_in_image: bool,
}

impl InferenceNode {
    /// `seed` drives the goal schedule's pauses.
    pub fn new(cfg: InferenceConfig, goals: GoalConfig, seed: u64) -> Result<Self, InferenceError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            schedule: GoalSchedule::new(goals, seed),
            ai: None,
            model: None,
            joints: JointHistory::default(),
            held: VecDeque::new(),
            answered: None,
            awaiting_model: None,
            first_utime: None,
            last_stepped: None,
            last_frame_utime: None,
            steps: 0,
            forced: 0,
            goals_in_image: goals.in_image,
        })
    }

    /// Whether the next frame may be stepped now: the evidence actor has answered the last
    /// frame stepped, and no model is on its way.
    fn ready(&self) -> bool {
        let answered = match (self.last_stepped, self.answered) {
            (None, _) => true,
            (Some(s), Some(a)) => a >= s,
            (Some(_), None) => false,
        };
        answered && self.awaiting_model.is_none()
    }

    /// Steps every held frame that may be stepped, oldest first.
    fn drain(&mut self, out: &mut Outbox) -> Result<(), NodeError> {
        while !self.held.is_empty() {
            if !self.ready() {
                if self.held.len() <= MAX_HELD_FRAMES {
                    return Ok(());
                }
                self.forced += 1;
                if self.forced.is_power_of_two() {
                    tracing::warn!(
                        held = self.held.len(),
                        forced = self.forced,
                        "no SELF_EVIDENCE / MDN_MODEL for the previous frame; stepping without it"
                    );
                }
            }
            let v = self.held.pop_front().expect("front exists");
            let belief = self.step(&v)?;
            out.publish(BELIEF, &belief)?;
        }
        Ok(())
    }

    /// One active-inference step for one frame's features.
    pub fn step(&mut self, v: &VisualFeatures) -> Result<Belief, NodeError> {
        let utime = v.header.utime;
        if let Some(last) = self.last_frame_utime {
            if utime <= last {
                return Err(NodeError::rejected(format!(
                    "VISUAL_FEATURES at {utime} µs is not after the previous frame ({last} µs)"
                )));
            }
        }
        let dt = self
            .last_frame_utime
            .map_or(FIRST_DT, |last| ((utime - last) as f64 * 1e-6).min(0.1));
        let t0 = *self.first_utime.get_or_insert(utime);
        self.last_frame_utime = Some(utime);
        self.last_stepped = Some(v.header.seq);
        let s_p = self.joints.before(utime).map(|j| j.position);
        let ai = match (&mut self.ai, s_p) {
            (Some(ai), _) => ai,
            // Alg. 1 line 2: the belief starts at the first joint reading.
            (empty, Some(s_p)) => empty
                .insert(ActiveInference::new(self.cfg.clone(), s_p).map_err(NodeError::rejected)?),
            // No joint reading yet: nothing to infer from; the belief is empty.
            (None, None) => return Ok(self.empty_belief(v)),
        };
        let s_v = v
            .detected
            .then_some(v.largest.centroid)
            .filter(|c| c.iter().all(|x| x.is_finite()));
        let mu = ai.mu();
        let prediction = self.model.as_ref().map(|m| m.mdn.predict(&mu));
        let side = self.schedule.at((utime - t0) as f64 * 1e-6);
        let goal = side.map(|side| match &self.model {
            Some(m) if self.goals_in_image => Goal::Image(m.goals[side as usize]),
            _ => Goal::Joints(stroke_end(side)),
        });
        let step = ai
            .step(
                &Sensation {
                    s_p,
                    s_v,
                    prediction: prediction.as_ref(),
                    goal,
                },
                dt,
            )
            .map_err(NodeError::rejected)?;
        self.steps += 1;
        Ok(Belief {
            header: header(Self::NAME, utime, v.header.seq),
            num_joints: 7,
            mu: ai.mu().to_vec(),
            mu_dot: ai.mu_prime().to_vec(),
            e_p: step.e_p.unwrap_or([0.0; 7]).to_vec(),
            e_v: step.e_v.unwrap_or([0.0; 2]),
            has_visual: step.e_v.is_some(),
            action: ai.action().to_vec(),
            free_energy: step.free_energy,
            goal: match side {
                None => Belief::GOAL_NONE,
                Some(Side::Left) => Belief::GOAL_LEFT,
                Some(Side::Right) => Belief::GOAL_RIGHT,
            },
            goal_image: match goal {
                Some(Goal::Image(rho)) => rho,
                _ => [0.0; 2],
            },
            s_p: s_p.unwrap_or([0.0; 7]).to_vec(),
            detected: s_v.is_some(),
            s_v: s_v.unwrap_or([0.0; 2]),
            g: prediction.map_or([0.0; 2], |p| p.mean),
            visual_variance: prediction.map_or(0.0, |p| p.variance),
            model_version: self.model.as_ref().map_or(0, |m| m.version),
            features_utime: utime,
        })
    }

    /// The belief for a frame before any joint state: no step, no action.
    fn empty_belief(&self, v: &VisualFeatures) -> Belief {
        let zeros = vec![0.0; 7];
        Belief {
            header: header(Self::NAME, v.header.utime, v.header.seq),
            num_joints: 7,
            mu: zeros.clone(),
            mu_dot: zeros.clone(),
            e_p: zeros.clone(),
            action: zeros.clone(),
            s_p: zeros,
            detected: v.detected,
            s_v: if v.detected {
                v.largest.centroid
            } else {
                [0.0; 2]
            },
            features_utime: v.header.utime,
            ..Default::default()
        }
    }

    fn take_model(&mut self, m: &MdnModel) -> Result<(), NodeError> {
        if self.awaiting_model == Some(m.header.seq) {
            self.awaiting_model = None;
        }
        if !m.error.is_empty() {
            return Ok(());
        }
        let (mdn, info) = Mdn::from_lcm(m).map_err(NodeError::rejected)?;
        let goal = |q: &[f64; 7]| mdn.g(q).0;
        self.model = Some(Model {
            goals: [goal(&WAVE_LEFT), goal(&WAVE_RIGHT)],
            mdn,
            version: info.version,
        });
        Ok(())
    }

    /// The command answering joint-state tick `tick` at `utime`.
    fn command(&self, utime: i64, tick: i64) -> JointVelocityCmd {
        let fresh = self
            .last_frame_utime
            .is_some_and(|t| (utime - t) as f64 * 1e-6 <= STALE_FRAMES_S);
        let velocity = match (&self.ai, fresh) {
            (Some(ai), true) => ai.action(),
            _ => [0.0; 7],
        };
        arm_command(header(Self::NAME, utime, tick), tick, velocity)
    }
}

fn stroke_end(side: Side) -> [f64; 7] {
    match side {
        Side::Left => WAVE_LEFT,
        Side::Right => WAVE_RIGHT,
    }
}

impl Node for InferenceNode {
    const NAME: &'static str = "inference";
    const INPUTS: &'static [&'static str] = &[
        JOINT_STATE,
        VISUAL_FEATURES,
        SELF_EVIDENCE,
        TRAINING_SET,
        MDN_MODEL,
    ];
    const OUTPUTS: &'static [&'static str] = &[BELIEF, ARM_VELOCITY_CMD];

    fn handle(&mut self, channel: &str, data: &[u8], out: &mut Outbox) -> Result<(), NodeError> {
        match channel {
            JOINT_STATE => {
                let js = JointState::decode(data)?;
                self.joints.push(arm_joints(&js)?)?;
                return out.publish(
                    ARM_VELOCITY_CMD,
                    &self.command(js.header.utime, js.header.seq),
                );
            }
            VISUAL_FEATURES => {
                let v = VisualFeatures::decode(data)?;
                if self
                    .held
                    .back()
                    .is_some_and(|h| h.header.seq >= v.header.seq)
                {
                    return Err(NodeError::rejected(format!(
                        "VISUAL_FEATURES seq {} repeats or goes back",
                        v.header.seq
                    )));
                }
                self.held.push_back(v);
            }
            SELF_EVIDENCE => {
                let seq = SelfEvidence::decode(data)?.header.seq;
                self.answered = Some(self.answered.map_or(seq, |a| a.max(seq)));
            }
            TRAINING_SET => {
                let seq = TrainingSet::decode(data)?.header.seq;
                if self.answered.map_or(true, |a| seq > a) {
                    self.awaiting_model = Some(seq);
                }
            }
            _ => self.take_model(&MdnModel::decode(data)?)?,
        }
        self.drain(out)
    }

    fn detail(&self) -> String {
        format!(
            "{} steps, {} frames held, model version {}{}",
            self.steps,
            self.held.len(),
            self.model.as_ref().map_or(0, |m| m.version),
            if self.awaiting_model.is_some() {
                ", waiting for the model"
            } else {
                ""
            }
        )
    }
}
