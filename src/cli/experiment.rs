//! `selfother experiment`: the paper's experiments (Sec. 3.2, Table 1) as many in-process
//! trials, run `--jobs` at a time: the mirror at 10 random placements x 10 trials, another
//! robot, a human, and our extra rows `sync` (a robot copying our arm: the paper's reading
//! expects "self") and `static` (nothing moves: "other"). Prints the table and writes it as
//! JSON, one record per condition.
//!
//! Seeds: a mirror trial at placement p (1..=10) uses scene seed p (the placement, the
//! encoder noise) and trial seed 1000 p + t (the goal schedule's pauses, the forward model's
//! initialisation); every other trial i uses scene and trial seed i. Nothing is picked.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::{mpsc, Arc, Mutex};
use std::time::Instant;

use actors::config::Config;
use actors::contingency::ContingencyModel;
use actors::pipeline::{run_trial, TrialSpec};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use sim::{SceneConfig, SceneKind};

#[derive(clap::Args)]
pub struct Args {
    /// `paper` (mirror 10x10, robot 100, human 100, sync 10, static 10) or `smoke` (a few of
    /// each, for CI).
    #[arg(long, default_value = "paper", value_parser = ["paper", "smoke"])]
    suite: String,
    /// Trials per condition instead of the suite's (the mirror's spread over up to 10
    /// placements).
    #[arg(long)]
    trials: Option<usize>,
    /// Trials run at once [default: the number of CPUs].
    #[arg(long)]
    jobs: Option<usize>,
    /// Also write the table as JSON here.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    #[command(flatten)]
    algorithms: super::config::AlgorithmArgs,
    /// A trial still undecided after this many sim seconds counts as undecided.
    #[arg(long, default_value_t = 60.0)]
    max_duration: f64,
}

/// One condition of the suite.
#[derive(Debug, Clone, Copy)]
struct Condition {
    name: &'static str,
    scene: SceneKind,
    trials: usize,
    expected: &'static str,
}

fn suite(name: &str, trials: Option<usize>) -> Vec<Condition> {
    let n =
        |paper: usize, smoke: usize| trials.unwrap_or(if name == "smoke" { smoke } else { paper });
    let c = |name, scene, trials, expected| Condition {
        name,
        scene,
        trials,
        expected,
    };
    vec![
        c("mirror", SceneKind::Mirror, n(100, 2), "self"),
        c("robot", SceneKind::Robot, n(100, 2), "other"),
        c("human", SceneKind::Human, n(100, 2), "other"),
        c("sync", SceneKind::Sync, n(10, 1), "self"),
        c("static", SceneKind::Static, n(10, 1), "other"),
    ]
}

/// One trial to run.
#[derive(Debug, Clone)]
struct Job {
    condition: usize,
    scene_seed: u64,
    seed: u64,
}

fn jobs(conditions: &[Condition]) -> Vec<Job> {
    let mut out = Vec::new();
    for (ci, c) in conditions.iter().enumerate() {
        if c.scene == SceneKind::Mirror {
            let placements = c.trials.clamp(1, 10);
            for i in 0..c.trials {
                let (p, t) = ((i % placements) as u64 + 1, (i / placements) as u64);
                out.push(Job {
                    condition: ci,
                    scene_seed: p,
                    seed: 1000 * p + t,
                });
            }
        } else {
            out.extend((1..=c.trials as u64).map(|i| Job {
                condition: ci,
                scene_seed: i,
                seed: i,
            }));
        }
    }
    out
}

/// A trial's result.
#[derive(Debug, Clone, Serialize)]
struct TrialResult {
    scene_seed: u64,
    seed: u64,
    verdict: &'static str,
    time_to_decision_s: Option<f64>,
    reason: String,
    wall_s: f64,
    sim_s: f64,
}

