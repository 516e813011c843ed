//! `selfother bench pipeline`: the whole in-process pipeline in lock-step (issue 5's speed
//! goals): sim seconds per wall second of a trial (goal ≥ 30x), frames per second through
//! every actor, the process's resident memory sampled along the trial (flat, not growing
//! per frame), and the paper suite's wall time estimated from the trials run.

use std::sync::{Arc, Mutex};

use actors::contingency::ContingencyModel;
use actors::evidence::Verdict;
use actors::pipeline::{run_trial, TrialSpec};
use sim::{SceneConfig, SceneKind};

#[derive(clap::Args)]
pub struct Args {
    /// Trials per scene.
    #[arg(long, default_value_t = 2)]
    trials: u64,
    /// Trials the suite estimate assumes run at once.
    #[arg(long, default_value_t = 2)]
    jobs: u64,
}

/// Resident and peak resident memory of this process, MiB (Linux `/proc/self/status`).
fn memory_mib() -> (f64, f64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<f64>().ok())
            .map_or(f64::NAN, |kb| kb / 1024.0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

struct Measured {
    scene: &'static str,
    sim_s: f64,
    wall_s: f64,
    frames: u64,
    verdict: &'static str,
    /// RSS at 25 %, 50 %, 75 % and the end of the trial's frames, MiB.
    rss: Vec<f64>,
    peak: f64,
}

fn measure(
    scene: SceneKind,
    seed: u64,
    contingency: &ContingencyModel,
) -> anyhow::Result<Measured> {
    let spec = TrialSpec::new(SceneConfig::new(scene, seed), seed, contingency.clone());
    let samples = Arc::new(Mutex::new(Vec::new()));
    let tap = {
        let samples = Arc::clone(&samples);
        Box::new(move |channel: &Arc<str>, data: &[u8]| {
            if &**channel == actors::channels::SELF_EVIDENCE {
                if let Some((_, seq)) = lcmtypes::peek_header(data) {
                    if seq % 30 == 0 {
                        samples
                            .lock()
                            .unwrap_or_else(|p| p.into_inner())
                            .push(memory_mib().0);
                    }
                }
            }
        })
    };
    let out = run_trial(&spec, Some(tap))?;
    let rss = samples.lock().unwrap_or_else(|p| p.into_inner()).clone();
    let pick = |q: f64| {
        rss.get(((rss.len() as f64 * q) as usize).min(rss.len().saturating_sub(1)))
            .copied()
            .unwrap_or(f64::NAN)
    };
    Ok(Measured {
        scene: scene.name(),
        sim_s: out.sim_time_s,
        wall_s: out.wall_s,
        frames: out.sim.frames,
        verdict: Verdict::name_of(out.verdict()),
        rss: vec![pick(0.25), pick(0.5), pick(0.75), pick(1.0)],
        peak: memory_mib().1,
    })
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let contingency = super::super::config::load_contingency(None)?;
    let scenes = [SceneKind::Mirror, SceneKind::Robot, SceneKind::Human];
    println!(
        "| trial (lock-step, in-process) | verdict   | sim s | wall s | x real time (goal ≥ 30) | frames/s | RSS MiB at 25/50/75/100 % | peak MiB |"
    );
    println!("|---|---|---:|---:|---:|---:|---|---:|");
    let mut wall_per_scene = Vec::new();
    for scene in scenes {
        let mut walls = Vec::new();
        for seed in 1..=a.trials.max(1) {
            let m = measure(scene, seed, &contingency)?;
            println!(
                "| {} seed {seed} | {} | {:.1} | {:.2} | {:.1}x | {:.0} | {} | {:.0} |",
                m.scene,
                m.verdict,
                m.sim_s,
                m.wall_s,
                m.sim_s / m.wall_s.max(1e-9),
                m.frames as f64 / m.wall_s.max(1e-9),
                m.rss
                    .iter()
                    .map(|r| format!("{r:.0}"))
                    .collect::<Vec<_>>()
                    .join(" / "),
                m.peak
            );
            walls.push(m.wall_s);
        }
        wall_per_scene.push(walls.iter().sum::<f64>() / walls.len() as f64);
    }
    // The paper suite: 100 mirror, 100 robot, 100 human, 10 sync (~ mirror), 10 static (~ robot).
    let [mirror, robot, human] = [wall_per_scene[0], wall_per_scene[1], wall_per_scene[2]];
    let suite = 110.0 * mirror + 110.0 * robot + 100.0 * human;
    println!(
        "paper suite (320 trials) estimated from these means with {} jobs: {:.1} min (goal ≤ 10 min; \
         measure it with `selfother experiment --suite paper`)",
        a.jobs,
        suite / a.jobs.max(1) as f64 / 60.0
    );
    Ok(())
}
