//! Perception speed and accuracy on simulator frames: per DIS configuration and scene, ms per
//! frame (grayscale + pyramid + flow + segmentation; median and p90), the flow alone
//! (grayscale + pyramid + flow: what OpenCV's rows time), and the endpoint error against the
//! renderer's true flow on moving pixels (all of them, and those moving faster than 1 px per
//! frame). Single-threaded (perception uses no threads). Our rows: the defaults with and
//! without the variational refinement, and OpenCV's ULTRAFAST and FAST parameters run by our
//! implementation. Every timing is repeated `SELFOTHER_BENCH_PASSES` times (default 3) over
//! all frames, ours and OpenCV's alike, and the pass with the lowest median is reported: other
//! load on the machine only ever adds time.
//!
//! Then the same frames through OpenCV's DIS (presets ULTRAFAST and FAST, one thread) by
//! `perception_opencv.py` beside this file, in a virtual environment made on first use
//! (`target/pyenv-bench`, `pip install opencv-python-headless numpy`; or the Python in
//! `SELFOTHER_BENCH_PYTHON`), printed in the same table, and the goal of issue 4: our default
//! flow faster than OpenCV's ULTRAFAST at an endpoint error no worse than OpenCV's FAST.
//!
//! `cargo bench -p selfother-actors --bench perception`

use actors::perception::dis::DisFlow;
use actors::perception::gray::parse_encoding;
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

