//! Training data for the contingency classifier from the simulator (Sec. 2.3.3): the robot
//! waves while looking at its own arm directly (no mirror: the `static` scene with the head
//! turned right and down, [`OWN_ARM_HEAD`]), and every camera frame gives the true joint
//! velocities and the direction histogram of the true optical flow (`Sim::flow`).
//!
//! Labels (the paper's positives and negatives, Sec. 2.3.3 and Fig. 5c):
//! - contingent: the arm moves and the flow of that frame;
//! - not contingent: Gaussian-noise histograms with real actions; no movement with visual
//!   motion (another frame's flow); time-shifted / mismatched pairs (the flow of a frame in
//!   which the arm moved the opposite way); movement without visual motion; stillness.

use super::features::{Features, JOINTS};
use crate::nn::Rng;
use crate::perception::histogram::{direction_histogram, BINS};
use sim::flow::FlowField;
use sim::scene::SceneError;
use sim::{SceneConfig, SceneKind, Sim};

/// Head pan and tilt (rad) at which the static scene's camera sees our own waving arm whole
/// (pan −1.25 ≈ 72° right, within the head's ±75°; tilt −0.45 ≈ 26° down).
pub const OWN_ARM_HEAD: [f64; 2] = [-1.25, -0.45];
/// Flow shorter than this (px per frame) does not count as motion.
pub const MIN_FLOW_PX: f32 = 0.3;
/// A frame shows motion when at least this many pixels move.
pub const MIN_MOVING_PX: usize = 200;
/// The arm moves when its fastest joint exceeds this, rad/s.
pub const MIN_SPEED: f64 = 0.02;

/// What a sample shows; only [`Kind::Own`] is contingent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// The arm moves and the camera sees that frame's flow.
    Own,
    /// A real action with a Gaussian-noise histogram.
    NoiseHistogram,
    /// No movement (velocity noise only), yet another frame's visual motion.
    StillWithMotion,
    /// The arm moves, nothing moves in view.
    MovingWithoutMotion,
    /// Nothing moves, nothing is seen moving.
    Still,
    /// Time-shifted / mismatched: the flow of a frame in which the arm moved the other way.
    Mismatched,
}

impl Kind {
    /// Every kind, contingent first.
    pub const ALL: [Kind; 6] = [
        Kind::Own,
        Kind::NoiseHistogram,
        Kind::StillWithMotion,
        Kind::MovingWithoutMotion,
        Kind::Still,
        Kind::Mismatched,
    ];

    /// The label: was the visual effect caused by our own action?
    pub fn contingent(self) -> bool {
        self == Kind::Own
    }
}

/// One camera frame of the own-arm run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub velocity: [f64; JOINTS],
    pub mu: [f64; JOINTS],
    pub histogram: [f64; BINS],
    pub moving_px: usize,
}

impl Frame {
    fn arm_moves(&self) -> bool {
        self.velocity.iter().any(|v| v.abs() > MIN_SPEED)
    }
    fn sees_motion(&self) -> bool {
        self.moving_px >= MIN_MOVING_PX
    }
}

/// The scene: `static`, seeded, head on [`OWN_ARM_HEAD`].
pub fn own_arm_scene(seed: u64) -> SceneConfig {
    let mut c = SceneConfig::new(SceneKind::Static, seed);
    c.robot.head = OWN_ARM_HEAD;
    c
}

/// Runs the own-arm scene for `frames` camera frames (the first has no flow and is skipped).
pub fn record(seed: u64, frames: usize) -> Result<Vec<Frame>, SceneError> {
    let mut sim = Sim::new(own_arm_scene(seed))?;
    let mut flow = FlowField::default();
    let mut out = Vec::with_capacity(frames);
    sim.next_wave_frame();
    for _ in 0..frames {
        sim.next_wave_frame();
        sim.flow(&mut flow);
        let moving = (0..flow.moving.len())
            .filter(|&i| flow.moving[i] && flow.dx[i].hypot(flow.dy[i]) > MIN_FLOW_PX);
        let idx: Vec<usize> = moving.collect();
        out.push(Frame {
            velocity: sim.robot().velocity(),
            mu: sim.robot().configuration().arm,
            histogram: direction_histogram(idx.iter().map(|&i| (flow.dx[i], flow.dy[i]))),
            moving_px: idx.len(),
        });
    }
    Ok(out)
}

