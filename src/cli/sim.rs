//! `selfother sim`: runs a scene with no bus — the arm follows the built-in wave — and writes
//! its frames as PNG, a contact sheet of a few of them, and the per-frame truth as JSON lines.

use anyhow::{bail, Context};
use sim::config::{SceneConfig, SceneKind};
use sim::image::{Encoding, Image};
use sim::world::Sim;
use std::io::Write;
use std::path::PathBuf;

/// Which scene, as `selfother sim` and `selfother actor sim` take it.
#[derive(clap::Args)]
pub struct SceneArgs {
    /// Scene: mirror, robot, human, sync, static, noise or mirror+human [default: mirror].
    #[arg(long)]
    scene: Option<SceneKind>,
    /// Seed of every random draw [default: 0].
    #[arg(long)]
    seed: Option<u64>,
    /// Channel order of the frames: rgb8 or bgr8 [default: rgb8] (PNGs are always RGB).
    #[arg(long)]
    encoding: Option<Encoding>,
    /// A JSON SceneConfig (see --print-config); --scene, --seed and --encoding override it.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
}

/// A JSON SceneConfig file, parsed (not yet checked: overrides may follow).
pub fn read_scene(path: &std::path::Path) -> anyhow::Result<SceneConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

impl SceneArgs {
    /// The scene configuration these arguments give, checked.
    pub fn load(&self) -> anyhow::Result<SceneConfig> {
        let mut c = match &self.config {
            Some(path) => read_scene(path)?,
            None => SceneConfig::new(self.scene.unwrap_or_default(), self.seed.unwrap_or(0)),
        };
        if self.config.is_some() {
            if let Some(scene) = self.scene {
                // Scene-specific defaults (e.g. the noise scene's camera) only come with a fresh config.
                c.scene = scene;
            }
            if let Some(seed) = self.seed {
                c.seed = seed;
            }
        }
        if let Some(e) = self.encoding {
            c.camera.encoding = e;
        }
        c.validate()?;
        Ok(c)
    }
}

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Camera frames to simulate (30 per simulated second).
    #[arg(long, default_value_t = 90)]
    frames: u64,
    /// Write frame_NNNNN.png, contact_sheet.png and truth.jsonl into this directory.
    #[arg(long, value_name = "DIR")]
    write_png: Option<PathBuf>,
    /// Print the resulting configuration as JSON and exit.
    #[arg(long)]
    print_config: bool,
    /// Frames on the contact sheet, evenly spaced.
    #[arg(long, default_value_t = 8)]
    sheet: usize,
    /// Mark the true hand positions on the contact sheet (green: self, red: other).
    #[arg(long)]
    mark_hands: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = a.scene.load()?;
    // Written, not printed: a closed pipe (`| head`) is an error, not a panic.
    let mut stdout = std::io::stdout().lock();
    if a.print_config {
        writeln!(stdout, "{}", serde_json::to_string_pretty(&cfg)?)?;
        return Ok(());
    }
    if a.frames == 0 {
        bail!("--frames must be at least 1");
    }
    let mut sim = Sim::new(cfg.clone())?;
    if let Some(dir) = &a.write_png {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let picks: Vec<u64> = match (a.sheet as u64).clamp(1, a.frames) {
        1 => vec![0],
        n => (0..n).map(|i| i * (a.frames - 1) / (n - 1)).collect(),
    };
    let mut sheet: Vec<Image> = Vec::new();
    let mut truth_file = match &a.write_png {
        Some(dir) => Some(std::io::BufWriter::new(
            std::fs::File::create(dir.join("truth.jsonl")).context("creating truth.jsonl")?,
        )),
        None => None,
    };
    let mut self_visible = 0u64;
    let mut others_visible = 0u64;
    for k in 0..a.frames {
        sim.next_wave_frame();
        let truth = sim.truth();
        self_visible += u64::from(truth.hands.iter().any(|h| h.is_self && h.visible));
        others_visible += u64::from(truth.hands.iter().any(|h| !h.is_self && h.visible));
        if let Some(dir) = &a.write_png {
            sim::png::write(&dir.join(format!("frame_{k:05}.png")), sim.image())?;
            if let Some(f) = truth_file.as_mut() {
                serde_json::to_writer(&mut *f, truth)?;
                f.write_all(b"\n")?;
            }
            if picks.contains(&k) {
                let mut frame = sim.image().clone();
                if a.mark_hands {
                    sim::png::mark_hands(&mut frame, truth);
                }
                sheet.push(frame);
            }
        }
    }
    let stats = sim.robot().stats();
    writeln!(
        stdout,
        "scene {} seed {}: {} frames ({:.2} s simulated); a self hand visible in {}, another \
         agent's hand in {}; mirror draws {}; commands {} applied {} clamped values {} limit stops {}",
        cfg.scene,
        cfg.seed,
        a.frames,
        sim.time(),
        self_visible,
        others_visible,
        sim.scene().attempts,
        stats.commands,
        stats.applied,
        stats.clamped_values,
        stats.limit_stops,
    )?;
    if let Some(dir) = &a.write_png {
        if let Some(f) = truth_file.as_mut() {
            f.flush()?;
        }
        let path = dir.join("contact_sheet.png");
        let columns = sheet.len().min(4);
        sim::png::write(&path, &sim::png::contact_sheet(&sheet, columns, 2))?;
        writeln!(
            stdout,
            "wrote {} frames, {} and truth.jsonl to {}",
            a.frames,
            path.display(),
            dir.display()
        )?;
    }
    Ok(())
}
