//! Evidence (paper Sec. 2.3.4) and the learning state machine (Alg. 1 lines 30-38): known
//! answers, the leak's boundedness, thresholds held for a minimum time, and each of the
//! paper's three outcomes driven end to end.

use actors::evidence::likelihood::{
    ln_p_cont, log_likelihood, mixture_log_likelihood, with_outliers,
};
use actors::evidence::{
    Decider, Evidence, EvidenceConfig, EvidenceError, Learning, Likelihood, NormSpace, Observation,
    Phase, Reason, Request, Verdict,
};
use actors::forward_model::Mixture;

const LN_2PI: f64 = 1.837_877_066_409_345_3;

#[test]
fn log_likelihood_known_answers() {
    assert!((log_likelihood(&[0.0, 0.0], 1.0) + LN_2PI).abs() < 1e-12);
    // -1/2 (1/0.5 + 2 ln 0.5 + 2 ln 2 pi)
    let want = -0.5 * (2.0 + 2.0 * 0.5f64.ln() + 2.0 * LN_2PI);
    assert!((log_likelihood(&[1.0, 0.0], 0.5) - want).abs() < 1e-12);
    // The error enters squared: sign and axis do not matter, magnitude does.
    assert_eq!(
        log_likelihood(&[0.0, -1.0], 0.5),
        log_likelihood(&[1.0, 0.0], 0.5)
    );
    assert!(log_likelihood(&[0.2, 0.0], 0.01) < log_likelihood(&[0.1, 0.0], 0.01));
    assert_eq!(ln_p_cont(0.0, 1e-6), 1e-6f64.ln());
    assert_eq!(ln_p_cont(1.0, 1e-6), 0.0);
    assert!((ln_p_cont(0.5, 1e-6) - 0.5f64.ln()).abs() < 1e-15);
}

#[test]
fn leaky_mean_known_answer_and_bounded() {
    // The paper's Gaussian L_i (no outlier process); gaps of up to 1 s count in full.
    let cfg = EvidenceConfig {
        tau: 1.0,
        k: 0.5,
        outlier_probability: 0.0,
        max_gap: 1.0,
        ..Default::default()
    };
    let mut ev = Evidence::new(cfg.clone());
    let x = |e: f64| log_likelihood(&[e, 0.0], cfg.sigma_v);
    let s1 = ev.update(0.0, &[0.0, 0.0], cfg.sigma_v, 1.0);
    assert_eq!(s1.l, x(0.0), "the first sample sets L");
    let s2 = ev.update(1.0, &[0.1, 0.0], cfg.sigma_v, 1.0);
    let w = 1.0 - (-1.0f64).exp();
    assert!((s2.l - (x(0.0) + w * (x(0.1) - x(0.0)))).abs() < 1e-12);
    // A constant input keeps L constant however long it lasts (the literal sum diverges).
    let mut ev = Evidence::new(cfg.clone());
    let mut l = 0.0;
    for i in 0..100_000 {
        l = ev
            .update(f64::from(i) / 30.0, &[0.01, 0.02], cfg.sigma_v, 0.9)
            .l;
    }
    let x = log_likelihood(&[0.01, 0.02], cfg.sigma_v) + 0.9f64.ln();
    assert!((l - x).abs() < 1e-9, "{l} vs {x}");
}

#[test]
fn the_outlier_process_bounds_a_surprise() {
    let var = 1e-4;
    // epsilon = 0 is the paper's Gaussian.
    for e in [0.0, 0.01, 0.3] {
        assert_eq!(
            with_outliers(log_likelihood(&[e, 0.0], var), 0.0),
            log_likelihood(&[e, 0.0], var)
        );
    }
    // Known answer at a perfect prediction: ln(0.95 / (2 pi var) + 0.05).
    let want = (0.95 / (std::f64::consts::TAU * var) + 0.05f64).ln();
    assert!((with_outliers(log_likelihood(&[0.0, 0.0], var), 0.05) - want).abs() < 1e-12);
    // A 100 px miss costs about ln 0.05, not -½ |e|²/var (-200 here).
    let far = with_outliers(log_likelihood(&[0.2, 0.0], var), 0.05);
    assert!((far - 0.05f64.ln()).abs() < 1e-9, "{far}");
    assert!(log_likelihood(&[0.2, 0.0], var) < -190.0);
    // Still monotone in the error.
    let mut last = f64::INFINITY;
    for i in 0..50 {
        let l = with_outliers(log_likelihood(&[f64::from(i) * 0.002, 0.0], var), 0.05);
        assert!(l <= last && l.is_finite());
        last = l;
    }
}

