//! The actors together in one process (`actors::pipeline`): garbage on any input is counted
//! and changes nothing; the same seed gives the same messages; the mirror ends "self", the
//! other robot and the static room "other"; every actor publishes what `actors::graph` says.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use actors::channels::*;
use actors::contingency::ContingencyModel;
use actors::evidence::{BlobChoice, Reason, Verdict};
use actors::pipeline::{run_trial, run_trial_on, start, ActorKind, Settings, TrialSpec};
use bus::{Bus, BusError, Handler, InprocBus, Subscription};
use lcmtypes::selfother::{ActorStatus, Contingency, Header, SelfEvidence, SimTruth};
use lcmtypes::{Message, Reader};
use sim::{SceneConfig, SceneKind};

fn spec(scene: SceneKind, seed: u64) -> TrialSpec {
    TrialSpec::new(
        SceneConfig::new(scene, seed),
        seed,
        ContingencyModel::shipped().unwrap(),
    )
}

/// What a trial published.
struct Trial {
    /// Every payload on the channels asked for, in order, by channel.
    by_channel: BTreeMap<String, Vec<Vec<u8>>>,
    verdict: Option<Verdict>,
    /// Why (`None`: undecided).
    reason: Option<Reason>,
    /// Every (channel, `header.source`) seen.
    published: BTreeSet<(String, String)>,
}

impl Trial {
    /// Every payload on `channel`.
    fn on(&self, channel: &str) -> &[Vec<u8>] {
        self.by_channel.get(channel).map_or(&[], |m| m.as_slice())
    }
}

