//! A slice of a suite, and what a run's JSON says of itself so that slices can be joined.
//!
//! `--shard K/N` runs the trials at positions K−1, K−1+N, K−1+2N, … of the suite's job list
//! in its canonical order (every split, then every condition or swept value, then every
//! trial: [`super::suite::all_jobs`]), so that every shard has some of each condition and
//! the shards' sizes differ by one at most. Which trials a shard runs depends on K, N and the
//! suite alone: not on `--jobs`, the host, or the order trials finish in.
//!
//! A run's JSON starts with a [`Run`] record: its [`Plan`] (what was run: suite, sweeps,
//! splits, trials, the time limit, the SHA-256 of the configuration and of the classifier,
//! the suite's number of trials) and its slice (`shard`, `job_indices`); a whole run is shard
//! 1/1 with every index. Shards of one run have equal plans ([`super::merge`]).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::robustness;
use super::suite::{self, Condition, Split};
use super::Trials;

/// Shard `index` of `count` (1-based: `1/1` is the whole suite). As text and in JSON `K/N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(into = "String", try_from = "String")]
pub struct Shard {
    index: usize,
    count: usize,
}

/// Why a `K/N` is not a shard.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    #[error("expected K/N, shard K of N (e.g. 2/4), not {0:?}")]
    Syntax(String),
    #[error("shard {0}/{1}: shards count from 1 (1/{1} to {1}/{1})")]
    Zero(usize, usize),
    #[error("shard {0}/{1}: there are only {1} shards")]
    Beyond(usize, usize),
}

impl Shard {
    /// The whole suite.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Shard `index` (1..=`count`) of `count`.
    pub fn new(index: usize, count: usize) -> Result<Shard, ShardError> {
        if index == 0 || count == 0 {
            return Err(ShardError::Zero(index, count));
        }
        if index > count {
            return Err(ShardError::Beyond(index, count));
        }
        Ok(Shard { index, count })
    }

    /// K, from 1.
    pub fn index(self) -> usize {
        self.index
    }

    /// N.
    pub fn count(self) -> usize {
        self.count
    }

    /// Whether this is 1/1.
    pub fn is_whole(self) -> bool {
        self.count == 1
    }

    /// Whether the job at `position` of the suite's list is this shard's.
    pub fn contains(self, position: usize) -> bool {
        position % self.count == self.index - 1
    }

    /// This shard's positions in a list of `total` jobs, in order.
    pub fn positions(self, total: usize) -> Vec<usize> {
        (self.index - 1..total).step_by(self.count).collect()
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = ShardError;

    fn from_str(s: &str) -> Result<Shard, ShardError> {
        let syntax = || ShardError::Syntax(s.to_owned());
        let (k, n) = s.split_once('/').ok_or_else(syntax)?;
        let number = |t: &str| t.trim().parse::<usize>().map_err(|_| syntax());
        Shard::new(number(k)?, number(n)?)
    }
}

impl From<Shard> for String {
    fn from(s: Shard) -> String {
        s.to_string()
    }
}

impl TryFrom<String> for Shard {
    type Error = ShardError;

    fn try_from(s: String) -> Result<Shard, ShardError> {
        s.parse()
    }
}

/// What a run ran, all but its slice: the shards of one run have equal plans.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// `paper`, `smoke` or `robustness`.
    pub suite: String,
    /// The robustness suite's sweeps, in the order they run (every one unless `--sweep` said
    /// otherwise); empty for the other suites.
    pub sweeps: Vec<String>,
    /// The splits, in the order they run.
    pub splits: Vec<Split>,
    /// `--trials`; null: the suite's own counts.
    pub trials: Option<usize>,
    /// `--max-duration`, sim seconds.
    pub max_duration_s: f64,
    /// SHA-256 of the effective configuration, as `selfother config` prints it (so `--rules`
    /// and `--config` too).
    pub config_sha256: String,
    /// SHA-256 of the contingency classifier's weights, as `train-contingency` writes them.
    pub contingency_sha256: String,
    /// Trials in the whole suite (the length of its job list).
    pub suite_trials: usize,
    /// `--camera-latency`, frames; null: the scenes' own (0). (Absent in files written
    /// before it existed: null.)
    #[serde(default)]
    pub camera_latency_frames: Option<u32>,
}

