//! Perception on simulator frames (default camera noise σ = 1.5): the flow against the
//! renderer's true flow on moving pixels, and the largest blob against the true hand.
//!
//! What the blob means: the camera sees the whole moving arm (hand, wrist, forearm, and the
//! upper arm when the shoulder moves), so the largest blob's centroid — the paper's s_v — lies
//! on the arm, between the elbow and the hand, not on the hand itself. Perception is judged
//! against the centroid of the *true* moving region (same threshold on `Sim::flow`), which is
//! what s_v should be, and its distance to the true hand is reported and bounded loosely.

use actors::perception::{FlowRegion, Perception, PerceptionParams};
use sim::config::{SceneConfig, SceneKind};
use sim::flow::FlowField;
use sim::image::Encoding;
use sim::world::Sim;

const W: usize = 640;
const H: usize = 480;

/// Per-scene summary over the frames in which the true moving region is a real blob.
#[derive(Debug, Default)]
struct Summary {
    frames: usize,
    epe_sum: f64,
    epe_pixels: usize,
    true_centroid_err: Vec<f64>,
    hand_err: Vec<f64>,
    detected: usize,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn run(kind: SceneKind, seed: u64, agent: &str, frames: usize) -> Summary {
    let mut sim = Sim::new(SceneConfig::new(kind, seed)).unwrap();
    let params = PerceptionParams::default();
    let mut p = Perception::new(params).unwrap();
    let mut truth = FlowField::default();
    let mut s = Summary::default();
    for _ in 0..frames {
        let img = sim.next_wave_frame();
        let (w, h, enc) = (img.width, img.height, img.encoding.name());
        let got = p.push(&img.data, w, h, enc).unwrap().cloned();
        let Some(f) = got else { continue };
        sim.flow(&mut truth);
        assert!(truth.valid);
        // The true moving region and its centroid.
        let t2 = params.moving_threshold * params.moving_threshold;
        let (mut n, mut cx, mut cy) = (0usize, 0.0, 0.0);
        for y in 0..H {
            for x in 0..W {
                let i = y * W + x;
                if truth.moving[i] {
                    let (u, v) = (truth.dx[i], truth.dy[i]);
                    let e = (f64::from(p.flow_dx()[i] - u)).hypot(f64::from(p.flow_dy()[i] - v));
                    s.epe_sum += e;
                    s.epe_pixels += 1;
                    if u * u + v * v > t2 {
                        n += 1;
                        cx += x as f64;
                        cy += y as f64;
                    }
                }
            }
        }
        if n < 4 * params.min_blob_pixels {
            continue; // a pause or a barely moving arm
        }
        s.frames += 1;
        let (cx, cy) = (cx / n as f64, cy / n as f64);
        let Some(b) = f.largest() else { continue };
        s.detected += 1;
        let (bx, by) = (b.centroid[0] * W as f64, b.centroid[1] * H as f64);
        s.true_centroid_err.push((bx - cx).hypot(by - cy));
        let hand = sim.truth().hand(agent).expect("the hand is listed");
        if hand.visible {
            s.hand_err
                .push((bx - hand.pixel[0]).hypot(by - hand.pixel[1]));
        }
    }
    s
}

fn check(kind: SceneKind, seed: u64, agent: &str) {
    let mut s = run(kind, seed, agent, 120);
    let epe = s.epe_sum / s.epe_pixels as f64;
    let c = median(&mut s.true_centroid_err);
    let hmed = median(&mut s.hand_err);
    let hmax = s.hand_err.iter().cloned().fold(0.0, f64::max);
    println!(
        "{kind:?} seed {seed}: {} moving frames, detected in {}, EPE on true moving pixels {epe:.3} px, \
         blob centroid vs true moving-region centroid: median {c:.1} px; vs true hand ({agent}): median {hmed:.1} px, max {hmax:.1} px",
        s.frames, s.detected
    );
    assert!(s.frames >= 20, "the arm moved in only {} frames", s.frames);
    assert!(
        s.detected * 10 >= s.frames * 9,
        "{} of {}",
        s.detected,
        s.frames
    );
    assert!(epe < 1.0, "EPE {epe}");
    assert!(c < 20.0, "centroid error {c}");
    assert!(hmed < 40.0, "hand distance {hmed}");
}

#[test]
fn mirror_scene_wave() {
    check(SceneKind::Mirror, 1, "mirror");
}

#[test]
fn robot_scene_wave() {
    check(SceneKind::Robot, 2, "robot");
}

#[test]
fn bgr8_and_rgb8_give_the_same_features() {
    let mut sim = Sim::new(SceneConfig::new(SceneKind::Mirror, 3)).unwrap();
    let mut a = Perception::new(PerceptionParams::default()).unwrap();
    let mut b = Perception::new(PerceptionParams::default()).unwrap();
    let mut detected = 0;
    for _ in 0..40 {
        let rgb = sim.next_wave_frame().to_encoding(Encoding::Rgb8);
        let bgr = rgb.to_encoding(Encoding::Bgr8);
        assert_ne!(rgb.data, bgr.data);
        let fa = a.push(&rgb.data, 640, 480, "rgb8").unwrap().cloned();
        let fb = b.push(&bgr.data, 640, 480, "bgr8").unwrap().cloned();
        assert_eq!(fa, fb);
        detected += usize::from(fa.is_some_and(|f| f.detected()));
    }
    assert!(detected > 0);
}

/// Flow only around the changed cells (the default, `flow_region = "changed"`) against flow on the whole
/// frame: the features are those of the whole frame's flow, up to what the rectangle's far
/// edges change in the search (measured: 0.04–0.15 px on the largest blob's centroid, 0.1–0.4 %
/// of its area, median over a wave).
#[test]
fn flow_around_the_change_gives_the_whole_frames_features() {
    for (kind, seed) in [(SceneKind::Mirror, 5), (SceneKind::Human, 6)] {
        let mut sim = Sim::new(SceneConfig::new(kind, seed)).unwrap();
        let around = PerceptionParams::default();
        assert_eq!(around.flow_region, FlowRegion::Changed);
        let whole = PerceptionParams {
            flow_region: FlowRegion::Frame,
            ..around
        };
        let (mut a, mut b) = (
            Perception::new(around).unwrap(),
            Perception::new(whole).unwrap(),
        );
        let (mut shifts, mut areas, mut both, mut either) = (Vec::new(), Vec::new(), 0, 0);
        for _ in 0..90 {
            let img = sim.next_wave_frame();
            let (w, h, enc) = (img.width, img.height, img.encoding.name());
            let fa = a.push(&img.data, w, h, enc).unwrap().cloned();
            let fb = b.push(&img.data, w, h, enc).unwrap().cloned();
            let (Some(fa), Some(fb)) = (fa, fb) else {
                continue;
            };
            match (fa.largest(), fb.largest()) {
                (Some(x), Some(y)) => {
                    both += 1;
                    let d = (x.centroid[0] - y.centroid[0]) * W as f64;
                    let e = (x.centroid[1] - y.centroid[1]) * H as f64;
                    shifts.push(d.hypot(e));
                    areas.push((x.area - y.area).abs() / y.area);
                }
                (None, None) => {}
                _ => either += 1,
            }
        }
        let (shift, area) = (median(&mut shifts), median(&mut areas));
        println!(
            "{kind:?} seed {seed}: a blob in both {both} frames, in one only {either}; centroid \
             shift median {shift:.2} px, area change median {:.1} %",
            100.0 * area
        );
        assert!(both >= 30, "{both}");
        assert!(either * 10 <= both, "{either} of {both}");
        assert!(shift < 0.5 && area < 0.02, "shift {shift}, area {area}");
    }
}
