//! The MDN forward model (Sec. 2.3.2): gradients against central finite differences, the
//! Jacobian of g against finite differences, known answers, LCM round trip, typed errors.

use actors::forward_model::lcm::TrainingInfo;
use actors::forward_model::network::{log_sigma_row, logit_row, mean_row};
use actors::forward_model::{fit, Mdn, MdnConfig, MdnError, INPUTS, KERNELS, OUTPUTS};
use actors::nn::{Dense, Rng};
use lcmtypes::selfother::{Header, MdnModel};
use lcmtypes::Message;

/// A network with every parameter random (not the training init: kernels far apart, varied
/// mixing weights and sigmas), and a random standardisation.
fn random_mdn(seed: u64) -> Mdn {
    let mut r = Rng::new(seed);
    let mut hidden = Dense::xavier(&mut r);
    let mut out = Dense::xavier(&mut r);
    for v in hidden.b.iter_mut().chain(out.b.iter_mut()) {
        *v = 0.5 * r.gaussian();
    }
    for k in 0..KERNELS {
        out.b[log_sigma_row(k)] = -1.0 + 0.3 * r.gaussian();
    }
    Mdn {
        hidden,
        out,
        input_mean: std::array::from_fn(|_| r.gaussian()),
        input_scale: std::array::from_fn(|_| r.range([0.2, 2.0])),
    }
}

fn random_data(seed: u64, n: usize) -> (Vec<[f64; INPUTS]>, Vec<[f64; OUTPUTS]>) {
    let mut r = Rng::new(seed);
    let x = (0..n)
        .map(|_| std::array::from_fn(|_| r.gaussian()))
        .collect();
    let y = (0..n)
        .map(|_| std::array::from_fn(|_| r.range([-0.5, 1.5])))
        .collect();
    (x, y)
}

#[test]
fn training_gradients_match_central_differences_for_every_parameter() {
    for seed in [1, 2, 3] {
        let mdn = random_mdn(seed);
        let (x, y) = random_data(seed + 10, 12);
        let (loss, gh, go) = mdn.loss_and_grad(&x, &y);
        assert!((loss - mdn.mean_nll(&x, &y)).abs() < 1e-12);
        let eps = 1e-5;
        let mut worst = 0.0f64;
        let mut check = |analytic: f64, set: &dyn Fn(&mut Mdn, f64)| {
            let mut p = mdn.clone();
            set(&mut p, eps);
            let up = p.mean_nll(&x, &y);
            let mut m = mdn.clone();
            set(&mut m, -eps);
            let down = m.mean_nll(&x, &y);
            let fd = (up - down) / (2.0 * eps);
            let err = (fd - analytic).abs() / (1.0 + fd.abs());
            worst = worst.max(err);
            assert!(err < 1e-6, "seed {seed}: analytic {analytic} vs fd {fd}");
        };
        for k in 0..Dense::<INPUTS, 20>::NUM_PARAMS {
            let g = gh.params().nth(k).unwrap();
            check(g, &|n: &mut Mdn, d| *n.hidden.param_mut(k).unwrap() += d);
        }
        for k in 0..Dense::<20, 16>::NUM_PARAMS {
            let g = go.params().nth(k).unwrap();
            check(g, &|n: &mut Mdn, d| *n.out.param_mut(k).unwrap() += d);
        }
        assert!(worst < 1e-6, "{worst}");
        // The gradients are not trivially zero.
        assert!(gh.params().chain(go.params()).any(|g| g.abs() > 1e-3));
    }
}

