//! Rendering speed: one 640x480 frame per scene, single-threaded, with the arm waving in view.
//! Times `Sim::render` (moving solids, ray casting, z-buffer, noise, truth) and, separately,
//! the true optical flow; the wave and the agents are stepped between frames, untimed.
//!
//! `cargo bench -p selfother-sim --bench render [-- --frames N]` prints a table. Goal: a
//! median of at most 3 ms per frame.

use sim::config::{SceneConfig, SceneKind};
use sim::flow::FlowField;
use sim::world::Sim;
use std::time::Instant;

const GOAL_MS: f64 = 3.0;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let frames = args
        .windows(2)
        .find(|w| w[0] == "--frames")
        .and_then(|w| w[1].parse().ok())
        .unwrap_or(300usize);
    println!("render: 640x480, single thread, {frames} frames per scene (after 10 warm-up)");
    println!(
        "{:<14} {:>10} {:>9} {:>9} {:>9} {:>13} {:>12} {:>5}",
        "scene", "build ms", "median", "p90", "max", "flow median", "moving px", "met?"
    );
    let mut all_met = true;
    for kind in SceneKind::ALL {
        let t0 = Instant::now();
        let mut sim = Sim::new(SceneConfig::new(kind, 1)).expect("default scene builds");
        let build = t0.elapsed().as_secs_f64() * 1e3;
        let mut flow = FlowField::default();
        let mut render_ms = Vec::with_capacity(frames);
        let mut flow_ms = Vec::with_capacity(frames);
        let mut moving = 0usize;
        for k in 0..frames + 10 {
            if k > 0 {
                loop {
                    sim.wave_command();
                    if sim.step().camera {
                        break;
                    }
                }
            }
            let t = Instant::now();
            sim.render();
            let r = t.elapsed().as_secs_f64() * 1e3;
            let t = Instant::now();
            sim.flow(&mut flow);
            let f = t.elapsed().as_secs_f64() * 1e3;
            if k >= 10 {
                render_ms.push(r);
                flow_ms.push(f);
                moving += flow.moving.iter().filter(|&&m| m).count();
            }
        }
        render_ms.sort_by(f64::total_cmp);
        flow_ms.sort_by(f64::total_cmp);
        let median = percentile(&render_ms, 0.5);
        let met = median <= GOAL_MS;
        all_met &= met;
        println!(
            "{:<14} {:>10.1} {:>9.3} {:>9.3} {:>9.3} {:>13.3} {:>12} {:>5}",
            kind.name(),
            build,
            median,
            percentile(&render_ms, 0.9),
            render_ms[render_ms.len() - 1],
            percentile(&flow_ms, 0.5),
            moving / frames,
            if met { "yes" } else { "NO" }
        );
    }
    println!(
        "goal: median <= {GOAL_MS} ms per frame: {}",
        if all_met { "met" } else { "NOT met" }
    );
}
