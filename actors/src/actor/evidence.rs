//! The evidence actor (Sec. 2.3.4 and Alg. 1 lines 25-38): `BELIEF` n and `CONTINGENCY` n →
//! one step of the learning state machine ([`Learning`]) → `SELF_EVIDENCE` n.
//!
//! When the machine asks for a training it publishes `TRAINING_SET` n and holds
//! `SELF_EVIDENCE` n (and every later frame) until `MDN_MODEL` n answers; then it reports the
//! training at frame n's time and goes on, so the outcome does not depend on how long the
//! training took. While it waits, a forward-model actor that (re)starts — its first
//! `ACTOR_STATUS` says `STATE_STARTING` — is sent the request again. If no model comes
//! within [`MAX_HELD_FRAMES`] frames the training counts as failed.

use std::collections::{BTreeMap, VecDeque};

use lcmtypes::selfother::{
    ActorStatus, Belief, BlobEvidence as BlobEvidenceMsg, Contingency, MdnModel, SelfEvidence,
    TrainingSet,
};
use lcmtypes::Message;

use super::forward_model::ForwardModelNode;
use super::node::{header, Node, NodeError, Outbox};
use crate::channels::{ACTOR_STATUS, BELIEF, CONTINGENCY, MDN_MODEL, SELF_EVIDENCE, TRAINING_SET};
use crate::evidence::{
    AgentsInView, BlobChoice, BlobSample, Blobs, EvidenceConfig, EvidenceError, Learning,
    Observation, Phase, Prediction, Reason, Request, Sample, Verdict,
};
use crate::forward_model::Mdn;

/// Frames held while the forward model trains (10 s at 30 Hz).
pub const MAX_HELD_FRAMES: usize = 300;
/// Unpaired beliefs or contingencies kept for the join: more than the inference actor holds
/// back ([`super::inference::MAX_HELD_FRAMES`]), so that when it steps a frame that late (a
/// lost answer) the frame's contingency is still here to pair with, and the answer lets it
/// catch up.
const MAX_UNPAIRED: usize = 2 * super::inference::MAX_HELD_FRAMES;

/// A training on its way: the request and the frame it came from.
struct Pending {
    request: TrainingSet,
    belief: Belief,
    contingency: Contingency,
}

/// The evidence and learning state machine on the bus.
pub struct EvidenceNode {
    learning: Learning,
    beliefs: BTreeMap<i64, Belief>,
    contingencies: BTreeMap<i64, Contingency>,
    pending: Option<Pending>,
    held: VecDeque<(Belief, Contingency)>,
    /// The newest forward model, for the mixture's density at mu.
    model: Option<Mdn>,
    /// Every tracked blob's evidence, from the start of the accumulation.
    blobs: Option<Blobs>,
    /// Two agents in view at once? (which blob is s_v with `blob = "auto"`)
    agents: AgentsInView,
    frames: u64,
}

impl EvidenceNode {
    pub fn new(cfg: EvidenceConfig) -> Result<Self, EvidenceError> {
        Ok(Self {
            agents: AgentsInView::new(cfg.two_agents_spread, cfg.two_agents_frames),
            learning: Learning::new(cfg)?,
            blobs: None,
            beliefs: BTreeMap::new(),
            contingencies: BTreeMap::new(),
            pending: None,
            held: VecDeque::new(),
            model: None,
            frames: 0,
        })
    }

    /// The learning machine (tests, reports).
    pub fn learning(&self) -> &Learning {
        &self.learning
    }

    /// Pairs belief and contingency of the same frame; a frame whose partner never came is
    /// dropped once a later frame pairs.
    fn join(&mut self, out: &mut Outbox) -> Result<(), NodeError> {
        let Some(seq) = self
            .beliefs
            .keys()
            .rev()
            .find(|s| self.contingencies.contains_key(s))
            .copied()
        else {
            while self.beliefs.len() > MAX_UNPAIRED {
                self.beliefs.pop_first();
            }
            while self.contingencies.len() > MAX_UNPAIRED {
                self.contingencies.pop_first();
            }
            return Ok(());
        };
        let b = self.beliefs.remove(&seq).expect("found");
        let c = self.contingencies.remove(&seq).expect("found");
        self.beliefs = self.beliefs.split_off(&seq);
        self.contingencies = self.contingencies.split_off(&seq);
        self.held.push_back((b, c));
        self.drain(out)
    }

