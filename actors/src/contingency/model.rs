//! The classifier network (Sec. 2.3.3): standardised features -> 32 tanh -> 1 logit,
//! p(contingent) = sigmoid(logit); trained on binary cross-entropy with logits,
//! ℓ = softplus(s) − y s, ∂ℓ/∂s = sigmoid(s) − y, with minibatch Adam (lr 0.01), seeded.
//! Weights save to and load from a small JSON document.

use super::features::{Features, NUM_FEATURES};
use crate::nn::activation::{sigmoid, softplus, tanh_grad_from_output};
use crate::nn::init::shuffle;
use crate::nn::{Adam, AdamConfig, Dense, Rng};
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};

/// Hidden tanh units.
pub const HIDDEN: usize = 32;
/// The `format` tag of saved weights.
pub const FORMAT: &str = "selfother-contingency-v1";
/// The shipped weights (`actors/data/contingency.json`, built into the binary): what
/// `selfother train-contingency` writes with its defaults
/// ([`super::train::TrainingSetup::default`]).
pub const SHIPPED_JSON: &str = include_str!("../../data/contingency.json");

/// Why the classifier could not be trained, saved or loaded.
#[derive(Debug, thiserror::Error)]
pub enum ContingencyError {
    #[error("no training samples")]
    Empty,
    #[error("training needs both contingent and non-contingent samples")]
    OneClass,
    #[error("sample {index} is not finite")]
    NonFinite { index: usize },
    #[error("invalid training configuration: {0}")]
    Config(&'static str),
    #[error("training diverged")]
    Diverged,
    #[error("weights file: {0}")]
    Io(#[from] std::io::Error),
    #[error("weights file is not valid: {0}")]
    Format(String),
}

/// How to train the classifier.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContingencyConfig {
    pub epochs: usize,
    pub batch_size: usize,
    /// Adam; the paper's rate is 0.01.
    pub adam: AdamConfig,
    pub seed: u64,
    /// Feed the joints μ too (the paper's "optionally mu").
    pub use_mu: bool,
    /// Inputs are standardised by their training standard deviation, but never by less than
    /// this: a joint the training motions hardly move (std 0.0006 rad/s) would otherwise turn
    /// encoder noise (±0.005 rad/s) into inputs of 10 σ and the output into a coin toss.
    /// Default 0.05 (rad/s for velocities; histogram bins have std ≈ 0.1).
    pub min_input_std: f64,
}

impl Default for ContingencyConfig {
    fn default() -> Self {
        Self {
            epochs: 60,
            batch_size: 64,
            adam: AdamConfig::default(),
            seed: 0,
            use_mu: false,
            min_input_std: 0.05,
        }
    }
}

/// Training curve.
#[derive(Debug, Clone, PartialEq)]
pub struct ContingencyReport {
    /// Mean BCE of each epoch (over its minibatches, before their steps).
    pub loss_per_epoch: Vec<f64>,
    pub final_loss: f64,
}

/// The trained classifier.
#[derive(Debug, Clone, PartialEq)]
pub struct ContingencyModel {
    pub use_mu: bool,
    pub input_mean: [f64; NUM_FEATURES],
    pub input_scale: [f64; NUM_FEATURES],
    pub hidden: Dense<NUM_FEATURES, HIDDEN>,
    pub out: Dense<HIDDEN, 1>,
}

impl ContingencyModel {
    fn standardise(&self, f: &Features) -> [f64; NUM_FEATURES] {
        let mut v = f.vector(self.use_mu);
        for ((x, m), s) in v.iter_mut().zip(&self.input_mean).zip(&self.input_scale) {
            *x = (*x - m) / s;
        }
        v
    }

    fn hidden_of(&self, z: &[f64; NUM_FEATURES]) -> [f64; HIDDEN] {
        self.hidden.forward(z).map(f64::tanh)
    }

    /// The logit s; p(contingent) = sigmoid(s).
    pub fn logit(&self, f: &Features) -> f64 {
        self.out.forward(&self.hidden_of(&self.standardise(f)))[0]
    }

    /// p(contingent) (Sec. 2.3.3: the sigmoid of the logistic output).
    pub fn probability(&self, f: &Features) -> f64 {
        sigmoid(self.logit(f))
    }

