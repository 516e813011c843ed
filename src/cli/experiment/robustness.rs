//! The robustness suite (issue 11): what the paper could not show. Each sweep changes one
//! scene parameter of one condition, value by value, and every value is a condition of its
//! own (with its [`Tweak`]) run on the same seeds as the others, so the values differ in that
//! parameter only:
//!
//! - `delay`: the other robot copying our arm (scene `sync`) `delay_ms` late; 0 ms is the
//!   paper's perfect synchrony (expected "self"), any delay is expected "other" (the only
//!   ground truth there is: where "other" turns into "self" is what the curve shows);
//! - `mirror-distance`, `mirror-yaw`: the mirror fixed at one distance (the default draws
//!   0.9–1.4 m) or one yaw (default ±20°), the rest of the placement drawn as usual; a value
//!   where no placement keeps the arm visible makes its trials errors, not the suite's;
//! - `image-noise`: the camera's per-pixel noise, grey levels (default 1.5);
//! - `frame-drop`: the probability that a camera frame is lost (not published);
//! - `joint-noise`: the encoders' position and velocity noise, both scaled from the defaults.
//!
//! All but `delay` run the mirror, expected "self".

use actors::evidence::Verdict;
use sim::{SceneConfig, SceneKind};

use super::suite::{Condition, Tweak};

/// Trials per value unless `--trials` says otherwise (the mirror's over 10 placements).
pub const DEFAULT_TRIALS: usize = 10;

/// One parameter swept over values.
#[derive(Debug, Clone, Copy)]
pub struct Sweep {
    /// `--sweep NAME`; the rows' `condition`.
    pub name: &'static str,
    /// What the figure's title says is swept.
    pub title: &'static str,
    pub scene: SceneKind,
    /// The rows' `parameter`, with its unit.
    pub parameter: &'static str,
    /// The x axis.
    pub axis: &'static str,
    pub values: &'static [f64],
    /// Sets the parameter on a scene's defaults.
    pub apply: fn(&mut SceneConfig, f64),
    /// The verdict expected at a value.
    pub expected: fn(f64) -> Verdict,
    /// The expectation in words (the figure's subtitle).
    pub expectation: &'static str,
}

fn always_self(_: f64) -> Verdict {
    Verdict::SelfAgent
}

/// The sweeps, in the order they run.
pub const SWEEPS: [Sweep; 6] = [
    Sweep {
        name: "delay",
        title: "the other robot's delay: it copies our arm that late",
        scene: SceneKind::Sync,
        parameter: "delay_ms",
        axis: "delay of the copy (ms)",
        values: &[0.0, 33.0, 100.0, 200.0, 300.0, 500.0, 1000.0],
        apply: |c, ms| c.other.copy_delay_s = ms / 1000.0,
        expected: |ms| {
            if ms == 0.0 {
                Verdict::SelfAgent
            } else {
                Verdict::Other
            }
        },
        expectation: "expected self at 0 ms (perfect synchrony), other at any delay",
    },
    Sweep {
        name: "mirror-distance",
        title: "the mirror's distance",
        scene: SceneKind::Mirror,
        parameter: "distance_m",
        axis: "distance of the mirror ahead of the base (m; default drawn from 0.9–1.4)",
        values: &[0.7, 0.9, 1.15, 1.4, 1.8],
        apply: |c, d| c.mirror.distance = [d, d],
        expected: always_self,
        expectation: "expected self",
    },
    Sweep {
        name: "mirror-yaw",
        title: "the mirror's angle",
        scene: SceneKind::Mirror,
        parameter: "yaw_deg",
        axis: "turn of the mirror about the vertical (degrees; default drawn from ±20)",
        values: &[0.0, 5.0, 10.0, 15.0, 20.0],
        apply: |c, deg| c.mirror.yaw_deg = [deg, deg],
        expected: always_self,
        expectation: "expected self",
    },
    Sweep {
        name: "image-noise",
        title: "image noise",
        scene: SceneKind::Mirror,
        parameter: "sigma",
        axis: "camera noise, standard deviation per pixel and channel (grey levels; default 1.5)",
        values: &[0.0, 1.5, 4.0, 8.0, 16.0],
        apply: |c, sigma| c.camera.noise_sigma = sigma,
        expected: always_self,
        expectation: "expected self",
    },
    Sweep {
        name: "frame-drop",
        title: "dropped camera frames",
        scene: SceneKind::Mirror,
        parameter: "p_drop",
        axis: "probability that a camera frame is lost",
        values: &[0.0, 0.1, 0.25, 0.5],
        apply: |c, p| c.camera.drop_probability = p,
        expected: always_self,
        expectation: "expected self",
    },
    Sweep {
        name: "joint-noise",
        title: "joint-state noise",
        scene: SceneKind::Mirror,
        parameter: "scale",
        axis: "encoder position and velocity noise, times the defaults (0.0005 rad, 0.002 rad/s)",
        values: &[0.0, 1.0, 2.0, 4.0, 8.0],
        apply: |c, k| {
            c.robot.encoder_noise *= k;
            c.robot.velocity_noise *= k;
        },
        expected: always_self,
        expectation: "expected self",
    },
];

