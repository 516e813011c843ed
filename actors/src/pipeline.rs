//! The actors wired together: [`start`] runs any of them on a bus in the current actix
//! system (what `selfother actor NAME` does in its own process), and [`run_trial`] runs one
//! whole trial in this process — every actor on a fresh in-process bus, the simulator in
//! lock-step with a barrier on `SELF_EVIDENCE` — until the verdict (what `selfother demo` and
//! `selfother experiment` do).

use std::future::Future;
use std::pin::Pin;
use std::str::FromStr;
use std::sync::atomic::AtomicBool;
use std::sync::{mpsc, Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use bus::{Bus, BusError, BusExt, BytesHandler, ChannelStats, InprocBus};
use lcmtypes::selfother::{ActorStatus, JointVelocityCmd, SelfEvidence};
use sim::SceneConfig;

use crate::actor::contingency::ContingencyNode;
use crate::actor::evidence::{reason_of, verdict_of, EvidenceNode};
use crate::actor::forward_model::ForwardModelNode;
use crate::actor::inference::InferenceNode;
use crate::actor::perception::PerceptionNode;
use crate::actor::shell::{GetStatus, NodeHandle};
use crate::actor::{spawn, Mailbox, Node};
use crate::channels::{ARM_VELOCITY_CMD, SELF_EVIDENCE};
use crate::config::Config;
use crate::contingency::ContingencyModel;
use crate::edge::sim::{Barrier, ClockMode, SimNodeConfig, SimNodeError, SimNodeReport};
use crate::evidence::{Reason, Verdict};

/// The actors that run the algorithms (the simulator and the recorder are their own loops).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ActorKind {
    Perception,
    Contingency,
    ForwardModel,
    Inference,
    Evidence,
}

impl ActorKind {
    /// Every algorithm actor, upstream first.
    pub const ALL: [ActorKind; 5] = [
        ActorKind::Perception,
        ActorKind::Contingency,
        ActorKind::ForwardModel,
        ActorKind::Inference,
        ActorKind::Evidence,
    ];

    /// The actor's name (`selfother actor NAME`, `ACTOR_STATUS.actor`).
    pub fn name(self) -> &'static str {
        match self {
            ActorKind::Perception => PerceptionNode::NAME,
            ActorKind::Contingency => ContingencyNode::NAME,
            ActorKind::ForwardModel => ForwardModelNode::NAME,
            ActorKind::Inference => InferenceNode::NAME,
            ActorKind::Evidence => EvidenceNode::NAME,
        }
    }
}

impl FromStr for ActorKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        ActorKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = ActorKind::ALL.iter().map(|k| k.name()).collect();
                format!("no actor '{s}' (actors: {})", names.join(", "))
            })
    }
}

/// What the actors are made from.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Every algorithm's parameters.
    pub config: Config,
    /// The trial's seed: the goal schedule's pauses and the forward model's initialisation
    /// and shuffles (`forward_model.seed` is replaced by it).
    pub seed: u64,
    /// The contingency classifier.
    pub contingency: ContingencyModel,
    /// The `ACTOR_STATUS` period.
    pub heartbeat: Duration,
    /// How the actors queue their inputs: [`Mailbox::Every`] for trials and replays,
    /// [`Mailbox::Newest`] in real time (camera frames skipped when perception falls behind).
    pub mailbox: Mailbox,
}