    /// Mean binary cross-entropy over labelled samples.
    pub fn mean_loss(&self, data: &[(Features, bool)]) -> f64 {
        data.iter()
            .map(|(f, y)| bce(self.logit(f), *y))
            .sum::<f64>()
            / data.len() as f64
    }

    fn accumulate_grad(
        &self,
        z: &[f64; NUM_FEATURES],
        y: bool,
        gh: &mut Dense<NUM_FEATURES, HIDDEN>,
        go: &mut Dense<HIDDEN, 1>,
    ) -> f64 {
        let h = self.hidden_of(z);
        let s = self.out.forward(&h)[0];
        let ds = [sigmoid(s) - f64::from(u8::from(y))];
        Dense::accumulate_grad(&h, &ds, go);
        let mut da = self.out.backward_input(&ds);
        for (a, hv) in da.iter_mut().zip(&h) {
            *a *= tanh_grad_from_output(*hv);
        }
        Dense::accumulate_grad(z, &da, gh);
        bce(s, y)
    }

    /// Mean BCE and its gradient with respect to every parameter.
    pub fn loss_and_grad(
        &self,
        data: &[(Features, bool)],
    ) -> (f64, Dense<NUM_FEATURES, HIDDEN>, Dense<HIDDEN, 1>) {
        let (mut gh, mut go) = (Dense::zeros(), Dense::zeros());
        let mut loss = 0.0;
        for (f, y) in data {
            loss += self.accumulate_grad(&self.standardise(f), *y, &mut gh, &mut go);
        }
        let s = 1.0 / data.len().max(1) as f64;
        gh.scale(s);
        go.scale(s);
        (loss * s, gh, go)
    }

