//! The shipped classifier, regenerated from a seed (`selfother train-contingency`, Sec. 2.3.3):
//! record the own arm seen directly and the arm moving out of view ([`super::data`]), label,
//! augment, train; score a held-out set recorded with other seeds; and check the result on the
//! pipeline's scenes (mean p(contingent) while the arm moves).
//!
//! Everything is drawn from [`TrainingSetup::seed`]: the same setup gives the same weights, byte
//! for byte (`actors/data/contingency.json` is `TrainingSetup::default()`'s).

use super::data::{
    augment, label, labelled, record, static_scene, Augmentation, DataError, Frame, Kind,
    AWAY_HEAD, OWN_ARM_HEAD,
};
use super::features::Features;
use super::metrics::{accuracy, auc};
use super::model::{ContingencyConfig, ContingencyError, ContingencyModel, ContingencyReport};
use crate::nn::Rng;
use crate::perception::PerceptionParams;
use sim::{SceneConfig, SceneKind};

/// Head poses (pan, tilt, rad) from which the own arm is recorded: the default view and one
/// closer, more from above.
pub const OWN_VIEWS: [[f64; 2]; 2] = [OWN_ARM_HEAD, [-1.2, -0.8]];
/// Head poses looking away from the arm: ahead at the table, to the left, up at the wall and
/// ceiling — whatever perception reports there while the arm moves is not the arm's doing.
pub const AWAY_VIEWS: [[f64; 2]; 3] = [AWAY_HEAD, [0.9, 0.1], [0.0, 0.5]];

/// Why the classifier could not be regenerated.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error(transparent)]
    Data(#[from] DataError),
    #[error(transparent)]
    Model(#[from] ContingencyError),
}

/// How to regenerate the classifier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainingSetup {
    /// Draws the scenes (waves, furniture, noise), the synthetic negatives and the network.
    pub seed: u64,
    /// Camera frames per own-arm recording (one per [`OWN_VIEWS`] entry).
    pub own_frames: usize,
    /// Camera frames per looking-away recording (one per [`AWAY_VIEWS`] entry).
    pub away_frames: usize,
    /// The held-out recordings have this fraction of the training recordings' frames.
    pub held_out_fraction: f64,
    pub augmentation: Augmentation,
    /// The network's training (its `seed` is replaced by [`Self::seed`]).
    pub model: ContingencyConfig,
    /// The perception the histograms come from (the pipeline's).
    pub perception: PerceptionParams,
}

impl Default for TrainingSetup {
    fn default() -> Self {
        Self {
            seed: 1,
            own_frames: 300,
            away_frames: 150,
            held_out_fraction: 0.5,
            augmentation: Augmentation::Dihedral,
            model: ContingencyConfig::default(),
            perception: PerceptionParams::default(),
        }
    }
}

/// Recordings of one data set: own arm and looking away.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recordings {
    pub own: Vec<Vec<Frame>>,
    pub away: Vec<Vec<Frame>>,
}

impl TrainingSetup {
    /// The scene seed of recording `index` of the set `set` ("train" or "held-out").
    fn scene_seed(&self, set: &str, index: u64) -> u64 {
        Rng::indexed(self.seed, set, index).next_u64()
    }

    fn record_set(
        &self,
        set: &str,
        fraction: f64,
        progress: &mut dyn FnMut(&str),
    ) -> Result<Recordings, DataError> {
        let frames = |n: usize| ((n as f64 * fraction).round() as usize).max(2);
        let mut out = Recordings::default();
        let views = OWN_VIEWS
            .iter()
            .map(|h| (true, h))
            .chain(AWAY_VIEWS.iter().map(|h| (false, h)));
        for (k, (own, head)) in views.enumerate() {
            let n = frames(if own {
                self.own_frames
            } else {
                self.away_frames
            });
            let what = if own { "own arm" } else { "looking away" };
            progress(&format!(
                "{set}: recording {what}, head [{:.2}, {:.2}], {n} frames",
                head[0], head[1]
            ));
            let scene = static_scene(self.scene_seed(set, k as u64), *head);
            let rec = record(scene, n, &self.perception)?;
            if own {
                out.own.push(rec);
            } else {
                out.away.push(rec);
            }
        }
        Ok(out)
    }

    /// The training recordings.
    pub fn record_training(&self, progress: &mut dyn FnMut(&str)) -> Result<Recordings, DataError> {
        self.record_set("train", 1.0, progress)
    }

    /// The held-out recordings (other scene seeds).
    pub fn record_held_out(&self, progress: &mut dyn FnMut(&str)) -> Result<Recordings, DataError> {
        self.record_set("held-out", self.held_out_fraction, progress)
    }

    /// Labelled, not yet augmented samples of `recordings`.
    pub fn samples(&self, recordings: &Recordings, set: &str) -> Vec<(Features, Kind)> {
        label(
            &recordings.own,
            &recordings.away,
            self.augmentation,
            Rng::stream(self.seed, set).next_u64(),
        )
    }

