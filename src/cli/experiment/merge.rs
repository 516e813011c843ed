//! `selfother experiment merge FILE...`: the JSON of the shards of one run (`--shard K/N`)
//! joined into what the run would have written in one piece.
//!
//! Every file must be a shard of the same [`Plan`](super::shard::Plan) (suite, sweeps, splits, trials, time limit,
//! configuration and classifier) and of the same N, each of the N shards given once, and each
//! file's trials exactly those at its shard's positions in the suite's job list (by row, scene
//! seed and seed); anything else is an error naming the file. The merged run is shard 1/1
//! with every job index, and its rows are built from the trials as a whole run builds them:
//! its JSON is the whole run's but for the wall times measured (each trial's `wall_s`, each
//! row's `mean_wall_s`), which are those of the run the trial ran in.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::shard::{PlanError, Run, Shard};
use super::suite::{self, Condition, Split};
use super::table::TrialResult;

/// A run's JSON, as far as merging reads it.
#[derive(Debug, Deserialize)]
pub struct RunFile {
    pub run: Run,
    pub rows: Vec<RowRecord>,
}

/// A row of a run's JSON, as far as merging reads it: which condition (and swept value) on
/// which split, and its trials.
#[derive(Debug, Deserialize)]
pub struct RowRecord {
    pub condition: String,
    pub value: Option<f64>,
    pub split: Split,
    pub results: Vec<TrialResult>,
}

/// Why files cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    #[error("{}: not the JSON of `selfother experiment --json`: {why}", file.display())]
    Format { file: PathBuf, why: String },
    #[error("{}: {why}", file.display())]
    Plan {
        file: PathBuf,
        #[source]
        why: PlanError,
    },
    #[error(
        "{}: not a shard of the run {} is from: its {field} is {this}, not {that}",
        file.display(),
        first.display()
    )]
    Mismatch {
        file: PathBuf,
        first: PathBuf,
        field: String,
        this: String,
        that: String,
    },
    #[error("{} and {} are both shard {shard}", file.display(), other.display())]
    Duplicate {
        file: PathBuf,
        other: PathBuf,
        shard: Shard,
    },
    #[error("shard {} of {count} missing (given: {given})", list(missing))]
    Missing {
        missing: Vec<usize>,
        count: usize,
        given: String,
    },
    #[error("{}: shard {shard}: {why}", file.display())]
    Trials {
        file: PathBuf,
        shard: Shard,
        why: String,
    },
    #[error("no file to merge")]
    Nothing,
}

fn list(numbers: &[usize]) -> String {
    let n: Vec<String> = numbers.iter().map(|k| k.to_string()).collect();
    n.join(", ")
}

/// `text`, the contents of `file`, as a run's JSON.
pub fn parse(file: &Path, text: &str) -> Result<RunFile, MergeError> {
    serde_json::from_str(text).map_err(|e| MergeError::Format {
        file: file.to_owned(),
        why: if text.trim_start().starts_with('[') {
            "a list of rows without the `run` record merging needs (written before --shard \
             existed: run it again)"
                .into()
        } else {
            e.to_string()
        },
    })
}

/// The whole run the shards make: its run record (shard 1/1), its conditions, and its trials
/// by row (the groups of [`suite::all_jobs`], in their order).
#[derive(Debug)]
pub struct Merged {
    pub run: Run,
    pub conditions: Vec<Condition>,
    pub results: Vec<Vec<TrialResult>>,
}

