//! `selfother graph`: every launch file in `launch/` starts a connected pipeline whose inputs
//! all have a writer; the DOT output is a graph of one box per actor; a launch file without
//! perception is refused naming `VISUAL_FEATURES`.

use std::collections::BTreeSet;
use std::process::{Command, Output};

fn selfother(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_selfother"))
        .args(args)
        .output()
        .unwrap()
}

fn stdout(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// The actors of the text output: the first word of each line before the channels.
fn text_actors(text: &str) -> Vec<String> {
    text.lines()
        .take_while(|l| !l.is_empty())
        .map(|l| l.split_whitespace().next().unwrap().to_owned())
        .collect()
}

/// A DOT graph, read as `selfother graph --format dot` writes it.
struct Dot {
    nodes: Vec<String>,
    /// (from, to, label)
    edges: Vec<(String, String, String)>,
}

fn parse_dot(text: &str) -> Dot {
    assert!(text.starts_with("digraph selfother {"), "{text}");
    let mut depth = 0i32;
    for c in text.chars() {
        depth += match c {
            '{' => 1,
            '}' => -1,
            _ => 0,
        };
        assert!(depth >= 0, "a '}}' closes nothing: {text}");
    }
    assert_eq!(depth, 0, "unbalanced braces: {text}");
    assert!(text.trim_end().ends_with('}'));
    let unquote = |s: &str| {
        let s = s.trim();
        assert!(s.starts_with('"') && s.ends_with('"'), "not quoted: {s}");
        s.trim_matches('"').to_owned()
    };
    let mut dot = Dot {
        nodes: Vec::new(),
        edges: Vec::new(),
    };
    for line in text.lines().map(str::trim).filter(|l| l.starts_with('"')) {
        assert!(line.ends_with("];"), "{line}");
        let (statement, attrs) = line.split_once(" [").unwrap();
        match statement.split_once(" -> ") {
            Some((from, to)) => {
                let label = attrs.split_once("label=\"").unwrap().1;
                let label = label.split_once('"').unwrap().0.to_owned();
                dot.edges.push((unquote(from), unquote(to), label));
            }
            None => dot.nodes.push(unquote(statement)),
        }
    }
    dot
}

/// Whether the arrows join every node into one piece.
fn connected(dot: &Dot) -> bool {
    let mut reached = BTreeSet::from([dot.nodes[0].clone()]);
    loop {
        let before = reached.len();
        for (from, to, _) in &dot.edges {
            if reached.contains(from) || reached.contains(to) {
                reached.insert(from.clone());
                reached.insert(to.clone());
            }
        }
        if reached.len() == before {
            return reached.len() == dot.nodes.len();
        }
    }
}

#[test]
fn every_launch_file_starts_a_connected_pipeline_whose_inputs_all_have_a_writer() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/launch");
    let mut checked = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension() != Some("toml".as_ref()) {
            continue;
        }
        let file = path.to_str().unwrap();
        let text = stdout(&selfother(&["graph", "--launch", file]));
        let dot = parse_dot(&stdout(&selfother(&[
            "graph", "--format", "dot", "--launch", file,
        ])));
        assert_eq!(dot.nodes, text_actors(&text), "{file}");
        for (from, to, _) in &dot.edges {
            assert!(dot.nodes.contains(from) && dot.nodes.contains(to), "{file}");
        }
        assert!(connected(&dot), "{file}: not one connected graph:\n{text}");
        checked += 1;
    }
    assert!(checked >= 3, "{checked} launch files");
}

#[test]
fn the_dot_output_has_a_box_per_actor_and_an_arrow_per_channel() {
    let text = stdout(&selfother(&["graph"]));
    let dot = parse_dot(&stdout(&selfother(&["graph", "--format", "dot"])));
    let actors = text_actors(&text);
    assert_eq!(dot.nodes, actors);
    for name in ["sim", "ros1-bridge", "perception", "evidence", "recorder"] {
        assert!(actors.iter().any(|a| a == name), "{name}: {text}");
    }
    let arrow = |from: &str, to: &str, label: &str| {
        dot.edges
            .iter()
            .any(|e| (e.0.as_str(), e.1.as_str(), e.2.as_str()) == (from, to, label))
    };
    assert!(arrow("sim", "perception", "CAMERA_RGB"));
    assert!(arrow("ros1-bridge", "perception", "CAMERA_RGB"));
    assert!(arrow("inference", "sim", "ARM_VELOCITY_CMD"));
    assert!(arrow("evidence", "recorder", "SELF_EVIDENCE"));
    assert!(connected(&dot));
}

#[test]
fn a_launch_file_without_perception_is_refused_naming_visual_features() {
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-perception.toml");
    let mut launch = String::from("bus = \"inproc\"\n");
    for actor in [
        "contingency",
        "forward-model",
        "inference",
        "evidence",
        "sim",
    ] {
        launch += &format!("[[node]]\nname = \"{actor}\"\nrun = [\"actor\", \"{actor}\"]\n");
    }
    std::fs::write(&path, &launch).unwrap();
    let out = selfother(&["graph", "--launch", path.to_str().unwrap()]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("nobody writes VISUAL_FEATURES (read by contingency, inference)"),
        "{err}"
    );
    // With perception the same file passes.
    launch += "[[node]]\nname = \"perception\"\nrun = [\"actor\", \"perception\"]\n";
    std::fs::write(&path, &launch).unwrap();
    stdout(&selfother(&["graph", "--launch", path.to_str().unwrap()]));
}