/// Why actors or a trial could not run.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    #[error("bad configuration for the {actor} actor: {why}")]
    Config { actor: &'static str, why: String },
    #[error(transparent)]
    Bus(#[from] BusError),
    #[error(transparent)]
    Sim(#[from] SimNodeError),
    #[error("the actor system stopped unexpectedly")]
    ActorSystem,
}

type StatusFuture = Pin<Box<dyn Future<Output = Option<ActorStatus>> + Send>>;

/// A running actor, whatever its node.
trait Running: Send {
    fn status(&self) -> StatusFuture;
}

impl<N: Node> Running for NodeHandle<N> {
    fn status(&self) -> StatusFuture {
        let addr = self.addr.clone();
        Box::pin(async move { addr.send(GetStatus).await.ok() })
    }
}

/// Actors started by [`start`]; dropping this unsubscribes them.
pub struct Actors {
    running: Vec<Box<dyn Running>>,
}

impl Actors {
    /// Every actor's status now.
    pub fn statuses(&self) -> impl Future<Output = Vec<ActorStatus>> + Send {
        let asked: Vec<StatusFuture> = self.running.iter().map(|r| r.status()).collect();
        async move {
            let mut out = Vec::new();
            for status in asked {
                out.extend(status.await);
            }
            out
        }
    }
}

fn config_error(actor: &'static str) -> impl Fn(&dyn std::fmt::Display) -> PipelineError {
    move |e| PipelineError::Config {
        actor,
        why: e.to_string(),
    }
}

/// Starts the actors `kinds` on `bus`. Must be called inside an actix system.
pub fn start(
    bus: Arc<dyn Bus>,
    kinds: &[ActorKind],
    s: &Settings,
) -> Result<Actors, PipelineError> {
    let c = &s.config;
    let mut running: Vec<Box<dyn Running>> = Vec::new();
    for &kind in kinds {
        let bad = config_error(kind.name());
        let b = Arc::clone(&bus);
        let (hb, mb) = (s.heartbeat, s.mailbox);
        running.push(match kind {
            ActorKind::Perception => Box::new(spawn(
                b,
                PerceptionNode::new(c.perception).map_err(|e| bad(&e))?,
                hb,
                mb,
            )?),
            ActorKind::Contingency => Box::new(spawn(
                b,
                ContingencyNode::new(s.contingency.clone(), c.timing, c.tracks)
                    .map_err(|e| bad(&e))?,
                hb,
                mb,
            )?),
            ActorKind::ForwardModel => {
                let mut mdn = c.forward_model;
                mdn.seed = s.seed;
                Box::new(spawn(b, ForwardModelNode::new(mdn), hb, mb)?)
            }
            ActorKind::Inference => Box::new(spawn(
                b,
                InferenceNode::new(c.inference.clone(), c.goals, s.seed).map_err(|e| bad(&e))?,
                hb,
                mb,
            )?),
            ActorKind::Evidence => Box::new(spawn(
                b,
                EvidenceNode::new(c.evidence.clone()).map_err(|e| bad(&e))?,
                hb,
                mb,
            )?),
        });
    }
    Ok(Actors { running })
}

/// One in-process trial.
#[derive(Debug, Clone)]
pub struct TrialSpec {
    pub scene: SceneConfig,
    pub settings: Settings,
    /// Give up (undecided) after this much sim time, s.
    pub max_duration_s: f64,
    /// Sim time to go on after the verdict (for the plots), s.
    pub tail_s: f64,
    /// Lock-step: how long the simulator waits for a command or for the pipeline to answer a
    /// frame before going on.
    pub timeout: Duration,
    /// The bus: `inproc` (a fresh in-process bus, the default) or any bus URL (`udpm://…`
    /// lets `selfother record` or lcm-spy watch the trial).
    pub bus: String,
    /// Sum the in-process bus's delivery time ([`TrialOutcome::bus_delivery_s`]).
    pub account_bus: bool,
    /// Run the threads the trial starts on this CPU ([`crate::cpu`]: in lock-step they take
    /// turns, and on one CPU they hand over without waking another; a bus's own threads, LCM's
    /// or Zenoh's, started with the bus, are not pinned). Ignored when the camera has latency:
    /// then the camera draws while the actors work, on a CPU of its own. A CPU the kernel
    /// refuses is logged and the trial runs unpinned.
    pub cpu: Option<usize>,
}

impl TrialSpec {
    /// A trial of `scene` with the default settings and the classifier `contingency`.
    pub fn new(scene: SceneConfig, seed: u64, contingency: ContingencyModel) -> Self {
        Self {
            scene,
            settings: Settings {
                config: Config::default(),
                seed,
                contingency,
                heartbeat: crate::actor::shell::HEARTBEAT,
                // Lock-step: never more than one frame waits, so nothing would be skipped;
                // `Every` says so.
                mailbox: Mailbox::Every,
            },
            max_duration_s: 60.0,
            tail_s: 0.0,
            timeout: Duration::from_secs(5),
            bus: "inproc".into(),
            account_bus: false,
            cpu: None,
        }
    }
}

/// How a trial ended.
#[derive(Debug, Clone)]
pub struct TrialOutcome {
    /// The last `SELF_EVIDENCE` (its verdict, reason, time to decision); `None` if the
    /// pipeline never answered a frame.
    pub evidence: Option<SelfEvidence>,
    /// Sim time run, s.
    pub sim_time_s: f64,
    /// Wall time the trial took, s.
    pub wall_s: f64,
    pub sim: SimNodeReport,
    /// Every actor's status at the end (counters).
    pub statuses: Vec<ActorStatus>,
    /// The in-process bus's CPU time spent delivering, s ([`InprocBus::delivery_time`]);
    /// `None` on another bus or without [`TrialSpec::account_bus`].
    pub bus_delivery_s: Option<f64>,
}

impl TrialOutcome {
    /// The verdict; `None`: undecided.
    pub fn verdict(&self) -> Option<Verdict> {
        self.evidence.as_ref().and_then(|e| verdict_of(e.verdict))
    }

    /// Why the verdict is what it is; `None`: undecided.
    pub fn reason(&self) -> Option<Reason> {
        self.evidence
            .as_ref()
            .and_then(|e| reason_of(e.reason_code))
    }

    /// Seconds from the first observation to the verdict, if decided.
    pub fn time_to_decision_s(&self) -> Option<f64> {
        self.evidence
            .as_ref()
            .filter(|e| e.verdict != SelfEvidence::VERDICT_UNDECIDED)
            .map(|e| e.time_to_decision_s)
    }
}

/// Waits (at most `timeout`) for the command answering joint state `last`, the simulator's
/// last: it ends right after publishing it, without waiting for the answer. On the in-process
/// bus a message is handed to every subscriber before the next is delivered, so once the
/// answer is here the last joint state is in every actor's mailbox, ahead of the status
/// question: the counters then count every message of the trial, the same on every run
/// (otherwise whether the last joint state was counted depended on the machine's load).
fn await_last_command(answered: &(Mutex<i64>, Condvar), last: i64, timeout: Duration) {
    let (tick, changed) = answered;
    let tick = tick.lock().unwrap_or_else(|p| p.into_inner());
    let _ = changed
        .wait_timeout_while(tick, timeout, |t| *t < last)
        .unwrap_or_else(|p| p.into_inner());
}

/// Runs one trial in this process; `tap`, if given, sees every message on the bus (on the
/// thread that delivers it: keep it quick). Returns when the verdict is in (plus the tail) or
/// the maximum duration has passed.
pub fn run_trial(
    spec: &TrialSpec,
    tap: Option<BytesHandler>,
) -> Result<TrialOutcome, PipelineError> {
    // A fresh in-process bus per trial (trials may run side by side), or the URL's.
    let inproc = (spec.bus == "inproc").then(|| InprocBus::new("inproc"));
    if let (Some(b), true) = (&inproc, spec.account_bus) {
        b.account_delivery();
    }
    let bus: Arc<dyn Bus> = match &inproc {
        Some(b) => Arc::clone(b) as Arc<dyn Bus>,
        None => bus::open(&spec.bus)?,
    };
    let mut outcome = run_trial_on(bus, spec, tap)?;
    outcome.bus_delivery_s = inproc
        .filter(|_| spec.account_bus)
        .map(|b| b.delivery_time().as_secs_f64());
    Ok(outcome)
}

/// [`run_trial`] on `bus`, whatever `spec.bus` says: a bus of the caller's (a test's that
/// loses a message on the way).
pub fn run_trial_on(
    bus: Arc<dyn Bus>,
    spec: &TrialSpec,
    tap: Option<BytesHandler>,
) -> Result<TrialOutcome, PipelineError> {
    // Every thread below starts pinned, if the trial is to be (only the speed depends on it: a
    // refusal is logged and the trial runs where the kernel puts it).
    let _pinned = spec
        .cpu
        .filter(|_| spec.scene.camera.latency_frames == 0)
        .and_then(|cpu| {
            crate::cpu::pin(cpu)
                .inspect_err(|e| tracing::warn!("the trial runs unpinned: {e}"))
                .ok()
        });
    let (started_tx, started_rx) = mpsc::channel();
    let actor_bus = Arc::clone(&bus);
    let settings = spec.settings.clone();
    let actix_thread = std::thread::Builder::new()
        .name("actors".into())
        .spawn(move || {
            let system = actix::System::new();
            let actors = system.block_on(async {
                start(actor_bus, &ActorKind::ALL, &settings).map(|a| (a, actix::System::current()))
            });
            let ok = actors.is_ok();
            let _ = started_tx.send(actors);
            if ok {
                let _ = system.run();
            }
        })
        .map_err(|_| PipelineError::ActorSystem)?;
    let (actors, system) = started_rx
        .recv()
        .map_err(|_| PipelineError::ActorSystem)??;

    let stop = AtomicBool::new(false);
    let last = Arc::new(Mutex::new(None::<SelfEvidence>));
    let watch = {
        let last = Arc::clone(&last);
        bus.subscribe_msg::<SelfEvidence, _>(SELF_EVIDENCE, ChannelStats::new(), move |m| {
            *last.lock().unwrap_or_else(|p| p.into_inner()) = Some(m.msg);
        })?
    };
    let tap = tap.map(|t| bus.subscribe_bytes(".*", t)).transpose()?;
    // The newest tick a command answered (see `await_last_command`).
    let answered = Arc::new((Mutex::new(-1i64), Condvar::new()));
    let commands = {
        let answered = Arc::clone(&answered);
        bus.subscribe_msg::<JointVelocityCmd, _>(ARM_VELOCITY_CMD, ChannelStats::new(), move |m| {
            let (tick, changed) = &*answered;
            let mut tick = tick.lock().unwrap_or_else(|p| p.into_inner());
            *tick = (*tick).max(m.msg.tick);
            changed.notify_all();
        })?
    };

    let started = Instant::now();
    let sim = crate::edge::sim::run(
        &*bus,
        SimNodeConfig {
            duration_s: Some(spec.max_duration_s),
            barrier: Some(Barrier {
                channel: SELF_EVIDENCE.into(),
                timeout: spec.timeout,
            }),
            stop_after_verdict: Some(spec.tail_s),
            ..SimNodeConfig::new(
                spec.scene.clone(),
                ClockMode::LockStep {
                    timeout: spec.timeout,
                },
            )
        },
        &stop,
    );
    let wall_s = started.elapsed().as_secs_f64();
    if let Ok(report) = &sim {
        await_last_command(&answered, report.joint_states as i64 - 1, spec.timeout);
    }
    drop(commands);

    let (status_tx, status_rx) = mpsc::channel();
    system.arbiter().spawn(async move {
        let _ = status_tx.send(actors.statuses().await);
        actix::System::current().stop();
    });
    let statuses = status_rx
        .recv_timeout(Duration::from_secs(10))
        .unwrap_or_default();
    let _ = actix_thread.join();
    drop((watch, tap));
    let sim = sim?;
    let evidence = last.lock().unwrap_or_else(|p| p.into_inner()).take();
    Ok(TrialOutcome {
        sim_time_s: evidence
            .as_ref()
            .map_or(0.0, |e| e.header.utime as f64 * 1e-6),
        evidence,
        wall_s,
        sim,
        statuses,
        bus_delivery_s: None,
    })
}