    /// Trains on the training recordings: label, augment, fit.
    pub fn train(&self, progress: &mut dyn FnMut(&str)) -> Result<Trained, TrainError> {
        let rec = self.record_training(progress)?;
        let samples = self.samples(&rec, "train");
        let data = labelled(&augment(&samples, self.augmentation));
        progress(&format!(
            "training on {} samples ({} before augmentation)",
            data.len(),
            samples.len()
        ));
        let config = ContingencyConfig {
            seed: self.seed,
            ..self.model
        };
        let (model, loss) = ContingencyModel::train(&data, &config)?;
        Ok(Trained {
            model,
            samples,
            loss,
        })
    }
}

/// A classifier fresh from [`TrainingSetup::train`].
#[derive(Debug, Clone, PartialEq)]
pub struct Trained {
    pub model: ContingencyModel,
    /// Its training samples, before augmentation.
    pub samples: Vec<(Features, Kind)>,
    pub loss: ContingencyReport,
}

/// Samples of one kind and the classifier's verdict on them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KindScore {
    pub kind: Kind,
    pub count: usize,
    /// Mean p(contingent).
    pub mean_p: f64,
    /// Fraction classified right (p > 0.5 exactly for the contingent kind).
    pub accuracy: f64,
}

/// Held-out quality.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldOut {
    pub accuracy: f64,
    pub auc: f64,
    pub per_kind: Vec<KindScore>,
}

/// What regenerating the classifier gave.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingReport {
    /// Training samples per kind, before augmentation.
    pub train_counts: Vec<(Kind, usize)>,
    /// Training samples after augmentation.
    pub augmented: usize,
    pub loss: ContingencyReport,
    pub held_out: HeldOut,
}

fn counts(samples: &[(Features, Kind)]) -> Vec<(Kind, usize)> {
    Kind::ALL
        .iter()
        .map(|&k| (k, samples.iter().filter(|s| s.1 == k).count()))
        .filter(|c| c.1 > 0)
        .collect()
}

/// Scores `model` on labelled samples: accuracy, AUC, and per kind.
pub fn evaluate(model: &ContingencyModel, samples: &[(Features, Kind)]) -> HeldOut {
    let scored: Vec<(f64, bool)> = samples
        .iter()
        .map(|(f, k)| (model.probability(f), k.contingent()))
        .collect();
    let per_kind = counts(samples)
        .into_iter()
        .map(|(kind, count)| {
            let of: Vec<(f64, bool)> = samples
                .iter()
                .zip(&scored)
                .filter(|(s, _)| s.1 == kind)
                .map(|(_, p)| *p)
                .collect();
            KindScore {
                kind,
                count,
                mean_p: of.iter().map(|p| p.0).sum::<f64>() / count as f64,
                accuracy: accuracy(&of),
            }
        })
        .collect();
    HeldOut {
        accuracy: accuracy(&scored),
        auc: auc(&scored),
        per_kind,
    }
}

/// Regenerates the classifier of `setup` and scores it on the held-out recordings.
pub fn train_shipped(
    setup: &TrainingSetup,
    progress: &mut dyn FnMut(&str),
) -> Result<(ContingencyModel, TrainingReport), TrainError> {
    let Trained {
        model,
        samples,
        loss,
    } = setup.train(progress)?;
    let held = setup.record_held_out(progress)?;
    let held_out = evaluate(&model, &setup.samples(&held, "held-out"));
    let report = TrainingReport {
        train_counts: counts(&samples),
        augmented: samples.len() * setup.augmentation.transforms().len(),
        loss,
        held_out,
    };
    Ok((model, report))
}

/// Mean p(contingent) over some frames of a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanP {
    pub mean: f64,
    pub frames: usize,
}

impl MeanP {
    fn of(model: &ContingencyModel, frames: &[Frame], keep: impl Fn(&Frame) -> bool) -> Self {
        let p: Vec<f64> = frames
            .iter()
            .filter(|f| keep(f))
            .map(|f| model.probability(&f.features()))
            .collect();
        Self {
            mean: p.iter().sum::<f64>() / p.len() as f64,
            frames: p.len(),
        }
    }
}

/// The classifier on one of the pipeline's scenes, through our perception.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneScore {
    pub scene: SceneKind,
    /// While our arm moves (the paper's question: is what I see moving my doing?).
    pub moving: MeanP,
    /// While our arm moves and perception reports a moving blob.
    pub moving_detected: MeanP,
    /// While our arm is still.
    pub still: MeanP,
}

/// Runs each scene with each seed for `frames` camera frames (our arm waving) through
/// perception and scores `model` on them. NaN means: no such frames.
pub fn score_scenes(
    model: &ContingencyModel,
    scenes: &[SceneKind],
    seeds: &[u64],
    frames: usize,
    perception: &PerceptionParams,
) -> Result<Vec<SceneScore>, DataError> {
    scenes
        .iter()
        .map(|&scene| {
            let mut all = Vec::new();
            for &seed in seeds {
                all.extend(record(SceneConfig::new(scene, seed), frames, perception)?);
            }
            Ok(SceneScore {
                scene,
                moving: MeanP::of(model, &all, Frame::arm_moves),
                moving_detected: MeanP::of(model, &all, |f| f.arm_moves() && f.detected),
                still: MeanP::of(model, &all, |f| !f.arm_moves()),
            })
        })
        .collect()
}
