//! MDN speed (Sec. 2.3.2; issue 4 goals: 1000 epochs on 200 samples ≤ 0.2 s and ≥ 10x faster
//! than PyTorch, g + Jacobian ≥ 1000x faster than `torch.func.jacrev`), side by side with the
//! same network in PyTorch: `cargo bench -p selfother-actors --bench mdn`.
//!
//! Both sides train on the same 200 mirror samples from the simulator, from the same initial
//! weights (ours, handed over in a JSON file), with the same standardisation, NLL, Adam
//! hyper-parameters ([`MdnConfig::default`]), minibatch (the whole set: batch 200) and
//! best-epoch rule; PyTorch in f64 (as ours) and, for reference, f32, one thread. The Jacobian
//! dg/dmu of g(mu) = the most probable kernel's mean: ours analytic ([`Mdn::predict`]),
//! PyTorch's by `jacrev` on our trained weights, compared in value at a few points. Then the
//! two NLL curves side by side: equal to rounding until the training turns chaotic (its NLL
//! jumps back up around epoch 200-400 as the kernels sharpen), after which rounding
//! differences grow and the two runs end in different minima.
//!
//! The PyTorch side is `benches/mdn_torch.py`, run by the Python in `SELFOTHER_TORCH_PYTHON`
//! or in a virtual environment made on first use (`target/pyenv-torch`,
//! `pip install torch==2.15.0 numpy==2.4.6` from PyPI: 5.4 GB with the CUDA wheels PyPI's
//! Linux torch depends on, about 2 min here). Without it the PyTorch columns read n/a and a
//! line says why.
mod common;
use common::load;

use actors::forward_model::{fit, Mdn, MdnConfig, TrainReport, INPUTS, OUTPUTS};
use serde::Deserialize;
use sim::{SceneConfig, SceneKind, Sim};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// What `pip install` gets in a fresh `target/pyenv-torch`.
const TORCH_PINS: [&str; 2] = ["torch==2.15.0", "numpy==2.4.6"];
/// Trainings timed on each side (medians).
const TRAININGS: usize = 7;
const TORCH_TRAININGS: usize = 5;

fn mirror_samples(n: usize) -> (Vec<[f64; INPUTS]>, Vec<[f64; OUTPUTS]>) {
    let mut sim = Sim::new(SceneConfig::new(SceneKind::Mirror, 1)).expect("mirror scene");
    let (mut x, mut y) = (Vec::new(), Vec::new());
    let mut frames = 0u64;
    while x.len() < n {
        sim.next_wave_frame();
        frames += 1;
        if let Some(h) = sim.truth().hand("mirror").copied() {
            if h.visible && frames % 2 == 0 {
                x.push(sim.robot().configuration().arm);
                y.push([h.pixel[0] / 640.0, h.pixel[1] / 480.0]);
            }
        }
    }
    (x, y)
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// ns per call of `f`, one sample per batch of 20000 calls.
fn per_call_ns(mdn: &Mdn, mus: &[[f64; INPUTS]], f: fn(&Mdn, &[f64; INPUTS]) -> f64) -> Vec<f64> {
    let reps = 20;
    let calls = 20_000;
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            let mut acc = 0.0;
            for i in 0..calls {
                acc += f(black_box(mdn), black_box(&mus[i % mus.len()]));
            }
            black_box(acc);
            t.elapsed().as_secs_f64() * 1e9 / calls as f64
        })
        .collect()
}

/// Our side's timings: seconds per training, ns per g(μ) and per g(μ) + Jacobian call.
#[derive(Default)]
struct Timings {
    train_s: Vec<f64>,
    g_ns: Vec<f64>,
    jac_ns: Vec<f64>,
}

/// Times [`TRAININGS`] trainings, then g and g + Jacobian on the trained network; adds the
/// samples to `t` and returns the trained network and its report.
fn time_ours(
    x: &[[f64; INPUTS]],
    y: &[[f64; OUTPUTS]],
    cfg: &MdnConfig,
    t: &mut Timings,
) -> (Mdn, TrainReport) {
    let mut model = None;
    for _ in 0..TRAININGS {
        let start = Instant::now();
        let trained = fit(black_box(x), black_box(y), cfg).expect("fit");
        t.train_s.push(start.elapsed().as_secs_f64());
        model = Some(trained);
    }
    let (mdn, report) = model.expect("trained");
    t.g_ns.extend(per_call_ns(&mdn, x, |m, mu| m.g(mu).0[0]));
    t.jac_ns
        .extend(per_call_ns(&mdn, x, |m, mu| m.predict(mu).jacobian[0][3]));
    (mdn, report)
}