/// Timing passes over the frames (the fastest pass's median is reported).
fn passes() -> usize {
    std::env::var("SELFOTHER_BENCH_PASSES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3)
        .max(1)
}

/// The (median, p90) of the pass with the lowest median.
fn fastest_pass(mut pass: impl FnMut() -> Vec<f64>) -> (f64, f64) {
    (0..passes())
        .map(|_| {
            let mut t = pass();
            (percentile(&mut t, 0.5), percentile(&mut t, 0.9))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((f64::NAN, f64::NAN))
}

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

/// Median ms of the flow alone (grayscale, pyramid, DIS; no segmentation), fastest pass.
fn flow_only(dis: DisParams, frames: &[Image]) -> f64 {
    fastest_pass(|| flow_only_pass(dis, frames)).0
}

/// One pass: ms per frame of the flow alone.
fn flow_only_pass(dis: DisParams, frames: &[Image]) -> Vec<f64> {
    let mut engine = DisFlow::new(dis);
    let (w, h) = (frames[0].width as usize, frames[0].height as usize);
    let (levels, _) = engine.levels_for(w, h);
    let (mut cur, mut prev) = (Pyramid::default(), Pyramid::default());
    let mut times = Vec::new();
    for (k, img) in frames.iter().enumerate() {
        let enc = parse_encoding(img.encoding.name()).expect("encoding");
        let t0 = Instant::now();
        cur.build_from_frame(
            &img.data,
            img.width,
            img.height,
            enc,
            levels,
            dis.finest_scale,
        )
        .expect("frame");
        if k > 0 {
            engine.compute(&cur, &prev);
            times.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        std::mem::swap(&mut cur, &mut prev);
    }
    times
}

/// Writes a scene's frames and true flow for `perception_opencv.py`.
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

/// One row of the table.
struct Row {
    name: String,
    scene: String,
    frames: usize,
    median: f64,
    p90: f64,
    flow_only: Option<f64>,
    epe: f64,
    epe_fast: f64,
}

impl Row {
    fn print(&self) {
        let flow = self
            .flow_only
            .map_or("-".to_string(), |f| format!("{f:.2}"));
        println!(
            "{:<18} {:<7} {:>6} {:>9.2} {:>8.2} {:>13} {:>9.4} {:>12.4}",
            self.name,
            self.scene,
            self.frames,
            self.median,
            self.p90,
            flow,
            self.epe,
            self.epe_fast
        );
    }
}

fn ours(name: &str, dis: DisParams, scene: &str, frames: &[Image], flows: &[FlowField]) -> Row {
    let params = PerceptionParams {
        dis,
        ..Default::default()
    };
    // The endpoint errors (the flow is deterministic: one pass).
    let mut p = Perception::new(params).expect("params");
    let (mut e, mut n, mut e1, mut n1) = (0.0, 0usize, 0.0, 0usize);
    for (img, truth) in frames.iter().zip(flows) {
        let got = p
            .push(&img.data, img.width, img.height, img.encoding.name())
            .expect("frame")
            .is_some();
        if !got {
            continue;
        }
        for i in 0..truth.moving.len() {
            if truth.moving[i] {
                let (u, v) = (truth.dx[i], truth.dy[i]);
                let err = f64::from(p.flow_dx()[i] - u).hypot(f64::from(p.flow_dy()[i] - v));
                e += err;
                n += 1;
                if u * u + v * v > 1.0 {
                    e1 += err;
                    n1 += 1;
                }
            }
        }
    }
    // The whole pipeline's time per frame.
    let (median, p90) = fastest_pass(|| {
        let mut p = Perception::new(params).expect("params");
        let mut times = Vec::new();
        for img in frames {
            let t0 = Instant::now();
            let got = p
                .push(&img.data, img.width, img.height, img.encoding.name())
                .expect("frame")
                .is_some();
            if got {
                times.push(t0.elapsed().as_secs_f64() * 1e3);
            }
        }
        times
    });
    Row {
        name: name.to_string(),
        scene: scene.to_string(),
        frames: frames.len().saturating_sub(1),
        median,
        p90,
        flow_only: Some(flow_only(dis, frames)),
        epe: e / n.max(1) as f64,
        epe_fast: e1 / n1.max(1) as f64,
    }
}

/// OpenCV's rows, by `perception_opencv.py` (None, with the reason printed, if it cannot run).
fn opencv(dir: &Path, scenes: &[&str]) -> Option<Vec<Row>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let Some(python) = opencv_python(&root) else {
        println!("(OpenCV side skipped: no Python with opencv-python-headless could be set up)");
        return None;
    };
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/perception_opencv.py");
    let out = Command::new(python)
        .arg(&script)
        .arg(format!("--passes={}", passes()))
        .arg(dir)
        .args(scenes)
        .output()
        .expect("running perception_opencv.py");
    if !out.status.success() {
        println!(
            "(OpenCV side failed: {})",
            String::from_utf8_lossy(&out.stderr).trim()
        );
        return None;
    }
    let mut rows = Vec::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        if let Some(version) = line.strip_prefix("# opencv ") {
            println!(
                "(OpenCV {version}, one thread, grayscale + DIS: compare with 'flow only ms')"
            );
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if let [name, scene, n, med, p90, epe, epe1] = f[..] {
            let num = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
            rows.push(Row {
                name: name.to_string(),
                scene: scene.to_string(),
                frames: n.parse().unwrap_or(0),
                median: num(med),
                p90: num(p90),
                flow_only: None,
                epe: num(epe),
                epe_fast: num(epe1),
            });
        }
    }
    Some(rows)
}

fn main() {
    let scenes = [
        ("mirror", record(SceneKind::Mirror, 1)),
        ("robot", record(SceneKind::Robot, 2)),
    ];
    let configs = [
        ("ours", DisParams::default()),
        ("ours-unrefined", DisParams::unrefined()),
        ("ours-as-ultrafast", DisParams::ultrafast()),
        ("ours-as-fast", DisParams::fast()),
    ];
    println!(
        "{:<18} {:<7} {:>6} {:>9} {:>8} {:>13} {:>9} {:>12}",
        "config", "scene", "frames", "median ms", "p90 ms", "flow only ms", "EPE px", "EPE |f|>1"
    );
    let mut rows = Vec::new();
    for (name, dis) in configs {
        for (scene, (frames, flows)) in &scenes {
            let row = ours(name, dis, scene, frames, flows);
            row.print();
            rows.push(row);
        }
    }
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("perception-bench");
    for (scene, (frames, flows)) in &scenes {
        write_scene(&dir, scene, frames, flows);
    }
    let names: Vec<&str> = scenes.iter().map(|s| s.0).collect();
    let Some(cv) = opencv(&dir, &names) else {
        return;
    };
    for row in &cv {
        row.print();
    }
    // The goal, per scene: "ours" (the defaults) against OpenCV's ULTRAFAST time and FAST EPE.
    println!(
        "goal: single-threaded, faster than OpenCV ULTRAFAST at an EPE no worse than OpenCV FAST"
    );
    let find = |rows: &'_ [Row], name: &str, scene: &str| -> Option<usize> {
        rows.iter().position(|r| r.name == name && r.scene == scene)
    };
    for scene in &names {
        let (Some(o), Some(uf), Some(f)) = (
            find(&rows, "ours", scene),
            find(&cv, "opencv-ultrafast", scene),
            find(&cv, "opencv-fast", scene),
        ) else {
            continue;
        };
        let (o, uf, f) = (&rows[o], &cv[uf], &cv[f]);
        let t = o.flow_only.unwrap_or(f64::NAN);
        let yes = |b: bool| if b { "met" } else { "NOT met" };
        println!(
            "{scene:<7} time {t:.2} ms vs {:.2} ms ({}); EPE {:.4} vs {:.4} ({}); EPE |f|>1 {:.4} vs {:.4} ({})",
            uf.median,
            yes(t < uf.median),
            o.epe,
            f.epe,
            yes(o.epe <= f.epe),
            o.epe_fast,
            f.epe_fast,
            yes(o.epe_fast <= f.epe_fast)
        );
    }
}
