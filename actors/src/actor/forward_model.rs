//! The forward-model actor (Sec. 2.3.2, Alg. 1 line 36): `TRAINING_SET` → fit the MDN →
//! `MDN_MODEL` (same `header.seq` as the request, the fit error in it); and, for monitoring,
//! `BELIEF` n → `PREDICTION` n, g(mu) with its variance and Jacobian.
//!
//! A request it has already answered (the evidence actor re-sends it after a restart of this
//! actor) gets the same model again without retraining.

use lcmtypes::selfother::{Belief, Header, MdnModel, Prediction, TrainingSet};
use lcmtypes::Message;

use super::node::{header, Node, NodeError, Outbox};
use crate::channels::{BELIEF, MDN_MODEL, PREDICTION, TRAINING_SET};
use crate::forward_model::lcm::TrainingInfo;
use crate::forward_model::{fit, fit_error, Mdn, MdnConfig, INPUTS, KERNELS, OUTPUTS};

/// Trains on request; predicts for every belief once trained.
pub struct ForwardModelNode {
    config: MdnConfig,
    model: Option<Mdn>,
    version: i32,
    /// The last answer, by request seq.
    answered: Option<(i64, MdnModel)>,
}

/// A training set as the network's inputs (joints) and targets (image positions).
pub type Samples = (Vec<[f64; INPUTS]>, Vec<[f64; OUTPUTS]>);

/// The samples of a training set as the network's inputs and targets.
pub fn samples(t: &TrainingSet) -> Result<Samples, NodeError> {
    let n = t.joints.len();
    if t.num_joints as usize != INPUTS || t.s_v.len() != n {
        return Err(NodeError::rejected(format!(
            "TRAINING_SET has {} joints per sample and {} targets for {n} samples; expected {INPUTS} joints",
            t.num_joints,
            t.s_v.len()
        )));
    }
    let inputs = t
        .joints
        .iter()
        .map(|q| <[f64; INPUTS]>::try_from(q.as_slice()).expect("num_joints rows"))
        .collect();
    Ok((inputs, t.s_v.clone()))
}

impl ForwardModelNode {
    pub fn new(config: MdnConfig) -> Self {
        Self {
            config,
            model: None,
            version: 0,
            answered: None,
        }
    }

    /// The answer to a training request: the trained network, or an `error` saying why not.
    pub fn train(&mut self, t: &TrainingSet) -> Result<MdnModel, NodeError> {
        if let Some((seq, answer)) = &self.answered {
            if *seq == t.header.seq {
                return Ok(answer.clone());
            }
        }
        let h = header(ForwardModelNode::NAME, t.header.utime, t.header.seq);
        let (inputs, targets) = samples(t)?;
        let answer = match fit(&inputs, &targets, &self.config) {
            Ok((mdn, report)) => {
                self.version += 1;
                let info = TrainingInfo {
                    version: self.version,
                    num_samples: inputs.len() as i32,
                    epochs: report.nll_per_epoch.len() as i32,
                    final_nll: report.final_nll,
                    fit_error: fit_error(&mdn, &inputs, &targets),
                };
                let msg = mdn.to_lcm(h, info);
                self.model = Some(mdn);
                msg
            }
            Err(e) => failed(h, inputs.len(), &e.to_string()),
        };
        self.answered = Some((t.header.seq, answer.clone()));
        Ok(answer)
    }

    /// g(mu) for a belief; `valid` is false before the first model.
    pub fn predict(&self, b: &Belief) -> Result<Prediction, NodeError> {
        let mu = <[f64; INPUTS]>::try_from(b.mu.as_slice())
            .map_err(|_| NodeError::rejected(format!("BELIEF has {} joints", b.mu.len())))?;
        if !mu.iter().all(|v| v.is_finite()) {
            return Err(NodeError::rejected("BELIEF mu is not finite"));
        }
        let h = header(ForwardModelNode::NAME, b.header.utime, b.header.seq);
        let mut msg = Prediction {
            header: h,
            belief_utime: b.header.utime,
            num_joints: INPUTS as i32,
            dg_dmu: [vec![0.0; INPUTS], vec![0.0; INPUTS]],
            num_kernels: KERNELS as i32,
            pi: vec![0.0; KERNELS],
            ..Default::default()
        };
        if let Some(mdn) = &self.model {
            let p = mdn.predict(&mu);
            msg.valid = true;
            msg.model_version = self.version;
            msg.kernel = p.kernel as i32;
            msg.g = p.mean;
            msg.variance = p.variance;
            msg.dg_dmu = p.jacobian.map(|row| row.to_vec());
            msg.pi = mdn.mixture(&mu).pi.to_vec();
        }
        Ok(msg)
    }
}

/// An `MDN_MODEL` that carries no network, only why.
fn failed(header: Header, samples: usize, why: &str) -> MdnModel {
    MdnModel {
        header,
        num_samples: samples as i32,
        fit_error: f64::INFINITY,
        error: why.to_owned(),
        ..Default::default()
    }
}

impl Node for ForwardModelNode {
    const NAME: &'static str = "forward-model";
    const INPUTS: &'static [&'static str] = &[TRAINING_SET, BELIEF];
    const OUTPUTS: &'static [&'static str] = &[MDN_MODEL, PREDICTION];

    fn handle(&mut self, channel: &str, data: &[u8], out: &mut Outbox) -> Result<(), NodeError> {
        if channel == TRAINING_SET {
            let answer = self.train(&TrainingSet::decode(data)?)?;
            return out.publish(MDN_MODEL, &answer);
        }
        let p = self.predict(&Belief::decode(data)?)?;
        out.publish(PREDICTION, &p)
    }

    fn detail(&self) -> String {
        format!("model version {}", self.version)
    }
}
