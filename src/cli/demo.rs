//! `selfother demo`: one trial, every actor in this process on the in-process bus, the
//! simulator in lock-step; a live progress line, then the verdict, the figures,
//! `summary.json`, `frames.csv` and `timing.json` in `--out`.
//!
//! The README's figures are `docs/demo/`, made by `cargo run --release -- demo --out
//! docs/demo` with every other argument at its default; `tests/demo_cli.rs` checks that the
//! committed files are what that command writes now (all but `timing.json`, the wall clock).

use std::path::{Path, PathBuf};
use std::time::Duration;

use actors::pipeline::{run_trial, TrialSpec};
use anyhow::Context;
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
    /// The scene from a JSON SceneConfig (as `selfother sim --print-config` prints):
    /// its kind, seed and every parameter (a mirror's distance, the camera's noise, the other
    /// robot's copy delay …). `--seed` then seeds only the trial (the goal schedule and the
    /// forward model).
    #[arg(long, value_name = "FILE", conflicts_with = "scene")]
    scene_config: Option<PathBuf>,
    /// Where the figures, summary.json, frames.csv and timing.json go.
    #[arg(long, default_value = "out/demo")]
    out: PathBuf,
    #[command(flatten)]
    algorithms: super::config::AlgorithmArgs,
    /// Give up after this many sim seconds (undecided).
    #[arg(long, default_value_t = 60.0)]
    max_duration: f64,
    /// Keep watching this many sim seconds after the verdict: each moving blob's own
    /// evidence goes on (with two agents in view, which one is me), and the figures show it.
    #[arg(long, default_value_t = 5.0)]
    tail: f64,
    /// The bus the actors talk on: `inproc` (in this process only) or an LCM URL such as
    /// `udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304` to watch or record the trial
    /// from outside (needs --features lcm).
    #[arg(long, default_value = "inproc")]
    bus: String,
}

/// A scene configuration file, checked.
fn read_scene(path: &Path) -> anyhow::Result<SceneConfig> {
    let c = super::sim::read_scene(path)?;
    c.validate()
        .with_context(|| format!("checking {}", path.display()))?;
    Ok(c)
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
    anyhow::ensure!(
        a.tail.is_finite() && a.tail >= 0.0,
        "--tail must be a number of seconds, 0 or more (got {})",
        a.tail
    );
    let (config, contingency) = a.algorithms.load()?;
    let scene_config = match &a.scene_config {
        Some(path) => read_scene(path)?,
        None => SceneConfig::new(a.scene, a.seed),
    };
    let scene = scene_config.scene.name();
    let mut spec = TrialSpec::new(scene_config, a.seed, contingency);
    spec.settings.config = config;
    spec.max_duration_s = a.max_duration;
    spec.tail_s = a.tail;
    spec.bus = a.bus;
    // Lock-step: the trial's threads take turns, on the CPU the demo started on (on the
    // in-process bus: another bus's threads would not follow).
    spec.cpu = (spec.bus == "inproc").then(actors::cpu::current).flatten();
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
