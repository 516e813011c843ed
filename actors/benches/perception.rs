//! Perception speed and accuracy on simulator frames: per DIS preset and scene, ms per frame
//! (grayscale + pyramid + flow + segmentation; median and p90), the flow alone, and the
//! endpoint error against the renderer's true flow on moving pixels. Single-threaded.
//!
//! `cargo bench -p selfother-actors --bench perception`

use actors::perception::dis::DisFlow;
use actors::perception::gray::{parse_encoding, to_gray};
use actors::perception::pyramid::Pyramid;
use actors::perception::{DisParams, Perception, PerceptionParams};
use sim::config::{SceneConfig, SceneKind};
use sim::flow::FlowField;
use sim::image::Image;
use sim::world::Sim;
use std::time::Instant;

const FRAMES: usize = 150;

fn record(kind: SceneKind, seed: u64) -> (Vec<Image>, Vec<FlowField>) {
    let mut sim = Sim::new(SceneConfig::new(kind, seed)).expect("scene");
    let mut frames = Vec::new();
    let mut flows = Vec::new();
    for _ in 0..FRAMES {
        frames.push(sim.next_wave_frame().clone());
        let mut f = FlowField::default();
        sim.flow(&mut f);
        flows.push(f);
    }
    (frames, flows)
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Median ms of the flow alone (grayscale, pyramid, DIS; no segmentation).
fn flow_only(dis: DisParams, frames: &[Image]) -> f64 {
    let mut engine = DisFlow::new(dis);
    let (w, h) = (frames[0].width as usize, frames[0].height as usize);
    let (levels, _) = engine.levels_for(w, h);
    let (mut cur, mut prev) = (Pyramid::default(), Pyramid::default());
    let mut times = Vec::new();
    for (k, img) in frames.iter().enumerate() {
        let t0 = Instant::now();
        cur.levels.resize_with(levels, Default::default);
        let l0 = &mut cur.levels[0];
        (l0.width, l0.height) = (w, h);
        let enc = parse_encoding(img.encoding.name()).expect("encoding");
        to_gray(&img.data, img.width, img.height, enc, &mut l0.data).expect("frame");
        cur.build(levels, dis.finest_scale, true);
        if k > 0 {
            engine.compute(&cur, &prev);
            times.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        std::mem::swap(&mut cur, &mut prev);
    }
    percentile(&mut times, 0.5)
}

fn main() {
    let scenes = [
        ("mirror", record(SceneKind::Mirror, 1)),
        ("robot", record(SceneKind::Robot, 2)),
    ];
    let presets = [
        ("ultrafast", DisParams::ultrafast()),
        ("fast", DisParams::fast()),
        ("medium", DisParams::medium()),
    ];
    println!(
        "{:<10} {:<7} {:>7} {:>9} {:>8} {:>13} {:>10} {:>12}",
        "preset",
        "scene",
        "frames",
        "median ms",
        "p90 ms",
        "flow only ms",
        "EPE px",
        "EPE |f|>1 px"
    );
    for (name, dis) in presets {
        for (scene, (frames, flows)) in &scenes {
            let params = PerceptionParams {
                dis,
                ..Default::default()
            };
            let mut p = Perception::new(params).expect("params");
            let mut times = Vec::new();
            let (mut e, mut n, mut e1, mut n1) = (0.0, 0usize, 0.0, 0usize);
            for (img, truth) in frames.iter().zip(flows) {
                let t0 = Instant::now();
                let got = p
                    .push(&img.data, img.width, img.height, img.encoding.name())
                    .expect("frame")
                    .is_some();
                let dt = t0.elapsed().as_secs_f64() * 1e3;
                if !got {
                    continue;
                }
                times.push(dt);
                for i in 0..truth.moving.len() {
                    if truth.moving[i] {
                        let (u, v) = (truth.dx[i], truth.dy[i]);
                        let err =
                            f64::from(p.flow_dx()[i] - u).hypot(f64::from(p.flow_dy()[i] - v));
                        e += err;
                        n += 1;
                        if u * u + v * v > 1.0 {
                            e1 += err;
                            n1 += 1;
                        }
                    }
                }
            }
            let med = percentile(&mut times, 0.5);
            let p90 = percentile(&mut times, 0.9);
            println!(
                "{name:<10} {scene:<7} {:>7} {med:>9.2} {p90:>8.2} {:>13.2} {:>10.3} {:>12.3}",
                times.len(),
                flow_only(dis, frames),
                e / n.max(1) as f64,
                e1 / n1.max(1) as f64
            );
        }
    }
}