#[test]
fn jacobian_matches_central_differences_of_g() {
    let mut kernels_seen = [false; KERNELS];
    for seed in 0..20 {
        let mdn = random_mdn(100 + seed);
        let mut r = Rng::new(seed);
        let mu: [f64; INPUTS] = std::array::from_fn(|j| mdn.input_mean[j] + r.gaussian());
        let p = mdn.predict(&mu);
        kernels_seen[p.kernel] = true;
        let (g, var, k) = mdn.g(&mu);
        assert_eq!((g, var, k), (p.mean, p.variance, p.kernel));
        let eps = 1e-6;
        for j in 0..INPUTS {
            let mut up = mu;
            up[j] += eps;
            let mut down = mu;
            down[j] -= eps;
            // Differentiate the kernel i*'s mean (the argmax does not change for small steps).
            let o_up = mdn.outputs(&up);
            let o_down = mdn.outputs(&down);
            for d in 0..OUTPUTS {
                let fd =
                    (o_up[mean_row(p.kernel, d)] - o_down[mean_row(p.kernel, d)]) / (2.0 * eps);
                let a = p.jacobian[d][j];
                assert!(
                    (fd - a).abs() < 1e-7 * (1.0 + fd.abs()),
                    "seed {seed} d {d} j {j}: {a} vs {fd}"
                );
            }
        }
    }
    assert!(
        kernels_seen.iter().filter(|s| **s).count() >= 2,
        "{kernels_seen:?}"
    );
}

#[test]
fn known_nll_and_prediction_of_a_hand_set_network() {
    // All weights zero: equal mixing, every mean (0.5, 0.25), sigma 0.1 except kernel 2's.
    let mut out = Dense::zeros();
    for k in 0..KERNELS {
        out.b[mean_row(k, 0)] = 0.5;
        out.b[mean_row(k, 1)] = 0.25;
        out.b[log_sigma_row(k)] = 0.1f64.ln();
    }
    let mdn = Mdn {
        hidden: Dense::zeros(),
        out,
        input_mean: [0.0; INPUTS],
        input_scale: [1.0; INPUTS],
    };
    let mu = [0.3; INPUTS];
    // −ln 𝒩(y = mean; σ² I) in 2-D = ln(2π σ²).
    let want = (std::f64::consts::TAU * 0.01).ln();
    assert!((mdn.nll(&mu, &[0.5, 0.25]) - want).abs() < 1e-12);
    // One σ away along x: + 1/2.
    assert!((mdn.nll(&mu, &[0.6, 0.25]) - (want + 0.5)).abs() < 1e-12);
    let mix = mdn.mixture(&mu);
    assert!(mix.pi.iter().all(|p| (p - 0.25).abs() < 1e-15));
    // Kernel 2 most probable, with its own mean and variance.
    let mut out = mdn.out;
    out.b[logit_row(2)] = 1.0;
    out.b[mean_row(2, 1)] = 0.75;
    out.b[log_sigma_row(2)] = 0.2f64.ln();
    let mdn = Mdn { out, ..mdn };
    let p = mdn.predict(&mu);
    assert_eq!(p.kernel, 2);
    assert_eq!(p.mean, [0.5, 0.75]);
    assert!((p.variance - 0.04).abs() < 1e-15);
    assert_eq!(p.jacobian, [[0.0; INPUTS]; OUTPUTS]);
}

