//! MDN speed (Sec. 2.3.2; issue 4 goals: 1000 epochs on 200 samples ≤ 0.2 s, g + Jacobian
//! about 1 µs): `cargo bench -p selfother-actors --bench mdn`. Prints a table of medians.

use actors::forward_model::{fit, Mdn, MdnConfig, INPUTS, OUTPUTS};
use sim::{SceneConfig, SceneKind, Sim};
use std::hint::black_box;
use std::time::Instant;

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

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn per_call_ns(mdn: &Mdn, mus: &[[f64; INPUTS]], f: fn(&Mdn, &[f64; INPUTS]) -> f64) -> f64 {
    let reps = 20;
    let calls = 20_000;
    let samples: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            let mut acc = 0.0;
            for i in 0..calls {
                acc += f(black_box(mdn), black_box(&mus[i % mus.len()]));
            }
            black_box(acc);
            t.elapsed().as_secs_f64() * 1e9 / calls as f64
        })
        .collect();
    median(samples)
}

fn main() {
    let (x, y) = mirror_samples(200);
    let cfg = MdnConfig::default();
    let mut times = Vec::new();
    let mut model = None;
    for _ in 0..7 {
        let t = Instant::now();
        let (m, r) = fit(black_box(&x), black_box(&y), &cfg).expect("fit");
        times.push(t.elapsed().as_secs_f64());
        model = Some((m, r.final_nll));
    }
    let (mdn, nll) = model.expect("trained");
    let train_s = median(times);
    let g_ns = per_call_ns(&mdn, &x, |m, mu| m.g(mu).0[0]);
    let jac_ns = per_call_ns(&mdn, &x, |m, mu| m.predict(mu).jacobian[0][3]);
    println!("| MDN (7-20-16, f64, 1 thread)                 | this crate  | goal      |");
    println!("|----------------------------------------------|-------------|-----------|");
    println!(
        "| train: 1000 epochs, 200 samples, batch 200    | {:8.1} ms | ≤ 200 ms  |",
        train_s * 1e3
    );
    println!(
        "| train: per Adam step (batch 200)              | {:8.1} µs |           |",
        train_s * 1e6 / cfg.epochs as f64
    );
    println!(
        "| g(μ): mean, variance, kernel                  | {:8.1} ns |           |",
        g_ns
    );
    println!(
        "| g(μ) + Jacobian ∂g/∂μ (2x7)                   | {:8.1} ns | ~1000 ns  |",
        jac_ns
    );
    println!("(final training NLL {nll:.3}; medians of 7 trainings and 20 x 20000 calls)");
}
