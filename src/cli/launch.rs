//! `selfother launch FILE [--host NAME] [--scene S --seed N --out DIR]`: start the launch
//! file's nodes as child processes and supervise them (see `launch::supervisor`); with
//! `--out`, record the run and leave what `selfother demo` leaves (see `launch::trial`).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context};

use crate::launch::{supervise, trial, LaunchFile, Outcome, Trial};
use crate::report::{outputs, plots};

#[derive(clap::Args)]
pub struct Args {
    /// The launch file (`launch/*.toml`).
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// Start the nodes of this host (without it: the nodes that name no host).
    #[arg(long, conflicts_with = "all_hosts")]
    host: Option<String>,
    /// The bus for every node instead of the file's (e.g. the Zenoh router's address this host
    /// reaches: `zenoh://198.18.0.1:7447`), so one file serves every host.
    #[arg(long, value_name = "URL")]
    bus: Option<String>,
    /// Start every node, whatever its host: the whole system on this machine.
    #[arg(long)]
    all_hosts: bool,
    /// The scene for the simulator edge (`actor sim`, `actor fake-tiago`, `demo`).
    #[arg(long)]
    scene: Option<sim::SceneKind>,
    /// The trial's seed, for the simulator edge and the algorithm actors.
    #[arg(long)]
    seed: Option<u64>,
    /// Record the run to DIR/run.lcm and, when it ends, write the figures, summary.json,
    /// frames.csv and timing.json there, as `selfother demo` does (from the recorded SELF_EVIDENCE and the
    /// actors' messages: it works for a real robot too).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    // With --bus the file's own bus need not be one this binary has.
    let mut file = match a.bus {
        Some(_) => LaunchFile::load_any_bus(&a.file)?,
        None => LaunchFile::load(&a.file)?,
    };
    if let Some(url) = a.bus {
        bus::check_url(&url).with_context(|| format!("--bus {url}"))?;
        file.bus = url;
    }
    let trial = Trial {
        scene: a.scene.map(|s| s.name().to_owned()),
        seed: a.seed,
    };
    file.nodes.iter_mut().for_each(|n| trial.apply(n));
    let log = a.out.as_ref().map(|dir| dir.join("run.lcm"));
    if let (Some(dir), Some(log)) = (&a.out, &log) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let mut recorder = trial::recorder(log);
        recorder.host = a.host.clone();
        // First, so that it hears the run from its start.
        file.nodes.insert(0, recorder);
    }
    let nodes = match a.all_hosts {
        true => file.nodes.iter().collect(),
        false => file.nodes_for(a.host.as_deref()),
    };
    if nodes.is_empty() {
        bail!(
            "{} has no nodes for {}",
            a.file.display(),
            a.host
                .as_deref()
                .map_or("this launch (no --host)".to_owned(), |h| format!(
                    "host '{h}'"
                ))
        );
    }
    let exe = std::env::current_exe().context("finding the selfother binary")?;
    let stop = super::stop_on_signals()?;
    let started = Instant::now();
    let result = match supervise(&file, &nodes, &exe.to_string_lossy(), &stop) {
        Outcome::Finished | Outcome::Stopped => Ok(()),
        Outcome::RequiredEnded { node, status } if status == "exit status: 0" => {
            eprintln!("[launch] required node {node} finished; stopped the others");
            Ok(())
        }
        Outcome::RequiredEnded { node, status } => {
            bail!("required node {node} ended ({status}); stopped the others")
        }
        Outcome::Failed(nodes) => bail!("nodes failed: {}", nodes.join(", ")),
    };
    if let (Some(dir), Some(log)) = (&a.out, &log) {
        let (collector, outcome) = outputs::from_log(log, started.elapsed().as_secs_f64())?;
        let (scene, seed) = trial::scene_and_seed(&file);
        let th = plots::Thresholds::from(&actors::config::Config::default().evidence);
        let written = outputs::write(&collector, &outcome, &scene, seed, dir, &th)?;
        outputs::print(&written);
    }
    result
}
