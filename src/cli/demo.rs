//! `selfother demo`: one trial, every actor in this process on the in-process bus, the
//! simulator in lock-step; a live progress line, then the verdict, the figures,
//! `summary.json`, `frames.csv` and `timing.json` in `--out`.
//!
//! The README's figures are `docs/demo/`, made by `cargo run --release -- demo --out
//! docs/demo` with every other argument at its default; `tests/demo_cli.rs` checks that the
//! committed files are what that command writes now (all but `timing.json`, the wall clock).

use std::path::PathBuf;
use std::time::Duration;

use actors::pipeline::{run_trial, TrialSpec};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sim::{SceneConfig, SceneKind};

use crate::report::collect::{Collector, Progress};
use crate::report::{outputs, plots};

#[derive(clap::Args)]
pub struct Args {
    /// Scene: mirror, robot, human, sync, static, noise or mirror+human.
    #[arg(long, default_value = "mirror")]
    scene: SceneKind,
    /// Seed of the scene (mirror placement, the other agent, noise), the goal schedule and
    /// the forward model's initialisation.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where the figures, summary.json, frames.csv and timing.json go.
    #[arg(long, default_value = "out/demo")]
    out: PathBuf,
    #[command(flatten)]
    algorithms: super::config::AlgorithmArgs,
    /// Give up after this many sim seconds (undecided).
    #[arg(long, default_value_t = 60.0)]
    max_duration: f64,
    /// The bus the actors talk on: `inproc` (in this process only) or an LCM URL such as
    /// `udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304` to watch or record the trial
    /// from outside (needs --features lcm).
    #[arg(long, default_value = "inproc")]
    bus: String,
}

/// The progress line's text.
pub fn progress_text(p: &Progress) -> String {
    format!(
        "t {:5.1} s  frame {:5}  {:<12}  samples {:3}  p_self {:.3}",
        p.t,
        p.frame,
        p.phase.name(),
        p.samples,
        p.p_self
    )
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let (config, contingency) = a.algorithms.load()?;
    let mut spec = TrialSpec::new(SceneConfig::new(a.scene, a.seed), a.seed, contingency);
    spec.settings.config = config;
    spec.max_duration_s = a.max_duration;
    spec.tail_s = 1.0;
    spec.bus = a.bus;
    let scene = a.scene.name();
    eprintln!(
        "demo: scene {scene}, seed {}: every actor in this process, the simulator in lock-step",
        a.seed
    );
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    bar.set_style(ProgressStyle::with_template("{spinner} {msg}").expect("template"));
    bar.enable_steady_tick(Duration::from_millis(200));
    let collector = Collector::default();
    let line = bar.clone();
    let outcome = run_trial(
        &spec,
        Some(collector.tap(move |p| line.set_message(progress_text(&p)))),
    )?;
    bar.finish();

    let th = plots::Thresholds::from(&spec.settings.config.evidence);
    let written = outputs::write(&collector, &outcome, scene, a.seed, &a.out, &th)?;
    outputs::print(&written);
    Ok(())
}
