//! Training data for the contingency classifier from the simulator (Sec. 2.3.3): the robot waves
//! while looking at its own arm directly (no mirror: the `static` scene with the head turned
//! right and down, [`OWN_ARM_HEAD`]), and while looking ahead, away from its arm
//! ([`AWAY_HEAD`]). Every camera frame goes through our own perception
//! ([`crate::perception::Perception`], DIS flow on the rendered frame) — the same code path as at
//! run time, so the classifier learns the histograms the pipeline will show it, flow noise
//! included — and is paired with the arm's joint velocities on that frame's tick (what
//! `JOINT_STATE` reports, `Sim::robot().velocity()`).
//!
//! Labels (the paper's positives and negatives, Sec. 2.3.3 and Fig. 5c):
//! - contingent: the arm moves and perception sees its motion ([`Kind::Own`]);
//! - not contingent: Gaussian-noise histograms with real actions; no movement with visual
//!   motion; the arm moving out of view while perception sees something else (flow noise of
//!   the room); time-shifted pairs (the velocity of one frame, the histogram of a frame up to
//!   1.5 s away, one of them still); moving without visual motion; stillness.
//!
//! The view problem, and why the samples are augmented: the robot's own arm seen from its head
//! is seen from behind and above, the stroke running along the line of sight; in a mirror, or
//! as another robot copying it, the same stroke is seen from the front, across the image. The
//! direction in the image that one joint velocity produces differs from view to view. Measured
//! with DIS on the wave (and the same with the simulator's true flow): a stroke to the robot's
//! left moves the arm down the image seen directly, left and a little up in the mirror, right
//! and a little up in the copying robot. The mirror and the copying robot are each other's
//! horizontal flip, but the direct view is no flip or rotation of either, so a classifier that
//! learnt the direct view's directions — even augmented with horizontally flipped histograms —
//! calls the mirror image not contingent. What does not depend on the view is that a coherent
//! visual motion appears when, and only when, the arm moves. [`Augmentation::Dihedral`] (the
//! default) makes the classifier invariant to the view's mapping of directions by showing it
//! every sample under each of the 20 symmetries of the 10-bin circle (rotations by a bin,
//! reflections). The price: the direction of the flow no longer tells a reversed stroke from
//! a forward one, so the negatives that rely on direction alone (the histogram of a stroke the
//! other way, time-shifted pairs of two moving frames) are left out, and another agent moving
//! at the same time as the arm looks contingent in that frame — telling it apart is left to
//! the forward model and the evidence, as in the paper (Sec. 2.3.2, 2.3.4).

use super::features::{Features, JOINTS};
use crate::nn::Rng;
use crate::perception::histogram::BINS;
use crate::perception::{Perception, PerceptionError, PerceptionParams};
use sim::scene::SceneError;
use sim::{SceneConfig, SceneKind, Sim};

/// Head pan and tilt (rad) at which the static scene's camera sees our own waving arm
/// (pan −1.25 ≈ 72° right, within the head's ±75°; tilt −0.45 ≈ 26° down).
pub const OWN_ARM_HEAD: [f64; 2] = [-1.25, -0.45];
/// Head pan and tilt (rad) looking ahead at the room, the arm out of view (the default head).
pub const AWAY_HEAD: [f64; 2] = [0.0, -0.15];
/// The arm moves when its fastest joint exceeds this, rad/s.
pub const MIN_SPEED: f64 = 0.02;
/// Standard deviation of the velocity noise of a still arm in `JOINT_STATE`, rad/s.
pub const STILL_VELOCITY_NOISE: f64 = 0.002;
/// Time shifts of the time-shifted pairs, camera frames (0.33–1.5 s at 30 Hz).
pub const SHIFT_FRAMES: [usize; 2] = [10, 45];

/// Why a data set could not be made.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    #[error("scene: {0}")]
    Scene(#[from] SceneError),
    #[error("perception: {0}")]
    Perception(#[from] PerceptionError),
}

/// What a sample shows; only [`Kind::Own`] is contingent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// The arm moves and the camera sees it move.
    Own,
    /// A real action with a Gaussian-noise histogram.
    NoiseHistogram,
    /// No movement (velocity noise only), yet visual motion (of an own-motion frame).
    StillWithMotion,
    /// The arm moves out of view; perception sees what the room shows (flow noise).
    Away,
    /// The velocity of one frame, the histogram of a frame 0.33–1.5 s away, one of them still.
    TimeShifted,
    /// The arm moves, nothing moves in view.
    MovingWithoutMotion,
    /// Nothing moves, nothing is seen moving.
    Still,
    /// The histogram of a frame in which the arm moved the other way (direction-aware only).
    Mismatched,
}

