//! `summary.json`: one trial's result in numbers.

use std::path::{Path, PathBuf};

use actors::evidence::Verdict;
use actors::pipeline::TrialOutcome;
use serde::Serialize;

/// One actor's counters at the end of the trial.
#[derive(Debug, Serialize)]
pub struct ActorCounters {
    pub actor: String,
    pub messages_in: i64,
    pub messages_out: i64,
    pub decode_errors: i64,
    pub detail: String,
}

/// The trial in numbers.
#[derive(Debug, Serialize)]
pub struct Summary {
    pub scene: String,
    pub seed: u64,
    /// `self`, `other` or `undecided`.
    pub verdict: String,
    /// Sim seconds from the first frame to the verdict; null when undecided.
    pub time_to_decision_s: Option<f64>,
    pub reason: String,
    pub frames: u64,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    /// Sim seconds per wall second.
    pub real_time_factor: f64,
    /// The forward model's training set size (0: it never trained).
    pub training_samples: usize,
    /// Median |s_v − g(q)| over the training set, pixels (×640); null without a model.
    pub fit_error_px: Option<f64>,
    pub plots: Vec<PathBuf>,
    pub actors: Vec<ActorCounters>,
    /// The simulator's counters.
    pub sim: String,
}

impl Summary {
    pub fn new(
        scene: &str,
        seed: u64,
        outcome: &TrialOutcome,
        training_samples: usize,
        fit_error: Option<f64>,
        plots: Vec<PathBuf>,
    ) -> Self {
        Self {
            scene: scene.to_owned(),
            seed,
            verdict: Verdict::name_of(outcome.verdict()).to_owned(),
            time_to_decision_s: outcome.time_to_decision_s(),
            reason: outcome
                .evidence
                .as_ref()
                .map(|e| e.reason.clone())
                .unwrap_or_default(),
            frames: outcome.sim.frames,
            sim_time_s: outcome.sim_time_s,
            wall_time_s: outcome.wall_s,
            real_time_factor: outcome.sim_time_s / outcome.wall_s.max(1e-9),
            training_samples,
            fit_error_px: fit_error.map(|e| e * 640.0),
            plots,
            actors: outcome
                .statuses
                .iter()
                .map(|s| ActorCounters {
                    actor: s.actor.clone(),
                    messages_in: s.messages_in,
                    messages_out: s.messages_out,
                    decode_errors: s.decode_errors,
                    detail: s.detail.clone(),
                })
                .collect(),
            sim: outcome.sim.to_string(),
        }
    }

    /// Writes it as pretty JSON.
    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        use anyhow::Context;
        let text = serde_json::to_string_pretty(self)?;
        std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))
    }
}