/// A network's weights as `mdn_torch.py` reads them (rows = outputs, as `torch.nn.Linear`).
fn weights_json(m: &Mdn) -> serde_json::Value {
    serde_json::json!({
        "w_hidden": m.hidden.w, "b_hidden": m.hidden.b,
        "w_out": m.out.w, "b_out": m.out.b,
        "input_mean": m.input_mean, "input_scale": m.input_scale,
    })
}

/// One dtype's trainings on the PyTorch side.
#[derive(Deserialize)]
struct TorchTraining {
    train_s: Vec<f64>,
    final_nll: f64,
    last_nll: f64,
    #[serde(default)]
    nll_per_epoch: Vec<f64>,
}

/// Everything `mdn_torch.py` prints.
#[derive(Deserialize)]
struct TorchResult {
    torch: String,
    threads: i64,
    standardisation_max_diff: f64,
    f64: TorchTraining,
    f32: TorchTraining,
    g_ns: Vec<f64>,
    jacrev_ns: Vec<f64>,
    jacobians: Vec<[[f64; INPUTS]; OUTPUTS]>,
    kernels: Vec<usize>,
    means: Vec<[f64; OUTPUTS]>,
}

fn imports_torch(python: &Path) -> bool {
    Command::new(python)
        .args(["-c", "import torch, numpy"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// The Python with PyTorch: `SELFOTHER_TORCH_PYTHON`, or a venv made under target/ on first
/// use; the reason when there is none.
fn torch_python(root: &Path) -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("SELFOTHER_TORCH_PYTHON") {
        let p = PathBuf::from(p);
        return if imports_torch(&p) {
            Ok(p)
        } else {
            Err(format!(
                "SELFOTHER_TORCH_PYTHON={} cannot import torch and numpy",
                p.display()
            ))
        };
    }
    let venv = root.join("target/pyenv-torch");
    let python = venv.join("bin/python");
    if imports_torch(&python) {
        return Ok(python);
    }
    eprintln!(
        "installing PyTorch for the side-by-side columns into {} (first run only; \
         pip install {}: 5.4 GB with its CUDA wheels, a few minutes)",
        venv.display(),
        TORCH_PINS.join(" ")
    );
    let t = Instant::now();
    let venv_ok = Command::new("python3")
        .args(["-m", "venv"])
        .arg(&venv)
        .status()
        .map_err(|e| format!("cannot run python3 -m venv: {e}"))?;
    if !venv_ok.success() {
        return Err(format!(
            "python3 -m venv {} failed ({venv_ok})",
            venv.display()
        ));
    }
    // pip's progress goes to our stderr, so stdout keeps only the table.
    let pip = Command::new(venv.join("bin/pip"))
        .args(["install", "--disable-pip-version-check", "--no-cache-dir"])
        .args(TORCH_PINS)
        .stdout(std::io::stderr())
        .status()
        .map_err(|e| format!("cannot run pip: {e}"))?;
    if !pip.success() {
        return Err(format!(
            "pip install {} failed ({pip}; its messages are above)",
            TORCH_PINS.join(" ")
        ));
    }
    if !imports_torch(&python) {
        return Err("torch installed but `import torch, numpy` fails".into());
    }
    eprintln!("PyTorch installed in {:.0} s", t.elapsed().as_secs_f64());
    Ok(python)
}

/// Runs `mdn_torch.py` on `input` (JSON); its parsed result or why there is none.
fn run_torch(input: &serde_json::Value) -> Result<TorchResult, String> {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = torch_python(manifest.parent().unwrap_or(manifest))?;
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mdn-torch");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let file = dir.join("input.json");
    std::fs::write(&file, input.to_string()).map_err(|e| format!("{}: {e}", file.display()))?;
    eprintln!("running benches/mdn_torch.py (PyTorch, one thread; about a minute)");
    let out = Command::new(python)
        .arg(manifest.join("benches/mdn_torch.py"))
        .arg(&file)
        .env("OMP_NUM_THREADS", "1")
        .env("MKL_NUM_THREADS", "1")
        .output()
        .map_err(|e| format!("cannot run benches/mdn_torch.py: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "benches/mdn_torch.py failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| format!("mdn_torch.py printed bad JSON: {e}"))
}

/// A table cell: the formatted value, or n/a.
fn cell(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map_or_else(|| "n/a".into(), f)
}

fn met(ok: Option<bool>) -> &'static str {
    match ok {
        Some(true) => "met",
        Some(false) => "NO",
        None => "n/a",
    }
}

fn row(cols: [&str; 6]) {
    println!(
        "| {:<44} | {:>11} | {:>11} | {:>9} | {:<26} | {:<4} |",
        cols[0], cols[1], cols[2], cols[3], cols[4], cols[5]
    );
}

fn main() {
    let (x, y) = mirror_samples(200);
    let cfg = MdnConfig::default();
    let mut ours = Timings::default();
    let (mdn, report) = time_ours(&x, &y, &cfg, &mut ours);

    // The untrained network (fit without epochs returns it) and the last epoch's NLL.
    let (initial, _) = fit(&x, &y, &MdnConfig { epochs: 0, ..cfg }).expect("initial network");
    let (_, last) = fit(
        &x,
        &y,
        &MdnConfig {
            keep_best: false,
            ..cfg
        },
    )
    .expect("fit without best-epoch rule");
    let mut points: Vec<[f64; INPUTS]> = [0, 40, 80, 120, 160, 199].map(|i| x[i]).to_vec();
    points.push(std::array::from_fn(|j| x[0][j] + 0.05 * (j as f64 - 3.0)));

    let input = serde_json::json!({
        "config": {
            "epochs": cfg.epochs, "batch_size": cfg.batch_size,
            "lr": cfg.adam.lr, "beta1": cfg.adam.beta1, "beta2": cfg.adam.beta2,
            "eps": cfg.adam.eps, "min_input_std": cfg.min_input_std, "keep_best": cfg.keep_best,
        },
        "runs": TORCH_TRAININGS, "jac_warmup": 500, "jac_calls": 3000,
        "inputs": x, "targets": y,
        "initial": weights_json(&initial), "trained": weights_json(&mdn),
        "jac_points": points,
    });
    let torch = run_torch(&input);
    let t = torch.as_ref().ok();
    if t.is_some() {
        // Ours again after PyTorch, so that a busy stretch of a shared machine is less likely
        // to fall on one side only.
        time_ours(&x, &y, &cfg, &mut ours);
    }
    let (train_s, g_ns, jac_ns) = (
        median(&ours.train_s),
        median(&ours.g_ns),
        median(&ours.jac_ns),
    );

    let torch_train = t.map(|t| median(&t.f64.train_s));
    let torch_train32 = t.map(|t| median(&t.f32.train_s));
    let torch_g = t.map(|t| median(&t.g_ns));
    let torch_jac = t.map(|t| median(&t.jacrev_ns));
    let speedup = |theirs: Option<f64>, ours: f64| theirs.map(|v| v / ours);
    let train_x = speedup(torch_train, train_s);
    let jac_x = speedup(torch_jac, jac_ns);
    let train_met = match train_x {
        _ if train_s > 0.2 => Some(false),
        Some(s) => Some(s >= 10.0),
        None => None,
    };
    let ms = |v: f64| format!("{:.1} ms", v * 1e3);
    let us = |v: f64| format!("{:.1} µs", v * 1e6);
    let ns = |v: f64| format!("{v:.0} ns");
    let times_x = |v: f64| format!("{v:.1}x");
    let nll = |v: f64| format!("{v:.6}");
    let per_step = |v: f64| v / cfg.epochs as f64;

    row([
        "MDN 7-20-16, f64, 1 thread",
        "this crate",
        "PyTorch",
        "speed-up",
        "goal",
        "met?",
    ]);
    println!(
        "|{}|{}|{}|{}|{}|{}|",
        "-".repeat(46),
        "-".repeat(13),
        "-".repeat(13),
        "-".repeat(11),
        "-".repeat(28),
        "-".repeat(6)
    );
    row([
        "train: 1000 epochs, 200 samples, batch 200",
        &ms(train_s),
        &cell(torch_train, ms),
        &cell(train_x, times_x),
        "≥ 10x torch and ≤ 200 ms",
        met(train_met),
    ]);
    row([
        "train: per Adam step (batch 200)",
        &us(per_step(train_s)),
        &cell(torch_train.map(per_step), us),
        &cell(train_x, times_x),
        "",
        "",
    ]);
    row([
        "train: the same, PyTorch in f32",
        "",
        &cell(torch_train32, ms),
        &cell(speedup(torch_train32, train_s), times_x),
        "",
        "",
    ]);
    row([
        "final NLL (best epoch, f64)",
        &nll(report.final_nll),
        &cell(t.map(|t| t.f64.final_nll), nll),
        "",
        "",
        "",
    ]);
    row([
        "NLL after the last epoch (f64)",
        &nll(last.final_nll),
        &cell(t.map(|t| t.f64.last_nll), nll),
        "",
        "",
        "",
    ]);
    row([
        "final NLL, PyTorch in f32",
        "",
        &cell(t.map(|t| t.f32.final_nll), nll),
        "",
        "",
        "",
    ]);
    row([
        "g(μ): mean, variance, kernel (torch no_grad)",
        &ns(g_ns),
        &cell(torch_g, ns),
        &cell(speedup(torch_g, g_ns), times_x),
        "",
        "",
    ]);
    row([
        "g(μ) + Jacobian ∂g/∂μ (2x7) (torch jacrev)",
        &ns(jac_ns),
        &cell(torch_jac, ns),
        &cell(jac_x, times_x),
        "≥ 1000x torch.func.jacrev",
        met(jac_x.map(|s| s >= 1000.0)),
    ]);
    let here = if t.is_some() {
        format!(
            "{} trainings here ({TRAININGS} before PyTorch's, {TRAININGS} after)",
            2 * TRAININGS
        )
    } else {
        format!("{TRAININGS} trainings here")
    };
    println!(
        "(medians: {here}, {TORCH_TRAININGS} in PyTorch after a warm-up; {} \
         batches of 20000 calls here, 3000 single calls in PyTorch after 500 warm-up calls; {})",
        ours.g_ns.len(),
        load()
    );
    match &torch {
        Ok(t) => agreement(t, &report.nll_per_epoch, &mdn, &points),
        Err(why) => println!("(PyTorch columns n/a: {why})"),
    }
}

/// The epochs shown in the NLL curves.
const CURVE_EPOCHS: [usize; 14] = [0, 1, 2, 5, 10, 20, 50, 100, 200, 400, 600, 800, 900, 999];

/// The first epoch with the lowest NLL (the one `keep_best` returns the parameters of).
fn best_epoch(curve: &[f64]) -> Option<usize> {
    (0..curve.len()).reduce(|b, e| if curve[e] < curve[b] { e } else { b })
}

/// How closely the two sides agree: standardisation, the NLL curves, g and the Jacobians.
fn agreement(t: &TorchResult, ours: &[f64], mdn: &Mdn, points: &[[f64; INPUTS]]) {
    let theirs = &t.f64.nll_per_epoch;
    println!();
    println!(
        "Agreement (PyTorch {}, {} thread): standardisation max |Δ| {:.1e}",
        t.torch, t.threads, t.standardisation_max_diff
    );
    println!("| epoch | NLL this crate | NLL PyTorch f64 |     |Δ| f64 | NLL PyTorch f32 |");
    println!("|------:|---------------:|----------------:|----------:|----------------:|");
    let at = |c: &[f64], e: usize| c.get(e).copied();
    let f4 = |v: f64| format!("{v:.6}");
    for e in CURVE_EPOCHS.into_iter().filter(|&e| e < ours.len()) {
        let d = at(theirs, e).map(|v| (v - ours[e]).abs());
        println!(
            "| {e:>5} | {:>14} | {:>15} | {:>9} | {:>15} |",
            f4(ours[e]),
            cell(at(theirs, e), f4),
            cell(d, |v| format!("{v:.1e}")),
            cell(at(&t.f32.nll_per_epoch, e), f4),
        );
    }
    let n = ours.len().min(theirs.len());
    let diff = |e: usize| (ours[e] - theirs[e]).abs();
    let first_apart = |tol: f64| {
        (0..n)
            .find(|&e| diff(e) > tol)
            .map_or_else(|| "never".to_string(), |e| format!("epoch {e}"))
    };
    let show = |e: Option<usize>, c: &[f64]| {
        e.map_or_else(|| "n/a".into(), |e| format!("epoch {e} ({:.6})", c[e]))
    };
    println!(
        "NLL curves over {n} epochs: max |Δ| {:.1e}; |Δ| first above 1e-9 at {}, above 1e-3 at {}; \
         lowest NLL: here {}, PyTorch f64 {}",
        (0..n).map(diff).fold(0.0, f64::max),
        first_apart(1e-9),
        first_apart(1e-3),
        show(best_epoch(ours), ours),
        show(best_epoch(theirs), theirs),
    );
    let (mut max_diff, mut max_abs, mut mean_diff, mut same_kernel) = (0.0f64, 0.0f64, 0.0f64, 0);
    for (k, mu) in points.iter().enumerate() {
        let p = mdn.predict(mu);
        if t.kernels.get(k) == Some(&p.kernel) {
            same_kernel += 1;
        }
        if let Some(m) = t.means.get(k) {
            mean_diff = mean_diff.max((m[0] - p.mean[0]).abs().max((m[1] - p.mean[1]).abs()));
        }
        if let Some(j) = t.jacobians.get(k) {
            for (a, b) in p.jacobian.iter().flatten().zip(j.iter().flatten()) {
                max_diff = max_diff.max((a - b).abs());
                max_abs = max_abs.max(a.abs());
            }
        }
    }
    println!(
        "Our trained network in both (f64) at {} points: g(μ) max |Δ| {mean_diff:.1e}, same \
         kernel i* at {same_kernel} of {}; Jacobian ∂g/∂μ vs jacrev max |Δ| {max_diff:.1e} \
         (largest |entry| {max_abs:.3})",
        points.len(),
        points.len()
    );
}
