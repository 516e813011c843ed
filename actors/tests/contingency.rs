//! The contingency classifier (Sec. 2.3.3): BCE gradients against central finite
//! differences, a known separable problem, save/load, typed errors.

use actors::contingency::metrics::{accuracy, auc};
use actors::contingency::model::bce;
use actors::contingency::{ContingencyConfig, ContingencyError, ContingencyModel, Features};
use actors::nn::{Dense, Rng};

fn random_features(r: &mut Rng) -> Features {
    let mut h: [f64; 10] = std::array::from_fn(|_| r.uniform());
    let s: f64 = h.iter().sum();
    h.iter_mut().for_each(|v| *v /= s);
    Features {
        velocity: std::array::from_fn(|_| 0.3 * r.gaussian()),
        histogram: h,
        mu: std::array::from_fn(|_| r.gaussian()),
    }
}

/// Contingent when joint 1 moves one way and the flow points into bins 0..5, or the other way
/// and bins 5..10 — a sign flip in either input changes the label.
fn synthetic(seed: u64, n: usize) -> Vec<(Features, bool)> {
    let mut r = Rng::new(seed);
    (0..n)
        .map(|_| {
            let mut f = random_features(&mut r);
            let up = r.chance(0.5);
            let mut h = [0.0; 10];
            let lo = if up { 0 } else { 5 };
            for v in &mut h[lo..lo + 5] {
                *v = 0.2;
            }
            f.histogram = h;
            let contingent = r.chance(0.5);
            f.velocity[1] = if up == contingent { 0.3 } else { -0.3 } + 0.05 * r.gaussian();
            (f, contingent)
        })
        .collect()
}

#[test]
fn bce_known_values() {
    assert!((bce(0.0, true) - 2f64.ln()).abs() < 1e-15);
    assert!((bce(0.0, false) - 2f64.ln()).abs() < 1e-15);
    assert!((bce(2.0, true) + (1.0 / (1.0 + (-2f64).exp())).ln()).abs() < 1e-12);
    assert!((bce(2.0, false) + (1.0 - 1.0 / (1.0 + (-2f64).exp())).ln()).abs() < 1e-12);
    assert!(bce(-800.0, false) < 1e-300 && (bce(-800.0, true) - 800.0).abs() < 1e-9);
}

#[test]
fn gradients_match_central_differences_for_every_parameter() {
    for use_mu in [false, true] {
        let data = synthetic(3, 16);
        let cfg = ContingencyConfig {
            epochs: 0,
            use_mu,
            ..ContingencyConfig::default()
        };
        let (mut model, _) = ContingencyModel::train(&data, &cfg).unwrap();
        let mut r = Rng::new(11);
        for v in model.hidden.b.iter_mut().chain(model.out.b.iter_mut()) {
            *v = 0.3 * r.gaussian();
        }
        let (loss, gh, go) = model.loss_and_grad(&data);
        assert!((loss - model.mean_loss(&data)).abs() < 1e-12);
        let eps = 1e-6;
        let hidden_params = Dense::<24, 32>::NUM_PARAMS;
        let analytic: Vec<f64> = gh.params().chain(go.params()).collect();
        for (k, a) in analytic.iter().enumerate() {
            let nudge = |d: f64| {
                let mut m = model.clone();
                if k < hidden_params {
                    *m.hidden.param_mut(k).unwrap() += d;
                } else {
                    *m.out.param_mut(k - hidden_params).unwrap() += d;
                }
                m.mean_loss(&data)
            };
            let fd = (nudge(eps) - nudge(-eps)) / (2.0 * eps);
            assert!(
                (fd - a).abs() < 1e-7 * (1.0 + fd.abs()),
                "param {k}: {a} vs {fd}"
            );
        }
        // μ's weights get no gradient unless the model uses μ (its inputs are zero).
        let mu_grad: f64 =
            gh.w.iter()
                .map(|row| row[17..].iter().map(|g| g.abs()).sum::<f64>())
                .sum();
        assert_eq!(mu_grad == 0.0, !use_mu, "{mu_grad}");
    }
}

#[test]
fn learns_a_separable_rule() {
    let train = synthetic(1, 800);
    let test = synthetic(2, 400);
    let (model, report) = ContingencyModel::train(&train, &ContingencyConfig::default()).unwrap();
    assert!(
        report.final_loss < 0.1 && report.loss_per_epoch[0] > 0.3,
        "{report:?}"
    );
    let scored: Vec<(f64, bool)> = test
        .iter()
        .map(|(f, y)| (model.probability(f), *y))
        .collect();
    assert!(accuracy(&scored) > 0.97, "{}", accuracy(&scored));
    assert!(auc(&scored) > 0.99, "{}", auc(&scored));
    // Flipping the velocity's sign flips the verdict.
    let (f, y) = test[0];
    let mut g = f;
    g.velocity[1] = -f.velocity[1];
    assert_eq!(model.probability(&f) > 0.5, y);
    assert_eq!(model.probability(&g) > 0.5, !y);
}

#[test]
fn save_load_round_trip_and_bad_files() {
    let data = synthetic(4, 100);
    let cfg = ContingencyConfig {
        epochs: 3,
        use_mu: true,
        ..ContingencyConfig::default()
    };
    let (model, _) = ContingencyModel::train(&data, &cfg).unwrap();
    let mut bytes = Vec::new();
    model.save(&mut bytes).unwrap();
    let back = ContingencyModel::load(&bytes[..]).unwrap();
    assert_eq!(back, model);
    assert!(bytes.len() < 32_000, "{} bytes", bytes.len());

    assert!(matches!(
        ContingencyModel::load(&b"not json"[..]),
        Err(ContingencyError::Format(_))
    ));
    let text = String::from_utf8(bytes).unwrap();
    let wrong_tag = text.replace("selfother-contingency-v1", "other-v9");
    assert!(matches!(
        ContingencyModel::load(wrong_tag.as_bytes()),
        Err(ContingencyError::Format(_))
    ));
    let wrong_size = text.replace("\"hidden_units\":32", "\"hidden_units\":31");
    assert!(ContingencyModel::load(wrong_size.as_bytes()).is_err());
}

#[test]
fn bad_training_input_is_a_typed_error() {
    let cfg = ContingencyConfig::default();
    assert!(matches!(
        ContingencyModel::train(&[], &cfg),
        Err(ContingencyError::Empty)
    ));
    let mut data = synthetic(5, 10);
    let one_class: Vec<_> = data.iter().map(|(f, _)| (*f, true)).collect();
    assert!(matches!(
        ContingencyModel::train(&one_class, &cfg),
        Err(ContingencyError::OneClass)
    ));
    data[0].1 = true;
    data[1].1 = false;
    data[3].0.histogram[2] = f64::INFINITY;
    assert!(matches!(
        ContingencyModel::train(&data, &cfg),
        Err(ContingencyError::NonFinite { index: 3 })
    ));
}
