//! `selfother launch FILE --scene S --seed N --out DIR`: one trial from a launch file. The
//! scene and seed go to the simulator edge (`actor sim`, `actor fake-tiago`, `demo`), the seed
//! also to the algorithm actors (their goal schedule and forward model); with `--out` a
//! recorder node writes `DIR/run.lcm`, from which the figures and `summary.json` are made
//! when the run ends.

use std::path::Path;

use super::file::Node;

/// What the command line asks of the trial.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Trial {
    pub scene: Option<String>,
    pub seed: Option<u64>,
}

/// The `actor` subcommands whose scene is the trial's.
const EDGES: [&str; 2] = ["sim", "fake-tiago"];
/// The `actor` subcommands whose seed is the trial's.
const SEEDED: [&str; 8] = [
    "sim",
    "fake-tiago",
    "perception",
    "contingency",
    "forward-model",
    "inference",
    "evidence",
    "all",
];

/// Sets option `flag` to `value` in `args`, replacing a value already there.
fn set(args: &mut Vec<String>, flag: &str, value: &str) {
    match args.iter().position(|a| a == flag) {
        Some(i) if i + 1 < args.len() => args[i + 1] = value.to_owned(),
        _ => args.extend([flag.to_owned(), value.to_owned()]),
    }
}

impl Trial {
    /// `node` with the trial's scene and seed in its command line, where they belong.
    pub fn apply(&self, node: &mut Node) {
        let Some(run) = node.run.as_mut() else { return };
        let (scene_here, seed_here) = match run.first().map(String::as_str) {
            Some("demo") => (true, true),
            Some("actor") => {
                let what = run.get(1).map_or("", String::as_str);
                (EDGES.contains(&what), SEEDED.contains(&what))
            }
            _ => (false, false),
        };
        if let (true, Some(scene)) = (scene_here, &self.scene) {
            set(run, "--scene", scene);
        }
        if let (true, Some(seed)) = (seed_here, self.seed) {
            set(run, "--seed", &seed.to_string());
        }
    }
}

/// The scene and seed the file's simulator edge runs (its `--scene`/`--seed`, else the
/// simulator's defaults: mirror, 0); without a simulating node (a real TIAGo) the scene is
/// `tiago` and the seed the algorithm actors' (the first `--seed` of one, else 0).
pub fn scene_and_seed(file: &super::LaunchFile) -> (String, u64) {
    let runs = || file.nodes.iter().filter_map(|n| n.run.as_ref());
    let actor_in = |run: &&Vec<String>, set: &[&str]| {
        run.first().is_some_and(|c| c == "actor")
            && run.get(1).is_some_and(|a| set.contains(&a.as_str()))
    };
    let value = |run: &Vec<String>, flag: &str| {
        run.iter()
            .position(|a| a == flag)
            .and_then(|i| run.get(i + 1))
            .cloned()
    };
    let seed = |run: &Vec<String>| value(run, "--seed").and_then(|s| s.parse().ok());
    let edge = runs().find(|run| run.first().is_some_and(|c| c == "demo") || actor_in(run, &EDGES));
    match edge {
        Some(run) => (
            value(run, "--scene").unwrap_or_else(|| "mirror".into()),
            seed(run).unwrap_or(0),
        ),
        None => (
            "tiago".into(),
            runs()
                .filter(|run| actor_in(run, &SEEDED))
                .find_map(seed)
                .unwrap_or(0),
        ),
    }
}

/// The recorder node of a trial with `--out DIR`.
pub fn recorder(log: &Path) -> Node {
    Node {
        name: "trial-recorder".into(),
        run: Some(vec![
            "record".into(),
            "-o".into(),
            log.display().to_string(),
        ]),
        exec: None,
        with_bus: true,
        host: None,
        respawn: true,
        required: false,
        env: Default::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(run: &[&str]) -> Node {
        Node {
            name: "n".into(),
            run: Some(run.iter().map(|s| s.to_string()).collect()),
            exec: None,
            with_bus: true,
            host: None,
            respawn: false,
            required: false,
            env: Default::default(),
        }
    }

    fn applied(run: &[&str]) -> Vec<String> {
        let t = Trial {
            scene: Some("robot".into()),
            seed: Some(7),
        };
        let mut n = node(run);
        t.apply(&mut n);
        n.run.unwrap()
    }

    #[test]
    fn scene_and_seed_go_where_they_belong() {
        assert_eq!(
            applied(&["actor", "fake-tiago", "--scene", "mirror", "--seed", "1"]),
            ["actor", "fake-tiago", "--scene", "robot", "--seed", "7"]
        );
        assert_eq!(
            applied(&["actor", "sim", "--clock", "scaled"]),
            ["actor", "sim", "--clock", "scaled", "--scene", "robot", "--seed", "7"]
        );
        assert_eq!(
            applied(&["actor", "inference", "--seed", "1"]),
            ["actor", "inference", "--seed", "7"]
        );
        assert_eq!(applied(&["actor", "ros1-bridge"]), ["actor", "ros1-bridge"]);
        assert_eq!(
            applied(&["record", "-o", "x.lcm"]),
            ["record", "-o", "x.lcm"]
        );
        let mut exec = node(&[]);
        exec.run = None;
        exec.exec = Some(vec!["roscore".into()]);
        Trial::default().apply(&mut exec);
        assert_eq!(exec.exec.unwrap(), ["roscore"]);
    }

    #[test]
    fn the_summary_names_the_edge_s_scene_or_the_robot_and_the_actors_seed() {
        let file = |runs: &[&[&str]]| super::super::LaunchFile {
            bus: "inproc".into(),
            stop_timeout_ms: 0,
            backoff_ms: 0,
            max_backoff_ms: 0,
            nodes: runs.iter().map(|r| node(r)).collect(),
        };
        let sim = file(&[
            &["actor", "inference", "--seed", "3"],
            &["actor", "sim", "--scene", "robot", "--seed", "7"],
        ]);
        assert_eq!(scene_and_seed(&sim), ("robot".into(), 7));
        let defaults = file(&[&["actor", "fake-tiago"]]);
        assert_eq!(scene_and_seed(&defaults), ("mirror".into(), 0));
        let robot = file(&[
            &["actor", "ros1-bridge", "--seed", "9"],
            &["actor", "forward-model", "--seed", "4"],
        ]);
        assert_eq!(scene_and_seed(&robot), ("tiago".into(), 4));
        assert_eq!(scene_and_seed(&file(&[])), ("tiago".into(), 0));
    }
}
