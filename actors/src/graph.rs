//! The dataflow of the whole system: which actor reads and writes which channel.
//!
//! Each algorithm actor declares its channels on its [`Node`] (`INPUTS`, `OUTPUTS`; the shell
//! adds the `ACTOR_STATUS` heartbeat); the actors that are not nodes — the simulator
//! ([`sim`]), the ROS 1 bridge ([`ros1_bridge`]), the fake TIAGo ([`fake_tiago`]) and the
//! recorder ([`recorder`]) — declare theirs here. From a set of [`ActorSpec`]s come its [`channels`] with their writers and
//! readers, the [`edges`] between actors, and [`check`]: has every input a writer in the set?

use bus::ChannelPattern;

use crate::actor::contingency::ContingencyNode;
use crate::actor::evidence::EvidenceNode;
use crate::actor::forward_model::ForwardModelNode;
use crate::actor::inference::InferenceNode;
use crate::actor::perception::PerceptionNode;
use crate::actor::Node;
use crate::channels::ACTOR_STATUS;
use crate::pipeline::ActorKind;

/// What an actor is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpecKind {
    /// An algorithm actor: a [`Node`] in the shell.
    Node(ActorKind),
    /// A clock source at the edge of the graph: the simulator or the robot's bridge.
    Edge,
    /// A tool that only watches: the recorder.
    Tool,
}

/// One actor's channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ActorSpec {
    /// `ACTOR_STATUS.actor`, `selfother actor NAME`.
    pub name: &'static str,
    pub kind: SpecKind,
    /// What it subscribes to: channel names or patterns (regular expressions matching the
    /// whole name, as the bus takes them).
    pub inputs: &'static [&'static str],
    /// The inputs it also runs without (some of `inputs`).
    pub optional: &'static [&'static str],
    /// What it publishes, but for a node's heartbeat (see [`ActorSpec::writes`]).
    pub outputs: &'static [&'static str],
}

impl ActorSpec {
    /// Every channel it writes: its outputs and, for a node, the shell's `ACTOR_STATUS`.
    pub fn writes(&self) -> impl Iterator<Item = &'static str> {
        let heartbeat = matches!(self.kind, SpecKind::Node(_)).then_some(ACTOR_STATUS);
        self.outputs.iter().copied().chain(heartbeat)
    }

    /// Whether it reads `channel`, and if so whether it runs without it.
    fn reader_of(&self, channel: &str) -> Option<Reader> {
        let mut matching = self.inputs.iter().filter(|&&i| matches(i, channel));
        let first = matching.next()?;
        let optional = std::iter::once(first)
            .chain(matching)
            .all(|i| self.optional.contains(i));
        Some(Reader {
            actor: self.name,
            optional,
        })
    }
}

/// Whether the input pattern `pattern` takes `channel`.
fn matches(pattern: &str, channel: &str) -> bool {
    pattern == channel || ChannelPattern::new(pattern).is_ok_and(|p| p.matches(channel))
}

impl ActorKind {
    /// The actor's channels, as its node declares them.
    pub fn spec(self) -> ActorSpec {
        fn node<N: Node>(kind: ActorKind) -> ActorSpec {
            ActorSpec {
                name: N::NAME,
                kind: SpecKind::Node(kind),
                inputs: N::INPUTS,
                optional: &[],
                outputs: N::OUTPUTS,
            }
        }
        match self {
            ActorKind::Perception => node::<PerceptionNode>(self),
            ActorKind::Contingency => node::<ContingencyNode>(self),
            ActorKind::ForwardModel => node::<ForwardModelNode>(self),
            ActorKind::Inference => node::<InferenceNode>(self),
            ActorKind::Evidence => node::<EvidenceNode>(self),
        }
    }
}

/// The simulated TIAGo ([`crate::sim`], `selfother actor sim`): the clock source in place
/// of the robot.
pub mod sim {
    use super::{ActorSpec, SpecKind};
    use crate::channels::{
        ACTOR_STATUS, ARM_VELOCITY_CMD, CAMERA_RGB, JOINT_STATE, SELF_EVIDENCE, SIM_TRUTH,
    };

