//! Training of the MDN (Sec. 2.3.2, Sec. 3): inputs standardised with the training set's mean
//! and standard deviation, minibatch Adam on the mean NLL, seeded initialisation and shuffles.

use super::error::MdnError;
use super::network::{log_sigma_row, mean_row, Mdn, Minibatch, HIDDEN, INPUTS, OUTPUTS, OUT_ROWS};
use crate::nn::init::shuffle;
use crate::nn::{Adam, AdamConfig, Dense, Rng};
use crate::robust::median;
use serde::{Deserialize, Serialize};

/// How to train the MDN.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MdnConfig {
    /// Passes over the training set (Sec. 3: 1000).
    pub epochs: usize,
    /// Minibatch size (Sec. 3: 200).
    pub batch_size: usize,
    /// Adam's parameters. The paper does not give the MDN's rate; 0.001 (Kingma & Ba's
    /// default) converges within the paper's 400 epochs on 200 mirror samples, 0.01 oscillates
    /// once the kernels are sharp.
    pub adam: AdamConfig,
    /// Seeds the initial weights and the shuffles.
    pub seed: u64,
    /// A joint whose training standard deviation is below this (rad) is not scaled (scale 1).
    /// Default 0.05 (3°): a joint the waving hardly moves varies in the samples by its encoder
    /// noise only (std 0.002–0.005 rad); scaled up to unit variance, that noise becomes an
    /// input the network memorises the samples by, and g(μ) is wild between them.
    pub min_input_std: f64,
    /// Return the parameters of the epoch with the lowest mean NLL instead of the last ones
    /// (with one minibatch per epoch that NLL is the whole set's, before the epoch's step), so
    /// a late Adam overshoot on sharp kernels cannot spoil the model.
    pub keep_best: bool,
}

impl Default for MdnConfig {
    fn default() -> Self {
        Self {
            epochs: 1000,
            batch_size: 200,
            adam: AdamConfig {
                lr: 0.001,
                ..AdamConfig::default()
            },
            seed: 0,
            min_input_std: 0.05,
            keep_best: true,
        }
    }
}

/// What happened during training.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainReport {
    /// Mean training NLL of each epoch (over its minibatches, before their steps).
    pub nll_per_epoch: Vec<f64>,
    /// Mean NLL over the whole training set of the model returned.
    pub final_nll: f64,
}

/// The fit error of Sec. 3 (Fig. 4): the median distance |s_v − g(q)| between each training
/// sample's hand and the model's prediction for its joints, normalised image units (×640 for
/// pixels across). The median, not the mean: when perception's largest blob alternates between
/// two views of the arm (the hand in the mirror, the forearm at the image's edge), g — the most
/// probable kernel's mean — follows one of them and the mean would count the other against a
/// model that fits both. NaN for an empty set.
pub fn fit_error(mdn: &Mdn, inputs: &[[f64; INPUTS]], targets: &[[f64; OUTPUTS]]) -> f64 {
    let mut errors: Vec<f64> = inputs
        .iter()
        .zip(targets)
        .map(|(x, y)| {
            let (g, _, _) = mdn.g(x);
            (y[0] - g[0]).hypot(y[1] - g[1])
        })
        .collect();
    median(&mut errors).unwrap_or(f64::NAN)
}

/// Trains an MDN on `inputs` (joints μ) -> `targets` (normalised image positions).
pub fn fit(
    inputs: &[[f64; INPUTS]],
    targets: &[[f64; OUTPUTS]],
    config: &MdnConfig,
) -> Result<(Mdn, TrainReport), MdnError> {
    check(inputs, targets, config)?;
    let mut mdn = init(inputs, targets, config);
    let z: Vec<[f64; INPUTS]> = inputs.iter().map(|x| mdn.standardise(x)).collect();
    let mut adam = Adam::new(
        config.adam,
        Dense::<INPUTS, HIDDEN>::NUM_PARAMS + Dense::<HIDDEN, OUT_ROWS>::NUM_PARAMS,
    );
    let mut rng = Rng::stream(config.seed, "mdn-shuffle");
    let mut order: Vec<usize> = (0..inputs.len()).collect();
    let mut nll_per_epoch = Vec::with_capacity(config.epochs);
    let mut best: Option<(f64, Mdn)> = None;
    for epoch in 0..config.epochs {
        shuffle(&mut rng, &mut order);
        let before = config.keep_best.then(|| mdn.clone());
        let mut total = 0.0;
        for batch in order.chunks(config.batch_size) {
            let mut gh = Dense::zeros();
            let mut go = Dense::zeros();
            let b = Minibatch {
                z: &z,
                y: targets,
                batch,
            };
            total += mdn.accumulate_batch(b, &mut gh, &mut go);
            let s = 1.0 / batch.len() as f64;
            gh.scale(s);
            go.scale(s);
            let [a, b] = mdn.hidden.tensors(&gh);
            let [c, d] = mdn.out.tensors(&go);
            adam.step([a, b, c, d]);
        }
        let mean = total / inputs.len() as f64;
        if !mean.is_finite() {
            return Err(MdnError::Diverged { epoch });
        }
        nll_per_epoch.push(mean);
        if let Some(before) = before {
            if best.as_ref().map_or(true, |(b, _)| mean < *b) {
                best = Some((mean, before));
            }
        }
    }
    let mut final_nll = mdn.mean_nll(inputs, targets);
    if let Some((_, b)) = best {
        let nll = b.mean_nll(inputs, targets);
        if nll < final_nll || !final_nll.is_finite() {
            (mdn, final_nll) = (b, nll);
        }
    }
    if !final_nll.is_finite() || !mdn.hidden.is_finite() || !mdn.out.is_finite() {
        return Err(MdnError::Diverged {
            epoch: config.epochs,
        });
    }
    Ok((
        mdn,
        TrainReport {
            nll_per_epoch,
            final_nll,
        },
    ))
}

