//! The MDN fitted on simulated mirror samples as in the paper (Sec. 2.3.2, Fig. 4): the
//! robot waves in front of the mirror; each camera frame gives (true joints μ, the pixel of
//! the mirrored hand normalised by 640/480); 200 samples train the network, the frames after
//! them test it. Prints the NLL curve and the fit error in pixels
//! (`cargo test -p selfother-actors --test mdn_mirror -- --nocapture`).

use actors::forward_model::{fit, MdnConfig, INPUTS, OUTPUTS};
use sim::{SceneConfig, SceneKind, Sim};

const W: f64 = 640.0;
const H: f64 = 480.0;

/// (joints, normalised hand pixel) of every frame in which the mirrored hand is visible.
fn mirror_samples(seed: u64, n: usize) -> (Vec<[f64; INPUTS]>, Vec<[f64; OUTPUTS]>) {
    let mut sim = Sim::new(SceneConfig::new(SceneKind::Mirror, seed)).unwrap();
    let (mut x, mut y) = (Vec::new(), Vec::new());
    let mut frames = 0;
    while x.len() < n {
        sim.next_wave_frame();
        frames += 1;
        assert!(frames < 20 * n, "the mirrored hand is hardly ever visible");
        let Some(hand) = sim.truth().hand("mirror").copied() else {
            continue;
        };
        // Every other frame, so the 200 samples span several strokes (about 13 s of waving).
        if hand.visible && frames % 2 == 0 {
            x.push(sim.robot().configuration().arm);
            y.push([hand.pixel[0] / W, hand.pixel[1] / H]);
        }
    }
    (x, y)
}

#[test]
fn fits_the_mirrored_hand_to_a_few_pixels() {
    for seed in [1, 2, 3] {
        let (x, y) = mirror_samples(seed, 300);
        let (train_x, test_x) = x.split_at(200);
        let (train_y, test_y) = y.split_at(200);
        let cfg = MdnConfig::default();
        let (mdn, report) = fit(train_x, train_y, &cfg).unwrap();
        println!("scene mirror seed {seed}: NLL per epoch (every 50th)");
        for (e, nll) in report.nll_per_epoch.iter().enumerate().step_by(50) {
            println!("  epoch {e:4}  nll {nll:8.3}");
        }
        println!("  final    nll {:8.3}", report.final_nll);
        let errors: Vec<f64> = test_x
            .iter()
            .zip(test_y)
            .map(|(m, t)| {
                let (g, _, _) = mdn.g(m);
                ((g[0] - t[0]) * W).hypot((g[1] - t[1]) * H)
            })
            .collect();
        let train_err: f64 = train_x
            .iter()
            .zip(train_y)
            .map(|(m, t)| {
                let (g, _, _) = mdn.g(m);
                ((g[0] - t[0]) * W).hypot((g[1] - t[1]) * H)
            })
            .sum::<f64>()
            / 200.0;
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        let mut sorted = errors.clone();
        sorted.sort_by(f64::total_cmp);
        let p95 = sorted[sorted.len() * 95 / 100];
        let max = sorted[sorted.len() - 1];
        let spread_x = test_y.iter().map(|t| t[0] * W).fold(f64::NAN, f64::max)
            - test_y.iter().map(|t| t[0] * W).fold(f64::NAN, f64::min);
        println!(
            "  fit error px: train mean {train_err:.2}; held-out ({} samples) mean {mean:.2}, p95 {p95:.2}, max {max:.2}; hand x range {spread_x:.0} px",
            errors.len()
        );
        assert!(report.final_nll < report.nll_per_epoch[0] - 3.0);
        assert!(
            spread_x > 20.0,
            "the hand should sweep the image: {spread_x}"
        );
        assert!(
            mean < 1.5 && p95 < 5.0,
            "held-out error mean {mean} p95 {p95}"
        );
    }
}

#[test]
fn fits_through_pixel_noise_like_a_flow_centroid() {
    // The paper's targets are optical-flow blob centroids, not exact truth: 2 px of Gaussian
    // noise on the training targets; the held-out error is measured against the truth.
    let (x, y) = mirror_samples(4, 300);
    let mut r = actors::nn::Rng::new(4);
    let noisy: Vec<[f64; OUTPUTS]> = y[..200]
        .iter()
        .map(|t| [t[0] + 2.0 * r.gaussian() / W, t[1] + 2.0 * r.gaussian() / H])
        .collect();
    let (mdn, report) = fit(&x[..200], &noisy, &MdnConfig::default()).unwrap();
    let errors: Vec<f64> = x[200..]
        .iter()
        .zip(&y[200..])
        .map(|(m, t)| {
            let (g, var, _) = mdn.g(m);
            assert!(var.sqrt() * W > 0.5, "sigma {} px", var.sqrt() * W);
            ((g[0] - t[0]) * W).hypot((g[1] - t[1]) * H)
        })
        .collect();
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let max = errors.iter().copied().fold(0.0, f64::max);
    let sigma_px = mdn.g(&x[250]).1.sqrt() * W;
    println!(
        "2 px target noise: final NLL {:.3}, held-out error vs truth mean {mean:.2} px, max {max:.2} px, sigma_i* {sigma_px:.2} px",
        report.final_nll
    );
    assert!(mean < 2.0 && max < 6.0, "mean {mean} max {max}");
    // The most probable kernel's sigma recovers the noise level.
    assert!((1.2..3.0).contains(&sigma_px), "sigma {sigma_px} px");
}
