//! `selfother graph [--format text|dot] [--launch FILE [--host NAME]]`: the actors, the
//! channels between them (`actors::graph`), and any input nobody writes — an error.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use actors::graph::{self, ActorSpec, SpecKind};
use actors::pipeline::ActorKind;
use anyhow::{bail, Context};

use crate::launch::LaunchFile;

#[derive(clap::Args)]
pub struct Args {
    /// `text` (a line per actor, then per channel: writers -> readers) or `dot` (Graphviz).
    #[arg(long, default_value = "text", value_parser = ["text", "dot"])]
    format: String,
    /// Only the actors this launch file starts, on every host (default: every actor there is).
    #[arg(long, value_name = "FILE")]
    launch: Option<PathBuf>,
    /// Only the nodes `selfother launch FILE --host NAME` starts.
    #[arg(long, requires = "launch")]
    host: Option<String>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let actors = match &a.launch {
        Some(path) => launched(path, a.host.as_deref())?,
        None => graph::every_actor(),
    };
    match a.format.as_str() {
        "dot" => print!("{}", dot(&actors)),
        _ => print!("{}", text(&actors)),
    }
    graph::check(&actors).with_context(|| match &a.launch {
        Some(path) => format!("{}: an input has no writer", path.display()),
        None => "an input has no writer".to_owned(),
    })
}

/// The actors the launch file's nodes start, each once, in the file's order.
fn launched(path: &Path, host: Option<&str>) -> anyhow::Result<Vec<ActorSpec>> {
    let file = LaunchFile::load_any_bus(path)?;
    let nodes = match host {
        Some(_) => file.nodes_for(host),
        None => file.nodes.iter().collect(),
    };
    let mut actors: Vec<ActorSpec> = Vec::new();
    for node in nodes {
        let Some(started) = node.run.as_deref().and_then(started_by) else {
            eprintln!(
                "graph: node '{}' starts no actor the graph knows; left out",
                node.name
            );
            continue;
        };
        for s in started {
            if !actors.iter().any(|a| a.name == s.name) {
                actors.push(s);
            }
        }
    }
    if actors.is_empty() {
        bail!("{} starts no actor", path.display());
    }
    Ok(actors)
}

/// The actors a selfother command line starts (`None`: not one the graph knows).
fn started_by(run: &[String]) -> Option<Vec<ActorSpec>> {
    match run.first()?.as_str() {
        "demo" => Some(graph::in_process()),
        "record" => Some(vec![graph::recorder::SPEC]),
        "actor" => match run.get(1)?.as_str() {
            "all" => Some(ActorKind::ALL.map(ActorKind::spec).to_vec()),
            "sim" if run.iter().any(|a| a == "--wave") => Some(vec![graph::sim::WAVING]),
            name => graph::by_name(name).map(|s| vec![s]),
        },
        _ => None,
    }
}

fn kind(a: &ActorSpec) -> &'static str {
    match a.kind {
        SpecKind::Node(_) => "node",
        SpecKind::Edge => "edge",
        SpecKind::Tool => "tool",
    }
}

/// `items`, comma-separated, or `none`.
fn list(items: impl Iterator<Item = String>, none: &str) -> String {
    let items: Vec<String> = items.collect();
    if items.is_empty() {
        none.to_owned()
    } else {
        items.join(", ")
    }
}

fn optional(name: &str, optional: bool) -> String {
    if optional {
        format!("{name} (optional)")
    } else {
        name.to_owned()
    }
}

/// A line per actor (reads … / writes …), then a line per channel (writers -> readers; the
/// reader of a channel nobody writes is marked optional if it runs without it).
fn text(actors: &[ActorSpec]) -> String {
    let mut out = String::new();
    for a in actors {
        let reads = a.inputs.iter().map(|i| optional(i, a.optional.contains(i)));
        let _ = writeln!(
            out,
            "{:<13} {}  reads {} / writes {}",
            a.name,
            kind(a),
            list(reads, "nothing"),
            list(a.writes().map(str::to_owned), "nothing")
        );
    }
    out.push('\n');
    for c in graph::channels(actors) {
        let writers = c.writers.iter().map(|w| w.to_string());
        let unwritten = c.writers.is_empty();
        let readers = c
            .readers
            .iter()
            .map(|r| optional(r.actor, unwritten && r.optional));
        let _ = writeln!(
            out,
            "{:<16} {} -> {}",
            c.name,
            list(writers, "nobody"),
            list(readers, "nobody")
        );
    }
    out
}

/// Graphviz: the actors as boxes (edges bold, tools dashed), a labelled arrow per channel
/// from writer to reader (dashed when the reader runs without it).
fn dot(actors: &[ActorSpec]) -> String {
    let mut out = String::from("digraph selfother {\n  rankdir=LR;\n  node [shape=box];\n");
    for a in actors {
        let style = match a.kind {
            SpecKind::Node(_) => "solid",
            SpecKind::Edge => "bold",
            SpecKind::Tool => "dashed",
        };
        let _ = writeln!(out, "  \"{}\" [style={style}];", a.name);
    }
    for e in graph::edges(actors) {
        let style = if e.optional { ", style=dashed" } else { "" };
        let _ = writeln!(
            out,
            "  \"{}\" -> \"{}\" [label=\"{}\"{style}];",
            e.from, e.to, e.channel
        );
    }
    out.push_str("}\n");
    out
}