fn dot(a: &[f64; JOINTS], b: &[f64; JOINTS]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A Gaussian-noise histogram: |N(0, 1)| per bin, normalised.
fn noise_histogram(rng: &mut Rng) -> [f64; BINS] {
    let mut h = [0.0; BINS];
    for v in &mut h {
        *v = rng.gaussian().abs();
    }
    let s: f64 = h.iter().sum();
    h.map(|v| v / s.max(1e-12))
}

/// Samples from recorded frames, with their kind: every contingent frame once, and about as
/// many non-contingent samples spread over the five other kinds. Seeded.
pub fn label(frames: &[Frame], seed: u64) -> Vec<(Features, Kind)> {
    let mut rng = Rng::stream(seed, "contingency-negatives");
    let moving: Vec<usize> = (0..frames.len())
        .filter(|&i| frames[i].arm_moves() && frames[i].sees_motion())
        .collect();
    let mut out = Vec::new();
    if moving.is_empty() {
        return out;
    }
    for &i in &moving {
        let f = &frames[i];
        out.push((feat(f.velocity, f.histogram, f.mu), Kind::Own));
    }
    let still_noise =
        |rng: &mut Rng| -> [f64; JOINTS] { std::array::from_fn(|_| 0.002 * rng.gaussian()) };
    let per_kind = moving.len() / 5 + 1;
    let pick = |rng: &mut Rng| moving[rng.below(moving.len())];
    for _ in 0..per_kind {
        // Gaussian-noise histogram with a real action.
        let f = &frames[pick(&mut rng)];
        out.push((
            feat(f.velocity, noise_histogram(&mut rng), f.mu),
            Kind::NoiseHistogram,
        ));
        // No movement, yet visual motion.
        let f = &frames[pick(&mut rng)];
        let v = still_noise(&mut rng);
        out.push((feat(v, f.histogram, f.mu), Kind::StillWithMotion));
        // Movement without visual motion, and stillness without it.
        let f = &frames[pick(&mut rng)];
        out.push((
            feat(f.velocity, [0.0; BINS], f.mu),
            Kind::MovingWithoutMotion,
        ));
        out.push((feat(still_noise(&mut rng), [0.0; BINS], f.mu), Kind::Still));
        // Time-shifted / mismatched: the flow of a frame in which the arm moved the other way.
        let i = pick(&mut rng);
        let candidates: Vec<usize> = moving
            .iter()
            .copied()
            .filter(|&j| dot(&frames[i].velocity, &frames[j].velocity) < 0.0)
            .collect();
        if !candidates.is_empty() {
            let j = candidates[rng.below(candidates.len())];
            let (a, b) = (&frames[i], &frames[j]);
            out.push((feat(a.velocity, b.histogram, a.mu), Kind::Mismatched));
        }
    }
    out
}

fn feat(velocity: [f64; JOINTS], histogram: [f64; BINS], mu: [f64; JOINTS]) -> Features {
    Features {
        velocity,
        histogram,
        mu,
    }
}

/// `(features, contingent)` pairs for training.
pub fn labelled(samples: &[(Features, Kind)]) -> Vec<(Features, bool)> {
    samples.iter().map(|(f, k)| (*f, k.contingent())).collect()
}

/// `record`, `label`, `labelled`: a training set from `frames` camera frames of seed `seed`.
pub fn dataset(seed: u64, frames: usize) -> Result<Vec<(Features, bool)>, SceneError> {
    Ok(labelled(&label(&record(seed, frames)?, seed)))
}
