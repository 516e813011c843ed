//! Active inference (paper Sec. 2.3.1, Alg. 1 lines 8-24) against hand-computed steps and,
//! closed loop, against the simulator's own projection of its kinematics seen in a mirror.

use actors::inference::attractor::{attract, damped_pinv};
use actors::inference::{
    ActiveInference, ForwardModel, Goal, GoalConfig, GoalSchedule, InferenceConfig, InferenceError,
    Matrix2x7, Prediction, Sensation, Side, Vector7,
};
use sim::camera::Intrinsics;
use sim::config::{WAVE_LEFT, WAVE_RIGHT, WAVE_START};
use sim::kinematics::{forward, Configuration, ARM};
use sim::mirror::Mirror;

/// The true g: the tool point of the arm, reflected in a mirror 1 m ahead, projected by the
/// head camera and normalised by 640/480; dg/dmu by central differences.
struct MirrorModel {
    mirror: Mirror,
    intrinsics: Intrinsics,
}

impl MirrorModel {
    fn new() -> Self {
        Self {
            mirror: Mirror::ahead(1.0, 0.0, 1.0, 0.9, 1.7),
            intrinsics: Intrinsics::default(),
        }
    }

    fn g(&self, q: &[f64; 7]) -> [f64; 2] {
        let frames = forward(&Configuration {
            torso: 0.15,
            arm: *q,
            head: [0.0, -0.15],
        });
        let tool = nalgebra::Point3::from(frames.tool.translation.vector);
        let p = self
            .intrinsics
            .project(&frames.camera, &self.mirror.reflect_point(&tool))
            .expect("the mirrored hand is in front of the camera");
        [p.pixel.x / 640.0, p.pixel.y / 480.0]
    }
}

impl ForwardModel for MirrorModel {
    fn predict(&self, mu: &[f64; 7]) -> Prediction {
        let h = 1e-6;
        let mut jacobian = [[0.0; 7]; 2];
        for j in 0..7 {
            let (mut up, mut down) = (*mu, *mu);
            up[j] += h;
            down[j] -= h;
            let (gu, gd) = (self.g(&up), self.g(&down));
            for r in 0..2 {
                jacobian[r][j] = (gu[r] - gd[r]) / (2.0 * h);
            }
        }
        Prediction {
            kernel: 0,
            mean: self.g(mu),
            variance: 1e-3,
            jacobian,
        }
    }
}

fn add(a: &[f64; 7], b: &[f64; 7]) -> [f64; 7] {
    std::array::from_fn(|i| a[i] + b[i])
}

