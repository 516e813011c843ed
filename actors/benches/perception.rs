//! Perception speed and accuracy on simulator frames: per DIS preset and scene, ms per frame
//! (grayscale + pyramid + flow + segmentation; median and p90), the flow alone, and the
//! endpoint error against the renderer's true flow on moving pixels. Single-threaded.
//!
//! Then the same frames through OpenCV's DIS (presets ULTRAFAST and FAST, one thread) by
//! `benches/opencv_dis.py`, in a virtual environment made on first use
//! (`target/pyenv-bench`, `pip install opencv-python-headless numpy`; or the Python in
//! `SELFOTHER_BENCH_PYTHON`), printed in the same table.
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
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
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

/// Writes a scene's frames and true flow for `opencv_dis.py`.
fn write_scene(dir: &Path, scene: &str, frames: &[Image], flows: &[FlowField]) {
    let dir = dir.join(scene);
    std::fs::create_dir_all(&dir).expect("bench directory");
    let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("frames.u8")).unwrap());
    for img in frames {
        f.write_all(&img.data).unwrap();
    }
    let mut t = std::io::BufWriter::new(std::fs::File::create(dir.join("truth.f32")).unwrap());
    for flow in flows {
        for i in 0..flow.moving.len() {
            for v in [flow.dx[i], flow.dy[i], f32::from(u8::from(flow.moving[i]))] {
                t.write_all(&v.to_le_bytes()).unwrap();
            }
        }
    }
}

/// The Python with OpenCV: `SELFOTHER_BENCH_PYTHON`, or a venv made under target/ on first use.
fn opencv_python(root: &Path) -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("SELFOTHER_BENCH_PYTHON") {
        return Some(p.into());
    }
    let venv = root.join("target/pyenv-bench");
    let python = venv.join("bin/python");
    let has_cv2 = |p: &Path| {
        Command::new(p)
            .args(["-c", "import cv2, numpy"])
            .status()
            .is_ok_and(|s| s.success())
    };
    if !has_cv2(&python) {
        eprintln!(
            "creating {} with opencv-python-headless (once)",
            venv.display()
        );
        let made = Command::new("python3")
            .args(["-m", "venv"])
            .arg(&venv)
            .status()
            .is_ok_and(|s| s.success())
            && Command::new(venv.join("bin/pip"))
                .args(["install", "-q", "opencv-python-headless", "numpy"])
                .status()
                .is_ok_and(|s| s.success());
        if !made {
            return None;
        }
    }
    has_cv2(&python).then_some(python)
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
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("perception-bench");
    for (scene, (frames, flows)) in &scenes {
        write_scene(&dir, scene, frames, flows);
    }
    let Some(python) = opencv_python(&root) else {
        println!("(OpenCV side skipped: no Python with opencv-python-headless could be set up)");
        return;
    };
    let out = Command::new(python)
        .arg(root.join("benches/opencv_dis.py"))
        .arg(&dir)
        .args(scenes.iter().map(|s| s.0))
        .output()
        .expect("running benches/opencv_dis.py");
    if !out.status.success() {
        println!(
            "(OpenCV side failed: {})",
            String::from_utf8_lossy(&out.stderr).trim()
        );
        return;
    }
    println!("(OpenCV rows: grayscale + DIS, one thread — compare with 'flow only ms')");
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        if let [name, scene, n, med, p90, epe, epe1] = f[..] {
            println!(
                "{name:<10} {scene:<7} {n:>7} {med:>9} {p90:>8} {:>13} {epe:>10} {epe1:>12}",
                "-"
            );
        }
    }
}
