//! The MDN as `selfother.mdn_model_t` (lcmtypes/mdn_model.lcm), whose output-layer row order
//! (logits, kernel-major means, log sigmas) is the network's own ([`super::network`]).

use super::error::MdnError;
use super::network::{Mdn, HIDDEN, INPUTS, KERNELS, OUTPUTS, OUT_ROWS};
use crate::nn::Dense;
use lcmtypes::selfother::{Header, MdnModel};

/// What `mdn_model_t` says about a training besides the weights.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrainingInfo {
    /// Trainings so far.
    pub version: i32,
    pub num_samples: i32,
    pub epochs: i32,
    pub final_nll: f64,
    /// Median |s_v − g(q)| over the training set, normalised image units ([`super::fit_error`]).
    pub fit_error: f64,
}

impl Mdn {
    /// The message carrying this network.
    pub fn to_lcm(&self, header: Header, info: TrainingInfo) -> MdnModel {
        MdnModel {
            header,
            version: info.version,
            num_inputs: INPUTS as i32,
            num_hidden: HIDDEN as i32,
            num_kernels: KERNELS as i32,
            num_outputs: OUTPUTS as i32,
            num_out_rows: OUT_ROWS as i32,
            w_hidden: self.hidden.w.iter().map(|r| r.to_vec()).collect(),
            b_hidden: self.hidden.b.to_vec(),
            w_out: self.out.w.iter().map(|r| r.to_vec()).collect(),
            b_out: self.out.b.to_vec(),
            input_mean: self.input_mean.to_vec(),
            input_scale: self.input_scale.to_vec(),
            num_samples: info.num_samples,
            epochs: info.epochs,
            final_nll: info.final_nll,
            fit_error: info.fit_error,
            error: String::new(),
        }
    }

    /// The network a message carries; its sizes must be ours (7, 20, 4, 2, 16), every weight
    /// finite and every input scale positive.
    pub fn from_lcm(m: &MdnModel) -> Result<(Self, TrainingInfo), MdnError> {
        dim("num_inputs", m.num_inputs, INPUTS)?;
        dim("num_hidden", m.num_hidden, HIDDEN)?;
        dim("num_kernels", m.num_kernels, KERNELS)?;
        dim("num_outputs", m.num_outputs, OUTPUTS)?;
        dim("num_out_rows", m.num_out_rows, OUT_ROWS)?;
        let hidden = Dense {
            w: matrix("w_hidden", &m.w_hidden)?,
            b: vector("b_hidden", &m.b_hidden)?,
        };
        let out = Dense {
            w: matrix("w_out", &m.w_out)?,
            b: vector("b_out", &m.b_out)?,
        };
        let input_mean = vector("input_mean", &m.input_mean)?;
        let input_scale: [f64; INPUTS] = vector("input_scale", &m.input_scale)?;
        if input_scale.iter().any(|s| *s <= 0.0) {
            return Err(MdnError::Lcm {
                field: "input_scale",
                reason: "must be positive".into(),
            });
        }
        Ok((
            Self {
                hidden,
                out,
                input_mean,
                input_scale,
            },
            TrainingInfo {
                version: m.version,
                num_samples: m.num_samples,
                epochs: m.epochs,
                final_nll: m.final_nll,
                fit_error: m.fit_error,
            },
        ))
    }
}

fn dim(field: &'static str, got: i32, want: usize) -> Result<(), MdnError> {
    if got as i64 == want as i64 {
        Ok(())
    } else {
        Err(MdnError::Lcm {
            field,
            reason: format!("is {got}, this build's network has {want}"),
        })
    }
}

fn vector<const N: usize>(field: &'static str, v: &[f64]) -> Result<[f64; N], MdnError> {
    let a: [f64; N] = v.try_into().map_err(|_| MdnError::Lcm {
        field,
        reason: format!("has {} values, expected {N}", v.len()),
    })?;
    if a.iter().all(|x| x.is_finite()) {
        Ok(a)
    } else {
        Err(MdnError::Lcm {
            field,
            reason: "holds a non-finite value".into(),
        })
    }
}

fn matrix<const I: usize, const O: usize>(
    field: &'static str,
    rows: &[Vec<f64>],
) -> Result<[[f64; I]; O], MdnError> {
    if rows.len() != O {
        return Err(MdnError::Lcm {
            field,
            reason: format!("has {} rows, expected {O}", rows.len()),
        });
    }
    let mut m = [[0.0; I]; O];
    for (dst, src) in m.iter_mut().zip(rows) {
        *dst = vector(field, src)?;
    }
    Ok(m)
}
