//! `selfother experiment`: the paper's experiments (Sec. 3.2, Table 1) as many in-process
//! trials, run `--jobs` at a time: the mirror at 10 random placements x 10 trials, another
//! robot, a human, and our extra rows `sync` (a robot copying our arm: the paper's reading
//! expects "self") and `static` (nothing moves: "other"). Prints the table, each condition's
//! trials by reason, and writes it as JSON, one record per condition and split, every trial
//! in it; with `--plots`, the figures (the decision times per condition; the robustness
//! suite's curves). A trial that cannot run (its scene cannot be built) is recorded as an
//! error in its row; the others go on.
//!
//! `--shard K/N` runs a slice of the suite (for many hosts: a Slurm job array, GNU parallel),
//! and `selfother experiment merge FILE...` joins the slices' JSON into the table and JSON of
//! the whole run.
//!
//! [`suite`]: the conditions and their seeds (the `dev` and `test` splits); [`robustness`]:
//! the robustness sweeps; [`table`]: rows, reasons, the table; [`shard`]: slices and the run
//! record; [`merge`]: joining the slices.

pub mod merge;
pub mod robustness;
pub mod shard;
pub mod suite;
pub mod table;

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::{mpsc, Arc, Mutex};
use std::time::Instant;

use actors::config::Config;
use actors::contingency::ContingencyModel;
use actors::cpu;
use actors::pipeline::{run_trial, TrialSpec};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use actors::channels::{CONTINGENCY, SIM_TRUTH};
use lcmtypes::selfother::{Contingency, SimTruth};
use lcmtypes::Message;

use crate::report::truth::BlobTruth;
use shard::{Plan, Run, Shard};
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
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    #[command(subcommand)]
    command: Option<Command>,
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
    /// Run only shard K of N (1-based): the trials at positions K-1, K-1+N, … of the suite's
    /// job list (every split, condition and trial in order), whatever --jobs; `selfother
    /// experiment merge` joins the N shards' --json into the whole run's.
    #[arg(long, value_name = "K/N", default_value = "1/1")]
    shard: Shard,
    #[command(flatten)]
    outputs: Outputs,
    #[command(flatten)]
    algorithms: super::config::AlgorithmArgs,
    /// A trial still undecided after this many sim seconds counts as undecided.
    #[arg(long, default_value_t = 60.0)]
    max_duration: f64,
    /// The simulated camera's latency in every trial, frames (`camera.latency_frames`, at most
    /// 30): with 1 or more the camera draws the next frame while the actors work on the last,
    /// and trials run faster [default: the scenes', 0]. The run record keeps it.
    #[arg(long, value_name = "FRAMES",
          value_parser = clap::value_parser!(u32).range(0..=i64::from(sim::config::MAX_LATENCY_FRAMES)))]
    camera_latency: Option<u32>,
    /// Let the kernel place every trial's threads anywhere, instead of keeping each trial
    /// running at once on a CPU of its own (a lock-step trial's threads take turns: on one
    /// CPU they hand over without waking another; the results are the same either way).
    #[arg(long)]
    no_pin: bool,
}

/// What every trial of a run shares besides its condition and seeds.
#[derive(Clone)]
pub struct Trials {
    pub config: Config,
    pub contingency: ContingencyModel,
    /// `--max-duration`: a trial still undecided after this many sim seconds is undecided.
    pub max_duration_s: f64,
    /// `--camera-latency`: `camera.latency_frames` of every scene; `None`: the scenes' own.
    pub camera_latency_frames: Option<u32>,
    /// Keep each trial running at once on a CPU of its own (not `--no-pin`, [`actors::cpu`]).
    pub pin: bool,
}

impl Trials {
    /// `config` and `contingency`, 60 s at most, the scenes' camera.
    pub fn new(config: Config, contingency: ContingencyModel) -> Self {
        Trials {
            config,
            contingency,
            max_duration_s: 60.0,
            camera_latency_frames: None,
            pin: true,
        }
    }

    /// The trial of `job` of `c`.
    fn spec(&self, job: &Job, c: &Condition) -> TrialSpec {
        let mut scene = c.scene_config(job.scene_seed);
        if let Some(frames) = self.camera_latency_frames {
            scene.camera.latency_frames = frames;
        }
        let mut spec = TrialSpec::new(scene, job.seed, self.contingency.clone());
        spec.settings.config = self.config.clone();
        spec.max_duration_s = self.max_duration_s;
        spec
    }
}

/// `selfother experiment`'s subcommands.
#[derive(clap::Subcommand)]
enum Command {
    /// Join the JSON of the shards of one run (`--shard K/N --json FILE`, all N of them, in
    /// any order) into the whole run's table and JSON (its wall times are the shards'); files
    /// of another run, a shard twice or one missing are refused.
    Merge(MergeArgs),
}

