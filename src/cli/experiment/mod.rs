//! `selfother experiment`: the paper's experiments (Sec. 3.2, Table 1) as many in-process
//! trials, run `--jobs` at a time: the mirror at 10 random placements x 10 trials, another
//! robot, a human, and our extra rows `sync` (a robot copying our arm: the paper's reading
//! expects "self") and `static` (nothing moves: "other"). Prints the table, each condition's
//! trials by reason, and writes it as JSON, one record per condition and split, every trial
//! in it; with `--plots`, the figures (the decision times per condition; the robustness
//! suite's curves). A trial that cannot run (its scene cannot be built) is recorded as an
//! error in its row; the others go on.
//!
//! [`suite`]: the conditions and their seeds (the `dev` and `test` splits); [`robustness`]:
//! the robustness sweeps; [`table`]: rows, reasons, the table.

pub mod robustness;
pub mod suite;
pub mod table;

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::{mpsc, Arc, Mutex};
use std::time::Instant;

use actors::config::Config;
use actors::contingency::ContingencyModel;
use actors::pipeline::{run_trial, TrialSpec};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use actors::channels::{CONTINGENCY, SIM_TRUTH};
use lcmtypes::selfother::{Contingency, SimTruth};
use lcmtypes::Message;

use crate::report::truth::BlobTruth;
use suite::{Condition, Job, Split, NAMING_TAIL_S};
use table::{Row, SelfBlob, TrialResult};

/// Which seeds to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Splits {
    Dev,
    Test,
    /// `test`, then `dev` beside it.
    Both,
}

impl Splits {
    fn list(self) -> Vec<Split> {
        match self {
            Splits::Dev => vec![Split::Dev],
            Splits::Test => vec![Split::Test],
            Splits::Both => vec![Split::Test, Split::Dev],
        }
    }
}

#[derive(clap::Args)]
pub struct Args {
    /// `paper` (mirror 10x10, robot 100, human 100, sync 10, static 10, mirror+human 20:
    /// two agents at once, which blob is me?), `smoke` (a few of
    /// each, for CI) or `robustness` (sweeps of one scene parameter each, 10 trials per
    /// value: `delay` of a robot copying our arm 0–1000 ms, `mirror-distance`, `mirror-yaw`,
    /// `image-noise`, `frame-drop`, `joint-noise`; see --sweep).
    #[arg(long, default_value = "paper", value_parser = ["paper", "smoke", "robustness"])]
    suite: String,
    /// Robustness suite only: run just this sweep (repeat for more) [default: all].
    #[arg(long, value_name = "NAME", value_parser = robustness::NAMES)]
    sweep: Vec<String>,
    /// Seeds: `dev` (what defaults may be tuned on), `test` (held out: what the README
    /// reports) or `both`.
    #[arg(long, value_enum, default_value = "test")]
    split: Splits,
    /// Trials per condition (robustness: per value) instead of the suite's (the mirror's
    /// spread over up to 10 placements).
    #[arg(long)]
    trials: Option<usize>,
    /// Trials run at once [default: the number of CPUs].
    #[arg(long)]
    jobs: Option<usize>,
    /// Also write the table as JSON here: a record per condition (robustness: per sweep and
    /// value: `condition` is the sweep, `parameter` and `value` the value) and split, each
    /// with every trial (`results`; a trial that could not run has its `error`).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write the figures into this directory (created if missing): `decision_times.png` (the
    /// paper and smoke suites: the time to decision per condition, its ECDF and every trial)
    /// or `sweep_NAME.png` per sweep (robustness: p(self) and the decision times against
    /// the swept value, every trial a point).
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    #[command(flatten)]
    algorithms: super::config::AlgorithmArgs,
    /// A trial still undecided after this many sim seconds counts as undecided.
    #[arg(long, default_value_t = 60.0)]
    max_duration: f64,
}