#[test]
fn learns_a_linear_map_and_its_jacobian() {
    let a = [
        [0.20, -0.10, 0.00, 0.30, 0.05, 0.00, -0.15],
        [0.00, 0.25, -0.20, 0.10, 0.00, 0.10, 0.05],
    ];
    let c = [0.5, 0.4];
    let lin = |mu: &[f64; INPUTS]| -> [f64; OUTPUTS] {
        std::array::from_fn(|d| c[d] + (0..INPUTS).map(|j| a[d][j] * mu[j]).sum::<f64>())
    };
    let mut r = Rng::new(5);
    let mut sample = |n: usize| -> (Vec<[f64; INPUTS]>, Vec<[f64; OUTPUTS]>) {
        let x: Vec<[f64; INPUTS]> = (0..n)
            .map(|_| std::array::from_fn(|_| r.range([-0.5, 0.5])))
            .collect();
        let y = x
            .iter()
            .map(|m| lin(m).map(|v| v + 0.003 * r.gaussian()))
            .collect();
        (x, y)
    };
    let (x, y) = sample(400);
    // A smooth noisy target tolerates the larger rate (the default 0.001 suits the sharp,
    // noise-free mirror samples).
    let mut cfg = MdnConfig::default();
    cfg.adam.lr = 0.01;
    let (mdn, report) = fit(&x, &y, &cfg).unwrap();
    assert_eq!(report.nll_per_epoch.len(), 1000);
    assert!(
        report.final_nll < report.nll_per_epoch[0] - 2.0,
        "{report:?}"
    );
    let (xt, _) = sample(100);
    let mut worst_g = 0.0f64;
    let mut jac_err = 0.0;
    let a_norm: f64 = a.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
    for m in &xt {
        let p = mdn.predict(m);
        let want = lin(m);
        worst_g = worst_g.max((p.mean[0] - want[0]).hypot(p.mean[1] - want[1]));
        let e: f64 = (0..OUTPUTS)
            .flat_map(|d| (0..INPUTS).map(move |j| (d, j)))
            .map(|(d, j)| (p.jacobian[d][j] - a[d][j]).powi(2))
            .sum();
        jac_err += e.sqrt() / a_norm;
    }
    jac_err /= xt.len() as f64;
    assert!(worst_g < 0.02, "worst g error {worst_g}");
    assert!(jac_err < 0.08, "mean relative Jacobian error {jac_err}");
}

#[test]
fn learns_a_two_mode_mixture_and_predicts_the_more_probable_mode() {
    // y is (0.2, 0.5) with probability 0.7 and (0.8, 0.5) with 0.3, whatever μ (one joint
    // moves): a single Gaussian (or a mean-squared-error fit) would put g near 0.38.
    let mut r = Rng::new(9);
    let mut sample = |n: usize| -> (Vec<[f64; INPUTS]>, Vec<[f64; OUTPUTS]>) {
        let x: Vec<[f64; INPUTS]> = (0..n)
            .map(|_| {
                let mut m = [0.1; INPUTS];
                m[2] = r.range([-1.0, 1.0]);
                m
            })
            .collect();
        let y = x
            .iter()
            .map(|_| {
                let cx = if r.chance(0.7) { 0.2 } else { 0.8 };
                [cx + 0.02 * r.gaussian(), 0.5 + 0.02 * r.gaussian()]
            })
            .collect();
        (x, y)
    };
    let (x, y) = sample(600);
    let (mdn, _) = fit(&x, &y, &MdnConfig::default()).unwrap();
    let (xt, _) = sample(200);
    let (mut at_major, mut left_mass, mut right_mass) = (0, 0.0, 0.0);
    for m in &xt {
        let p = mdn.predict(m);
        if (p.mean[0] - 0.2).abs() < 0.03
            && (p.mean[1] - 0.5).abs() < 0.03
            && p.variance.sqrt() < 0.05
        {
            at_major += 1;
        }
        let mix = mdn.mixture(m);
        for k in 0..KERNELS {
            if (mix.means[k][0] - 0.2).abs() < 0.1 {
                left_mass += mix.pi[k];
            } else if (mix.means[k][0] - 0.8).abs() < 0.1 {
                right_mass += mix.pi[k];
            }
        }
    }
    let n = xt.len() as f64;
    assert!(
        at_major as f64 >= 0.9 * n,
        "{at_major} of {n} at the major mode"
    );
    let (left, right) = (left_mass / n, right_mass / n);
    assert!(
        (left - 0.7).abs() < 0.1 && (right - 0.3).abs() < 0.1,
        "{left} {right}"
    );
}

#[test]
fn training_is_deterministic_per_seed() {
    let (x, y) = random_data(4, 50);
    let y: Vec<_> = y.iter().map(|v| [v[0] * 0.1, v[1] * 0.1]).collect();
    let cfg = MdnConfig {
        epochs: 30,
        batch_size: 16,
        ..MdnConfig::default()
    };
    let (a, ra) = fit(&x, &y, &cfg).unwrap();
    let (b, rb) = fit(&x, &y, &cfg).unwrap();
    assert_eq!((&a, &ra), (&b, &rb));
    let (c, _) = fit(&x, &y, &MdnConfig { seed: 1, ..cfg }).unwrap();
    assert_ne!(a, c);
}