/// Two kernels: the hand at (0.7, 0.5) (weight 0.7), the forearm at (0.6, 0.4) (0.3).
fn hand_and_forearm() -> Mixture {
    Mixture {
        pi: [0.7, 0.3, 0.0, 0.0],
        means: [[0.7, 0.5], [0.6, 0.4], [0.0, 0.0], [0.0, 0.0]],
        log_sigma: [(0.01f64).ln(), (0.01f64).ln(), 0.0, 0.0],
    }
}

#[test]
fn the_mixture_scores_every_view_the_model_learnt() {
    let m = hand_and_forearm();
    let var = 1e-4;
    // At each kernel's mean: ln(pi_i N(0)) (the other kernel is 14 sigma away).
    for (s_v, pi) in [([0.7, 0.5], 0.7f64), ([0.6, 0.4], 0.3)] {
        let want = pi.ln() + log_likelihood(&[0.0, 0.0], var);
        assert!((mixture_log_likelihood(&s_v, &m, var) - want).abs() < 1e-9);
    }
    // One kernel of weight 1 is the paper's Gaussian at g.
    let one = Mixture {
        pi: [1.0, 0.0, 0.0, 0.0],
        ..m
    };
    let l = mixture_log_likelihood(&[0.72, 0.49], &one, var);
    assert!((l - log_likelihood(&[0.02, -0.01], var)).abs() < 1e-9);
    // The kernels' variances are floored: a collapsed kernel does not explode.
    let tight = Mixture {
        log_sigma: [-20.0; 4],
        ..m
    };
    let floored = mixture_log_likelihood(&[0.7, 0.5], &tight, var);
    assert!((floored - (0.7f64.ln() + log_likelihood(&[0.0, 0.0], var))).abs() < 1e-9);
    // The forearm's view scores well under the mixture; against g (the hand) it is a surprise.
    let cfg = EvidenceConfig::default();
    let mut mix = Evidence::new(cfg.clone());
    let mut kernel = Evidence::new(cfg);
    let a = mix.update_mixture(0.0, &[0.6, 0.4], &m, 1.0);
    let b = kernel.update(0.0, &[-0.1, -0.1], 1e-4, 1.0);
    assert!(a.l_i > 5.0 && b.l_i < -2.9, "{a:?} {b:?}");
}

#[test]
fn a_pause_neither_erases_the_evidence_nor_hands_it_to_the_next_sample() {
    let cfg = EvidenceConfig::default();
    let mut ev = Evidence::new(cfg.clone());
    let mut l = 0.0;
    for i in 0..30 {
        l = ev.update(f64::from(i) / 30.0, &[0.0, 0.0], 1e-4, 1.0).l;
    }
    // Nothing seen for 5 s, then one bad blob: it weighs as one sample after max_gap.
    let bad = ev.update(6.0, &[0.2, 0.0], 1e-4, 1.0);
    let w = 1.0 - (-cfg.max_gap / cfg.tau).exp();
    assert!((bad.l - (l + w * (bad.l_i - l))).abs() < 1e-12);
    assert!(bad.p_norm > 0.8, "one surprise after a pause: {bad:?}");
}

#[test]
fn p_self_starts_undecided() {
    let ev = Evidence::new(EvidenceConfig::default());
    assert_eq!(ev.p_self(), 0.5);
    let bad = |f: fn(&mut EvidenceConfig)| {
        let mut c = EvidenceConfig::default();
        f(&mut c);
        c.validate().is_err()
    };
    assert!(bad(|c| c.p_self_prior = 1.5));
    assert!(bad(|c| c.outlier_probability = 1.0));
    assert!(bad(|c| c.max_gap = 0.0));
    assert!(bad(|c| c.fit_ratio_bound = Some(f64::NAN)));
    assert!(bad(|c| c.fit_ratio_bound = Some(0.0)));
    assert!(bad(|c| c.two_agents_spread = 0.0));
    assert!(bad(|c| c.two_agents_spread = f64::NAN));
    assert!(bad(|c| c.two_agents_frames = 0));
}