/// Runs one trial; one that cannot run (its scene cannot be built, the pipeline fails) is a
/// result with its error.
fn run_one(
    job: &Job,
    c: &Condition,
    config: &Config,
    contingency: &ContingencyModel,
    max_duration: f64,
) -> TrialResult {
    let started = Instant::now();
    let mut spec = TrialSpec::new(
        c.scene_config(job.scene_seed),
        job.seed,
        contingency.clone(),
    );
    spec.settings.config = config.clone();
    spec.max_duration_s = max_duration;
    let mut result = TrialResult {
        scene_seed: job.scene_seed,
        seed: job.seed,
        verdict: None,
        reason: None,
        time_to_decision_s: None,
        wall_s: 0.0,
        sim_s: 0.0,
        p_self: None,
        samples: None,
        self_blob: None,
        error: None,
    };
    let truth = Arc::new(Mutex::new(BlobTruth::default()));
    let tap = c.names_blob.then(|| {
        spec.tail_s = NAMING_TAIL_S;
        truth_tap(Arc::clone(&truth))
    });
    match run_trial(&spec, tap) {
        Ok(out) => {
            if c.names_blob {
                let truth = truth.lock().unwrap_or_else(|p| p.into_inner());
                let id = out.evidence.as_ref().map_or(0, |e| e.self_blob);
                result.self_blob = Some(SelfBlob::of(id, &truth));
            }
            result.verdict = out.verdict();
            result.reason = out.reason();
            result.time_to_decision_s = out.time_to_decision_s();
            result.wall_s = out.wall_s;
            result.sim_s = out.sim_time_s;
            result.p_self = out.evidence.as_ref().map(|e| e.p_self);
            result.samples = out.evidence.as_ref().map(|e| e.samples_collected);
        }
        Err(e) => {
            result.wall_s = started.elapsed().as_secs_f64();
            result.error = Some(e.to_string());
        }
    }
    result
}

/// A bus tap that feeds `truth` the simulator's hands and the tracks.
fn truth_tap(truth: Arc<Mutex<BlobTruth>>) -> bus::BytesHandler {
    Box::new(move |channel: &Arc<str>, data: &[u8]| {
        let mut t = truth.lock().unwrap_or_else(|p| p.into_inner());
        match &**channel {
            SIM_TRUTH => {
                if let Ok(m) = SimTruth::decode(data) {
                    t.sim_truth(&m);
                }
            }
            CONTINGENCY => {
                if let Ok(m) = Contingency::decode(data) {
                    t.contingency(&m);
                }
            }
            _ => {}
        }
    })
}

/// Every trial of `conditions` on each of `splits`, `jobs_n` at a time, with a progress bar;
/// one row per condition and split (split by split, conditions in order), and the wall time.
pub fn run_suite(
    conditions: &[Condition],
    splits: &[Split],
    config: &Config,
    contingency: &ContingencyModel,
    jobs_n: Option<usize>,
    max_duration: f64,
) -> anyhow::Result<(Vec<Row>, f64)> {
    let groups: Vec<(Split, usize)> = splits
        .iter()
        .flat_map(|&s| (0..conditions.len()).map(move |c| (s, c)))
        .collect();
    let all: Vec<(usize, Job)> = splits
        .iter()
        .enumerate()
        .flat_map(|(si, &s)| {
            suite::jobs(conditions, s)
                .into_iter()
                .map(move |j| (si * conditions.len() + j.condition, j))
        })
        .collect();
    let jobs_n = jobs_n
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, all.len().max(1));
    eprintln!(
        "experiment: {} trials on {}, {jobs_n} at a time",
        all.len(),
        splits
            .iter()
            .map(|s| s.name())
            .collect::<Vec<_>>()
            .join(" and ")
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
                (config.clone(), contingency.clone(), conditions.to_vec());
            std::thread::spawn(move || loop {
                let Some((group, job)) =
                    queue.lock().unwrap_or_else(|p| p.into_inner()).pop_front()
                else {
                    return;
                };
                let c = &conditions[job.condition];
                let r = run_one(&job, c, &config, &contingency, max_duration);
                if tx.send((group, r)).is_err() {
                    return;
                }
            })
        })
        .collect();
    drop(tx);
    let mut results: Vec<Vec<TrialResult>> = vec![Vec::new(); groups.len()];
    for (group, r) in rx {
        let c = &conditions[groups[group].1];
        let value = c
            .tweak
            .map_or(String::new(), |t| format!(" {}={}", t.parameter, t.value));
        bar.set_message(format!("last: {}{value} {}", c.name, r.verdict_name()));
        bar.inc(1);
        results[group].push(r);
    }
    for w in workers {
        let _ = w.join();
    }
    bar.finish_and_clear();
    let rows = groups
        .iter()
        .zip(results)
        .map(|(&(split, c), r)| Row::new(&conditions[c], split, r))
        .collect();
    Ok((rows, started.elapsed().as_secs_f64()))
}