fn dist7(a: &[f64; 7], b: &[f64; 7]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn dist2(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

const DT: f64 = 0.02;

#[test]
fn mirrored_hand_is_in_view_on_the_right() {
    let m = MirrorModel::new();
    let g = m.g(&WAVE_START);
    assert!(
        g[0] > 0.5 && g[0] < 1.0 && g[1] > 0.0 && g[1] < 1.0,
        "{g:?}"
    );
}

#[test]
fn one_proprioceptive_step_known_answer() {
    let cfg = InferenceConfig::default();
    let mut ai = ActiveInference::new(cfg.clone(), [0.0; 7]).unwrap();
    let mut s_p = [0.0; 7];
    s_p[2] = 0.1;
    let dt = 0.01;
    let step = ai
        .step(
            &Sensation {
                s_p: Some(s_p),
                ..Default::default()
            },
            dt,
        )
        .unwrap();
    // e_p = s_p - mu = 0.1 on joint 3; mu_dot = e_p / Sigma_p = 1; mu = 0.01.
    assert_eq!(step.e_p.unwrap()[2], 0.1);
    assert!((step.mu_dot[2] - 1.0).abs() < 1e-12);
    assert!((ai.mu()[2] - 0.01).abs() < 1e-12);
    assert_eq!(ai.mu()[0], 0.0);
    // a_dot = -k_a dt e_p / Sigma_p = -500 * 0.01 * 1 = -5: the arm moves towards the
    // belief (s_p > mu, so down); a = dt * a_dot = -0.05.
    assert!((step.a_dot[2] + 5.0).abs() < 1e-12);
    assert!((ai.action()[2] + 0.05).abs() < 1e-12);
    // F = 1/2 (0.01 / 0.1 + 7 ln(2 pi 0.1)).
    let f = 0.5 * (0.01 / 0.1 + 7.0 * (std::f64::consts::TAU * 0.1).ln());
    assert!((step.free_energy - f).abs() < 1e-12);
}

#[test]
fn one_visual_step_known_answer() {
    let cfg = InferenceConfig {
        sigma_v: 0.02,
        ..Default::default()
    };
    let mut ai = ActiveInference::new(cfg.clone(), [0.0; 7]).unwrap();
    let mut jacobian = [[0.0; 7]; 2];
    jacobian[0][1] = 2.0; // dg_x / dmu_2
    jacobian[1][4] = -3.0; // dg_y / dmu_5
    let p = Prediction {
        kernel: 0,
        mean: [0.5, 0.5],
        variance: 0.01,
        jacobian,
    };
    let s = Sensation {
        s_v: Some([0.6, 0.45]),
        prediction: Some(&p),
        ..Default::default()
    };
    let step = ai.step(&s, 0.01).unwrap();
    let e = step.e_v.unwrap();
    assert!((e[0] - 0.1).abs() < 1e-12 && (e[1] + 0.05).abs() < 1e-12);
    // mu_dot = J^T e_v / Sigma_v: joint 2 gets 2 * 0.1 / 0.02 = 10, joint 5 gets
    // -3 * -0.05 / 0.02 = 7.5; saturated at max_mu_dot = 3.
    assert_eq!(step.mu_dot[1], 3.0);
    assert_eq!(step.mu_dot[4], 3.0);
    assert_eq!(step.mu_dot[0], 0.0);
    // a_dot = -k_a dt J^T e_v / Sigma_v (unsaturated): -500 * 0.01 * 10 = -50 and -37.5.
    assert!((step.a_dot[1] + 50.0).abs() < 1e-9);
    assert!((step.a_dot[4] + 37.5).abs() < 1e-9);
    // With a looser mu_dot cap the exact values show.
    let cfg = InferenceConfig {
        max_mu_dot: 100.0,
        ..cfg
    };
    let mut ai = ActiveInference::new(cfg, [0.0; 7]).unwrap();
    let step = ai.step(&s, 0.01).unwrap();
    assert!((step.mu_dot[1] - 10.0).abs() < 1e-9);
    assert!((step.mu_dot[4] - 7.5).abs() < 1e-9);
    assert!((ai.mu()[1] - 0.1).abs() < 1e-9);
}

#[test]
fn one_joint_goal_step_known_answer() {
    let cfg = InferenceConfig {
        sigma_mu: 0.5,
        attractor_gain: 2.0,
        ..Default::default()
    };
    let mut ai = ActiveInference::new(cfg, [0.0; 7]).unwrap();
    let mut rho = [0.0; 7];
    rho[3] = 0.5;
    let step = ai
        .step(
            &Sensation {
                goal: Some(Goal::Joints(rho)),
                ..Default::default()
            },
            0.01,
        )
        .unwrap();
    // f = 2 (0.5 - 0) = 1; e_f = mu' - f = -1; df/dmu = -2 I;
    // mu_dot = mu' + (df/dmu)^T e_f / Sigma_mu = 0 + (-2)(-1)/0.5 = 4.
    assert!((step.f.unwrap()[3] - 1.0).abs() < 1e-12);
    assert!((step.e_f.unwrap()[3] + 1.0).abs() < 1e-12);
    assert!(
        (step.mu_dot[3] - 3.0).abs() < 1e-12,
        "capped at 3: {:?}",
        step.mu_dot
    );
    // mu' += dt * (-e_f / Sigma_mu) = 0.01 * 2 = 0.02; no action without sensations.
    assert!((ai.mu_prime()[3] - 0.02).abs() < 1e-12);
    assert_eq!(ai.action(), [0.0; 7]);
    assert_eq!(ai.mu()[0], 0.0);
}

#[test]
fn damped_pseudo_inverse_inverts_the_jacobian() {
    let m = MirrorModel::new();
    let p = m.predict(&WAVE_START);
    let j = Matrix2x7::from_fn(|r, c| p.jacobian[r][c]);
    let pinv = damped_pinv(&j, 1e-6).unwrap();
    let i = j * pinv;
    assert!((i - nalgebra::Matrix2::identity()).norm() < 1e-6, "{i}");
    // Damping shrinks the step: |J⁺_λ e| < |J⁺_0 e|.
    let e = nalgebra::Vector2::new(0.1, -0.05);
    let damped = damped_pinv(&j, 0.5).unwrap() * e;
    assert!(damped.norm() < (pinv * e).norm());
    // Undamped and rank-deficient: no inverse.
    assert!(damped_pinv(&Matrix2x7::zeros(), 0.0).is_none());
}

#[test]
fn image_attractor_points_the_image_towards_the_goal() {
    let m = MirrorModel::new();
    let mu = Vector7::from(WAVE_START);
    let p = m.predict(&WAVE_START);
    let rho = [p.mean[0] + 0.05, p.mean[1] - 0.02];
    let at = attract(&Goal::Image(rho), &mu, Some(&p), 1.0, 1e-4).unwrap();
    // J f = gain (rho - g) for a full-rank J and small damping.
    let j = Matrix2x7::from_fn(|r, c| p.jacobian[r][c]);
    let jf = j * at.f;
    assert!(
        (jf[0] - 0.05).abs() < 1e-4 && (jf[1] + 0.02).abs() < 1e-4,
        "{jf}"
    );
    // df/dmu = -gain J⁺J: symmetric, negative semi-definite, rank 2.
    let d = at.df_dmu;
    assert!((d - d.transpose()).norm() < 1e-6);
    assert!((d.trace() + 2.0).abs() < 1e-3);
    // Without a prediction an image goal has no attraction.
    assert!(attract(&Goal::Image(rho), &mu, None, 1.0, 0.05).is_none());
}

#[test]
fn belief_converges_to_the_true_joints_from_a_wrong_start() {
    let m = MirrorModel::new();
    let q = WAVE_START;
    let s_v = m.g(&q);
    let offset = [0.15, -0.1, 0.2, -0.2, 0.1, 0.05, -0.1];
    let mut ai = ActiveInference::new(InferenceConfig::default(), add(&q, &offset)).unwrap();
    let start = dist7(&ai.mu(), &q);
    let mut first_f = None;
    let mut last_f = 0.0;
    for _ in 0..150 {
        let p = m.predict(&ai.mu());
        let step = ai
            .step(
                &Sensation {
                    s_p: Some(q),
                    s_v: Some(s_v),
                    prediction: Some(&p),
                    goal: None,
                },
                DT,
            )
            .unwrap();
        first_f.get_or_insert(step.free_energy);
        last_f = step.free_energy;
    }
    let end = dist7(&ai.mu(), &q);
    assert!(end < 1e-4 * start, "|mu - q| from {start} to {end}");
    assert!(dist2(&m.g(&ai.mu()), &s_v) < 1e-5);
    assert!(
        last_f < first_f.unwrap(),
        "F must fall: {first_f:?} -> {last_f}"
    );
}

#[test]
fn vision_alone_pulls_the_prediction_onto_the_observation() {
    // Without proprioception only the 2-D image error is observable: g(mu) must reach s_v.
    let m = MirrorModel::new();
    let q = WAVE_START;
    let s_v = m.g(&q);
    // A tight Sigma_v (the default, 1, pulls 50 times more gently).
    let cfg = InferenceConfig {
        sigma_v: 0.02,
        ..Default::default()
    };
    let mut ai = ActiveInference::new(cfg, add(&q, &[0.0, 0.0, 0.0, 0.15, 0.0, 0.0, 0.0])).unwrap();
    let before = dist2(&m.g(&ai.mu()), &s_v);
    for _ in 0..500 {
        let p = m.predict(&ai.mu());
        ai.step(
            &Sensation {
                s_v: Some(s_v),
                prediction: Some(&p),
                ..Default::default()
            },
            DT,
        )
        .unwrap();
    }
    let after = dist2(&m.g(&ai.mu()), &s_v);
    assert!(
        after < 0.05 * before,
        "image error from {before} to {after}"
    );
}

/// Integrates the arm q += a dt within the joint limits.
fn move_arm(q: &mut [f64; 7], a: &[f64; 7], dt: f64) {
    for i in 0..7 {
        q[i] = ARM[i].clamp(q[i] + a[i] * dt);
    }
}

#[test]
fn action_brings_the_hand_to_image_goals() {
    // Goals are the images of the wave's two ends: reachable within the joint limits.
    let m = MirrorModel::new();
    let mut q = WAVE_START;
    let cfg = InferenceConfig::default();
    let max_v = cfg.max_velocity;
    let mut ai = ActiveInference::new(cfg, q).unwrap();
    for end in [WAVE_RIGHT, WAVE_LEFT] {
        let rho = m.g(&end);
        let start = dist2(&m.g(&q), &rho);
        for _ in 0..500 {
            let p = m.predict(&ai.mu());
            let s = Sensation {
                s_p: Some(q),
                s_v: Some(m.g(&q)),
                prediction: Some(&p),
                goal: Some(Goal::Image(rho)),
            };
            ai.step(&s, DT).unwrap();
            let a = ai.action();
            assert!(a.iter().all(|v| v.abs() <= max_v));
            move_arm(&mut q, &a, DT);
        }
        let reached = dist2(&m.g(&q), &rho);
        assert!(
            reached < 0.05 * start,
            "hand-goal distance from {start} to {reached}"
        );
        assert!(dist7(&q, &ai.mu()) < 1e-2, "the arm follows the belief");
    }
}

#[test]
fn action_follows_joint_goals_left_and_right() {
    let mut q = WAVE_START;
    let mut ai = ActiveInference::new(InferenceConfig::default(), q).unwrap();
    for rho in [WAVE_LEFT, WAVE_RIGHT] {
        let start = dist7(&q, &rho);
        for _ in 0..400 {
            let s = Sensation {
                s_p: Some(q),
                goal: Some(Goal::Joints(rho)),
                ..Default::default()
            };
            ai.step(&s, DT).unwrap();
            move_arm(&mut q, &ai.action(), DT);
        }
        let end = dist7(&q, &rho);
        assert!(end < 0.1 * start, "|q - rho| from {start} to {end}");
    }
}

#[test]
fn goals_last_two_seconds_and_pause_at_random() {
    let cfg = GoalConfig::default();
    let sample = |seed| {
        let mut s = GoalSchedule::new(cfg, seed);
        (0..3000)
            .map(|i| s.at(f64::from(i) * 0.01))
            .collect::<Vec<_>>()
    };
    let a = sample(7);
    assert_eq!(a, sample(7), "seeded: same seed, same schedule");
    assert_ne!(a, sample(8), "different seeds differ");
    assert_eq!(a[0], Some(Side::Left));
    // Runs of goals: 2 s each (200 ticks at 10 ms), alternating; pauses 0-3 s and not all equal.
    let mut runs: Vec<(Option<Side>, usize)> = Vec::new();
    for g in &a {
        match runs.last_mut() {
            Some((s, n)) if s == g => *n += 1,
            _ => runs.push((*g, 1)),
        }
    }
    runs.pop(); // the last run is cut by the sample window
    let goals: Vec<_> = runs.iter().filter(|r| r.0.is_some()).collect();
    assert!(goals.len() >= 6);
    for w in goals.windows(2) {
        assert_ne!(w[0].0, w[1].0, "left and right alternate");
    }
    assert!(
        goals.iter().all(|r| (199..=201).contains(&r.1)),
        "{goals:?}"
    );
    let pauses: Vec<usize> = runs.iter().filter(|r| r.0.is_none()).map(|r| r.1).collect();
    assert!(pauses.iter().all(|&n| n <= 300));
    assert!(
        pauses.windows(2).any(|w| w[0] != w[1]),
        "not periodic: {pauses:?}"
    );
}

#[test]
fn bad_input_is_an_error_and_changes_nothing() {
    let mut ai = ActiveInference::new(InferenceConfig::default(), [0.1; 7]).unwrap();
    let before = ai.clone();
    let mut s_p = [0.0; 7];
    s_p[3] = f64::NAN;
    assert_eq!(
        ai.step(
            &Sensation {
                s_p: Some(s_p),
                ..Default::default()
            },
            DT
        ),
        Err(InferenceError::NonFinite { field: "s_p" })
    );
    assert!(matches!(
        ai.step(&Sensation::default(), 0.0),
        Err(InferenceError::BadDt(_))
    ));
    let p = Prediction {
        kernel: 0,
        mean: [0.5, f64::INFINITY],
        variance: 1e-3,
        jacobian: [[0.0; 7]; 2],
    };
    assert!(ai
        .step(
            &Sensation {
                prediction: Some(&p),
                ..Default::default()
            },
            DT
        )
        .is_err());
    assert_eq!(ai, before);
    let cfg = InferenceConfig {
        sigma_p: 0.0,
        ..Default::default()
    };
    assert_eq!(
        ActiveInference::new(cfg, [0.0; 7]).unwrap_err(),
        InferenceError::Config { field: "sigma_p" }
    );
}

#[test]
fn config_round_trips_and_defaults_fill_in() {
    let cfg: InferenceConfig = serde_json::from_str(r#"{"sigma_p": 0.2}"#).unwrap();
    assert_eq!(cfg.sigma_p, 0.2);
    assert_eq!(cfg.sigma_v, InferenceConfig::default().sigma_v);
    let back: InferenceConfig =
        serde_json::from_str(&serde_json::to_string(&cfg).unwrap()).unwrap();
    assert_eq!(back, cfg);
    assert!(serde_json::from_str::<InferenceConfig>(r#"{"sigma_q": 1}"#).is_err());
}

#[test]
fn scheduled_goals_wave_the_hand_between_both_sides() {
    // Paper Sec. 3.1: left/right image goals, 2 s each, random pauses; the hand must travel
    // most of the way between the two goals, in both directions.
    let m = MirrorModel::new();
    let (left, right) = (m.g(&WAVE_LEFT), m.g(&WAVE_RIGHT));
    let mut q = WAVE_START;
    let mut ai = ActiveInference::new(InferenceConfig::default(), q).unwrap();
    let mut schedule = GoalSchedule::new(GoalConfig::default(), 3);
    let (mut min_x, mut max_x) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..1000 {
        let goal = schedule.at(f64::from(i) * DT).map(|side| match side {
            Side::Left => Goal::Image(left),
            Side::Right => Goal::Image(right),
        });
        let p = m.predict(&ai.mu());
        let s = Sensation {
            s_p: Some(q),
            s_v: Some(m.g(&q)),
            prediction: Some(&p),
            goal,
        };
        ai.step(&s, DT).unwrap();
        move_arm(&mut q, &ai.action(), DT);
        let x = m.g(&q)[0];
        if i > 100 {
            min_x = min_x.min(x);
            max_x = max_x.max(x);
        }
    }
    let (lo, hi) = (left[0].min(right[0]), left[0].max(right[0]));
    let span = hi - lo;
    assert!(
        min_x < lo + 0.2 * span && max_x > hi - 0.2 * span,
        "x in [{min_x}, {max_x}], goals [{lo}, {hi}]"
    );
}