/// The shards in `files` (each with the file it was read from), joined.
pub fn merge(files: Vec<(PathBuf, RunFile)>) -> Result<Merged, MergeError> {
    let (first_path, first) = files.first().ok_or(MergeError::Nothing)?;
    let (first_path, plan, count) = (
        first_path.clone(),
        first.run.plan.clone(),
        first.run.shard.count(),
    );
    let mine = identity(&first.run);
    for (path, f) in &files[1..] {
        let theirs = identity(&f.run);
        if let Some(((field, this), (_, that))) =
            theirs.into_iter().zip(&mine).find(|(a, b)| a != *b)
        {
            return Err(MergeError::Mismatch {
                file: path.clone(),
                first: first_path,
                field,
                this,
                that: that.clone(),
            });
        }
    }
    let mut by_shard: BTreeMap<usize, &Path> = BTreeMap::new();
    for (path, f) in &files {
        if let Some(other) = by_shard.insert(f.run.shard.index(), path) {
            return Err(MergeError::Duplicate {
                file: path.clone(),
                other: other.to_owned(),
                shard: f.run.shard,
            });
        }
    }
    let missing: Vec<usize> = (1..=count).filter(|k| !by_shard.contains_key(k)).collect();
    if !missing.is_empty() {
        let given: Vec<String> = by_shard
            .iter()
            .map(|(k, p)| format!("{k}/{count} in {}", p.display()))
            .collect();
        return Err(MergeError::Missing {
            missing,
            count,
            given: given.join(", "),
        });
    }
    let conditions = plan.conditions().map_err(|why| MergeError::Plan {
        file: first_path.clone(),
        why,
    })?;
    let jobs = suite::all_jobs(&conditions, &plan.splits);
    let mut results = vec![Vec::new(); plan.splits.len() * conditions.len()];
    for (path, f) in files {
        let shard = f.run.shard;
        let wrong = |why: String| MergeError::Trials {
            file: path.clone(),
            shard,
            why,
        };
        if jobs.len() != plan.suite_trials {
            return Err(wrong(format!(
                "its suite has {} trials, this selfother's {}",
                plan.suite_trials,
                jobs.len()
            )));
        }
        if f.run.job_indices != shard.positions(jobs.len()) {
            return Err(wrong(format!(
                "its job_indices are not the shard's ({} of them, the shard has {})",
                f.run.job_indices.len(),
                shard.positions(jobs.len()).len()
            )));
        }
        let mut want: Vec<(usize, u64, u64)> = f
            .run
            .job_indices
            .iter()
            .map(|&i| (jobs[i].0, jobs[i].1.scene_seed, jobs[i].1.seed))
            .collect();
        let mut have = Vec::new();
        for row in f.rows {
            let group = plan
                .splits
                .iter()
                .position(|&s| s == row.split)
                .zip(
                    conditions
                        .iter()
                        .position(|c| c.is(&row.condition, row.value)),
                )
                .map(|(s, c)| s * conditions.len() + c)
                .ok_or_else(|| {
                    let value = row.value.map_or(String::new(), |v| format!(" {v}"));
                    wrong(format!(
                        "its row {}{value} ({}) is not one of the suite's",
                        row.condition,
                        row.split.name()
                    ))
                })?;
            for t in row.results {
                have.push((group, t.scene_seed, t.seed));
                results[group].push(t);
            }
        }
        want.sort_unstable();
        have.sort_unstable();
        if want != have {
            let first_odd =
                want.iter()
                    .zip(&have)
                    .find(|(w, h)| w != h)
                    .map_or(String::new(), |(w, h)| {
                        format!(
                            "; the first that differs: row {} scene seed {} seed {}, where the \
                         shard has row {} scene seed {} seed {}",
                            h.0, h.1, h.2, w.0, w.1, w.2
                        )
                    });
            return Err(wrong(format!(
                "its rows have {} trials, not the {} the shard has{first_odd}",
                have.len(),
                want.len()
            )));
        }
    }
    Ok(Merged {
        run: Run::new(plan, Shard::WHOLE),
        conditions,
        results,
    })
}

/// What the shards of one run share: the number of shards and the plan's fields, each by its
/// JSON name and value.
fn identity(run: &Run) -> Vec<(String, String)> {
    let mut fields = vec![("number of shards".into(), run.shard.count().to_string())];
    if let Ok(serde_json::Value::Object(plan)) = serde_json::to_value(&run.plan) {
        fields.extend(plan.into_iter().map(|(k, v)| (k, v.to_string())));
    }
    fields
}

#[cfg(test)]
mod tests {
    use actors::config::Config;
    use actors::contingency::ContingencyModel;
    use actors::evidence::Verdict;

    use super::super::shard::Plan;
    use super::super::table::tests::ran;
    use super::super::Trials;
    use super::*;