    /// Steps held frames while no training is on its way.
    fn drain(&mut self, out: &mut Outbox) -> Result<(), NodeError> {
        let mut result = Ok(());
        while self.pending.is_none() {
            let Some((b, c)) = self.held.pop_front() else {
                break;
            };
            if let Err(e) = self.step(b, c, out) {
                result = Err(e);
            }
        }
        if self.held.len() > MAX_HELD_FRAMES {
            if let Some(p) = self.pending.take() {
                tracing::warn!(
                    frame = p.request.header.seq,
                    "no MDN_MODEL answered the training request in {MAX_HELD_FRAMES} frames: \
                     the training failed"
                );
                self.finish_training(p, None, out)?;
                return self.drain(out);
            }
        }
        result
    }

    /// One frame through the state machine. `SELF_EVIDENCE` goes out even when the inputs
    /// are rejected (the state stays as it was), so downstream never waits for it.
    fn step(&mut self, b: Belief, c: Contingency, out: &mut Outbox) -> Result<(), NodeError> {
        self.frames += 1;
        let blob = self.blob_choice(&c);
        let cfg = self.learning.config();
        let ticked = observation(&b, &c, self.model.as_ref(), blob, cfg.delta).and_then(|o| {
            let request = self.learning.tick(&o).map_err(NodeError::rejected)?;
            self.score_blobs(&b, &c, &o);
            Ok(request)
        });
        match ticked {
            Ok(Some(Request::Train(samples))) => {
                let request = training_set(&b, &samples);
                out.publish(TRAINING_SET, &request)?;
                self.pending = Some(Pending {
                    request,
                    belief: b,
                    contingency: c,
                });
                Ok(())
            }
            Ok(None) => out.publish(SELF_EVIDENCE, &self.evidence(&b, &c)),
            Err(e) => {
                out.publish(SELF_EVIDENCE, &self.evidence(&b, &c))?;
                Err(e)
            }
        }
    }

    /// Which blob is s_v in this frame: `auto` resolved by whether two agents were in view.
    fn blob_choice(&mut self, c: &Contingency) -> BlobChoice {
        let choice = self.learning.config().blob;
        if choice != BlobChoice::Auto {
            return choice;
        }
        if self.agents.two_agents() {
            return BlobChoice::Contingent;
        }
        let seen: Vec<[f64; 2]> = c
            .tracks
            .iter()
            .filter(|t| t.seen)
            .map(|t| t.centroid)
            .collect();
        if self.agents.observe(&seen) {
            tracing::info!(
                frame = c.header.seq,
                "two agents in view: s_v is now the blob I most likely moved"
            );
            BlobChoice::Contingent
        } else {
            BlobChoice::Largest
        }
    }

    /// From the start of the accumulation on — after the verdict too: the robot keeps
    /// watching which blob is which — every seen blob's evidence.
    fn score_blobs(&mut self, b: &Belief, c: &Contingency, o: &Observation) {
        let accumulating = self.learning.phase() == Phase::Accumulating;
        if !(accumulating || self.blobs.is_some()) || b.model_version <= 0 {
            return;
        }
        let seen: Vec<BlobSample> = c
            .tracks
            .iter()
            .filter(|t| t.seen)
            .map(|t| BlobSample {
                id: t.id,
                s_v: t.centroid,
                p_cont: t.p_contingent,
            })
            .collect();
        let prediction = Prediction {
            g: b.g,
            variance: b.visual_variance.max(f64::MIN_POSITIVE),
            mixture: o.mixture,
        };
        let cfg = self.learning.config();
        self.blobs
            .get_or_insert_with(|| Blobs::new(cfg.clone()))
            .update(b.header.utime, &seen, &prediction);
    }

    fn finish_training(
        &mut self,
        p: Pending,
        fit_error: Option<f64>,
        out: &mut Outbox,
    ) -> Result<(), NodeError> {
        let trained = self.learning.trained(p.belief.header.utime, fit_error);
        out.publish(SELF_EVIDENCE, &self.evidence(&p.belief, &p.contingency))?;
        trained.map_err(NodeError::rejected)
    }

