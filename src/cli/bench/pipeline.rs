//! `selfother bench pipeline`: the whole in-process pipeline in lock-step (issue 13's speed
//! goals): sim seconds per wall second of a trial (goal ≥ 30x), frames per second through
//! every actor, the CPU time the trial took (all its threads: it overlaps the simulator's
//! camera with the actors), the in-process bus's share of the trial (the CPU time its
//! publishers spent delivering, [`bus::InprocBus::delivery_time`], over the wall time,
//! goal < 5 %), the process's resident memory sampled along the
//! trial (flat, not growing per frame, goal ≤ 64 MiB) and the paper suite's wall time
//! estimated from the trials run (goal ≤ 3 min with 2 jobs).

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
    /// The simulated camera's latency, frames (`camera.latency_frames`): with 1 or more the
    /// camera draws the next frame while the actors work on the last (default: the scenes', 0;
    /// at most 30).
    #[arg(long, value_name = "FRAMES",
          value_parser = clap::value_parser!(u32).range(0..=i64::from(sim::config::MAX_LATENCY_FRAMES)))]
    camera_latency: Option<u32>,
    /// Let the kernel place the trial's threads anywhere, instead of on the CPU the bench
    /// started on (a lock-step trial's threads take turns: on one CPU they hand over without
    /// waking another; `experiment` does the same unless told `--no-pin`).
    #[arg(long)]
    no_pin: bool,
}

/// CPU time of this process, every thread's, living or ended, s (`/proc/self/stat`: utime
/// and stime, in clock ticks of 10 ms).
fn process_cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // The fields after the command name (which is in parentheses and may hold spaces).
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map_or("", |(_, rest)| rest)
        .split_whitespace()
        .collect();
    let ticks = |i: usize| fields.get(i).and_then(|v| v.parse::<f64>().ok());
    match (ticks(11), ticks(12)) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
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
    /// CPU time of the trial, every thread, s.
    cpu_s: f64,
    /// CPU time spent delivering on the bus, s.
    bus_s: f64,
    verdict: &'static str,
    /// RSS at 25 %, 50 %, 75 % and the end of the trial's frames, MiB.
    rss: Vec<f64>,
    peak: f64,
}

fn measure(
    scene: SceneKind,
    seed: u64,
    contingency: &ContingencyModel,
    camera_latency: Option<u32>,
    cpu: Option<usize>,
) -> anyhow::Result<Measured> {
    let mut config = SceneConfig::new(scene, seed);
    if let Some(frames) = camera_latency {
        config.camera.latency_frames = frames;
    }
    config.validate()?;
    let spec = TrialSpec {
        account_bus: true,
        cpu,
        ..TrialSpec::new(config, seed, contingency.clone())
    };
    let samples = Arc::new(Mutex::new(Vec::new()));
    let tap = {
        let samples = Arc::clone(&samples);
        // Resident memory once a second of frames.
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
    let cpu_before = process_cpu_s();
    let out = run_trial(&spec, Some(tap))?;
    let cpu_s = process_cpu_s() - cpu_before;
    let bus_s = out.bus_delivery_s.unwrap_or(f64::NAN);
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
        cpu_s,
        bus_s,
        verdict: Verdict::name_of(out.verdict()),
        rss: vec![pick(0.25), pick(0.5), pick(0.75), pick(1.0)],
        peak: memory_mib().1,
    })
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let contingency = super::super::config::load_contingency(None)?;
    let scenes = [SceneKind::Mirror, SceneKind::Robot, SceneKind::Human];
    println!(
        "| trial (lock-step, in-process) | verdict   | sim s | wall s | x real time (goal ≥ 30) | frames/s | CPU s | bus % of wall (goal < 5) | RSS MiB at 25/50/75/100 % | peak MiB (goal ≤ 64) |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---|---:|");
    let mut wall_per_scene = Vec::new();
    let mut cpu_per_scene = Vec::new();
    let cpu = (!a.no_pin).then(actors::cpu::current).flatten();
    for scene in scenes {
        let (mut walls, mut cpus) = (Vec::new(), Vec::new());
        for seed in 1..=a.trials.max(1) {
            let m = measure(scene, seed, &contingency, a.camera_latency, cpu)?;
            println!(
                "| {} seed {seed} | {} | {:.1} | {:.2} | {:.1}x | {:.0} | {:.2} | {:.1} | {} | {:.0} |",
                m.scene,
                m.verdict,
                m.sim_s,
                m.wall_s,
                m.sim_s / m.wall_s.max(1e-9),
                m.frames as f64 / m.wall_s.max(1e-9),
                m.cpu_s,
                100.0 * m.bus_s / m.wall_s.max(1e-9),
                m.rss
                    .iter()
                    .map(|r| format!("{r:.0}"))
                    .collect::<Vec<_>>()
                    .join(" / "),
                m.peak
            );
            walls.push(m.wall_s);
            cpus.push(m.cpu_s);
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        wall_per_scene.push(mean(&walls));
        cpu_per_scene.push(mean(&cpus));
    }
    // The paper suite: 100 mirror, 100 robot, 100 human, 10 sync (~ mirror), 10 static (~ robot),
    // 20 mirror+human (~ mirror). `jobs` trials side by side take no less than their wall time
    // over `jobs`, nor than their CPU time over the cores.
    let suite = |v: &[f64]| 130.0 * v[0] + 110.0 * v[1] + 100.0 * v[2];
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let jobs = a.jobs.max(1) as f64;
    let minutes =
        (suite(&wall_per_scene) / jobs).max(suite(&cpu_per_scene) / cores.min(jobs)) / 60.0;
    println!(
        "paper suite (340 trials) estimated from these means with {} jobs on {cores} cores: \
         {minutes:.1} min (goal ≤ 3 min; measure it with `selfother experiment --suite paper \
         --jobs {}`)",
        a.jobs, a.jobs
    );
    Ok(())
}