    fn plan(config: &Config) -> Plan {
        let every = Trials {
            max_duration_s: 2.0,
            ..Trials::new(config.clone(), ContingencyModel::shipped().unwrap())
        };
        Plan::new("smoke", &[], &[Split::Test, Split::Dev], Some(1), &every).unwrap()
    }

    /// Shard `k` of `n` of `plan` as its file (`shard-K.json`) would have it, every trial
    /// "self".
    fn shard(plan: &Plan, k: usize, n: usize) -> (PathBuf, RunFile) {
        let run = Run::new(plan.clone(), Shard::new(k, n).unwrap());
        let conditions = plan.conditions().unwrap();
        let jobs = suite::all_jobs(&conditions, &plan.splits);
        let mut rows: Vec<RowRecord> = Vec::new();
        for &i in &run.job_indices {
            let (group, job) = &jobs[i];
            let (split, c) = (
                plan.splits[group / conditions.len()],
                &conditions[group % conditions.len()],
            );
            let t = TrialResult {
                scene_seed: job.scene_seed,
                seed: job.seed,
                ..ran(Some(Verdict::SelfAgent), Some(job.seed as f64 / 1000.0))
            };
            match rows
                .iter_mut()
                .find(|r| r.split == split && c.is(&r.condition, r.value))
            {
                Some(r) => r.results.push(t),
                None => rows.push(RowRecord {
                    condition: c.name.clone(),
                    value: c.value(),
                    split,
                    results: vec![t],
                }),
            }
        }
        (format!("shard-{k}.json").into(), RunFile { run, rows })
    }

    fn as_json(m: &Merged) -> serde_json::Value {
        serde_json::to_value((&m.run, &m.results)).unwrap()
    }

    #[test]
    fn shards_in_any_order_make_the_whole_run() {
        let p = plan(&Config::default());
        let whole = merge(vec![shard(&p, 1, 1)]).unwrap();
        assert_eq!(whole.run.job_indices, (0..12).collect::<Vec<_>>());
        assert_eq!(whole.results.len(), 12);
        let three = merge(vec![shard(&p, 3, 3), shard(&p, 1, 3), shard(&p, 2, 3)]).unwrap();
        let mut a = as_json(&whole);
        let mut b = as_json(&three);
        // Row::new sorts each row's trials; the order they arrive in is not the JSON's.
        for v in [&mut a, &mut b] {
            for row in v[1].as_array_mut().unwrap() {
                row.as_array_mut()
                    .unwrap()
                    .sort_by_key(|t| t["seed"].as_u64());
            }
        }
        assert_eq!(a, b);
        // More shards than trials: the last ones are empty.
        let many: Vec<_> = (1..=13).map(|k| shard(&p, k, 13)).collect();
        assert!(many[12].1.rows.is_empty());
        assert_eq!(merge(many).unwrap().run, whole.run);
    }

    fn error(files: Vec<(PathBuf, RunFile)>) -> String {
        merge(files).unwrap_err().to_string()
    }

    #[test]
    fn shards_of_other_runs_are_refused_by_name() {
        let p = plan(&Config::default());
        let paper = plan(&Config::paper());
        let (_, f) = shard(&paper, 2, 2);
        let e = error(vec![shard(&p, 1, 2), ("paper.json".into(), f)]);
        assert!(
            e.starts_with(
                "paper.json: not a shard of the run shard-1.json is from: its config_sha256"
            ),
            "{e}"
        );
        let e = error(vec![shard(&p, 1, 2), shard(&p, 2, 3)]);
        assert_eq!(
            e,
            "shard-2.json: not a shard of the run shard-1.json is from: its number of shards is 3, \
             not 2"
        );
        let longer = Plan {
            max_duration_s: 60.0,
            ..p.clone()
        };
        let e = error(vec![shard(&p, 1, 2), shard(&longer, 2, 2)]);
        assert!(e.contains("its max_duration_s is 60.0, not 2.0"), "{e}");
        let late = Plan {
            camera_latency_frames: Some(1),
            ..p.clone()
        };
        let e = error(vec![shard(&p, 1, 2), shard(&late, 2, 2)]);
        assert!(
            e.contains("its camera_latency_frames is 1, not null"),
            "{e}"
        );
        // A file from before the field: null, the scenes' own latency.
        let mut old = serde_json::to_value(&p).unwrap();
        old.as_object_mut().unwrap().remove("camera_latency_frames");
        assert_eq!(serde_json::from_value::<Plan>(old).unwrap(), p);
    }

