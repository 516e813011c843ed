//! Builds a [`TrialTrace`] from the bus: a tap that decodes what the report needs from every
//! actor's messages, joined by frame (`header.seq`), and keeps a bounded number of camera
//! frames (every `every`-th; when too many, every other is dropped and `every` doubles), so
//! its memory does not grow with the trial beyond one small row per frame.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use actors::actor::evidence::{phase_of, verdict_of};
use actors::channels::{
    BELIEF, CAMERA_RGB, CONTINGENCY, MDN_MODEL, SELF_EVIDENCE, SIM_TRUTH, TRAINING_SET,
    VISUAL_FEATURES,
};
use actors::evidence::Verdict;
use actors::forward_model::Mdn;
use actors::pipeline::TrialOutcome;
use bus::BytesHandler;
use lcmtypes::selfother::{
    Belief, Contingency, Image, MdnModel, SelfEvidence, SimTruth, TrainingSet, VisualFeatures,
};
use lcmtypes::Message;

use super::trace::{BlobTrace, FrameRow, Snapshot, TracePhase, TrainingSample, TrialTrace};
use super::truth::BlobTruth;

/// Camera frames kept at most.
const MAX_SNAPSHOTS: usize = 12;
/// Keep every this many frames at first (1.5 s at 30 Hz).
const FIRST_EVERY: i64 = 45;

/// What one frame's messages said.
#[derive(Debug, Default, Clone)]
struct Row {
    utime: i64,
    evidence: Option<(TracePhase, f64, f64)>,
    e_p: f64,
    e_v: Option<f64>,
    s_v: Option<[f64; 2]>,
    g: Option<[f64; 2]>,
    p_cont: f64,
    p_classifier: f64,
    p_timing: Option<f64>,
    bbox: Option<[i32; 4]>,
}

#[derive(Default)]
struct State {
    rows: BTreeMap<i64, Row>,
    training: Vec<TrainingSample>,
    model: Option<Mdn>,
    fit_error: Option<f64>,
    frames: Vec<(i64, Image)>,
    every: i64,
    last: Option<SelfEvidence>,
    /// Every scored blob; its p_self series is stamped in seconds of `utime` until
    /// [`Collector::trace`] makes them trial time.
    blobs: BTreeMap<i32, BlobTrace>,
    /// The simulator's truth: which track is my hand.
    truth: BlobTruth,
}

impl State {
    /// The blobs of one `SELF_EVIDENCE`: a point of p_self for each blob scored since the
    /// last.
    fn add_blobs(&mut self, e: &SelfEvidence) {
        for b in &e.blobs {
            let t = self.blobs.entry(b.id).or_insert_with(|| BlobTrace {
                id: b.id,
                verdict: None,
                samples: 0,
                centroid: b.centroid,
                p_self: Vec::new(),
                mine: None,
            });
            if b.samples > t.samples {
                t.p_self.push((e.header.utime as f64 * 1e-6, b.p_self));
            }
            t.samples = b.samples;
            t.verdict = verdict_of(b.verdict);
            t.centroid = b.centroid;
        }
    }
}

/// What the progress line shows, after each `SELF_EVIDENCE`.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    pub frame: i64,
    pub t: f64,
    pub phase: TracePhase,
    pub p_self: f64,
    pub samples: i32,
}

/// Collects a trial's trace from the bus.
#[derive(Clone, Default)]
pub struct Collector {
    state: Arc<Mutex<State>>,
}

/// The trace's phase for `SELF_EVIDENCE.phase` (an unknown code reads as observing).
pub fn phase(code: i8) -> TracePhase {
    phase_of(code).unwrap_or(TracePhase::Observing)
}

impl Collector {
    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The bus tap; `progress` is called after every `SELF_EVIDENCE`.
    pub fn tap(&self, mut progress: impl FnMut(Progress) + Send + 'static) -> BytesHandler {
        let me = self.clone();
        Box::new(move |channel: &Arc<str>, data: &[u8]| {
            if let Some(p) = me.take(channel, data) {
                progress(p);
            }
        })
    }