impl Kind {
    /// Every kind, contingent first.
    pub const ALL: [Kind; 8] = [
        Kind::Own,
        Kind::NoiseHistogram,
        Kind::StillWithMotion,
        Kind::Away,
        Kind::TimeShifted,
        Kind::MovingWithoutMotion,
        Kind::Still,
        Kind::Mismatched,
    ];

    /// The label: was the visual effect caused by our own action?
    pub fn contingent(self) -> bool {
        self == Kind::Own
    }
}

/// Which symmetries of the histogram every sample is also shown under.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Augmentation {
    /// As recorded: the classifier learns the direct view's directions.
    None,
    /// Also left-right mirrored.
    HorizontalFlip,
    /// Under all 20 symmetries of the 10 bins; direction-only negatives are left out.
    Dihedral,
}

impl Augmentation {
    /// The symmetries, as (flip horizontally first, then rotate by this many bins).
    pub fn transforms(self) -> Vec<(bool, usize)> {
        match self {
            Augmentation::None => vec![(false, 0)],
            Augmentation::HorizontalFlip => vec![(false, 0), (true, 0)],
            Augmentation::Dihedral => (0..BINS).flat_map(|r| [(false, r), (true, r)]).collect(),
        }
    }
}

/// One camera frame of a recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Joint velocities on the frame's tick, rad/s.
    pub velocity: [f64; JOINTS],
    /// The true arm joints, rad.
    pub mu: [f64; JOINTS],
    /// Perception's direction histogram (all zero: nothing moved).
    pub histogram: [f64; BINS],
    /// Perception found a moving blob.
    pub detected: bool,
}

impl Frame {
    /// The fastest joint exceeds [`MIN_SPEED`].
    pub fn arm_moves(&self) -> bool {
        self.velocity.iter().any(|v| v.abs() > MIN_SPEED)
    }

    /// The classifier's input for this frame.
    pub fn features(&self) -> Features {
        Features {
            velocity: self.velocity,
            histogram: self.histogram,
            mu: self.mu,
        }
    }
}

/// The `static` scene, seeded, with the head at `head`.
pub fn static_scene(seed: u64, head: [f64; 2]) -> SceneConfig {
    let mut c = SceneConfig::new(SceneKind::Static, seed);
    c.robot.head = head;
    c
}

/// Runs `scene` with the built-in wave for `frames` camera frames through perception; the
/// first frame has no flow and gives no sample.
pub fn record(
    scene: SceneConfig,
    frames: usize,
    perception: &PerceptionParams,
) -> Result<Vec<Frame>, DataError> {
    let mut sim = Sim::new(scene)?;
    let mut eyes = Perception::new(*perception)?;
    let mut out = Vec::with_capacity(frames.saturating_sub(1));
    for _ in 0..frames {
        let image = sim.next_wave_frame();
        let seen = eyes.push(
            &image.data,
            image.width,
            image.height,
            image.encoding.name(),
        )?;
        if let Some(f) = seen {
            out.push(Frame {
                velocity: sim.robot().velocity(),
                mu: sim.robot().configuration().arm,
                histogram: f.histogram,
                detected: f.detected(),
            });
        }
    }
    Ok(out)
}