/// Why a plan names no suite this binary has.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PlanError {
    #[error("no suite is called {0:?}")]
    Suite(String),
    #[error("no sweep is called {0:?}")]
    Sweep(String),
    #[error("--sweep picks sweeps of --suite robustness")]
    SweepOutsideRobustness,
    #[error("the classifier's weights cannot be written for their hash: {0}")]
    Classifier(String),
}

impl Plan {
    /// The plan of `suite` with `sweeps` (`--sweep`: empty for all) on `splits`, `trials`
    /// per condition (`--trials`), with what `every` trial shares (the hashes of its
    /// configuration and classifier).
    pub fn new(
        suite: &str,
        sweeps: &[String],
        splits: &[Split],
        trials: Option<usize>,
        every: &Trials,
    ) -> Result<Plan, PlanError> {
        let sweeps: Vec<String> = if suite == "robustness" {
            if let Some(bad) = sweeps.iter().find(|s| robustness::sweep(s).is_none()) {
                return Err(PlanError::Sweep(bad.clone()));
            }
            robustness::NAMES
                .iter()
                .filter(|n| sweeps.is_empty() || sweeps.iter().any(|s| s == *n))
                .map(|n| n.to_string())
                .collect()
        } else if sweeps.is_empty() {
            Vec::new()
        } else {
            return Err(PlanError::SweepOutsideRobustness);
        };
        let mut weights = Vec::new();
        every
            .contingency
            .save(&mut weights)
            .map_err(|e| PlanError::Classifier(e.to_string()))?;
        let mut plan = Plan {
            suite: suite.to_owned(),
            sweeps,
            splits: splits.to_vec(),
            trials,
            max_duration_s: every.max_duration_s,
            config_sha256: sha256_hex(every.config.to_toml().as_bytes()),
            contingency_sha256: sha256_hex(&weights),
            suite_trials: 0,
            camera_latency_frames: every.camera_latency_frames,
        };
        plan.suite_trials = plan.jobs()?.len();
        Ok(plan)
    }

    /// The suite's conditions.
    pub fn conditions(&self) -> Result<Vec<Condition>, PlanError> {
        match self.suite.as_str() {
            "paper" | "smoke" if self.sweeps.is_empty() => {
                Ok(suite::paper(self.suite == "smoke", self.trials))
            }
            "paper" | "smoke" => Err(PlanError::SweepOutsideRobustness),
            "robustness" => match self.sweeps.iter().find(|s| robustness::sweep(s).is_none()) {
                Some(bad) => Err(PlanError::Sweep(bad.clone())),
                None => Ok(robustness::robustness(&self.sweeps, self.trials)),
            },
            other => Err(PlanError::Suite(other.to_owned())),
        }
    }

    /// The suite's job list ([`suite::all_jobs`]).
    pub fn jobs(&self) -> Result<Vec<(usize, suite::Job)>, PlanError> {
        Ok(suite::all_jobs(&self.conditions()?, &self.splits))
    }
}

/// A run as its JSON's `run` record has it: the plan, the shard, and the positions in the
/// suite's job list of the trials it ran.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Run {
    #[serde(flatten)]
    pub plan: Plan,
    pub shard: Shard,
    pub job_indices: Vec<usize>,
}

impl Run {
    /// `shard` of `plan`.
    pub fn new(plan: Plan, shard: Shard) -> Run {
        let job_indices = shard.positions(plan.suite_trials);
        Run {
            plan,
            shard,
            job_indices,
        }
    }
}

