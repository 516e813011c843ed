//! What `selfother demo` and `selfother launch --out` leave in their output folder — the
//! figures, `summary.json`, `frames.csv` and `timing.json` — from a collected trace, and the
//! lines they print. All but `timing.json` are the same bytes for the same trial
//! ([`super::summary`]). [`from_log`] rebuilds the trace from a recorded LCM log, so a launched run (the
//! simulator or a real robot) leaves what the demo leaves.

use std::path::{Path, PathBuf};

use actors::edge::sim::SimNodeReport;
use actors::pipeline::TrialOutcome;
use anyhow::Context;
use eventlog::{Item, LogReader};
use lcmtypes::selfother::{ActorStatus, SelfEvidence};
use lcmtypes::Message;

use super::collect::Collector;
use super::plots;
use super::summary::{Summary, Timing};

/// What [`write`] wrote: the summary, the timing and every file.
pub struct Written {
    pub summary: Summary,
    pub timing: Timing,
    pub files: Vec<PathBuf>,
}

/// Writes the figures, `summary.json`, `frames.csv` and `timing.json` of the trial `outcome`
/// ended into `out`.
pub fn write(
    collector: &Collector,
    outcome: &TrialOutcome,
    scene: &str,
    seed: u64,
    out: &Path,
    thresholds: &plots::Thresholds,
) -> anyhow::Result<Written> {
    let trace = collector.trace(scene, seed, outcome);
    let figures = plots::write_all(&trace, out, thresholds)
        .with_context(|| format!("drawing the figures in {}", out.display()))?;
    let summary = Summary::new(
        scene,
        seed,
        outcome,
        trace.training.len(),
        collector.fit_error(),
        &trace.blobs,
        figures
            .iter()
            .map(|f| {
                f.file_name()
                    .expect("a figure's file")
                    .to_string_lossy()
                    .into()
            })
            .collect(),
    );
    let timing = Timing::new(outcome);
    let path = out.join("summary.json");
    let csv = out.join("frames.csv");
    let times = out.join("timing.json");
    let mut files = figures;
    files.extend([path.clone(), csv.clone(), times.clone()]);
    summary.write(&path)?;
    super::csv::write_frames(&trace.frames, &csv)
        .with_context(|| format!("writing {}", csv.display()))?;
    timing.write(&times)?;
    Ok(Written {
        summary,
        timing,
        files,
    })
}

/// The verdict line, the timing line and the files, as the demo prints them.
pub fn print(written: &Written) {
    let Written {
        summary,
        timing,
        files,
    } = written;
    println!(
        "verdict: {}{} — {}",
        summary.verdict,
        summary
            .time_to_decision_s
            .map(|t| format!(" after {t:.1} s"))
            .unwrap_or_default(),
        summary.reason
    );
    println!(
        "{:.1} s of sim time in {:.1} s ({:.1}x real time), {} frames; forward model: {}",
        timing.sim_time_s,
        timing.wall_time_s,
        timing.real_time_factor,
        summary.frames,
        match summary.fit_error_px {
            Some(px) => format!("{} samples, fit error {px:.1} px", summary.training_samples),
            None => "not trained".into(),
        }
    );
    for f in files {
        println!("  {}", f.display());
    }
}

/// A trial rebuilt from a recorded log: the collector fed every event, and the outcome — the
/// last `SELF_EVIDENCE`, the stamps' span, the frames, every actor's last `ACTOR_STATUS`.
/// Damaged stretches of the log are skipped (the reader says so in the counts it returns).
pub fn from_log(log: &Path, wall_s: f64) -> anyhow::Result<(Collector, TrialOutcome)> {
    let mut reader = LogReader::open(log)?;
    let collector = Collector::default();
    let mut tap = collector.tap(|_| {});
    let mut evidence: Option<SelfEvidence> = None;
    let mut statuses: Vec<ActorStatus> = Vec::new();
    let (mut first, mut frames) = (None, 0u64);
    while let Some(item) = reader
        .next_item()
        .with_context(|| format!("reading {}", log.display()))?
    {
        let Item::Event { event, .. } = item else {
            continue;
        };
        let channel: std::sync::Arc<str> = event.channel.as_str().into();
        tap(&channel, &event.data);
        match &*channel {
            actors::channels::SELF_EVIDENCE => {
                if let Ok(e) = SelfEvidence::decode(&event.data) {
                    first.get_or_insert(e.header.utime);
                    evidence = Some(e);
                }
            }
            actors::channels::CAMERA_RGB => frames += 1,
            actors::channels::ACTOR_STATUS => {
                if let Ok(s) = ActorStatus::decode(&event.data) {
                    statuses.retain(|o| o.actor != s.actor);
                    statuses.push(s);
                }
            }
            _ => {}
        }
    }
    let span = match (&evidence, first) {
        (Some(e), Some(t0)) => (e.header.utime - t0) as f64 * 1e-6,
        _ => 0.0,
    };
    let outcome = TrialOutcome {
        evidence,
        sim_time_s: span,
        wall_s,
        sim: SimNodeReport {
            frames,
            ..Default::default()
        },
        statuses,
        bus_delivery_s: None,
    };
    Ok((collector, outcome))
}