fn check(
    inputs: &[[f64; INPUTS]],
    targets: &[[f64; OUTPUTS]],
    config: &MdnConfig,
) -> Result<(), MdnError> {
    if inputs.is_empty() {
        return Err(MdnError::Empty);
    }
    if inputs.len() != targets.len() {
        return Err(MdnError::LengthMismatch {
            inputs: inputs.len(),
            targets: targets.len(),
        });
    }
    if let Some(index) = inputs
        .iter()
        .zip(targets)
        .position(|(x, y)| !x.iter().chain(y).all(|v| v.is_finite()))
    {
        return Err(MdnError::NonFinite { index });
    }
    if config.batch_size == 0 {
        return Err(MdnError::Config("batch_size must be at least 1"));
    }
    let a = &config.adam;
    if !(a.lr > 0.0 && a.lr.is_finite()) {
        return Err(MdnError::Config("adam.lr must be positive"));
    }
    if !((0.0..1.0).contains(&a.beta1) && (0.0..1.0).contains(&a.beta2)) {
        return Err(MdnError::Config("adam.beta1 and beta2 must be in [0, 1)"));
    }
    if !(a.eps > 0.0 && a.eps.is_finite()) {
        return Err(MdnError::Config("adam.eps must be positive"));
    }
    if !(config.min_input_std >= 0.0 && config.min_input_std.is_finite()) {
        return Err(MdnError::Config("min_input_std must be non-negative"));
    }
    Ok(())
}

/// The initial network: input mean and scale from the data; Xavier weights (output weights
/// scaled by 0.1 so every kernel starts near the targets' mean); mean biases at the targets'
/// mean, ln σ biases at the ln of their spread, equal mixing logits.
fn init(inputs: &[[f64; INPUTS]], targets: &[[f64; OUTPUTS]], config: &MdnConfig) -> Mdn {
    let n = inputs.len() as f64;
    let mut input_mean = [0.0; INPUTS];
    let mut input_scale = [1.0; INPUTS];
    for j in 0..INPUTS {
        let m = inputs.iter().map(|x| x[j]).sum::<f64>() / n;
        let var = inputs.iter().map(|x| (x[j] - m).powi(2)).sum::<f64>() / n;
        input_mean[j] = m;
        if var.sqrt() >= config.min_input_std && var > 0.0 {
            input_scale[j] = var.sqrt();
        }
    }
    let mut tmean = [0.0; OUTPUTS];
    for (d, t) in tmean.iter_mut().enumerate() {
        *t = targets.iter().map(|y| y[d]).sum::<f64>() / n;
    }
    let spread = (targets
        .iter()
        .map(|y| (0..OUTPUTS).map(|d| (y[d] - tmean[d]).powi(2)).sum::<f64>())
        .sum::<f64>()
        / (n * OUTPUTS as f64))
        .sqrt()
        .max(1e-3);
    let mut rng = Rng::stream(config.seed, "mdn-init");
    let hidden = Dense::xavier(&mut rng);
    let mut out = Dense::<HIDDEN, OUT_ROWS>::xavier(&mut rng);
    for row in &mut out.w {
        for w in row {
            *w *= 0.1;
        }
    }
    for k in 0..super::KERNELS {
        for (d, t) in tmean.iter().enumerate() {
            out.b[mean_row(k, d)] = *t;
        }
        out.b[log_sigma_row(k)] = spread.ln();
    }
    Mdn {
        hidden,
        out,
        input_mean,
        input_scale,
    }
}