/// Rows of the same condition (and swept value) next to each other (test, then dev).
fn by_condition(mut rows: Vec<Row>, conditions: &[Condition]) -> Vec<Row> {
    let position = |r: &Row| {
        conditions
            .iter()
            .position(|c| c.name == r.condition && c.tweak.map(|t| t.value) == r.value)
    };
    rows.sort_by_key(|r| position(r));
    rows
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let robust = a.suite == "robustness";
    if !robust && !a.sweep.is_empty() {
        anyhow::bail!("--sweep picks sweeps of --suite robustness");
    }
    let (config, contingency) = a.algorithms.load()?;
    let conditions = if robust {
        robustness::robustness(&a.sweep, a.trials)
    } else {
        suite::paper(a.suite == "smoke", a.trials)
    };
    let (rows, wall) = run_suite(
        &conditions,
        &a.split.list(),
        &config,
        &contingency,
        a.jobs,
        a.max_duration,
    )?;
    let rows = by_condition(rows, &conditions);
    print!("{}", table::table(&rows));
    let trials: usize = rows.iter().map(|r| r.trials).sum();
    let sim: f64 = rows.iter().flat_map(|r| &r.results).map(|r| r.sim_s).sum();
    println!(
        "{trials} trials, {sim:.0} s of sim time in {wall:.0} s wall ({:.1}x real time overall)",
        sim / wall.max(1e-9)
    );
    for r in &rows {
        for f in r.failures().take(5) {
            println!(
                "  {} ({}) not {}: scene seed {} seed {}: {} ({})",
                r.label(),
                r.split.name(),
                r.expected.name(),
                f.scene_seed,
                f.seed,
                f.verdict_name(),
                table::reason_label(f.reason)
            );
        }
        if let Some(first) = r.errors().next() {
            println!(
                "  {} ({}): {} of {} trials did not run, e.g. scene seed {}: {}",
                r.label(),
                r.split.name(),
                r.errors,
                r.trials,
                first.scene_seed,
                first.error.as_deref().unwrap_or_default()
            );
        }
    }
    if let Some(path) = &a.json {
        let text = serde_json::to_string_pretty(&rows)?;
        std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(dir) = &a.plots {
        let written = if robust {
            crate::report::sweeps::write_sweeps(&rows, dir)?
        } else {
            vec![crate::report::sweeps::write_decision_times(
                &rows,
                a.max_duration,
                dir,
            )?]
        };
        for path in written {
            println!("wrote {}", path.display());
        }
    }
    if trials > 0 && rows.iter().all(|r| r.errors == r.trials) {
        anyhow::bail!("no trial ran");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::suite::Tweak;
    use super::*;
    use actors::evidence::Verdict;
    use sim::SceneKind;

    /// The two-agent row end to end: the trial runs past its verdict with the truth tap on,
    /// and records the blob it held "self" as my reflection's.
    #[test]
    fn a_two_agent_trial_records_whether_the_blob_it_held_self_is_mine() {
        let c = suite::paper(true, None).pop().unwrap();
        assert!(c.names_blob, "{c:?}");
        let (rows, _) = run_suite(
            &[c],
            &[Split::Dev],
            &Config::default(),
            &ContingencyModel::shipped().unwrap(),
            Some(1),
            60.0,
        )
        .unwrap();
        let t = &rows[0].results[0];
        assert_eq!(t.verdict, Some(Verdict::SelfAgent), "{t:?}");
        assert_eq!(t.self_blob, Some(table::SelfBlob::Mine), "{t:?}");
        let decided = t.time_to_decision_s.unwrap();
        assert!(
            t.sim_s >= decided + NAMING_TAIL_S - 0.1,
            "the tail ran: {t:?}"
        );
        assert_eq!(rows[0].by_self_blob["mine"], 1);
    }

    #[test]
    fn a_trial_that_cannot_run_is_recorded_and_the_others_go_on() {
        let tweaked = |name, parameter, value, apply| Condition {
            tweak: Some(Tweak {
                parameter,
                value,
                apply,
            }),
            ..Condition::new(name, SceneKind::Mirror, 2, Verdict::SelfAgent)
        };
        let conditions = [
            // No placement keeps the hand 10 000 px inside the image.
            tweaked("nowhere", "margin_px", 1e4, |c, m| {
                c.mirror.margin_px = m;
                c.mirror.max_attempts = 3;
            }),
            // Out of the room: the scene's configuration is refused.
            tweaked("outside", "distance_m", 10.0, |c, d| {
                c.mirror.distance = [d, d]
            }),
            Condition::new("static", SceneKind::Static, 1, Verdict::Other),
        ];
        let (rows, _) = run_suite(
            &conditions,
            &[Split::Dev],
            &Config::default(),
            &ContingencyModel::shipped().unwrap(),
            Some(1),
            0.5,
        )
        .unwrap();
        let errors: Vec<(usize, usize)> = rows.iter().map(|r| (r.trials, r.errors)).collect();
        assert_eq!(errors, [(2, 2), (2, 2), (1, 0)]);
        let why = |r: &Row| r.results[0].error.clone().unwrap();
        assert!(
            why(&rows[0]).contains("no mirror placement"),
            "{}",
            why(&rows[0])
        );
        assert!(
            why(&rows[1]).contains("mirror.distance"),
            "{}",
            why(&rows[1])
        );
        assert_eq!(
            rows[2].undecided, 1,
            "the static trial ran (0.5 s: undecided)"
        );
    }
}