    fn take_model(&mut self, m: &MdnModel, out: &mut Outbox) -> Result<(), NodeError> {
        if self.pending.as_ref().map(|p| p.request.header.seq) != Some(m.header.seq) {
            return Ok(());
        }
        let p = self.pending.take().expect("pending");
        let model = Mdn::from_lcm(m).ok().filter(|_| m.error.is_empty());
        let fit_error = match model {
            Some((mdn, _)) if m.fit_error.is_finite() => {
                self.model = Some(mdn);
                Some(m.fit_error)
            }
            _ => {
                tracing::warn!(frame = m.header.seq, error = %m.error, "the forward model failed to train");
                None
            }
        };
        self.finish_training(p, fit_error, out)?;
        self.drain(out)
    }

    /// `SELF_EVIDENCE` for frame `b`, from the machine's state after it.
    fn evidence(&self, b: &Belief, c: &Contingency) -> SelfEvidence {
        let s = self.learning.status();
        let (l_i, ln_p_contingent, log_evidence, p_norm) = match s.last {
            Some(l) => (l.l_i, l.ln_p_cont, l.l, l.p_norm),
            None => (0.0, c.p_contingent.max(f64::MIN_POSITIVE).ln(), 0.0, 0.0),
        };
        let (verdict, reason, code, outcome, ttd) = match s.decision {
            Some(d) => (
                verdict_code(Some(d.verdict)),
                d.reason.text().to_owned(),
                reason_code(Some(d.reason)),
                d.reason.outcome() as i8,
                d.time_to_decision,
            ),
            None => (
                verdict_code(None),
                phase_text(s.phase).to_owned(),
                reason_code(None),
                0,
                -1.0,
            ),
        };
        let blobs: Vec<BlobEvidenceMsg> = self
            .blobs
            .iter()
            .flat_map(|b| b.blobs())
            .map(|b| BlobEvidenceMsg {
                id: b.id,
                centroid: b.s_v,
                samples: b.samples as i32,
                log_evidence: b.evidence.l().unwrap_or(0.0),
                p_self: b.p_self(),
                verdict: verdict_code(b.verdict),
            })
            .collect();
        SelfEvidence {
            header: header(Self::NAME, b.header.utime, b.header.seq),
            phase: phase_code(s.phase),
            l_i,
            ln_p_contingent,
            log_evidence,
            p_norm,
            p_self: s.p_self,
            verdict,
            reason,
            reason_code: code,
            outcome,
            time_to_decision_s: ttd,
            samples_collected: s.samples as i32,
            self_blob: self
                .blobs
                .as_ref()
                .and_then(|b| b.self_blob())
                .map_or(0, |b| b.id),
            num_blobs: blobs.len() as i32,
            blobs,
        }
    }
}

/// What the state machine sees of one frame.
fn observation(
    b: &Belief,
    c: &Contingency,
    model: Option<&Mdn>,
    blob: BlobChoice,
    delta: f64,
) -> Result<Observation, NodeError> {
    let joints = |field: &str, v: &[f64]| {
        <[f64; 7]>::try_from(v)
            .map_err(|_| NodeError::rejected(format!("BELIEF has {} joints in {field}", v.len())))
    };
    let s_p = joints("s_p", &b.s_p)?;
    let mixture = match model.filter(|_| b.model_version > 0) {
        Some(mdn) => Some(mdn.mixture(&joints("mu", &b.mu)?)),
        None => None,
    };
    let largest = Observation {
        utime: b.header.utime,
        s_p,
        s_v: b.detected.then_some(b.s_v),
        e_v: b.has_visual.then_some(b.e_v),
        variance: b.has_visual.then_some(b.visual_variance),
        mixture,
        p_cont: c.p_contingent,
    };
    if blob != BlobChoice::Contingent {
        return Ok(largest);
    }
    // The blob I most likely moved, if I more likely moved it than not; else no s_v.
    let contingent = c
        .tracks
        .iter()
        .filter(|t| t.seen && t.p_contingent.is_finite() && t.p_contingent > delta)
        .max_by(|x, y| x.p_contingent.total_cmp(&y.p_contingent));
    let modelled = b.model_version > 0;
    Ok(match contingent {
        Some(t) => Observation {
            s_v: Some(t.centroid),
            e_v: modelled.then(|| [t.centroid[0] - b.g[0], t.centroid[1] - b.g[1]]),
            variance: modelled.then_some(b.visual_variance),
            p_cont: t.p_contingent,
            ..largest
        },
        None => Observation {
            s_v: None,
            e_v: None,
            variance: None,
            ..largest
        },
    })
}