/// SHA-256 of `bytes`, in hexadecimal.
pub fn sha256_hex(bytes: &[u8]) -> String {
    format!("{:x}", Sha256::digest(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use actors::config::Config;
    use actors::contingency::ContingencyModel;

    #[test]
    fn k_of_n_parses_and_nothing_else_does() {
        assert_eq!("2/4".parse(), Shard::new(2, 4));
        assert_eq!("1/1".parse::<Shard>().unwrap(), Shard::WHOLE);
        assert_eq!(Shard::new(3, 7).unwrap().to_string(), "3/7");
        for (text, err) in [
            ("0/4", ShardError::Zero(0, 4)),
            ("1/0", ShardError::Zero(1, 0)),
            ("5/4", ShardError::Beyond(5, 4)),
            ("2", ShardError::Syntax("2".into())),
            ("a/b", ShardError::Syntax("a/b".into())),
            ("-1/4", ShardError::Syntax("-1/4".into())),
            ("1/2/3", ShardError::Syntax("1/2/3".into())),
        ] {
            assert_eq!(text.parse::<Shard>(), Err(err), "{text}");
        }
        let json = serde_json::to_string(&Shard::new(2, 3).unwrap()).unwrap();
        assert_eq!(json, "\"2/3\"");
        assert!(serde_json::from_str::<Shard>("\"4/3\"").is_err());
    }

    #[test]
    fn the_shards_cover_every_job_once_evenly() {
        for total in [0, 1, 9, 10, 11, 350] {
            for count in 1..=7 {
                let mut seen = vec![0; total];
                let mut sizes = Vec::new();
                for k in 1..=count {
                    let s = Shard::new(k, count).unwrap();
                    let p = s.positions(total);
                    assert!(p.iter().all(|&i| s.contains(i)));
                    assert_eq!(
                        (0..total).filter(|&i| s.contains(i)).count(),
                        p.len(),
                        "{s} of {total}"
                    );
                    for i in p.iter().copied() {
                        seen[i] += 1;
                    }
                    sizes.push(p.len());
                }
                assert!(seen.iter().all(|&n| n == 1), "{count} shards of {total}");
                let (lo, hi) = (sizes.iter().min(), sizes.iter().max());
                assert!(hi.unwrap() - lo.unwrap() <= 1, "{sizes:?}");
            }
        }
    }

    #[test]
    fn every_shard_of_the_paper_suite_has_every_condition() {
        let c = suite::paper(false, None);
        let all = suite::all_jobs(&c, &[Split::Test, Split::Dev]);
        for k in 1..=4 {
            let s = Shard::new(k, 4).unwrap();
            let mut groups: Vec<usize> = s.positions(all.len()).iter().map(|&i| all[i].0).collect();
            groups.sort();
            groups.dedup();
            assert_eq!(groups, (0..2 * c.len()).collect::<Vec<_>>(), "{s}");
        }
    }

    fn plan(suite: &str, sweeps: &[&str], config: &Config) -> Result<Plan, PlanError> {
        let sweeps: Vec<String> = sweeps.iter().map(|s| s.to_string()).collect();
        let every = Trials::new(config.clone(), ContingencyModel::shipped().unwrap());
        Plan::new(suite, &sweeps, &[Split::Test], Some(1), &every)
    }

    #[test]
    fn a_plan_names_its_sweeps_in_order_and_hashes_the_configuration() {
        let ours = plan("robustness", &["frame-drop", "delay"], &Config::default()).unwrap();
        assert_eq!(ours.sweeps, ["delay", "frame-drop"]);
        assert_eq!(ours.suite_trials, 7 + 4);
        assert_eq!(ours.conditions().unwrap().len(), 11);
        let all = plan("robustness", &[], &Config::default()).unwrap();
        assert_eq!(all.sweeps, robustness::NAMES);
        let paper = plan("robustness", &["frame-drop", "delay"], &Config::paper()).unwrap();
        assert_ne!(ours.config_sha256, paper.config_sha256);
        assert_eq!(ours.contingency_sha256, paper.contingency_sha256);
        assert_eq!(ours.config_sha256.len(), 64);
        let smoke = plan("smoke", &[], &Config::default()).unwrap();
        assert!(smoke.sweeps.is_empty());
        assert_eq!(smoke.suite_trials, 6);
        assert_eq!(
            plan("smoke", &["delay"], &Config::default()),
            Err(PlanError::SweepOutsideRobustness)
        );
        assert_eq!(
            plan("robustness", &["nope"], &Config::default()),
            Err(PlanError::Sweep("nope".into()))
        );
        let other = Plan {
            suite: "huge".into(),
            ..smoke
        };
        assert_eq!(
            other.conditions().err(),
            Some(PlanError::Suite("huge".into()))
        );
    }
}