#[test]
fn leak_is_set_in_seconds_not_samples() {
    // The same step in error seen at 30 Hz and at 60 Hz gives about the same L after 1 s.
    let cfg = EvidenceConfig::default();
    let after = |hz: f64| {
        let mut ev = Evidence::new(cfg.clone());
        let n = (2.0 * hz) as usize;
        let mut l = 0.0;
        for i in 0..=n {
            let t = i as f64 / hz;
            let e = if t < 1.0 { [0.0, 0.0] } else { [0.1, 0.0] };
            l = ev.update(t, &e, cfg.sigma_v, 1.0).l;
        }
        l
    };
    let (a, b) = (after(30.0), after(60.0));
    assert!((a - b).abs() < 0.02 * a.abs().max(1.0), "{a} vs {b}");
}

#[test]
fn p_norm_in_log_and_linear_space() {
    let ev = Evidence::new(EvidenceConfig {
        log_min: 0.0,
        log_max: 4.0,
        ..Default::default()
    });
    assert!((ev.normalise(2.0) - 0.5).abs() < 1e-12);
    assert_eq!(ev.normalise(-10.0), 0.0);
    assert_eq!(ev.normalise(10.0), 1.0);
    assert_eq!(ev.normalise(f64::NAN), 0.0);
    let lin = Evidence::new(EvidenceConfig {
        norm_space: NormSpace::Linear,
        log_min: 1.0,
        log_max: 3.0,
        ..Default::default()
    });
    // (exp(ln 2) - 1) / (3 - 1) = 0.5; huge L does not overflow.
    assert!((lin.normalise(2f64.ln()) - 0.5).abs() < 1e-12);
    assert_eq!(lin.normalise(1e6), 1.0);
    assert_eq!(lin.normalise(-1e6), 0.0);
}

#[test]
fn p_self_smooths_with_k() {
    let cfg = EvidenceConfig {
        k: 0.1,
        log_min: -100.0,
        log_max: -99.0,
        p_self_prior: 0.0,
        ..Default::default()
    };
    let mut ev = Evidence::new(cfg.clone());
    // p_norm = 1 (L far above LOGMAX): p_self = 0.1, then 0.19, 0.271.
    let p: Vec<f64> = (0..3)
        .map(|i| {
            ev.update(f64::from(i), &[0.0, 0.0], cfg.sigma_v, 1.0)
                .p_self
        })
        .collect();
    for (got, want) in p.iter().zip([0.1, 0.19, 0.271]) {
        assert!((got - want).abs() < 1e-12, "{p:?}");
    }
}

#[test]
fn thresholds_must_be_held() {
    let mut d = Decider::new(0.8, 0.2, 2.0, 1);
    assert_eq!(d.observe(0.0, 0.9), None);
    assert_eq!(d.observe(1.9, 0.9), None);
    assert_eq!(d.observe(1.95, 0.5), None, "a dip resets the clock");
    assert_eq!(d.observe(2.0, 0.85), None);
    assert_eq!(d.observe(3.99, 0.85), None);
    assert_eq!(d.observe(4.0, 0.8), Some(Verdict::SelfAgent));
    let mut d = Decider::new(0.8, 0.2, 2.0, 1);
    assert_eq!(d.observe(10.0, 0.1), None);
    assert_eq!(d.observe(12.0, 0.2), Some(Verdict::Other));
}

#[test]
fn thresholds_must_be_held_over_enough_samples() {
    // Two samples either side of a pause do not hold a threshold: the third one does.
    let mut d = Decider::new(0.8, 0.2, 2.0, 3);
    assert_eq!(d.observe(0.0, 0.9), None);
    assert_eq!(d.observe(5.0, 0.9), None, "2 s held, but over 2 samples");
    assert_eq!(d.observe(5.1, 0.9), Some(Verdict::SelfAgent));
    let mut d = Decider::new(0.8, 0.2, 2.0, 3);
    assert_eq!(d.observe(0.0, 0.1), None);
    assert_eq!(d.observe(0.1, 0.1), None);
    assert_eq!(d.observe(0.2, 0.1), None, "3 samples, but not 2 s");
    assert_eq!(
        d.observe(0.3, 0.5),
        None,
        "a return between the thresholds resets both"
    );
    assert_eq!(d.observe(2.4, 0.1), None);
    assert_eq!(d.observe(4.4, 0.1), None);
    assert_eq!(d.observe(4.5, 0.1), Some(Verdict::Other));
}