/// The request for the forward model.
fn training_set(b: &Belief, samples: &[Sample]) -> TrainingSet {
    TrainingSet {
        header: header(EvidenceNode::NAME, b.header.utime, b.header.seq),
        num_samples: samples.len() as i32,
        num_joints: 7,
        joints: samples.iter().map(|s| s.joints.to_vec()).collect(),
        s_v: samples.iter().map(|s| s.s_v).collect(),
    }
}

/// `SELF_EVIDENCE.phase` of a phase.
pub fn phase_code(p: Phase) -> i8 {
    match p {
        Phase::Observing => SelfEvidence::PHASE_OBSERVING,
        Phase::Collecting => SelfEvidence::PHASE_COLLECTING,
        Phase::Training => SelfEvidence::PHASE_TRAINING,
        Phase::Decided => SelfEvidence::PHASE_DECIDED,
        Phase::Evaluating => SelfEvidence::PHASE_EVALUATING,
        Phase::Accumulating => SelfEvidence::PHASE_ACCUMULATING,
    }
}

/// The phase a `SELF_EVIDENCE.phase` code stands for.
pub fn phase_of(code: i8) -> Option<Phase> {
    [
        Phase::Observing,
        Phase::Collecting,
        Phase::Training,
        Phase::Decided,
        Phase::Evaluating,
        Phase::Accumulating,
    ]
    .into_iter()
    .find(|p| phase_code(*p) == code)
}

fn phase_text(p: Phase) -> &'static str {
    match p {
        Phase::Observing => "observing: waiting for a visual outlier",
        Phase::Collecting => "collecting contingent samples",
        Phase::Training => "training the forward model",
        Phase::Evaluating => "evaluating the trained forward model",
        Phase::Accumulating => "accumulating evidence",
        Phase::Decided => "decided",
    }
}

/// `SELF_EVIDENCE.verdict` of a verdict (`None`: undecided).
pub fn verdict_code(v: Option<Verdict>) -> i8 {
    match v {
        None => SelfEvidence::VERDICT_UNDECIDED,
        Some(Verdict::SelfAgent) => SelfEvidence::VERDICT_SELF,
        Some(Verdict::Other) => SelfEvidence::VERDICT_OTHER,
    }
}

/// The verdict a `SELF_EVIDENCE.verdict` code stands for (`None`: undecided or unknown).
pub fn verdict_of(code: i8) -> Option<Verdict> {
    [Verdict::SelfAgent, Verdict::Other]
        .into_iter()
        .find(|v| verdict_code(Some(*v)) == code)
}

/// `SELF_EVIDENCE.reason_code` of a reason (`None`: undecided).
pub fn reason_code(r: Option<Reason>) -> i8 {
    match r {
        None => SelfEvidence::REASON_NONE,
        Some(Reason::NoContingentSamples) => SelfEvidence::REASON_NO_CONTINGENT_SAMPLES,
        Some(Reason::FitErrorHigh) => SelfEvidence::REASON_FIT_ERROR_HIGH,
        Some(Reason::LiveErrorHigh) => SelfEvidence::REASON_LIVE_ERROR_HIGH,
        Some(Reason::HandNeverSeen) => SelfEvidence::REASON_HAND_NEVER_SEEN,
        Some(Reason::TrainingFailed) => SelfEvidence::REASON_TRAINING_FAILED,
        Some(Reason::EvidenceHigh) => SelfEvidence::REASON_EVIDENCE_HIGH,
        Some(Reason::EvidenceLow) => SelfEvidence::REASON_EVIDENCE_LOW,
    }
}

/// The reason a `SELF_EVIDENCE.reason_code` stands for (`None`: undecided or unknown).
pub fn reason_of(code: i8) -> Option<Reason> {
    Reason::ALL
        .into_iter()
        .find(|r| reason_code(Some(*r)) == code)
}