fn trial_channels(spec: &TrialSpec, channels: &[&'static str]) -> Trial {
    let channels = channels.to_vec();
    let seen = Arc::new(Mutex::new((BTreeMap::new(), BTreeSet::new())));
    let tap = {
        let seen = Arc::clone(&seen);
        Box::new(move |c: &Arc<str>, data: &[u8]| {
            let header = Header::decode_body(&mut Reader::new(&data[8..])).unwrap();
            let mut seen = seen.lock().unwrap();
            seen.1.insert((c.to_string(), header.source));
            if channels.contains(&&**c) {
                seen.0
                    .entry(c.to_string())
                    .or_insert_with(Vec::new)
                    .push(data.to_vec());
            }
        })
    };
    let out = run_trial(spec, Some(tap)).unwrap();
    let (by_channel, published) = seen.lock().unwrap().clone();
    Trial {
        by_channel,
        verdict: out.verdict(),
        reason: out.reason(),
        published,
    }
}

#[test]
fn the_same_seed_gives_the_same_messages() {
    let mut s = spec(SceneKind::Mirror, 2);
    s.max_duration_s = 3.0;
    let a = trial_channels(&s, &[BELIEF]).on(BELIEF).to_vec();
    let b = trial_channels(&s, &[BELIEF]).on(BELIEF).to_vec();
    assert_eq!(a.len(), 91, "one belief per frame");
    assert!(a == b, "beliefs differ between two runs of the same seed");
    let e1 = trial_channels(&s, &[SELF_EVIDENCE])
        .on(SELF_EVIDENCE)
        .to_vec();
    assert_eq!(e1.len(), 91, "one SELF_EVIDENCE per frame");
    for (i, m) in e1.iter().enumerate() {
        assert_eq!(SelfEvidence::decode(m).unwrap().header.seq, i as i64);
    }
}

#[test]
fn a_pinned_trial_runs_on_its_cpu_and_publishes_the_same() {
    let mut s = spec(SceneKind::Mirror, 2);
    s.max_duration_s = 2.0;
    let free = trial_channels(&s, &[BELIEF]).on(BELIEF).to_vec();
    let before = actors::cpu::allowed();
    let cpu = *before.last().unwrap();
    s.cpu = Some(cpu);
    // The CPUs of every thread that published (the simulator's and the actors').
    let seen = Arc::new(Mutex::new((BTreeSet::new(), Vec::new())));
    let tap = {
        let seen = Arc::clone(&seen);
        Box::new(move |c: &Arc<str>, data: &[u8]| {
            let mut seen = seen.lock().unwrap();
            seen.0.insert(actors::cpu::allowed());
            if &**c == BELIEF {
                seen.1.push(data.to_vec());
            }
        })
    };
    run_trial(&s, Some(tap)).unwrap();
    let (cpus, pinned) = seen.lock().unwrap().clone();
    assert_eq!(
        cpus,
        BTreeSet::from([vec![cpu]]),
        "every publisher on CPU {cpu}"
    );
    assert!(
        pinned == free,
        "a pinned trial publishes what a free one does"
    );
    assert_eq!(
        actors::cpu::allowed(),
        before,
        "the caller gets its CPUs back"
    );
    // A CPU the kernel refuses, and camera latency (the camera needs a CPU of its own): the
    // trial runs, unpinned.
    let unpinned = |s: &TrialSpec| {
        let seen = Arc::new(Mutex::new(BTreeSet::new()));
        let tap = {
            let seen = Arc::clone(&seen);
            Box::new(move |_: &Arc<str>, _: &[u8]| {
                seen.lock().unwrap().insert(actors::cpu::allowed());
            })
        };
        run_trial(s, Some(tap)).unwrap();
        let seen = seen.lock().unwrap().clone();
        seen
    };
    s.cpu = Some(usize::MAX);
    assert_eq!(unpinned(&s), BTreeSet::from([before.clone()]));
    s.cpu = Some(cpu);
    s.scene.camera.latency_frames = 1;
    assert_eq!(unpinned(&s), BTreeSet::from([before]));
}

#[test]
fn garbage_on_every_input_is_counted_and_the_actors_go_on() {
    let bus: Arc<dyn Bus> = InprocBus::new("inproc");
    let settings = Settings {
        config: Default::default(),
        seed: 1,
        contingency: ContingencyModel::shipped().unwrap(),
        heartbeat: Duration::from_secs(3600),
        mailbox: Default::default(),
    };
    let sys = actix::System::new();
    let statuses: Vec<ActorStatus> = sys.block_on(async {
        let actors = start(Arc::clone(&bus), &ActorKind::ALL, &settings).unwrap();
        for channel in [
            CAMERA_RGB,
            JOINT_STATE,
            VISUAL_FEATURES,
            CONTINGENCY,
            BELIEF,
            TRAINING_SET,
            MDN_MODEL,
            SELF_EVIDENCE,
            ACTOR_STATUS,
        ] {
            bus.publish(channel, b"\x01\x02 not a message").unwrap();
            bus.publish(channel, &[]).unwrap();
        }
        // A valid frame after the garbage still goes through perception.
        let mut sim = sim::Sim::new(SceneConfig::new(SceneKind::Static, 1)).unwrap();
        sim.render();
        let frame = sim.image().to_lcm(Default::default()).encode().unwrap();
        bus.publish(CAMERA_RGB, &frame).unwrap();
        // A frame of the wrong size is rejected, not fatal.
        let mut small = sim.image().to_lcm(Default::default());
        small.width = 320;
        small.row_stride = 960;
        bus.publish(CAMERA_RGB, &small.encode().unwrap()).unwrap();
        actix::clock::sleep(Duration::from_millis(500)).await;
        actors.statuses().await
    });
    assert_eq!(statuses.len(), 5, "every actor answers");
    for s in &statuses {
        assert!(
            s.decode_errors >= 2,
            "{} counted {} decode errors: {s:?}",
            s.actor,
            s.decode_errors
        );
        assert_eq!(s.state, ActorStatus::STATE_DEGRADED, "{}", s.actor);
    }
    let perception = statuses.iter().find(|s| s.actor == "perception").unwrap();
    let out = perception
        .channels
        .iter()
        .find(|c| c.channel == VISUAL_FEATURES)
        .map_or(0, |c| c.published);
    assert_eq!(out, 1, "the valid frame gave features");
    let camera = perception
        .channels
        .iter()
        .find(|c| c.channel == CAMERA_RGB)
        .unwrap();
    assert_eq!(camera.dropped, 1, "the wrong-size frame was dropped");
}

/// The paper's result (Sec. 3.1): the robot recognises itself in the mirror, by outcome 3.
/// On the way (a training included) every actor publishes exactly the channels the graph
/// declares for it.
#[test]
fn the_mirror_is_self() {
    let t = trial_channels(&spec(SceneKind::Mirror, 1), &[SELF_EVIDENCE]);
    assert_eq!(t.verdict, Some(Verdict::SelfAgent));
    assert_eq!(t.reason, Some(Reason::EvidenceHigh));
    let last = SelfEvidence::decode(t.on(SELF_EVIDENCE).last().unwrap()).unwrap();
    assert_eq!(
        (last.outcome, last.reason_code),
        (3, SelfEvidence::REASON_EVIDENCE_HIGH)
    );
    assert!(last.reason.starts_with("outcome 3"), "{last:?}");
    let declared: BTreeSet<(String, String)> = actors::graph::in_process()
        .iter()
        .flat_map(|a| a.writes().map(|c| (c.to_owned(), a.name.to_owned())))
        .collect();
    assert_eq!(t.published, declared);
}

/// An in-process bus that loses the `BELIEF` of one frame, as a Zenoh client loses what it
/// publishes while its router restarts.
struct LosesOneBelief {
    inner: Arc<InprocBus>,
    frame: i64,
    lost: Mutex<bool>,
}

impl Bus for LosesOneBelief {
    fn publish(&self, channel: &str, data: &[u8]) -> Result<(), BusError> {
        if channel == BELIEF && lcmtypes::peek_header(data).map(|(_, seq)| seq) == Some(self.frame)
        {
            *self.lost.lock().unwrap() = true;
            return Ok(());
        }
        self.inner.publish(channel, data)
    }

    fn subscribe(&self, pattern: &str, handler: Handler) -> Result<Subscription, BusError> {
        self.inner.subscribe(pattern, handler)
    }

    fn url(&self) -> &str {
        "inproc"
    }
}

/// A lost `BELIEF`: evidence never answers that frame, inference holds the frames after it
/// until its queue is full and then steps them without the answer, late. The evidence still
/// pairs those late beliefs with their frames' contingencies, answers, and the trial decides
/// (it once stayed 90 frames behind, unanswered, to the end), the lost frame reported.
#[test]
fn a_lost_belief_is_reported_and_the_mirror_still_decides() {
    let mut s = spec(SceneKind::Mirror, 1);
    // Unanswered frames cost this (a tenth of it while behind), not 5 s each.
    s.timeout = Duration::from_millis(300);
    let bus = Arc::new(LosesOneBelief {
        inner: InprocBus::new("inproc"),
        frame: 200,
        lost: Mutex::new(false),
    });
    let out = run_trial_on(Arc::clone(&bus) as Arc<dyn Bus>, &s, None).unwrap();
    assert!(
        *bus.lost.lock().unwrap(),
        "BELIEF 200 was published and lost"
    );
    assert!(out.sim.barrier_missing > 0, "{}", out.sim);
    assert_eq!(
        out.verdict(),
        Some(Verdict::SelfAgent),
        "{:?} after {} s",
        out.reason(),
        out.sim_time_s
    );
}

#[test]
fn another_robot_is_other() {
    let t = trial_channels(&spec(SceneKind::Robot, 1), &[SELF_EVIDENCE]);
    assert_eq!(t.verdict, Some(Verdict::Other), "{:?}", t.reason);
}

#[test]
fn a_static_room_is_other_after_the_collection_timeout() {
    let t = trial_channels(&spec(SceneKind::Static, 1), &[SELF_EVIDENCE]);
    assert_eq!(t.verdict, Some(Verdict::Other));
    assert_eq!(t.reason, Some(Reason::NoContingentSamples));
    let last = SelfEvidence::decode(t.on(SELF_EVIDENCE).last().unwrap()).unwrap();
    assert!((last.time_to_decision_s - 20.0).abs() < 0.1, "{last:?}");
}

/// Two agents at once (the paper's stated limit): the mirror and a person walking past. The
/// blobs are tracked across frames (`CONTINGENCY.tracks`, each with its image region's timing
/// cue); at the defaults (`[evidence] blob = "auto"`) the evidence sees two agents in view and
/// takes s_v from the most contingent blob, and once the model predicts every tracked blob
/// gets its own evidence in `SELF_EVIDENCE.blobs`. The
/// robot says which blob is itself: the one it holds "self" is its reflection's hand (the
/// simulator's truth), and no blob of the person's is held "self".
#[test]
fn with_two_agents_in_view_the_reflection_is_self_and_the_person_is_not() {
    let mut s = spec(SceneKind::MirrorHuman, 6);
    s.max_duration_s = 45.0;
    s.tail_s = 5.0;
    assert_eq!(s.settings.config.evidence.blob, BlobChoice::Auto);
    let t = trial_channels(&s, &[SELF_EVIDENCE, CONTINGENCY, SIM_TRUTH]);
    assert_eq!(t.verdict, Some(Verdict::SelfAgent), "{:?}", t.reason);
    // Where the reflection's hand was at each frame (normalised), by frame.
    let mirror_hand: BTreeMap<i64, [f64; 2]> = t
        .on(SIM_TRUTH)
        .iter()
        .map(|m| SimTruth::decode(m).unwrap())
        .filter_map(|m| {
            let h = m.hands.iter().find(|h| h.agent == "mirror" && h.visible)?;
            Some((m.header.seq, [h.pixel[0] / 640.0, h.pixel[1] / 480.0]))
        })
        .collect();
    // Each track's distances from it, over the frames it was seen in.
    let mut distances: BTreeMap<i32, Vec<f64>> = BTreeMap::new();
    for c in t
        .on(CONTINGENCY)
        .iter()
        .map(|m| Contingency::decode(m).unwrap())
    {
        let Some(hand) = mirror_hand.get(&c.header.seq) else {
            continue;
        };
        for tr in c.tracks.iter().filter(|tr| tr.seen) {
            let d = (tr.centroid[0] - hand[0]).hypot(tr.centroid[1] - hand[1]);
            distances.entry(tr.id).or_default().push(d);
        }
    }
    let median_distance = |id: i32| {
        let mut d = distances.get(&id).cloned().unwrap_or_default();
        assert!(!d.is_empty(), "blob {id} is a track that was seen");
        d.sort_by(f64::total_cmp);
        d[d.len() / 2]
    };
    let last = SelfEvidence::decode(t.on(SELF_EVIDENCE).last().unwrap()).unwrap();
    assert!(last.self_blob > 0, "no blob held self: {:?}", last.blobs);
    assert!(
        median_distance(last.self_blob) < 0.06,
        "the self blob {} is not the reflection's hand",
        last.self_blob
    );
    let mut others = 0;
    for b in &last.blobs {
        assert!((0.0..=1.0).contains(&b.p_self) && b.samples > 0, "{b:?}");
        let d = median_distance(b.id);
        if d > 0.15 && b.samples >= 10 {
            // Somewhere else in the image: the person.
            others += 1;
            assert!(
                b.verdict != SelfEvidence::VERDICT_SELF && b.p_self < 0.5,
                "{b:?}"
            );
        }
    }
    assert!(
        others >= 2,
        "the person's blobs were scored: {:?}",
        last.blobs
    );
}