fn dot(a: &[f64; JOINTS], b: &[f64; JOINTS]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A Gaussian-noise histogram: |N(0, 1)| per bin, normalised.
fn noise_histogram(rng: &mut Rng) -> [f64; BINS] {
    let h: [f64; BINS] = std::array::from_fn(|_| rng.gaussian().abs());
    let s: f64 = h.iter().sum();
    h.map(|v| v / s.max(1e-12))
}

fn still_velocity(rng: &mut Rng) -> [f64; JOINTS] {
    std::array::from_fn(|_| STILL_VELOCITY_NOISE * rng.gaussian())
}

/// Samples with their kind from recordings of the own arm (`own`) and looking away (`away`):
/// every own frame in which the arm moves and perception sees motion once as [`Kind::Own`],
/// every frame looking away once as [`Kind::Away`] (arm moving) or [`Kind::Still`], and about
/// as many synthetic negatives as positives spread over the other kinds (time-shifted pairs
/// within one recording). With [`Augmentation::Dihedral`] the direction-only negatives
/// ([`Kind::Mismatched`], time-shifted pairs of two moving frames) are left out. Seeded; not
/// yet augmented (see [`augment`]).
pub fn label(
    own: &[Vec<Frame>],
    away: &[Vec<Frame>],
    augmentation: Augmentation,
    seed: u64,
) -> Vec<(Features, Kind)> {
    let mut rng = Rng::stream(seed, "contingency-negatives");
    let moving: Vec<(usize, usize)> = own
        .iter()
        .enumerate()
        .flat_map(|(r, rec)| {
            (0..rec.len())
                .filter(move |&i| rec[i].arm_moves() && rec[i].detected)
                .map(move |i| (r, i))
        })
        .collect();
    let mut out = Vec::new();
    if moving.is_empty() {
        return out;
    }
    out.extend(
        moving
            .iter()
            .map(|&(r, i)| (own[r][i].features(), Kind::Own)),
    );
    for f in away.iter().flatten() {
        let kind = if f.arm_moves() {
            Kind::Away
        } else {
            Kind::Still
        };
        out.push((f.features(), kind));
    }
    let direction_negatives = augmentation != Augmentation::Dihedral;
    let per_kind = moving.len() / 5 + 1;
    let pick = |rng: &mut Rng| moving[rng.below(moving.len())];
    for _ in 0..per_kind {
        let (r, i) = pick(&mut rng);
        let f = own[r][i];
        let noise = noise_histogram(&mut rng);
        out.push((feat(f.velocity, noise, f.mu), Kind::NoiseHistogram));
        let (r, i) = pick(&mut rng);
        let f = own[r][i];
        let v = still_velocity(&mut rng);
        out.push((feat(v, f.histogram, f.mu), Kind::StillWithMotion));
        let (r, i) = pick(&mut rng);
        let f = own[r][i];
        out.push((
            feat(f.velocity, [0.0; BINS], f.mu),
            Kind::MovingWithoutMotion,
        ));
        let v = still_velocity(&mut rng);
        out.push((feat(v, [0.0; BINS], f.mu), Kind::Still));
        // Time-shifted: this frame's action, the view of a frame 0.33–1.5 s earlier or later.
        let (r, i) = pick(&mut rng);
        let span = SHIFT_FRAMES[1] - SHIFT_FRAMES[0] + 1;
        let d = SHIFT_FRAMES[0] + rng.below(span);
        let j = if rng.chance(0.5) {
            i.checked_sub(d)
        } else {
            Some(i + d)
        };
        if let Some(j) = j.filter(|&j| j < own[r].len()) {
            let (a, b) = (&own[r][i], &own[r][j]);
            if direction_negatives || !(a.arm_moves() && b.arm_moves()) {
                out.push((feat(a.velocity, b.histogram, a.mu), Kind::TimeShifted));
            }
        }
        if direction_negatives {
            // Mismatched: the flow of a frame in which the arm moved the other way.
            let (r, i) = pick(&mut rng);
            let a = &own[r][i];
            let other: Vec<(usize, usize)> = moving
                .iter()
                .copied()
                .filter(|&(q, j)| dot(&a.velocity, &own[q][j].velocity) < 0.0)
                .collect();
            if !other.is_empty() {
                let (q, j) = other[rng.below(other.len())];
                let b = &own[q][j];
                out.push((feat(a.velocity, b.histogram, a.mu), Kind::Mismatched));
            }
        }
    }
    out
}

/// The histogram seen in a mirror turned edge-on to the image's rows: x → −x, so the
/// direction θ (bin k) becomes π − θ (bin 4 − k mod 10).
pub fn flip_horizontal(h: &[f64; BINS]) -> [f64; BINS] {
    std::array::from_fn(|k| h[(BINS + BINS / 2 - 1 - k) % BINS])
}

/// The histogram with every direction turned by `bins` bins (36° each).
pub fn rotate(h: &[f64; BINS], bins: usize) -> [f64; BINS] {
    std::array::from_fn(|k| h[(k + BINS - bins % BINS) % BINS])
}

/// Every sample under each symmetry of `augmentation`, the identity first.
pub fn augment(samples: &[(Features, Kind)], augmentation: Augmentation) -> Vec<(Features, Kind)> {
    let transforms = augmentation.transforms();
    let mut out = Vec::with_capacity(samples.len() * transforms.len());
    for &(f, k) in samples {
        for &(flip, r) in &transforms {
            let h = if flip {
                flip_horizontal(&f.histogram)
            } else {
                f.histogram
            };
            out.push((
                Features {
                    histogram: rotate(&h, r),
                    ..f
                },
                k,
            ));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::histogram::{bin, direction_histogram};

    fn one_hot(k: usize) -> [f64; BINS] {
        let mut h = [0.0; BINS];
        h[k] = 1.0;
        h
    }

    #[test]
    fn flip_and_rotate_move_directions_to_their_bins() {
        // Directions at bin centres, so no flow lands on a bin edge.
        for k in 0..BINS {
            let a = -std::f64::consts::PI + (k as f64 + 0.5) * std::f64::consts::TAU / 10.0;
            let (dx, dy) = (a.cos() as f32, a.sin() as f32);
            let h = direction_histogram([(dx, dy)]);
            assert_eq!(h, one_hot(k));
            assert_eq!(
                flip_horizontal(&h),
                direction_histogram([(-dx, dy)]),
                "bin {k}"
            );
            let b = a + 3.0 * std::f64::consts::TAU / 10.0;
            let turned = direction_histogram([(b.cos() as f32, b.sin() as f32)]);
            assert_eq!(rotate(&h, 3), turned, "bin {k}");
        }
        // Right (bin 5) flips to left (bin 9); up (bin 2) and down (bin 7) stay.
        assert_eq!(bin(1.0, 0.01), 5);
        assert_eq!(flip_horizontal(&one_hot(5)), one_hot(9));
        assert_eq!(flip_horizontal(&one_hot(2)), one_hot(2));
        assert_eq!(flip_horizontal(&one_hot(7)), one_hot(7));
        let h: [f64; BINS] = std::array::from_fn(|k| k as f64);
        assert_eq!(flip_horizontal(&flip_horizontal(&h)), h);
        assert_eq!(rotate(&h, BINS), h);
        assert_eq!(rotate(&rotate(&h, 4), 6), h);
    }

    #[test]
    fn augmentation_multiplies_every_sample_and_keeps_the_rest() {
        let f = Features {
            velocity: [0.1; JOINTS],
            histogram: [0.5, 0.3, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            mu: [0.2; JOINTS],
        };
        let samples = [(f, Kind::Own), (f, Kind::Still)];
        assert_eq!(augment(&samples, Augmentation::None), samples);
        let flipped = augment(&samples, Augmentation::HorizontalFlip);
        assert_eq!(flipped.len(), 4);
        assert_eq!(flipped[1].0.histogram, flip_horizontal(&f.histogram));
        let all = augment(&samples, Augmentation::Dihedral);
        assert_eq!(all.len(), 40);
        assert!(all[..20]
            .iter()
            .all(|s| s.1 == Kind::Own && s.0.velocity == f.velocity));
        // 20 distinct images of an asymmetric histogram, each still normalised.
        let mut seen: Vec<[f64; BINS]> = all[..20].iter().map(|s| s.0.histogram).collect();
        seen.sort_by(|a, b| a.partial_cmp(b).unwrap());
        seen.dedup();
        assert_eq!(seen.len(), 20);
        assert!(all
            .iter()
            .all(|s| (s.0.histogram.iter().sum::<f64>() - 1.0).abs() < 1e-12));
    }

    fn frame(v: f64, h: usize, detected: bool) -> Frame {
        Frame {
            velocity: [0.0, 0.0, 0.0, v, 0.0, 0.0, 0.0],
            mu: [0.0; JOINTS],
            histogram: if detected { one_hot(h) } else { [0.0; BINS] },
            detected,
        }
    }

    #[test]
    fn labels_follow_the_kinds() {
        // A stroke one way (flow in bin 7), a pause, a stroke back (bin 2), a pause.
        let mut own = Vec::new();
        for _ in 0..3 {
            own.extend((0..30).map(|_| frame(0.4, 7, true)));
            own.extend((0..30).map(|_| frame(0.0, 0, false)));
            own.extend((0..30).map(|_| frame(-0.4, 2, true)));
            own.extend((0..30).map(|_| frame(0.0, 0, false)));
        }
        let away: Vec<Frame> = (0..40)
            .map(|i| frame(if i < 20 { 0.4 } else { 0.0 }, 4, true))
            .collect();
        for aug in [Augmentation::None, Augmentation::Dihedral] {
            let s = label(
                std::slice::from_ref(&own),
                std::slice::from_ref(&away),
                aug,
                3,
            );
            let n = |k: Kind| s.iter().filter(|x| x.1 == k).count();
            assert_eq!(n(Kind::Own), 180);
            assert_eq!(n(Kind::Away), 20);
            for (f, k) in &s {
                let moving = f.velocity.iter().any(|v| v.abs() > MIN_SPEED);
                let seen = f.histogram.iter().any(|&h| h > 0.0);
                match k {
                    Kind::Own | Kind::Away | Kind::NoiseHistogram => assert!(moving),
                    Kind::StillWithMotion => assert!(!moving && seen),
                    Kind::MovingWithoutMotion => assert!(moving && !seen),
                    Kind::Still => assert!(!moving),
                    Kind::TimeShifted => assert!(moving || seen),
                    Kind::Mismatched => {
                        // The other stroke's flow: bin 2 with +v, bin 7 with −v.
                        assert_eq!(f.histogram[if f.velocity[3] > 0.0 { 2 } else { 7 }], 1.0);
                    }
                }
                assert_eq!(k.contingent(), *k == Kind::Own);
            }
            assert_eq!(n(Kind::Mismatched) > 0, aug == Augmentation::None);
            assert!(n(Kind::NoiseHistogram) > 30 && n(Kind::StillWithMotion) > 30);
            assert_eq!(
                s,
                label(
                    std::slice::from_ref(&own),
                    std::slice::from_ref(&away),
                    aug,
                    3
                )
            );
        }
        assert!(label(&[], &[away], Augmentation::None, 3).is_empty());
    }
}