    /// Files one message; undecodable ones are skipped (the actors count them).
    fn take(&self, channel: &str, data: &[u8]) -> Option<Progress> {
        let mut s = self.lock();
        match channel {
            SELF_EVIDENCE => {
                let e = SelfEvidence::decode(data).ok()?;
                let t0 = s.rows.keys().next().map_or(e.header.seq, |k| *k);
                let row = s.rows.entry(e.header.seq).or_default();
                row.utime = e.header.utime;
                row.evidence = Some((phase(e.phase), e.p_self, e.p_norm));
                let p = Progress {
                    frame: e.header.seq - t0,
                    t: e.header.utime as f64 * 1e-6,
                    phase: phase(e.phase),
                    p_self: e.p_self,
                    samples: e.samples_collected,
                };
                s.add_blobs(&e);
                s.last = Some(e);
                return Some(p);
            }
            BELIEF => {
                let b = Belief::decode(data).ok()?;
                let row = s.rows.entry(b.header.seq).or_default();
                row.utime = b.header.utime;
                row.e_p = b.e_p.iter().map(|e| e * e).sum::<f64>().sqrt();
                row.e_v = b.has_visual.then(|| b.e_v[0].hypot(b.e_v[1]));
                row.s_v = b.detected.then_some(b.s_v);
                row.g = (b.model_version > 0).then_some(b.g);
            }
            CONTINGENCY => {
                let c = Contingency::decode(data).ok()?;
                let row = s.rows.entry(c.header.seq).or_default();
                row.p_cont = c.p_contingent;
                row.p_classifier = c.p_classifier;
                row.p_timing = c.has_timing.then_some(c.p_timing);
                s.truth.contingency(&c);
            }
            SIM_TRUTH => {
                s.truth.sim_truth(&SimTruth::decode(data).ok()?);
            }
            VISUAL_FEATURES => {
                let v = VisualFeatures::decode(data).ok()?;
                s.rows.entry(v.header.seq).or_default().bbox = v.detected.then_some(v.largest.bbox);
            }
            TRAINING_SET => {
                let t = TrainingSet::decode(data).ok()?;
                s.training = t
                    .joints
                    .iter()
                    .zip(&t.s_v)
                    .filter_map(|(q, s_v)| {
                        Some(TrainingSample {
                            joints: q.as_slice().try_into().ok()?,
                            s_v: *s_v,
                        })
                    })
                    .collect();
            }
            MDN_MODEL => {
                let m = MdnModel::decode(data).ok()?;
                if let Ok((mdn, info)) = Mdn::from_lcm(&m) {
                    s.model = Some(mdn);
                    s.fit_error = Some(info.fit_error);
                }
            }
            CAMERA_RGB => {
                let seq = lcmtypes::peek_header(data)?.1;
                if s.every == 0 {
                    s.every = FIRST_EVERY;
                }
                if seq % s.every == 0 {
                    let img = Image::decode(data).ok()?;
                    s.frames.push((seq, img));
                    if s.frames.len() > MAX_SNAPSHOTS {
                        s.every *= 2;
                        let every = s.every;
                        s.frames.retain(|(q, _)| q % every == 0);
                    }
                }
            }
            _ => {}
        }
        None
    }

    /// The forward model's fit error, if it trained.
    pub fn fit_error(&self) -> Option<f64> {
        self.lock().fit_error
    }

    /// The trace of the trial that `outcome` ended.
    pub fn trace(&self, scene: &str, seed: u64, outcome: &TrialOutcome) -> TrialTrace {
        let s = self.lock();
        let t0 = s.rows.values().next().map_or(0, |r| r.utime);
        let secs = |utime: i64| (utime - t0) as f64 * 1e-6;
        let t0_s = t0 as f64 * 1e-6;
        let frames = s
            .rows
            .values()
            .filter_map(|r| {
                let (phase, p_self, p_norm) = r.evidence?;
                Some(FrameRow {
                    t: secs(r.utime),
                    phase,
                    e_p: r.e_p,
                    e_v: r.e_v,
                    p_self,
                    p_norm,
                    p_cont: r.p_cont,
                    p_classifier: r.p_classifier,
                    p_timing: r.p_timing,
                    s_v: r.s_v,
                    g: r.g,
                })
            })
            .collect();
        let snapshots = s
            .frames
            .iter()
            .filter_map(|(seq, img)| {
                let row = s.rows.get(seq).cloned().unwrap_or_default();
                Some(Snapshot {
                    t: secs(img.header.utime),
                    width: u32::try_from(img.width).ok()?,
                    height: u32::try_from(img.height).ok()?,
                    rgb: rgb8(img)?,
                    bbox: row.bbox,
                    s_v: row.s_v,
                    g: row.g,
                })
            })
            .collect();
        let last = s.last.as_ref();
        TrialTrace {
            scene: scene.to_owned(),
            seed,
            frames,
            training: s.training.clone(),
            model: s.model.clone(),
            verdict: Verdict::name_of(outcome.verdict()).to_owned(),
            reason: last.map(|e| e.reason.clone()).unwrap_or_default(),
            time_to_decision_s: outcome.time_to_decision_s(),
            snapshots,
            blobs: s
                .blobs
                .values()
                .map(|b| BlobTrace {
                    p_self: b.p_self.iter().map(|&(t, p)| (t - t0_s, p)).collect(),
                    mine: s.truth.is_mine(b.id),
                    ..b.clone()
                })
                .collect(),
        }
    }
}

/// A frame's pixels as packed rgb8 (`None` for encodings the sheet cannot show).
fn rgb8(img: &Image) -> Option<Vec<u8>> {
    let n = usize::try_from(img.width).ok()? * usize::try_from(img.height).ok()? * 3;
    if img.data.len() != n {
        return None;
    }
    match img.encoding.as_str() {
        "rgb8" => Some(img.data.clone()),
        "bgr8" => Some(
            img.data
                .chunks_exact(3)
                .flat_map(|p| [p[2], p[1], p[0]])
                .collect(),
        ),
        _ => None,
    }
}