/// A stream of observations at 30 Hz from `t0` s for `secs` s, until a request or a decision.
fn drive(
    m: &mut Learning,
    t0: f64,
    secs: f64,
    obs: impl Fn(f64) -> (Option<[f64; 2]>, Option<[f64; 2]>, f64),
) -> Vec<Request> {
    let mut out = Vec::new();
    let n = (secs * 30.0).round() as i64;
    for i in 0..n {
        let t = t0 + i as f64 / 30.0;
        let (s_v, e_v, p_cont) = obs(t);
        let o = Observation {
            utime: (t * 1e6).round() as i64,
            s_p: [t.sin(), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            s_v,
            e_v,
            variance: None,
            mixture: None,
            p_cont,
        };
        if let Some(r) = m.tick(&o).unwrap() {
            out.push(r);
            break;
        }
        if m.decision().is_some() {
            break;
        }
    }
    out
}

const HAND: Option<[f64; 2]> = Some([0.7, 0.6]);

#[test]
fn outcome_1_no_contingent_samples_is_other() {
    let mut m = Learning::new(EvidenceConfig::default()).unwrap();
    // Something moves, but not with us: collect for 20 s, keep nothing, decide other.
    assert!(drive(&mut m, 0.0, 30.0, |_| (HAND, None, 0.1)).is_empty());
    let d = m.decision().unwrap();
    assert_eq!(
        (d.verdict, d.reason),
        (Verdict::Other, Reason::NoContingentSamples)
    );
    assert!((d.time_to_decision - 20.0).abs() < 0.05, "{d:?}");
    assert_eq!(m.phase(), Phase::Decided);
}

#[test]
fn outcome_1_when_nothing_moves_at_all() {
    let mut m = Learning::new(EvidenceConfig::default()).unwrap();
    // Without a model every moment is an outlier: collecting starts at once, seen or not.
    assert!(drive(&mut m, 0.0, 1.0, |_| (None, None, 0.0)).is_empty());
    assert_eq!(m.phase(), Phase::Collecting);
    assert!(drive(&mut m, 1.0, 30.0, |_| (None, None, 0.0)).is_empty());
    let d = m.decision().unwrap();
    assert_eq!(
        (d.verdict, d.reason),
        (Verdict::Other, Reason::NoContingentSamples)
    );
    assert!((d.time_to_decision - 20.0).abs() < 0.05, "{d:?}");
}

#[test]
fn collection_stops_at_n_s_and_asks_to_train() {
    let mut m = Learning::new(EvidenceConfig::default()).unwrap();
    // Every other sample contingent: 200 samples take 400 frames (13.3 s < 20 s).
    let reqs = drive(&mut m, 0.0, 15.0, |t| {
        (
            HAND,
            None,
            if ((t * 30.0).round() as i64) % 2 == 0 {
                0.9
            } else {
                0.2
            },
        )
    });
    assert_eq!(reqs.len(), 1);
    let Request::Train(samples) = &reqs[0];
    assert_eq!(samples.len(), 200);
    assert!(samples.iter().all(|s| s.s_v == HAND.unwrap()));
    assert_eq!(m.phase(), Phase::Training);
    // Collecting on timeout with enough samples also trains.
    let mut m = Learning::new(EvidenceConfig::default()).unwrap();
    let reqs = drive(&mut m, 0.0, 25.0, |t| {
        (HAND, None, if t < 2.0 { 0.9 } else { 0.0 })
    });
    let Request::Train(samples) = &reqs[0];
    assert_eq!(samples.len(), 60);
    assert_eq!(m.status().phase, Phase::Training);
}

/// The hand waving sideways: its positions spread by about 0.07 (rms).
fn waving(t: f64) -> Option<[f64; 2]> {
    Some([0.7 + 0.1 * (3.0 * t).sin(), 0.6])
}

fn trained_machine(fit_ratio_bound: Option<f64>) -> Learning {
    let mut m = Learning::new(EvidenceConfig {
        fit_ratio_bound,
        ..Default::default()
    })
    .unwrap();
    let reqs = drive(&mut m, 0.0, 10.0, |t| (waving(t), None, 0.95));
    assert_eq!(reqs.len(), 1);
    m
}

#[test]
fn outcome_2_a_model_that_cannot_fit_is_other_judged_against_the_spread_of_the_samples() {
    // With the bound at 0.22 (not the default): the waving hand spreads 0.07, a fit error of
    // 0.2 explains nothing, one of 0.02 leaves 28 % unexplained (> 22 %), though it is within
    // the live error bound (0.05).
    for fit in [0.2, 0.02] {
        let mut m = trained_machine(Some(0.22));
        m.trained(7_000_000, Some(fit)).unwrap();
        let d = m.decision().unwrap();
        assert_eq!(
            (d.verdict, d.reason),
            (Verdict::Other, Reason::FitErrorHigh),
            "fit {fit}"
        );
    }
    let mut m = trained_machine(Some(0.22));
    m.trained(7_000_000, Some(0.012)).unwrap();
    assert_eq!(m.phase(), Phase::Evaluating);
    // Without the bound (the default) the live error judges the model, whatever its fit.
    for fit in [0.2, 0.012] {
        let mut m = trained_machine(None);
        m.trained(7_000_000, Some(fit)).unwrap();
        assert_eq!(m.phase(), Phase::Evaluating, "fit {fit}");
    }
    // A hand that never moved cannot be told from anything else: outcome 2 whatever the fit,
    // with the bound or without.
    for fit_ratio_bound in [Some(0.22), None] {
        let cfg = EvidenceConfig {
            fit_ratio_bound,
            ..Default::default()
        };
        let mut m = Learning::new(cfg).unwrap();
        drive(&mut m, 0.0, 10.0, |_| (HAND, None, 0.95));
        m.trained(7_000_000, Some(1e-6)).unwrap();
        assert_eq!(m.decision().unwrap().reason, Reason::FitErrorHigh);
    }
    // A model that never came back is outcome 2 too, with its own reason.
    let mut m = trained_machine(None);
    m.trained(7_000_000, None).unwrap();
    let d = m.decision().unwrap();
    assert_eq!(
        (d.verdict, d.reason),
        (Verdict::Other, Reason::TrainingFailed)
    );
    assert_eq!(d.reason.outcome(), 2);
}

#[test]
fn outcome_2_error_that_stays_high_is_other() {
    let mut m = trained_machine(None);
    m.trained(7_000_000, Some(0.005)).unwrap();
    assert_eq!(m.phase(), Phase::Evaluating);
    drive(&mut m, 7.0, 5.0, |_| (HAND, Some([0.15, -0.1]), 0.95));
    let d = m.decision().unwrap();
    assert_eq!(
        (d.verdict, d.reason),
        (Verdict::Other, Reason::LiveErrorHigh)
    );
    assert!((d.time_to_decision - 9.0).abs() < 0.05, "{d:?}");
}

#[test]
fn evaluation_waits_until_the_hand_was_seen_and_ignores_a_few_outliers() {
    let mut m = trained_machine(None);
    m.trained(7_000_000, Some(0.005)).unwrap();
    // The arm pauses: nothing seen for 3 s, longer than eval_time; still evaluating.
    drive(&mut m, 7.0, 3.0, |_| (None, None, 0.0));
    assert_eq!(m.phase(), Phase::Evaluating);
    // Then the hand is seen; one frame in four is a bad blob (0.2 off): the median decides.
    drive(&mut m, 10.0, 1.0, |t| {
        let bad = ((t * 30.0).round() as i64) % 4 == 0;
        (HAND, Some(if bad { [0.2, 0.0] } else { [0.01, 0.0] }), 0.9)
    });
    assert_eq!(m.phase(), Phase::Accumulating, "{:?}", m.decision());
}

#[test]
fn under_the_mixture_the_evaluation_judges_the_nearest_learnt_view() {
    // The blob is the forearm, the model's second kernel, 0.14 from g (the hand's kernel).
    let evaluate = |likelihood| {
        let cfg = EvidenceConfig {
            likelihood,
            ..Default::default()
        };
        let mut m = Learning::new(cfg).unwrap();
        assert_eq!(
            drive(&mut m, 0.0, 10.0, |t| (waving(t), None, 0.95)).len(),
            1
        );
        m.trained(7_000_000, Some(0.005)).unwrap();
        let forearm = [0.6, 0.4];
        for i in 0..90 {
            let t = 7.0 + f64::from(i) / 30.0;
            m.tick(&Observation {
                utime: (t * 1e6) as i64,
                s_p: [0.0; 7],
                s_v: Some(forearm),
                e_v: Some([-0.1, -0.1]),
                variance: None,
                mixture: Some(hand_and_forearm()),
                p_cont: 0.9,
            })
            .unwrap();
        }
        m.phase()
    };
    assert_eq!(evaluate(Likelihood::Mixture), Phase::Accumulating);
    assert_eq!(evaluate(Likelihood::Kernel), Phase::Decided);
}

#[test]
fn evaluation_gives_up_when_the_hand_is_never_seen() {
    let mut m = trained_machine(None);
    m.trained(7_000_000, Some(0.005)).unwrap();
    drive(&mut m, 7.0, 11.0, |_| (None, None, 0.0));
    let d = m.decision().unwrap();
    assert_eq!(
        (d.verdict, d.reason),
        (Verdict::Other, Reason::HandNeverSeen)
    );
    // eval_timeout 10 s after the training at 7 s.
    assert!((d.time_to_decision - 17.0).abs() < 0.05, "{d:?}");
}

#[test]
fn outcome_3_small_error_accumulates_to_self() {
    let mut m = trained_machine(None);
    m.trained(7_000_000, Some(0.005)).unwrap();
    drive(&mut m, 7.0, 30.0, |t| {
        (HAND, Some([0.01 * t.sin(), 0.005]), 0.95)
    });
    let d = m.decision().unwrap();
    assert_eq!(
        (d.verdict, d.reason),
        (Verdict::SelfAgent, Reason::EvidenceHigh)
    );
    // Not before the evaluation (2 s) and the hold (2 s) after training at 7 s.
    assert!(
        d.time_to_decision > 11.0 && d.time_to_decision < 20.0,
        "{d:?}"
    );
    let s = m.status();
    assert!(s.p_self >= 0.8);
    assert!(s.last.unwrap().p_norm > 0.9);
}

#[test]
fn surprises_after_a_good_start_give_low_evidence() {
    let mut m = trained_machine(None);
    m.trained(7_000_000, Some(0.005)).unwrap();
    // Good for the evaluation window, then the observation drifts off the prediction.
    drive(&mut m, 7.0, 40.0, |t| {
        let e = if t < 9.5 { 0.01 } else { 0.2 };
        (HAND, Some([e, 0.0]), 0.95)
    });
    let d = m.decision().unwrap();
    assert_eq!((d.verdict, d.reason), (Verdict::Other, Reason::EvidenceLow));
}

#[test]
fn bad_input_is_refused() {
    let mut m = Learning::new(EvidenceConfig::default()).unwrap();
    assert!(matches!(
        m.trained(0, Some(0.005)),
        Err(EvidenceError::NotTraining {
            phase: Phase::Observing
        })
    ));
    let o = Observation {
        utime: 10,
        s_p: [0.0; 7],
        s_v: HAND,
        e_v: None,
        variance: None,
        mixture: None,
        p_cont: 0.9,
    };
    assert_eq!(
        m.tick(&Observation { p_cont: 1.5, ..o }),
        Err(EvidenceError::NonFinite { field: "p_cont" })
    );
    assert_eq!(
        m.tick(&Observation {
            s_v: Some([f64::NAN, 0.0]),
            ..o
        }),
        Err(EvidenceError::NonFinite { field: "s_v" })
    );
    let mut nan = hand_and_forearm();
    nan.means[1][0] = f64::NAN;
    assert_eq!(
        m.tick(&Observation {
            mixture: Some(nan),
            ..o
        }),
        Err(EvidenceError::NonFinite { field: "mixture" })
    );
    assert_eq!(m.phase(), Phase::Observing, "refused input changes nothing");
    assert_eq!(m.status().samples, 0);
    m.tick(&o).unwrap();
    assert_eq!(
        m.tick(&Observation { utime: 5, ..o }),
        Err(EvidenceError::TimeWentBackwards {
            previous: 10,
            utime: 5
        })
    );
    for cfg in [
        EvidenceConfig {
            k: 0.0,
            ..Default::default()
        },
        EvidenceConfig {
            log_min: 5.0,
            ..Default::default()
        },
        EvidenceConfig {
            other_threshold: 0.9,
            ..Default::default()
        },
        EvidenceConfig {
            n_samples: 0,
            ..Default::default()
        },
    ] {
        assert!(matches!(
            Learning::new(cfg),
            Err(EvidenceError::Config { .. })
        ));
    }
}

#[test]
fn config_defaults_fill_in_from_json() {
    let cfg: EvidenceConfig =
        serde_json::from_str(r#"{"k": 0.1, "norm_space": "linear"}"#).unwrap();
    assert_eq!(cfg.k, 0.1);
    assert_eq!(cfg.norm_space, NormSpace::Linear);
    assert_eq!(cfg.n_samples, 200);
    assert_eq!(cfg.collect_timeout, 20.0);
    let back: EvidenceConfig = serde_json::from_str(&serde_json::to_string(&cfg).unwrap()).unwrap();
    assert_eq!(back, cfg);
    assert!(EvidenceConfig::default().validate().is_ok());
}