    /// `ARM_VELOCITY_CMD` moves the arm; `SELF_EVIDENCE` is the lock-step barrier
    /// (`--barrier`) and ends the run (`--stop-after-verdict`); `ACTOR_STATUS` tells who has
    /// started (`--start-after`).
    pub const INPUTS: &[&str] = &[ARM_VELOCITY_CMD, SELF_EVIDENCE, ACTOR_STATUS];
    /// The inputs only options use.
    pub const OPTIONAL: &[&str] = &[SELF_EVIDENCE, ACTOR_STATUS];
    pub const OUTPUTS: &[&str] = &[JOINT_STATE, CAMERA_RGB, SIM_TRUTH, ACTOR_STATUS];
    pub const SPEC: ActorSpec = ActorSpec {
        name: "sim",
        kind: SpecKind::Edge,
        inputs: INPUTS,
        optional: OPTIONAL,
        outputs: OUTPUTS,
    };
    /// With `--wave`: the arm follows the built-in wave, commands are only counted.
    pub const WAVING: ActorSpec = ActorSpec {
        optional: INPUTS,
        ..SPEC
    };
}

/// The ROS 1 bridge: the TIAGo's joint states and head camera onto the bus, the arm
/// commands to the robot.
pub mod ros1_bridge {
    use super::{ActorSpec, SpecKind};
    use crate::channels::{ACTOR_STATUS, ARM_VELOCITY_CMD, CAMERA_RGB, JOINT_STATE};

    pub const INPUTS: &[&str] = &[ARM_VELOCITY_CMD];
    pub const OUTPUTS: &[&str] = &[JOINT_STATE, CAMERA_RGB, ACTOR_STATUS];
    pub const SPEC: ActorSpec = ActorSpec {
        name: "ros1-bridge",
        kind: SpecKind::Edge,
        inputs: INPUTS,
        optional: &[],
        outputs: OUTPUTS,
    };
}

/// The fake TIAGo (`selfother actor fake-tiago`): the simulator on ROS topics, which the
/// ROS 1 bridge brings onto the bus; on the bus itself only its heartbeat, and the verdict it
/// may stop after.
pub mod fake_tiago {
    use super::{ActorSpec, SpecKind};
    use crate::channels::{ACTOR_STATUS, SELF_EVIDENCE};

    pub const INPUTS: &[&str] = &[SELF_EVIDENCE];
    pub const OUTPUTS: &[&str] = &[ACTOR_STATUS];
    pub const SPEC: ActorSpec = ActorSpec {
        name: "fake-tiago",
        kind: SpecKind::Edge,
        inputs: INPUTS,
        optional: INPUTS,
        outputs: OUTPUTS,
    };
}

/// The recorder (`selfother record`, `selfother actor recorder`): every channel to an LCM
/// log (`--channel` narrows it; the graph does not).
pub mod recorder {
    use super::{ActorSpec, SpecKind};

    pub const INPUTS: &[&str] = &[".*"];
    pub const OUTPUTS: &[&str] = &[];
    pub const SPEC: ActorSpec = ActorSpec {
        name: "recorder",
        kind: SpecKind::Tool,
        inputs: INPUTS,
        optional: INPUTS,
        outputs: OUTPUTS,
    };
}

/// The trial of `selfother demo` and `selfother experiment` ([`crate::pipeline::run_trial`]):
/// the simulator and every algorithm actor.
pub fn in_process() -> Vec<ActorSpec> {
    std::iter::once(sim::SPEC)
        .chain(ActorKind::ALL.map(ActorKind::spec))
        .collect()
}

/// Every actor there is: the simulator and the ROS 1 bridge (either drives the pipeline),
/// the algorithm actors, upstream first, and the recorder.
pub fn every_actor() -> Vec<ActorSpec> {
    let mut all = in_process();
    all.insert(1, ros1_bridge::SPEC);
    all.insert(2, fake_tiago::SPEC);
    all.push(recorder::SPEC);
    all
}

/// The actor called `name`, among [`every_actor`].
pub fn by_name(name: &str) -> Option<ActorSpec> {
    every_actor().into_iter().find(|a| a.name == name)
}

/// A reader of a channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reader {
    pub actor: &'static str,
    /// It runs without the channel.
    pub optional: bool,
}

/// A channel of a set of actors (or an input no written channel matches).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    pub name: &'static str,
    /// The actors that write it, in the set's order.
    pub writers: Vec<&'static str>,
    /// The actors that read it, in the set's order.
    pub readers: Vec<Reader>,
}