/// One row of the table.
#[derive(Debug, Serialize)]
pub struct Row {
    pub condition: String,
    pub expected: String,
    pub trials: usize,
    #[serde(rename = "self")]
    pub self_: usize,
    pub other: usize,
    pub undecided: usize,
    /// Trials with the expected verdict / trials, 0..1.
    pub accuracy: f64,
    /// Over decided trials, sim seconds; null when none decided.
    pub median_time_to_decision_s: Option<f64>,
    pub p90_time_to_decision_s: Option<f64>,
    /// Wall seconds per trial, mean.
    pub mean_wall_s: f64,
    pub failures: Vec<String>,
}

/// The q-quantile (nearest rank) of sorted values.
fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    Some(sorted[rank - 1])
}

fn row(c: &Condition, results: &[TrialResult]) -> Row {
    let count = |v: &str| results.iter().filter(|r| r.verdict == v).count();
    let mut ttd: Vec<f64> = results
        .iter()
        .filter_map(|r| r.time_to_decision_s)
        .collect();
    ttd.sort_by(f64::total_cmp);
    let n = results.len();
    Row {
        condition: c.name.to_owned(),
        expected: c.expected.to_owned(),
        trials: n,
        self_: count("self"),
        other: count("other"),
        undecided: count("undecided"),
        accuracy: if n == 0 {
            0.0
        } else {
            count(c.expected) as f64 / n as f64
        },
        median_time_to_decision_s: quantile(&ttd, 0.5),
        p90_time_to_decision_s: quantile(&ttd, 0.9),
        mean_wall_s: results.iter().map(|r| r.wall_s).sum::<f64>() / n.max(1) as f64,
        failures: results
            .iter()
            .filter(|r| r.verdict != c.expected)
            .map(|r| {
                format!(
                    "scene seed {} seed {}: {} ({})",
                    r.scene_seed, r.seed, r.verdict, r.reason
                )
            })
            .collect(),
    }
}

/// The table as text.
pub fn table(rows: &[Row]) -> String {
    let secs = |v: Option<f64>| v.map_or("-".to_owned(), |s| format!("{s:.1}"));
    let mut out = format!(
        "{:<10} {:>8} {:>6} {:>6} {:>10} {:>9} {:>12} {:>9} {:>8}\n",
        "condition",
        "expected",
        "trials",
        "self",
        "other",
        "undecided",
        "accuracy",
        "median s",
        "p90 s"
    );
    for r in rows {
        out.push_str(&format!(
            "{:<10} {:>8} {:>6} {:>6} {:>10} {:>9} {:>11.1}% {:>9} {:>8}\n",
            r.condition,
            r.expected,
            r.trials,
            r.self_,
            r.other,
            r.undecided,
            100.0 * r.accuracy,
            secs(r.median_time_to_decision_s),
            secs(r.p90_time_to_decision_s)
        ));
    }
    out
}