#[test]
fn standardisation_comes_from_the_training_set() {
    let x: Vec<[f64; INPUTS]> = (0..10)
        .map(|i| {
            let mut m = [0.09; INPUTS];
            m[3] = 1.0 + 0.1 * i as f64;
            m
        })
        .collect();
    let y = vec![[0.5, 0.5]; 10];
    let cfg = MdnConfig {
        epochs: 1,
        ..MdnConfig::default()
    };
    let (mdn, _) = fit(&x, &y, &cfg).unwrap();
    assert!((mdn.input_mean[3] - 1.45).abs() < 1e-12);
    let std = (0..10)
        .map(|i| (0.1 * i as f64 - 0.45).powi(2))
        .sum::<f64>()
        / 10.0;
    assert!((mdn.input_scale[3] - std.sqrt()).abs() < 1e-12);
    // Joints that did not move keep scale 1.
    assert_eq!(mdn.input_scale[0], 1.0);
    assert!((mdn.input_mean[0] - 0.09).abs() < 1e-15);
}

#[test]
fn lcm_round_trip_keeps_every_weight_and_rejects_wrong_shapes() {
    let mdn = random_mdn(7);
    let info = TrainingInfo {
        version: 3,
        num_samples: 200,
        epochs: 1000,
        final_nll: -4.5,
        fit_error: 0.01,
    };
    let header = Header {
        utime: 42,
        seq: 1,
        source: "forward-model".into(),
    };
    let msg = mdn.to_lcm(header, info);
    assert_eq!(msg.w_out.len(), 16);
    // Row order of mdn_model.lcm: logits, kernel-major means, log sigmas.
    assert_eq!(msg.b_out[4 + 2 + 1], mdn.out.b[mean_row(1, 1)]); // kernel 1, y
    assert_eq!(msg.b_out[12 + 3], mdn.out.b[log_sigma_row(3)]);
    let bytes = msg.encode().unwrap();
    let back = MdnModel::decode(&bytes).unwrap();
    let (again, info2) = Mdn::from_lcm(&back).unwrap();
    assert_eq!(again, mdn);
    assert_eq!(info2, info);

    let mut bad = msg.clone();
    bad.num_hidden = 21;
    assert!(matches!(
        Mdn::from_lcm(&bad),
        Err(MdnError::Lcm {
            field: "num_hidden",
            ..
        })
    ));
    let mut bad = msg.clone();
    bad.w_out[5].pop();
    assert!(matches!(
        Mdn::from_lcm(&bad),
        Err(MdnError::Lcm { field: "w_out", .. })
    ));
    let mut bad = msg.clone();
    bad.input_scale[2] = 0.0;
    assert!(matches!(
        Mdn::from_lcm(&bad),
        Err(MdnError::Lcm {
            field: "input_scale",
            ..
        })
    ));
    let mut bad = msg;
    bad.b_hidden[0] = f64::NAN;
    assert!(Mdn::from_lcm(&bad).is_err());
}

#[test]
fn bad_training_input_is_a_typed_error() {
    let cfg = MdnConfig::default();
    assert_eq!(fit(&[], &[], &cfg).unwrap_err(), MdnError::Empty);
    assert_eq!(
        fit(&[[0.0; INPUTS]; 2], &[[0.0; OUTPUTS]], &cfg).unwrap_err(),
        MdnError::LengthMismatch {
            inputs: 2,
            targets: 1
        }
    );
    let mut x = [[0.0; INPUTS]; 3];
    x[1][4] = f64::NAN;
    assert_eq!(
        fit(&x, &[[0.0; OUTPUTS]; 3], &cfg).unwrap_err(),
        MdnError::NonFinite { index: 1 }
    );
    let zero_batch = MdnConfig {
        batch_size: 0,
        ..cfg
    };
    assert!(matches!(
        fit(&[[0.0; INPUTS]], &[[0.0; OUTPUTS]], &zero_batch),
        Err(MdnError::Config(_))
    ));
}