/// Every channel the actors write, the first written first, with its writers and readers;
/// then every input that matches none of them, with no writer.
pub fn channels(actors: &[ActorSpec]) -> Vec<Channel> {
    let mut out: Vec<Channel> = Vec::new();
    for a in actors {
        for name in a.writes() {
            match out.iter_mut().find(|c| c.name == name) {
                Some(c) if c.writers.contains(&a.name) => {}
                Some(c) => c.writers.push(a.name),
                None => out.push(Channel {
                    name,
                    writers: vec![a.name],
                    readers: Vec::new(),
                }),
            }
        }
    }
    for c in &mut out {
        c.readers = actors.iter().filter_map(|a| a.reader_of(c.name)).collect();
    }
    let written = out.len();
    for a in actors {
        for &input in a.inputs {
            if out[..written].iter().any(|c| matches(input, c.name)) {
                continue;
            }
            let reader = Reader {
                actor: a.name,
                optional: a.optional.contains(&input),
            };
            match out.iter_mut().find(|c| c.name == input) {
                Some(c) => c.readers.push(reader),
                None => out.push(Channel {
                    name: input,
                    writers: Vec::new(),
                    readers: vec![reader],
                }),
            }
        }
    }
    out
}

/// Messages on `channel` from one actor to another (an actor's own messages are no edge).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Edge {
    pub channel: &'static str,
    pub from: &'static str,
    pub to: &'static str,
    /// The reader runs without them.
    pub optional: bool,
}

/// Every edge between the actors, channel by channel as [`channels`] orders them.
pub fn edges(actors: &[ActorSpec]) -> Vec<Edge> {
    let mut out = Vec::new();
    for c in channels(actors) {
        for &from in &c.writers {
            for r in c.readers.iter().filter(|r| r.actor != from) {
                out.push(Edge {
                    channel: c.name,
                    from,
                    to: r.actor,
                    optional: r.optional,
                });
            }
        }
    }
    out
}

/// Inputs no actor of the set writes, each with the actors that need it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", describe(.0))]
pub struct Unproduced(pub Vec<Channel>);

fn describe(missing: &[Channel]) -> String {
    let lines: Vec<String> = missing
        .iter()
        .map(|c| {
            let readers: Vec<_> = c.readers.iter().map(|r| r.actor).collect();
            format!("nobody writes {} (read by {})", c.name, readers.join(", "))
        })
        .collect();
    lines.join("; ")
}

/// Checks that every input of `actors` has a writer among them, unless the reader runs
/// without it.
pub fn check(actors: &[ActorSpec]) -> Result<(), Unproduced> {
    let missing: Vec<Channel> = channels(actors)
        .into_iter()
        .filter(|c| c.writers.is_empty())
        .map(|mut c| {
            c.readers.retain(|r| !r.optional);
            c
        })
        .filter(|c| !c.readers.is_empty())
        .collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(Unproduced(missing))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::channels::*;

    fn edge(edges: &[Edge], channel: &str, from: &str, to: &str) -> Option<Edge> {
        edges
            .iter()
            .copied()
            .find(|e| (e.channel, e.from, e.to) == (channel, from, to))
    }

    #[test]
    fn the_in_process_pipeline_is_closed() {
        let actors = in_process();
        check(&actors).unwrap();
        let e = edges(&actors);
        assert!(edge(&e, CAMERA_RGB, "sim", "perception").is_some());
        assert!(edge(&e, ARM_VELOCITY_CMD, "inference", "sim").is_some());
        assert!(edge(&e, SELF_EVIDENCE, "evidence", "sim").unwrap().optional);
        assert!(edge(&e, ACTOR_STATUS, "forward-model", "evidence").is_some());
        assert!(edge(&e, ACTOR_STATUS, "evidence", "evidence").is_none());
        // SIM_TRUTH is for the recorder and the figures: nobody in the trial reads it.
        let truth = channels(&actors).into_iter().find(|c| c.name == SIM_TRUTH);
        assert!(truth.unwrap().readers.is_empty());
    }

    #[test]
    fn the_recorder_reads_every_channel_and_needs_none() {
        let all = every_actor();
        check(&all).unwrap();
        for c in channels(&all) {
            assert!(
                c.readers.iter().any(|r| r.actor == "recorder"),
                "{}",
                c.name
            );
            assert!(!c.writers.is_empty(), "{}", c.name);
        }
        check(&[recorder::SPEC]).unwrap();
    }

    #[test]
    fn a_missing_writer_names_the_channel_and_its_readers() {
        let without: Vec<_> = in_process()
            .into_iter()
            .filter(|a| a.name != "perception")
            .collect();
        let e = check(&without).unwrap_err();
        assert_eq!(e.0.len(), 1, "{e}");
        assert_eq!(
            e.to_string(),
            "nobody writes VISUAL_FEATURES (read by contingency, inference)"
        );
        // The waving simulator runs alone; the commanded one needs inference.
        check(&[sim::WAVING]).unwrap();
        let e = check(&[sim::SPEC]).unwrap_err().to_string();
        assert_eq!(e, "nobody writes ARM_VELOCITY_CMD (read by sim)");
    }
}
