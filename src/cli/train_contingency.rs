//! `selfother train-contingency`: regenerates the contingency classifier (Sec. 2.3.3) from a
//! seed — records the own arm seen directly and the arm moving out of view through our
//! perception, labels, augments, trains — prints the data set per kind, the training loss, the
//! held-out accuracy and AUC and the mean p(contingent) on the pipeline's scenes, and writes the
//! weights. With the defaults it rewrites the shipped `actors/data/contingency.json` byte for
//! byte.

use std::io::Write;
use std::path::PathBuf;

use actors::contingency::data::Augmentation;
use actors::contingency::train::{score_scenes, train_shipped, TrainingSetup};
use anyhow::Context;
use sim::SceneKind;

/// Which symmetries of the flow-direction histogram the samples are shown under.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AugmentationArg {
    /// As recorded (the direct view's directions only).
    None,
    /// Also left-right mirrored.
    Flip,
    /// All 20 rotations and reflections of the 10 bins (view-independent; the default).
    Dihedral,
}

impl From<AugmentationArg> for Augmentation {
    fn from(a: AugmentationArg) -> Self {
        match a {
            AugmentationArg::None => Augmentation::None,
            AugmentationArg::Flip => Augmentation::HorizontalFlip,
            AugmentationArg::Dihedral => Augmentation::Dihedral,
        }
    }
}

#[derive(clap::Args)]
pub struct Args {
    /// Seed of the recordings, the synthetic negatives and the network.
    #[arg(long, default_value_t = TrainingSetup::default().seed)]
    seed: u64,
    /// Camera frames per own-arm recording (two head poses).
    #[arg(long, default_value_t = TrainingSetup::default().own_frames)]
    own_frames: usize,
    /// Camera frames per looking-away recording (three head poses).
    #[arg(long, default_value_t = TrainingSetup::default().away_frames)]
    away_frames: usize,
    #[arg(long, value_enum, default_value_t = AugmentationArg::Dihedral)]
    augmentation: AugmentationArg,
    /// A TOML configuration: its [contingency] (training) and [perception] sections are used.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Where to write the weights.
    #[arg(long, default_value = "actors/data/contingency.json")]
    out: PathBuf,
    /// Camera frames per scene and seed of the scene check (0: no check).
    #[arg(long, default_value_t = 90)]
    scene_frames: usize,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let config = super::config::load(a.config.as_deref())?;
    let setup = TrainingSetup {
        seed: a.seed,
        own_frames: a.own_frames,
        away_frames: a.away_frames,
        augmentation: a.augmentation.into(),
        model: config.contingency,
        perception: config.perception,
        ..TrainingSetup::default()
    };
    let (model, report) = train_shipped(&setup, &mut |line| eprintln!("{line}"))?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "training samples per kind (before augmentation):")?;
    for (kind, n) in &report.train_counts {
        writeln!(out, "  {kind:?}: {n}")?;
    }
    writeln!(
        out,
        "after augmentation ({:?}): {}",
        setup.augmentation, report.augmented
    )?;
    let curve: Vec<String> = report
        .loss
        .loss_per_epoch
        .iter()
        .step_by(10)
        .map(|l| format!("{l:.4}"))
        .collect();
    writeln!(
        out,
        "BCE every 10 epochs: {}; final {:.4}",
        curve.join(" "),
        report.loss.final_loss
    )?;
    let h = &report.held_out;
    writeln!(
        out,
        "held-out: accuracy {:.3}, AUC {:.4}",
        h.accuracy, h.auc
    )?;
    for k in &h.per_kind {
        writeln!(
            out,
            "  {:?}: {} samples, accuracy {:.3}, mean p(contingent) {:.3}",
            k.kind, k.count, k.accuracy, k.mean_p
        )?;
    }
    if a.scene_frames > 0 {
        let scenes = [
            SceneKind::Mirror,
            SceneKind::Sync,
            SceneKind::Robot,
            SceneKind::Human,
            SceneKind::Static,
        ];
        let seeds = [a.seed + 10, a.seed + 11];
        eprintln!(
            "scene check: {} frames per scene and seed {seeds:?}",
            a.scene_frames
        );
        let scores = score_scenes(&model, &scenes, &seeds, a.scene_frames, &setup.perception)?;
        writeln!(out, "mean p(contingent) per scene (frames):")?;
        writeln!(
            out,
            "  scene     arm moving      moving+detected  arm still"
        )?;
        for s in scores {
            writeln!(
                out,
                "  {:8}  {:.3} ({:4})    {:.3} ({:4})     {:.3} ({:4})",
                s.scene.name(),
                s.moving.mean,
                s.moving.frames,
                s.moving_detected.mean,
                s.moving_detected.frames,
                s.still.mean,
                s.still.frames
            )?;
        }
    }
    let mut bytes = Vec::new();
    model.save(&mut bytes)?;
    std::fs::write(&a.out, &bytes).with_context(|| format!("writing {}", a.out.display()))?;
    writeln!(out, "wrote {} ({} bytes)", a.out.display(), bytes.len())?;
    Ok(())
}