    #[test]
    fn a_duplicate_or_missing_shard_is_refused() {
        let p = plan(&Config::default());
        let (_, again) = shard(&p, 2, 3);
        let e = error(vec![
            shard(&p, 1, 3),
            shard(&p, 2, 3),
            ("again.json".into(), again),
        ]);
        assert_eq!(e, "again.json and shard-2.json are both shard 2/3");
        let e = error(vec![shard(&p, 3, 4), shard(&p, 1, 4)]);
        assert_eq!(
            e,
            "shard 2, 4 of 4 missing (given: 1/4 in shard-1.json, 3/4 in shard-3.json)"
        );
        assert_eq!(error(Vec::new()), "no file to merge");
    }

    #[test]
    fn a_shard_whose_trials_are_not_its_own_is_refused() {
        let p = plan(&Config::default());
        let (path, mut lost) = shard(&p, 2, 2);
        lost.rows[0].results.pop();
        let e = error(vec![shard(&p, 1, 2), (path, lost)]);
        assert!(
            e.starts_with("shard-2.json: shard 2/2: its rows have 5 trials, not the 6"),
            "{e}"
        );
        let (path, mut moved) = shard(&p, 1, 2);
        moved.rows[0].results[0].seed += 1;
        let e = error(vec![(path, moved), shard(&p, 2, 2)]);
        assert!(e.contains("the first that differs"), "{e}");
        let (path, mut listed) = shard(&p, 1, 2);
        listed.run.job_indices.pop();
        let e = error(vec![(path, listed), shard(&p, 2, 2)]);
        assert!(e.contains("its job_indices are not the shard's"), "{e}");
        let (path, mut renamed) = shard(&p, 1, 2);
        renamed.rows[0].condition = "ghost".into();
        let e = error(vec![(path, renamed), shard(&p, 2, 2)]);
        assert!(
            e.contains("its row ghost (test) is not one of the suite's"),
            "{e}"
        );
        let (path, mut unknown) = shard(&p, 1, 1);
        unknown.run.plan.suite = "huge".into();
        let e = error(vec![(path, unknown)]);
        assert_eq!(e, "shard-1.json: no suite is called \"huge\"");
    }

    #[test]
    fn garbage_truncated_and_old_json_are_errors_naming_the_file() {
        let p = plan(&Config::default());
        let (_, f) = shard(&p, 1, 2);
        let rows: Vec<serde_json::Value> = f
            .rows
            .iter()
            .map(|r| {
                serde_json::json!({
                    "condition": r.condition, "value": r.value, "split": r.split,
                    "results": r.results,
                })
            })
            .collect();
        let text = serde_json::to_string(&serde_json::json!({"run": f.run, "rows": rows})).unwrap();
        let back = parse(Path::new("a.json"), &text).unwrap();
        assert_eq!(back.run, f.run);
        assert_eq!(back.rows.len(), f.rows.len());
        let file = Path::new("x.json");
        for (bad, why) in [
            (&text[..text.len() / 2], "EOF while parsing"),
            ("not json", "expected"),
            ("[{\"condition\": \"mirror\"}]", "written before --shard"),
            ("{\"rows\": []}", "missing field `run`"),
        ] {
            let e = parse(file, bad).unwrap_err().to_string();
            assert!(
                e.starts_with("x.json: not the JSON of `selfother experiment --json`: "),
                "{e}"
            );
            assert!(e.contains(why), "{why}: {e}");
        }
        let wrong_shard = text.replace("\"1/2\"", "\"3/2\"");
        let e = parse(file, &wrong_shard).unwrap_err().to_string();
        assert!(e.contains("there are only 2 shards"), "{e}");
        let wrong_verdict = text.replacen("\"self\"", "\"maybe\"", 1);
        let e = parse(file, &wrong_verdict).unwrap_err().to_string();
        assert!(e.contains("no verdict is called \"maybe\""), "{e}");
    }
}