#[derive(clap::Args)]
struct MergeArgs {
    /// The shards' JSON.
    #[arg(value_name = "FILE", required = true)]
    files: Vec<PathBuf>,
    #[command(flatten)]
    outputs: Outputs,
}

/// Where a run's (or a merge's) table goes besides standard output.
#[derive(clap::Args)]
struct Outputs {
    /// Also write the table as JSON here: `run`, what was run (suite, sweeps, splits, trials,
    /// the SHA-256 of the configuration and of the classifier, `shard` K/N and the
    /// `job_indices` it ran), and `rows`, a record per condition (robustness: per sweep and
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
}

/// Runs one trial; one that cannot run (its scene cannot be built, the pipeline fails) is a
/// result with its error.
fn run_one(job: &Job, c: &Condition, trials: &Trials, cpu: Option<usize>) -> TrialResult {
    let started = Instant::now();
    let mut spec = trials.spec(job, c);
    spec.cpu = cpu;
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

/// The trials of `shard` of the suite (every trial of `conditions` on each of `splits`),
/// `jobs_n` at a time, with a progress bar; its rows ([`rows`]) and the wall time.
pub fn run_suite(
    conditions: &[Condition],
    splits: &[Split],
    shard: Shard,
    trials: &Trials,
    jobs_n: Option<usize>,
) -> anyhow::Result<(Vec<Row>, f64)> {
    let everything = suite::all_jobs(conditions, splits);
    let total = everything.len();
    let all: Vec<(usize, Job)> = everything
        .into_iter()
        .enumerate()
        .filter(|&(i, _)| shard.contains(i))
        .map(|(_, job)| job)
        .collect();
    let jobs_n = jobs_n
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, all.len().max(1));
    let of = if shard.is_whole() {
        String::new()
    } else {
        format!(" (shard {shard}, of {total})")
    };
    eprintln!(
        "experiment: {} trials{of} on {}, {jobs_n} at a time",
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
    let claims = trials.pin.then(|| Arc::new(cpu::Claims::default()));
    let workers: Vec<_> = (0..jobs_n)
        .map(|_| {
            let (queue, tx, claims) = (Arc::clone(&queue), tx.clone(), claims.clone());
            let (trials, conditions) = (trials.clone(), conditions.to_vec());
            std::thread::spawn(move || loop {
                let Some((group, job)) =
                    queue.lock().unwrap_or_else(|p| p.into_inner()).pop_front()
                else {
                    return;
                };
                let c = &conditions[job.condition];
                let claim = claims.as_ref().and_then(|cl| cl.claim());
                let r = run_one(&job, c, &trials, claim.as_ref().map(|cl| cl.cpu));
                drop(claim);
                if tx.send((group, r)).is_err() {
                    return;
                }
            })
        })
        .collect();
    drop(tx);
    let mut results: Vec<Vec<TrialResult>> = vec![Vec::new(); splits.len() * conditions.len()];
    for (group, r) in rx {
        let c = &conditions[group % conditions.len()];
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
    Ok((
        rows(conditions, splits, results),
        started.elapsed().as_secs_f64(),
    ))
}

/// The rows of `results`, the trials of each group of [`suite::all_jobs`] (a condition on a
/// split): rows of the same condition (and swept value) next to each other, test then dev.
pub fn rows(
    conditions: &[Condition],
    splits: &[Split],
    results: Vec<Vec<TrialResult>>,
) -> Vec<Row> {
    let mut rows: Vec<Row> = results
        .into_iter()
        .enumerate()
        .map(|(g, r)| {
            Row::new(
                &conditions[g % conditions.len()],
                splits[g / conditions.len()],
                r,
            )
        })
        .collect();
    let position = |r: &Row| conditions.iter().position(|c| c.is(&r.condition, r.value));
    rows.sort_by_key(|r| position(r));
    rows
}

/// `selfother experiment`: the suite (or the shard of it) run, or `merge`'s files joined.
pub fn run(a: Args) -> anyhow::Result<()> {
    if let Some(Command::Merge(m)) = a.command {
        return merge_files(m);
    }
    let (config, contingency) = a.algorithms.load()?;
    let trials = Trials {
        max_duration_s: a.max_duration,
        camera_latency_frames: a.camera_latency,
        pin: !a.no_pin,
        ..Trials::new(config, contingency)
    };
    let splits = a.split.list();
    let plan = Plan::new(&a.suite, &a.sweep, &splits, a.trials, &trials)?;
    let (mut rows, wall) = run_suite(&plan.conditions()?, &splits, a.shard, &trials, a.jobs)?;
    if !a.shard.is_whole() {
        // A shard's table and JSON have the rows it ran trials of.
        rows.retain(|r| r.trials > 0);
    }
    report(&Run::new(plan, a.shard), &rows, Some(wall), &a.outputs)
}

/// `selfother experiment merge`.
fn merge_files(m: MergeArgs) -> anyhow::Result<()> {
    let mut files = Vec::new();
    for path in m.files {
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        let file = merge::parse(&path, &text)?;
        files.push((path, file));
    }
    let n = files.len();
    let merged = merge::merge(files)?;
    eprintln!(
        "experiment merge: {n} shards of {} trials",
        merged.run.plan.suite_trials
    );
    let rows = rows(&merged.conditions, &merged.run.plan.splits, merged.results);
    report(&merged.run, &rows, None, &m.outputs)
}

/// The JSON of a run.
#[derive(serde::Serialize)]
struct RunJson<'a> {
    run: &'a Run,
    rows: &'a [Row],
}

/// Prints the table of `rows` of `run`, the trials and sim time (with the `wall` time the
/// run took, when it ran here; the shard), the failures, and writes `outputs`.
fn report(run: &Run, rows: &[Row], wall: Option<f64>, outputs: &Outputs) -> anyhow::Result<()> {
    print!("{}", table::table(rows));
    let trials: usize = rows.iter().map(|r| r.trials).sum();
    let sim: f64 = rows.iter().flat_map(|r| &r.results).map(|r| r.sim_s).sum();
    let wall = wall.map_or(String::new(), |w| {
        format!(
            " in {w:.0} s wall ({:.1}x real time overall)",
            sim / w.max(1e-9)
        )
    });
    let shard = if run.shard.is_whole() {
        String::new()
    } else {
        format!(", shard {} of {} trials", run.shard, run.plan.suite_trials)
    };
    println!("{trials} trials, {sim:.0} s of sim time{wall}{shard}");
    for r in rows {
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
    if let Some(path) = &outputs.json {
        let text = serde_json::to_string_pretty(&RunJson { run, rows })?;
        std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(dir) = &outputs.plots {
        let written = if run.plan.suite == "robustness" {
            crate::report::sweeps::write_sweeps(rows, dir)?
        } else {
            vec![crate::report::sweeps::write_decision_times(
                rows,
                run.plan.max_duration_s,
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

    /// The defaults and the shipped classifier, `max_duration_s` at most.
    fn shipped(max_duration_s: f64) -> Trials {
        Trials {
            max_duration_s,
            ..Trials::new(Config::default(), ContingencyModel::shipped().unwrap())
        }
    }

    /// The two-agent row end to end: the trial runs past its verdict with the truth tap on,
    /// and records the blob it held "self" as my reflection's.
    #[test]
    fn a_two_agent_trial_records_whether_the_blob_it_held_self_is_mine() {
        let c = suite::paper(true, None).pop().unwrap();
        assert!(c.names_blob, "{c:?}");
        let (rows, _) =
            run_suite(&[c], &[Split::Dev], Shard::WHOLE, &shipped(60.0), Some(1)).unwrap();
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
    fn camera_latency_reaches_every_trials_scene_and_the_run_record() {
        let c = Condition::new("robot", SceneKind::Robot, 1, Verdict::Other);
        let job = &suite::all_jobs(std::slice::from_ref(&c), &[Split::Test])[0].1;
        let own = shipped(1.0);
        assert_eq!(own.spec(job, &c).scene, c.scene_config(job.scene_seed));
        let late = Trials {
            camera_latency_frames: Some(2),
            ..own
        };
        let spec = late.spec(job, &c);
        assert_eq!(spec.scene.camera.latency_frames, 2);
        assert_eq!(
            (spec.max_duration_s, spec.scene.seed),
            (1.0, job.scene_seed)
        );
        let plan = Plan::new("smoke", &[], &[Split::Test], Some(1), &late).unwrap();
        assert_eq!(plan.camera_latency_frames, Some(2));
    }

    #[test]
    fn a_shard_runs_the_trials_at_its_positions_only() {
        let conditions = [
            Condition::new("static", SceneKind::Static, 3, Verdict::Other),
            Condition::new("robot", SceneKind::Robot, 2, Verdict::Other),
        ];
        let (rows, _) = run_suite(
            &conditions,
            &[Split::Dev],
            Shard::new(2, 3).unwrap(),
            &shipped(0.2),
            Some(2),
        )
        .unwrap();
        // Positions 1 and 4: static's second trial, robot's second.
        let seeds: Vec<(usize, Vec<u64>)> = rows
            .iter()
            .map(|r| (r.trials, r.results.iter().map(|t| t.seed).collect()))
            .collect();
        assert_eq!(seeds, [(1, vec![2]), (1, vec![2])]);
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
            Shard::WHOLE,
            &shipped(0.5),
            Some(1),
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
