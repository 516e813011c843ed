//! Speed of one active-inference step (paper Sec. 2.3.1, Alg. 1 lines 6-24; issue 4 goal
//! ≤ 10 µs per step) with the MDN forward model: g(mu) and dg/dmu by [`Mdn::predict`], then
//! [`ActiveInference::step`] with proprioception, vision and an image goal through the damped
//! pseudo-inverse. `cargo bench -p selfother-actors --bench inference_step`.
//!
//! The MDN is trained on 200 mirror samples of the simulator (as the `mdn` bench). The loop is
//! closed once, untimed: the arm follows the action (q += a·dt within the joint limits), the
//! eye sees s_v = g(q) through the same MDN, and the goal alternates between the images of the
//! wave's two ends every 2 s (always active: the attractor is computed at every step). Its
//! sensations are recorded, then replayed with a fresh belief, which retraces the same
//! trajectory, in timed batches: the whole step, the prediction alone and the update alone.
mod common;
use common::load;

use actors::forward_model::{fit, Mdn, MdnConfig, Prediction, INPUTS, OUTPUTS};
use actors::inference::{ActiveInference, Goal, InferenceConfig, Sensation};
use sim::config::{WAVE_LEFT, WAVE_RIGHT, WAVE_START};
use sim::kinematics::ARM;
use sim::{SceneConfig, SceneKind, Sim};
use std::hint::black_box;
use std::time::Instant;

/// Steps of the recorded trajectory (20 s at 50 Hz: ten goals).
const STEPS: usize = 1000;
/// Time step, s (50 Hz, the rate `InferenceConfig`'s defaults are tuned for).
const DT: f64 = 0.02;
/// Timed replays of the whole trajectory per measurement.
const REPLAYS: usize = 30;
/// Steps per goal (2 s, paper Sec. 3.1).
const GOAL_STEPS: usize = 100;

fn mirror_samples(n: usize) -> (Vec<[f64; INPUTS]>, Vec<[f64; OUTPUTS]>) {
    let mut sim = Sim::new(SceneConfig::new(SceneKind::Mirror, 1)).expect("mirror scene");
    let (mut x, mut y) = (Vec::new(), Vec::new());
    let mut frames = 0;
    while x.len() < n {
        sim.next_wave_frame();
        frames += 1;
        let Some(hand) = sim.truth().hand("mirror").copied() else {
            continue;
        };
        if hand.visible && frames % 2 == 0 {
            x.push(sim.robot().configuration().arm);
            y.push([hand.pixel[0] / 640.0, hand.pixel[1] / 480.0]);
        }
    }
    (x, y)
}

/// What the agent sensed at one step of the closed loop.
struct Recorded {
    s_p: [f64; 7],
    s_v: [f64; 2],
    goal: Goal,
}

/// The closed loop, run once.
struct Run {
    /// What the agent sensed at each step.
    sensed: Vec<Recorded>,
    /// The belief mu before each step.
    mus: Vec<[f64; 7]>,
    /// Mdn::predict at that belief.
    predictions: Vec<Prediction>,
    /// |g(q) − rho| in pixels at the start and at the end of each goal.
    goal_px: Vec<(f64, f64)>,
}

fn pixels(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    ((a[0] - b[0]) * 640.0).hypot((a[1] - b[1]) * 480.0)
}

/// Runs the closed loop once, recording it.
fn record(mdn: &Mdn, cfg: &InferenceConfig) -> Run {
    let ends = [mdn.g(&WAVE_LEFT).0, mdn.g(&WAVE_RIGHT).0];
    let mut q = WAVE_START;
    let mut ai = ActiveInference::new(cfg.clone(), q).expect("inference");
    let mut run = Run {
        sensed: Vec::new(),
        mus: Vec::new(),
        predictions: Vec::new(),
        goal_px: Vec::new(),
    };
    let mut start_px = 0.0;
    for i in 0..STEPS {
        let rho = ends[(i / GOAL_STEPS) % 2];
        let r = Recorded {
            s_p: q,
            s_v: mdn.g(&q).0,
            goal: Goal::Image(rho),
        };
        if i % GOAL_STEPS == 0 {
            start_px = pixels(&r.s_v, &rho);
        }
        run.mus.push(ai.mu());
        let p = mdn.predict(&ai.mu());
        run.predictions.push(p);
        ai.step(&sensation(&r, &p), DT).expect("step");
        let a = ai.action();
        for j in 0..7 {
            q[j] = ARM[j].clamp(q[j] + a[j] * DT);
        }
        run.sensed.push(r);
        if i % GOAL_STEPS == GOAL_STEPS - 1 {
            run.goal_px.push((start_px, pixels(&mdn.g(&q).0, &rho)));
        }
    }
    run
}