fn run_one(
    job: &Job,
    c: &Condition,
    config: &Config,
    contingency: &ContingencyModel,
    max_duration: f64,
) -> anyhow::Result<TrialResult> {
    let mut spec = TrialSpec::new(
        SceneConfig::new(c.scene, job.scene_seed),
        job.seed,
        contingency.clone(),
    );
    spec.settings.config = config.clone();
    spec.max_duration_s = max_duration;
    let out = run_trial(&spec, None)
        .with_context(|| format!("{} trial, scene seed {}", c.name, job.scene_seed))?;
    Ok(TrialResult {
        scene_seed: job.scene_seed,
        seed: job.seed,
        verdict: out.verdict(),
        time_to_decision_s: out.time_to_decision_s(),
        reason: out.evidence.map(|e| e.reason).unwrap_or_default(),
        wall_s: out.wall_s,
        sim_s: out.sim_time_s,
    })
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let (config, contingency) = a.algorithms.load()?;
    let conditions = suite(&a.suite, a.trials);
    let all = jobs(&conditions);
    let jobs_n = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, all.len().max(1));
    eprintln!(
        "experiment: suite {}, {} trials, {jobs_n} at a time",
        a.suite,
        all.len()
    );
    let bar = ProgressBar::with_draw_target(Some(all.len() as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} trials, {elapsed} elapsed, eta {eta} {msg}",
        )
        .expect("template"),
    );
    let started = Instant::now();
    let queue = Arc::new(Mutex::new(all.into_iter().collect::<VecDeque<_>>()));
    let (tx, rx) = mpsc::channel();
    let workers: Vec<_> = (0..jobs_n)
        .map(|_| {
            let (queue, tx) = (Arc::clone(&queue), tx.clone());
            let (config, contingency, conditions) =
                (config.clone(), contingency.clone(), conditions.clone());
            std::thread::spawn(move || loop {
                let Some(job) = queue.lock().unwrap_or_else(|p| p.into_inner()).pop_front() else {
                    return;
                };
                let c = &conditions[job.condition];
                let r = run_one(&job, c, &config, &contingency, a.max_duration);
                if tx.send((job.condition, r)).is_err() {
                    return;
                }
            })
        })
        .collect();
    drop(tx);
    let mut results: Vec<Vec<TrialResult>> = vec![Vec::new(); conditions.len()];
    for (ci, r) in rx {
        let r = r?;
        bar.set_message(format!("last: {} {}", conditions[ci].name, r.verdict));
        bar.inc(1);
        results[ci].push(r);
    }
    for w in workers {
        let _ = w.join();
    }
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let rows: Vec<Row> = conditions
        .iter()
        .zip(&mut results)
        .map(|(c, r)| {
            r.sort_by_key(|t| (t.scene_seed, t.seed));
            row(c, r)
        })
        .collect();
    print!("{}", table(&rows));
    let trials: usize = rows.iter().map(|r| r.trials).sum();
    let sim: f64 = results.iter().flatten().map(|r| r.sim_s).sum();
    println!(
        "{trials} trials, {sim:.0} s of sim time in {wall:.0} s wall with {jobs_n} jobs ({:.1}x real time overall)",
        sim / wall.max(1e-9)
    );
    for r in &rows {
        for f in r.failures.iter().take(5) {
            println!("  {} not {}: {f}", r.condition, r.expected);
        }
    }
    if let Some(path) = &a.json {
        let text = serde_json::to_string_pretty(&rows)?;
        std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirror_trials_spread_over_ten_placements() {
        let c = suite("paper", None);
        let j = jobs(&c);
        assert_eq!(j.len(), 100 + 100 + 100 + 10 + 10);
        let mirror: Vec<_> = j.iter().filter(|j| j.condition == 0).collect();
        let mut placements: Vec<u64> = mirror.iter().map(|j| j.scene_seed).collect();
        placements.sort();
        placements.dedup();
        assert_eq!(placements, (1..=10).collect::<Vec<_>>());
        let mut seeds: Vec<u64> = mirror.iter().map(|j| j.seed).collect();
        seeds.sort();
        seeds.dedup();
        assert_eq!(seeds.len(), 100, "every mirror trial has its own seed");
    }

    #[test]
    fn rows_count_and_rank() {
        let c = suite("smoke", Some(4))[0];
        let r = |verdict, t| TrialResult {
            scene_seed: 1,
            seed: 1,
            verdict,
            time_to_decision_s: t,
            reason: String::new(),
            wall_s: 1.0,
            sim_s: 10.0,
        };
        let results = [
            r("self", Some(10.0)),
            r("self", Some(12.0)),
            r("other", Some(20.0)),
            r("undecided", None),
        ];
        let row = row(&c, &results);
        assert_eq!((row.self_, row.other, row.undecided), (2, 1, 1));
        assert_eq!(row.accuracy, 0.5);
        assert_eq!(row.median_time_to_decision_s, Some(12.0));
        assert_eq!(row.p90_time_to_decision_s, Some(20.0));
        assert_eq!(row.failures.len(), 2);
        let json = serde_json::to_value(&row).unwrap();
        for key in [
            "condition",
            "trials",
            "self",
            "other",
            "undecided",
            "accuracy",
        ] {
            assert!(json.get(key).is_some(), "{key} in {json}");
        }
    }
}