impl Node for EvidenceNode {
    const NAME: &'static str = "evidence";
    const INPUTS: &'static [&'static str] = &[BELIEF, CONTINGENCY, MDN_MODEL, ACTOR_STATUS];
    const OUTPUTS: &'static [&'static str] = &[SELF_EVIDENCE, TRAINING_SET];

    fn handle(&mut self, channel: &str, data: &[u8], out: &mut Outbox) -> Result<(), NodeError> {
        match channel {
            BELIEF => {
                let b = Belief::decode(data)?;
                self.beliefs.insert(b.header.seq, b);
                self.join(out)
            }
            CONTINGENCY => {
                let c = Contingency::decode(data)?;
                if !(c.p_contingent.is_finite() && (0.0..=1.0).contains(&c.p_contingent)) {
                    return Err(NodeError::rejected(format!(
                        "CONTINGENCY p = {} is not a probability",
                        c.p_contingent
                    )));
                }
                self.contingencies.insert(c.header.seq, c);
                self.join(out)
            }
            MDN_MODEL => self.take_model(&MdnModel::decode(data)?, out),
            _ => {
                let s = ActorStatus::decode(data)?;
                if s.actor == ForwardModelNode::NAME && s.state == ActorStatus::STATE_STARTING {
                    if let Some(p) = &self.pending {
                        out.publish(TRAINING_SET, &p.request)?;
                    }
                }
                Ok(())
            }
        }
    }

    fn detail(&self) -> String {
        let s = self.learning.status();
        format!(
            "{} frames; {}; p_self {:.3}{}",
            self.frames,
            phase_text(s.phase),
            s.p_self,
            if self.pending.is_some() {
                format!("; waiting for the model, {} frames held", self.held.len())
            } else {
                String::new()
            }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcmtypes::selfother::Track;

    /// A frame's tracks at `at`, `seen` or not.
    fn tracks(at: &[[f64; 2]], seen: bool) -> Contingency {
        Contingency {
            tracks: at
                .iter()
                .map(|&centroid| Track {
                    centroid,
                    seen,
                    ..Default::default()
                })
                .collect(),
            ..Default::default()
        }
    }

    #[test]
    fn a_belief_as_late_as_inference_may_step_it_still_finds_its_contingency() {
        let mut n = EvidenceNode::new(EvidenceConfig::default()).unwrap();
        let mut out = Outbox::new(EvidenceNode::OUTPUTS);
        let late = super::super::inference::MAX_HELD_FRAMES as i64;
        for seq in 0..=late {
            let mut c = tracks(&[[0.5, 0.5]], true);
            c.num_tracks = 1;
            c.header.seq = seq;
            n.handle(CONTINGENCY, &c.encode().unwrap(), &mut out)
                .unwrap();
        }
        assert!(out.messages().is_empty());
        let mut b = Belief::default();
        b.header.seq = 0;
        // This belief is empty: rejected, but answered all the same.
        let _ = n.handle(BELIEF, &b.encode().unwrap(), &mut out);
        let answers: Vec<i64> = out
            .messages()
            .iter()
            .filter(|(c, _)| *c == SELF_EVIDENCE)
            .map(|(_, d)| SelfEvidence::decode(d).unwrap().header.seq)
            .collect();
        assert_eq!(answers, [0]);
    }

    #[test]
    fn auto_takes_the_largest_blob_until_two_agents_were_in_view_then_the_contingent_one() {
        let cfg = EvidenceConfig::default();
        assert_eq!(cfg.blob, BlobChoice::Auto);
        let one = tracks(&[[0.5, 0.5], [0.55, 0.6]], true);
        let two = tracks(&[[0.2, 0.5], [0.8, 0.5]], true);
        let mut n = EvidenceNode::new(cfg.clone()).unwrap();
        for _ in 0..100 {
            assert_eq!(n.blob_choice(&one), BlobChoice::Largest);
            let unseen = tracks(&[[0.2, 0.5], [0.8, 0.5]], false);
            assert_eq!(n.blob_choice(&unseen), BlobChoice::Largest, "unseen tracks");
        }
        for _ in 1..cfg.two_agents_frames {
            assert_eq!(n.blob_choice(&two), BlobChoice::Largest);
        }
        assert_eq!(n.blob_choice(&two), BlobChoice::Contingent);
        assert_eq!(n.blob_choice(&one), BlobChoice::Contingent, "for good");

        for fixed in [BlobChoice::Largest, BlobChoice::Contingent] {
            let mut n = EvidenceNode::new(EvidenceConfig {
                blob: fixed,
                ..cfg.clone()
            })
            .unwrap();
            for _ in 0..100 {
                assert_eq!(n.blob_choice(&two), fixed);
            }
        }
    }
}