    /// Trains a classifier on `(features, contingent)` samples.
    pub fn train(
        data: &[(Features, bool)],
        config: &ContingencyConfig,
    ) -> Result<(Self, ContingencyReport), ContingencyError> {
        if data.is_empty() {
            return Err(ContingencyError::Empty);
        }
        if data.iter().all(|d| d.1) || data.iter().all(|d| !d.1) {
            return Err(ContingencyError::OneClass);
        }
        if let Some(index) = data.iter().position(|(f, _)| !f.is_finite()) {
            return Err(ContingencyError::NonFinite { index });
        }
        if config.batch_size == 0 {
            return Err(ContingencyError::Config("batch_size must be at least 1"));
        }
        let a = &config.adam;
        let adam_ok = a.lr > 0.0
            && a.lr.is_finite()
            && (0.0..1.0).contains(&a.beta1)
            && (0.0..1.0).contains(&a.beta2)
            && a.eps > 0.0;
        if !adam_ok {
            return Err(ContingencyError::Config(
                "adam needs lr > 0, beta1 and beta2 in [0, 1), eps > 0",
            ));
        }
        let n = data.len() as f64;
        let mut input_mean = [0.0; NUM_FEATURES];
        let mut input_scale = [1.0; NUM_FEATURES];
        for j in 0..NUM_FEATURES {
            let col = || data.iter().map(|(f, _)| f.vector(config.use_mu)[j]);
            let m = col().sum::<f64>() / n;
            let sd = (col().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt();
            input_mean[j] = m;
            input_scale[j] = sd.max(config.min_input_std).max(1e-9);
        }
        let mut rng = Rng::stream(config.seed, "contingency-init");
        let mut model = Self {
            use_mu: config.use_mu,
            input_mean,
            input_scale,
            hidden: Dense::xavier(&mut rng),
            out: Dense::xavier(&mut rng),
        };
        let z: Vec<[f64; NUM_FEATURES]> = data.iter().map(|(f, _)| model.standardise(f)).collect();
        let mut adam = Adam::new(
            config.adam,
            Dense::<NUM_FEATURES, HIDDEN>::NUM_PARAMS + Dense::<HIDDEN, 1>::NUM_PARAMS,
        );
        let mut order: Vec<usize> = (0..data.len()).collect();
        let mut shuffler = Rng::stream(config.seed, "contingency-shuffle");
        let mut loss_per_epoch = Vec::with_capacity(config.epochs);
        for _ in 0..config.epochs {
            shuffle(&mut shuffler, &mut order);
            let mut total = 0.0;
            for batch in order.chunks(config.batch_size) {
                let (mut gh, mut go) = (Dense::zeros(), Dense::zeros());
                for &i in batch {
                    total += model.accumulate_grad(&z[i], data[i].1, &mut gh, &mut go);
                }
                let s = 1.0 / batch.len() as f64;
                gh.scale(s);
                go.scale(s);
                let [p, q] = model.hidden.tensors(&gh);
                let [r, t] = model.out.tensors(&go);
                adam.step([p, q, r, t]);
            }
            loss_per_epoch.push(total / n);
        }
        let final_loss = model.mean_loss(data);
        if !final_loss.is_finite() {
            return Err(ContingencyError::Diverged);
        }
        Ok((
            model,
            ContingencyReport {
                loss_per_epoch,
                final_loss,
            },
        ))
    }

    /// The shipped classifier ([`SHIPPED_JSON`]), the pipeline's default.
    pub fn shipped() -> Result<Self, ContingencyError> {
        Self::load(SHIPPED_JSON.as_bytes())
    }

    /// Writes the weights as JSON.
    pub fn save(&self, out: impl Write) -> Result<(), ContingencyError> {
        let file = File {
            format: FORMAT.into(),
            use_mu: self.use_mu,
            num_features: NUM_FEATURES,
            hidden_units: HIDDEN,
            input_mean: self.input_mean.to_vec(),
            input_scale: self.input_scale.to_vec(),
            w_hidden: self.hidden.w.iter().map(|r| r.to_vec()).collect(),
            b_hidden: self.hidden.b.to_vec(),
            w_out: self.out.w[0].to_vec(),
            b_out: self.out.b[0],
        };
        serde_json::to_writer(out, &file).map_err(|e| ContingencyError::Format(e.to_string()))
    }

    /// Reads weights written by [`Self::save`].
    pub fn load(input: impl Read) -> Result<Self, ContingencyError> {
        let f: File =
            serde_json::from_reader(input).map_err(|e| ContingencyError::Format(e.to_string()))?;
        let bad = |what: &str| ContingencyError::Format(what.to_string());
        if f.format != FORMAT {
            return Err(bad("unknown format tag"));
        }
        if f.num_features != NUM_FEATURES || f.hidden_units != HIDDEN {
            return Err(bad("sizes differ from this build's network"));
        }
        let arr = |v: &[f64], what: &str| -> Result<Vec<f64>, ContingencyError> {
            if v.iter().all(|x| x.is_finite()) {
                Ok(v.to_vec())
            } else {
                Err(bad(what))
            }
        };
        let input_mean: [f64; NUM_FEATURES] = arr(&f.input_mean, "input_mean")?
            .try_into()
            .map_err(|_| bad("input_mean length"))?;
        let input_scale: [f64; NUM_FEATURES] = arr(&f.input_scale, "input_scale")?
            .try_into()
            .map_err(|_| bad("input_scale length"))?;
        if input_scale.iter().any(|s| *s <= 0.0) {
            return Err(bad("input_scale must be positive"));
        }
        if f.w_hidden.len() != HIDDEN {
            return Err(bad("w_hidden rows"));
        }
        let mut hidden = Dense::<NUM_FEATURES, HIDDEN>::zeros();
        for (dst, src) in hidden.w.iter_mut().zip(&f.w_hidden) {
            *dst = arr(src, "w_hidden")?
                .try_into()
                .map_err(|_| bad("w_hidden row length"))?;
        }
        hidden.b = arr(&f.b_hidden, "b_hidden")?
            .try_into()
            .map_err(|_| bad("b_hidden length"))?;
        let w_out: [f64; HIDDEN] = arr(&f.w_out, "w_out")?
            .try_into()
            .map_err(|_| bad("w_out length"))?;
        if !f.b_out.is_finite() {
            return Err(bad("b_out"));
        }
        Ok(Self {
            use_mu: f.use_mu,
            input_mean,
            input_scale,
            hidden,
            out: Dense {
                w: [w_out],
                b: [f.b_out],
            },
        })
    }
}

/// Binary cross-entropy of logit `s` against label `y`: −ln sigmoid(s) or −ln(1 − sigmoid(s)).
pub fn bce(s: f64, y: bool) -> f64 {
    softplus(s) - if y { s } else { 0.0 }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    format: String,
    use_mu: bool,
    num_features: usize,
    hidden_units: usize,
    input_mean: Vec<f64>,
    input_scale: Vec<f64>,
    w_hidden: Vec<Vec<f64>>,
    b_hidden: Vec<f64>,
    w_out: Vec<f64>,
    b_out: f64,
}
