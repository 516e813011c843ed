//! The conditions of a suite and the trials that run them, with their seeds.
//!
//! Seeds: a mirror trial at placement p (1..=10) uses scene seed base + p (the placement, the
//! encoder noise) and trial seed base + 1000 p + t (the goal schedule's pauses, the forward
//! model's initialisation); every other trial i uses scene and trial seed base + i. The base is
//! the split's: `dev` 0 (the seeds the defaults were tuned on), `test` 1 000 000 (seeds nobody
//! tuned on). Nothing is picked.

use actors::evidence::Verdict;
use serde::{Deserialize, Serialize};
use sim::{SceneConfig, SceneKind};

/// Which seeds a suite runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// The seeds defaults may be tuned on.
    Dev,
    /// Held out: seeds nobody tuned on; what the README reports.
    Test,
}

impl Split {
    /// Added to every seed of the split.
    pub fn base(self) -> u64 {
        match self {
            Split::Dev => 0,
            Split::Test => 1_000_000,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Split::Dev => "dev",
            Split::Test => "test",
        }
    }
}

/// A change to a scene's defaults (a robustness sweep's parameter at one value).
#[derive(Debug, Clone, Copy)]
pub struct Tweak {
    /// What is swept, with its unit ("delay ms").
    pub parameter: &'static str,
    pub value: f64,
    pub apply: fn(&mut SceneConfig, f64),
}

/// One condition of a suite.
#[derive(Debug, Clone)]
pub struct Condition {
    pub name: String,
    pub scene: SceneKind,
    pub trials: usize,
    pub expected: Verdict,
    pub tweak: Option<Tweak>,
    /// Two agents in view: the trial runs [`NAMING_TAIL_S`] past its verdict (as the demo
    /// does) and records which blob it held "self", by the simulator's truth.
    pub names_blob: bool,
}

/// How long a two-agent trial goes on after its verdict, s, so that each blob's evidence can
/// settle (the demo's `--tail`).
pub const NAMING_TAIL_S: f64 = 5.0;

impl Condition {
    pub fn new(name: &str, scene: SceneKind, trials: usize, expected: Verdict) -> Self {
        Self {
            name: name.to_owned(),
            scene,
            trials,
            expected,
            tweak: None,
            names_blob: false,
        }
    }

    /// The swept parameter's value (robustness suites).
    pub fn value(&self) -> Option<f64> {
        self.tweak.map(|t| t.value)
    }

    /// Whether this is the condition a row names: `name` at the swept `value`.
    pub fn is(&self, name: &str, value: Option<f64>) -> bool {
        self.name == name && self.value() == value
    }

    /// The scene of a trial with `scene_seed`.
    pub fn scene_config(&self, scene_seed: u64) -> SceneConfig {
        let mut c = SceneConfig::new(self.scene, scene_seed);
        if let Some(t) = &self.tweak {
            (t.apply)(&mut c, t.value);
        }
        c
    }
}

/// The paper's conditions (Sec. 3.2, Table 1) and our extra rows: `paper` (mirror 10x10,
/// robot 100, human 100, sync 10, static 10, and the paper's limit, two agents at once:
/// `mirror+human` 20) or `smoke` (a few of each); `trials` overrides the count of every
/// condition.
pub fn paper(smoke: bool, trials: Option<usize>) -> Vec<Condition> {
    let n = |paper: usize, few: usize| trials.unwrap_or(if smoke { few } else { paper });
    vec![
        Condition::new("mirror", SceneKind::Mirror, n(100, 2), Verdict::SelfAgent),
        Condition::new("robot", SceneKind::Robot, n(100, 2), Verdict::Other),
        Condition::new("human", SceneKind::Human, n(100, 2), Verdict::Other),
        Condition::new("sync", SceneKind::Sync, n(10, 1), Verdict::SelfAgent),
        Condition::new("static", SceneKind::Static, n(10, 1), Verdict::Other),
        Condition {
            names_blob: true,
            ..Condition::new(
                "mirror+human",
                SceneKind::MirrorHuman,
                n(20, 1),
                Verdict::SelfAgent,
            )
        },
    ]
}

/// One trial to run.
#[derive(Debug, Clone)]
pub struct Job {
    /// Index into the conditions.
    pub condition: usize,
    pub scene_seed: u64,
    pub seed: u64,
}

/// Every trial of `conditions` on `split`'s seeds, condition by condition.
pub fn jobs(conditions: &[Condition], split: Split) -> Vec<Job> {
    let base = split.base();
    let mut out = Vec::new();
    for (ci, c) in conditions.iter().enumerate() {
        if c.scene.has_mirror() {
            let placements = c.trials.clamp(1, 10);
            for i in 0..c.trials {
                let (p, t) = ((i % placements) as u64 + 1, (i / placements) as u64);
                out.push(Job {
                    condition: ci,
                    scene_seed: base + p,
                    seed: base + 1000 * p + t,
                });
            }
        } else {
            out.extend((1..=c.trials as u64).map(|i| Job {
                condition: ci,
                scene_seed: base + i,
                seed: base + i,
            }));
        }
    }
    out
}

/// Every trial of `conditions` on each of `splits`: the suite's canonical order (split by
/// split, condition by condition, as [`jobs`]), each job with its group, the row it belongs to
/// (`split index * conditions + condition`). A shard runs the jobs at its positions in this
/// list ([`super::shard::Shard`]).
pub fn all_jobs(conditions: &[Condition], splits: &[Split]) -> Vec<(usize, Job)> {
    splits
        .iter()
        .enumerate()
        .flat_map(|(si, &s)| {
            jobs(conditions, s)
                .into_iter()
                .map(move |j| (si * conditions.len() + j.condition, j))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_split_s_jobs_follow_each_other_with_their_rows() {
        let c = paper(true, None);
        let one = jobs(&c, Split::Test).len();
        let all = all_jobs(&c, &[Split::Test, Split::Dev]);
        assert_eq!(all.len(), 2 * one);
        assert!(all[..one].iter().all(|(g, j)| *g == j.condition));
        assert!(all[one..].iter().all(|(g, j)| *g == c.len() + j.condition));
        assert_eq!(all[one].1.scene_seed, Split::Dev.base() + 1);
    }

    #[test]
    fn mirror_trials_spread_over_ten_placements() {
        let c = paper(false, None);
        let j = jobs(&c, Split::Dev);
        assert_eq!(j.len(), 100 + 100 + 100 + 10 + 10 + 20);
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
    fn the_test_split_shares_no_seed_with_dev() {
        let c = paper(false, None);
        let seeds = |split| {
            jobs(&c, split)
                .iter()
                .flat_map(|j| [j.scene_seed, j.seed])
                .collect::<std::collections::BTreeSet<_>>()
        };
        let (dev, test) = (seeds(Split::Dev), seeds(Split::Test));
        assert!(dev.is_disjoint(&test));
        assert_eq!(jobs(&c, Split::Test).len(), jobs(&c, Split::Dev).len());
    }
}