/// Every sweep's name (`--sweep`'s values).
pub const NAMES: [&str; SWEEPS.len()] = {
    let mut names = [""; SWEEPS.len()];
    let mut i = 0;
    while i < SWEEPS.len() {
        names[i] = SWEEPS[i].name;
        i += 1;
    }
    names
};

/// The sweep named `name`.
pub fn sweep(name: &str) -> Option<&'static Sweep> {
    SWEEPS.iter().find(|s| s.name == name)
}

impl Sweep {
    /// A condition per value, `trials` trials each.
    pub fn conditions(&self, trials: usize) -> Vec<Condition> {
        self.values
            .iter()
            .map(|&value| Condition {
                tweak: Some(Tweak {
                    parameter: self.parameter,
                    value,
                    apply: self.apply,
                }),
                ..Condition::new(self.name, self.scene, trials, (self.expected)(value))
            })
            .collect()
    }
}

/// The conditions of the sweeps named in `only` (all when empty), in [`SWEEPS`]' order, with
/// `trials` per value (default [`DEFAULT_TRIALS`]).
pub fn robustness(only: &[String], trials: Option<usize>) -> Vec<Condition> {
    let trials = trials.unwrap_or(DEFAULT_TRIALS);
    SWEEPS
        .iter()
        .filter(|s| only.is_empty() || only.iter().any(|o| o == s.name))
        .flat_map(|s| s.conditions(trials))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::suite::{jobs, Split};
    use super::*;

    fn condition(name: &str, value: f64) -> Condition {
        robustness(&[name.to_owned()], Some(2))
            .into_iter()
            .find(|c| c.tweak.unwrap().value == value)
            .unwrap()
    }

    #[test]
    fn every_sweep_has_its_values_and_names_are_unique() {
        let values = |name| sweep(name).unwrap().values.to_vec();
        assert_eq!(
            values("delay"),
            [0.0, 33.0, 100.0, 200.0, 300.0, 500.0, 1000.0]
        );
        assert_eq!(values("mirror-yaw"), [0.0, 5.0, 10.0, 15.0, 20.0]);
        assert_eq!(values("frame-drop"), [0.0, 0.1, 0.25, 0.5]);
        assert_eq!(values("joint-noise"), [0.0, 1.0, 2.0, 4.0, 8.0]);
        // The default (1.5 grey levels) is one of the noise values.
        let default = SceneConfig::new(SceneKind::Mirror, 1).camera.noise_sigma;
        assert!(values("image-noise").contains(&default));
        // The distances span the default range and go beyond it on both sides.
        let [lo, hi] = SceneConfig::new(SceneKind::Mirror, 1).mirror.distance;
        let d = values("mirror-distance");
        assert!(d[0] < lo && *d.last().unwrap() > hi && d.contains(&lo) && d.contains(&hi));
        let mut names = NAMES.to_vec();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), SWEEPS.len());
        let all = robustness(&[], None);
        let n: usize = SWEEPS.iter().map(|s| s.values.len()).sum();
        assert_eq!(all.len(), n);
        assert!(all.iter().all(|c| c.trials == DEFAULT_TRIALS));
        assert_eq!(robustness(&["frame-drop".into()], Some(3)).len(), 4);
    }

    #[test]
    fn the_tweaks_set_their_fields_and_nothing_else() {
        let base = |scene| SceneConfig::new(scene, 7);
        let delayed = condition("delay", 200.0).scene_config(7);
        assert_eq!(delayed.scene, SceneKind::Sync);
        assert_eq!(delayed.other.copy_delay_s, 0.2);
        let sync = condition("delay", 0.0);
        assert_eq!(
            sync.scene_config(7),
            base(SceneKind::Sync),
            "0 ms is today's sync"
        );
        assert_eq!(sync.expected, Verdict::SelfAgent);
        assert_eq!(condition("delay", 33.0).expected, Verdict::Other);

        let mut want = base(SceneKind::Mirror);
        want.mirror.distance = [1.8, 1.8];
        assert_eq!(condition("mirror-distance", 1.8).scene_config(7), want);
        let mut want = base(SceneKind::Mirror);
        want.mirror.yaw_deg = [15.0, 15.0];
        assert_eq!(condition("mirror-yaw", 15.0).scene_config(7), want);
        let mut want = base(SceneKind::Mirror);
        want.camera.noise_sigma = 8.0;
        assert_eq!(condition("image-noise", 8.0).scene_config(7), want);
        let mut want = base(SceneKind::Mirror);
        want.camera.drop_probability = 0.25;
        assert_eq!(condition("frame-drop", 0.25).scene_config(7), want);
        let mut want = base(SceneKind::Mirror);
        want.robot.encoder_noise *= 4.0;
        want.robot.velocity_noise *= 4.0;
        assert_eq!(condition("joint-noise", 4.0).scene_config(7), want);
        assert_eq!(
            condition("joint-noise", 1.0).scene_config(7),
            base(SceneKind::Mirror)
        );
        for c in robustness(&[], Some(1)) {
            let scene = c.scene_config(3);
            scene
                .validate()
                .unwrap_or_else(|e| panic!("{}: {e}", c.name));
            assert_eq!(scene.seed, 3);
            if c.scene == SceneKind::Mirror {
                assert_eq!(c.expected, Verdict::SelfAgent);
            }
        }
    }

    #[test]
    fn every_value_runs_the_same_seeds_and_splits_share_none() {
        let c = robustness(&[], None);
        let seeds = |split, condition| {
            jobs(&c, split)
                .iter()
                .filter(|j| j.condition == condition)
                .map(|j| (j.scene_seed, j.seed))
                .collect::<Vec<_>>()
        };
        // Values of a sweep differ in their parameter only: the same seeds.
        let delay: Vec<usize> = (0..c.len()).filter(|&i| c[i].name == "delay").collect();
        for &i in &delay {
            assert_eq!(seeds(Split::Test, i), seeds(Split::Test, delay[0]));
        }
        // The mirror's trials spread over the 10 placements.
        let i = c.iter().position(|c| c.name == "image-noise").unwrap();
        let mut placements: Vec<u64> = seeds(Split::Dev, i).iter().map(|s| s.0).collect();
        placements.dedup();
        assert_eq!(placements.len(), 10);
        let all = |split| {
            jobs(&c, split)
                .iter()
                .flat_map(|j| [j.scene_seed, j.seed])
                .collect::<std::collections::BTreeSet<_>>()
        };
        assert!(all(Split::Dev).is_disjoint(&all(Split::Test)));
    }
}