fn sensation<'a>(r: &Recorded, p: &'a Prediction) -> Sensation<'a> {
    Sensation {
        s_p: Some(r.s_p),
        s_v: Some(r.s_v),
        prediction: Some(p),
        goal: Some(r.goal),
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median ns per step of `f` over [`REPLAYS`] runs, each over the whole trajectory.
fn ns_per_step(mut f: impl FnMut() -> f64) -> f64 {
    black_box(f());
    let runs = (0..REPLAYS)
        .map(|_| {
            let t = Instant::now();
            black_box(f());
            t.elapsed().as_secs_f64() * 1e9 / STEPS as f64
        })
        .collect();
    median(runs)
}

fn main() {
    let (x, y) = mirror_samples(200);
    let (mdn, _) = fit(&x, &y, &MdnConfig::default()).expect("fit");
    let cfg = InferenceConfig::default();
    let run = record(&mdn, &cfg);
    let (rec, mus, preds) = (&run.sensed, &run.mus, &run.predictions);
    let fresh = || ActiveInference::new(cfg.clone(), WAVE_START).expect("inference");

    // The replay retraces the closed loop exactly: same inputs, same arithmetic.
    let mut ai = fresh();
    for (r, mu) in rec.iter().zip(mus) {
        assert_eq!(&ai.mu(), mu, "the replay left the recorded trajectory");
        let p = mdn.predict(&ai.mu());
        ai.step(&sensation(r, &p), DT).expect("step");
    }

    let step = ns_per_step(|| {
        let mut ai = fresh();
        for r in rec {
            let p = mdn.predict(&ai.mu());
            ai.step(&sensation(r, &p), DT).expect("step");
        }
        ai.mu()[0]
    });
    let predict = ns_per_step(|| {
        mus.iter()
            .map(|mu| mdn.predict(black_box(mu)).jacobian[0][3])
            .sum()
    });
    let update = ns_per_step(|| {
        let mut ai = fresh();
        for (r, p) in rec.iter().zip(preds) {
            ai.step(&sensation(r, black_box(p)), DT).expect("step");
        }
        ai.mu()[0]
    });

    let row = |what: &str, ns: f64, goal: &str, met: &str| {
        println!("| {what:<58} | {:>8.0} ns | {goal:<8} | {met:<4} |", ns);
    };
    println!(
        "| {:<58} | {:>11} | {:<8} | {:<4} |",
        "one active-inference step (MDN 7-20-16, f64, 1 thread)", "median", "goal", "met?"
    );
    println!(
        "|{}|{}|{}|{}|",
        "-".repeat(60),
        "-".repeat(13),
        "-".repeat(10),
        "-".repeat(6)
    );
    let met = if step <= 10_000.0 { "met" } else { "NO" };
    let rows = [
        (
            "step: g(μ) + ∂g/∂μ, then the update (s_p, s_v, image goal)",
            step,
            "≤ 10 µs",
            met,
        ),
        (
            "  Mdn::predict: g(μ) + Jacobian ∂g/∂μ (2x7)",
            predict,
            "",
            "",
        ),
        (
            "  ActiveInference::step: errors, J⁺ (damped), F, Euler",
            update,
            "",
            "",
        ),
    ];
    for (what, ns, goal, met) in rows {
        row(what, ns, goal, met);
    }
    println!(
        "(medians of {REPLAYS} replays of a {STEPS}-step closed loop at dt = {DT} s: the arm \
         follows the action, s_v = g(q), image goals alternating every {GOAL_STEPS} steps; {})",
        load()
    );
    let (from, to): (Vec<f64>, Vec<f64>) = run.goal_px.iter().copied().unzip();
    println!(
        "(the loop works: over its {} goals the hand g(q) went from a median {:.0} px to {:.1} px \
         from the goal)",
        run.goal_px.len(),
        median(from),
        median(to)
    );
}
