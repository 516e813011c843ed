//! Every scene builds and shows what it should (our arm in the mirror, the other agents'
//! hands), stays within the joint limits under absurd commands, and its truth goes onto the
//! wire as `selfother.sim_truth_t`.

use lcmtypes::Message;
use sim::config::{SceneConfig, SceneKind};
use sim::kinematics::ARM;
use sim::robot::{CommandOutcome, Rejection};
use sim::world::Sim;

/// Frames (of `frames`) in which a hand of `agent` is visible.
fn visible_frames(kind: SceneKind, seed: u64, agent: &str, frames: usize) -> usize {
    let mut sim = Sim::new(SceneConfig::new(kind, seed)).unwrap();
    (0..frames)
        .filter(|_| {
            sim.next_wave_frame();
            sim.truth()
                .hands
                .iter()
                .any(|h| h.agent == agent && h.visible)
        })
        .count()
}

#[test]
fn the_arm_is_always_visible_in_the_mirror() {
    for seed in 0..4 {
        assert_eq!(
            visible_frames(SceneKind::Mirror, seed, "mirror", 60),
            60,
            "seed {seed}"
        );
    }
}

#[test]
fn the_other_agents_hands_are_in_view() {
    for (kind, agent) in [
        (SceneKind::Robot, "robot"),
        (SceneKind::Sync, "sync"),
        (SceneKind::Human, "human"),
    ] {
        for seed in 0..3 {
            let n = visible_frames(kind, seed, agent, 30);
            assert_eq!(n, 30, "{kind} seed {seed}");
            // Our own arm is not in view in these scenes.
            assert_eq!(
                visible_frames(kind, seed, "self", 5),
                0,
                "{kind} seed {seed}"
            );
        }
    }
}

#[test]
fn mirror_and_a_passer_both_show() {
    let mut sim = Sim::new(SceneConfig::new(SceneKind::MirrorHuman, 1)).unwrap();
    let (mut ours, mut passer) = (0, 0);
    for _ in 0..240 {
        sim.next_wave_frame();
        let t = sim.truth();
        ours += usize::from(t.hand("mirror").is_some_and(|h| h.visible));
        passer += usize::from(t.hands.iter().any(|h| h.agent == "human" && h.visible));
        assert!(t
            .hands
            .iter()
            .all(|h| h.is_self == (h.agent == "mirror" || h.agent == "self")));
    }
    assert_eq!(ours, 240);
    assert!(
        passer > 10,
        "the passer's hands were seen in {passer} frames"
    );
}

#[test]
fn static_and_noise_scenes_have_no_hands_in_view() {
    for kind in [SceneKind::Static, SceneKind::Noise] {
        let mut sim = Sim::new(SceneConfig::new(kind, 5)).unwrap();
        let mut frames = Vec::new();
        for _ in 0..10 {
            sim.next_wave_frame();
            assert!(sim.truth().hands.iter().all(|h| !h.visible), "{kind}");
            assert!(sim.renderer().ids().iter().all(|&id| id == 0), "{kind}");
            frames.push(sim.image().data.clone());
        }
        let mean = |f: &Vec<u8>| f.iter().map(|&v| f64::from(v)).sum::<f64>() / f.len() as f64;
        let means: Vec<f64> = frames.iter().map(mean).collect();
        let spread = means.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - means.iter().cloned().fold(f64::INFINITY, f64::min);
        if kind == SceneKind::Noise {
            assert!(spread > 1.0, "flicker changes the brightness: {means:?}");
        } else {
            assert!(spread < 0.2, "no flicker: {means:?}");
        }
    }
}

#[test]
fn absurd_commands_are_reported_and_the_limits_hold_while_rendering() {
    let mut sim = Sim::new(SceneConfig::new(SceneKind::Mirror, 2)).unwrap();
    assert_eq!(
        sim.command(&[f64::NAN; 7]),
        CommandOutcome::Rejected(Rejection::NonFinite { joint: 0 })
    );
    assert_eq!(
        sim.command(&[0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0, 0.0]),
        CommandOutcome::Rejected(Rejection::NonFinite { joint: 2 })
    );
    assert_eq!(
        sim.command(&[1.0; 3]),
        CommandOutcome::Rejected(Rejection::WrongLength { got: 3 })
    );
    let within = |sim: &Sim| {
        sim.robot()
            .configuration()
            .arm
            .iter()
            .zip(ARM)
            .all(|(q, j)| (j.lower..=j.upper).contains(q))
    };
    for k in 0..900 {
        let s = if (k / 150) % 2 == 0 { 1e9 } else { -1e9 };
        let cmd = [s, -s, s, -s, s, -s, s];
        assert_eq!(sim.command(&cmd), CommandOutcome::Applied { clamped: 7 });
        let tick = sim.step();
        assert!(within(&sim), "tick {k}");
        for (v, j) in sim.robot().velocity().iter().zip(ARM) {
            assert!(v.abs() <= j.max_velocity + 1e-9);
        }
        if tick.camera {
            // The arm sweeps through the head and the camera: rendering copes.
            sim.render();
        }
        let r = sim.read_joints();
        assert!(r.position.iter().chain(&r.velocity).all(|v| v.is_finite()));
    }
    let stats = sim.robot().stats();
    assert_eq!(stats.rejected_non_finite, 2);
    assert_eq!(stats.rejected_length, 1);
    assert_eq!(stats.clamped_values, 7 * 900);
    assert!(stats.limit_stops > 0);
}

#[test]
fn truth_and_joint_state_go_onto_the_wire() {
    let mut sim = Sim::new(SceneConfig::new(SceneKind::MirrorHuman, 4)).unwrap();
    for _ in 0..3 {
        sim.next_wave_frame();
    }
    let header = lcmtypes::selfother::Header {
        utime: sim.utime(),
        seq: 2,
        source: "sim".into(),
    };
    let msg = sim.truth().to_lcm(header.clone());
    assert_eq!(msg.scene, "mirror+human");
    assert_eq!(msg.frame, 2);
    assert!(msg.mirror_present);
    assert_eq!(msg.num_hands as usize, msg.hands.len());
    assert!(
        msg.hands.len() >= 3,
        "ours in the mirror and the passer's two hands"
    );
    assert_eq!(msg.true_position, sim.truth().true_position.to_vec());
    let bytes = msg.encode().unwrap();
    assert_eq!(lcmtypes::selfother::SimTruth::decode(&bytes).unwrap(), msg);
    let js = sim.read_joints().to_lcm(header.clone());
    let bytes = js.encode().unwrap();
    assert_eq!(lcmtypes::selfother::JointState::decode(&bytes).unwrap(), js);
    let im = sim.image().to_lcm(header);
    assert_eq!(im.size as usize, 640 * 480 * 3);
    assert_eq!(
        lcmtypes::selfother::Image::decode(&im.encode().unwrap()).unwrap(),
        im
    );
}

#[test]
fn joint_states_at_50_hz_and_frames_at_30_hz() {
    let mut sim = Sim::new(SceneConfig::new(SceneKind::Static, 0)).unwrap();
    let (mut joints, mut frames) = (0, 0);
    for _ in 0..150 {
        sim.wave_command();
        let t = sim.step();
        joints += usize::from(t.joint_state);
        frames += usize::from(t.camera);
    }
    assert_eq!((joints, frames), (50, 30));
    assert_eq!(sim.utime(), 1_000_000);
}

/// The `sync` robot's hand in the image, frame by frame, copying `delay_s` late.
fn sync_hand_pixels(delay_s: f64, frames: usize) -> Vec<[f64; 2]> {
    let mut c = SceneConfig::new(SceneKind::Sync, 2);
    c.other.copy_delay_s = delay_s;
    let mut sim = Sim::new(c).unwrap();
    (0..frames)
        .map(|_| {
            sim.next_wave_frame();
            let hand = sim.truth().hands.iter().find(|h| h.agent == "sync");
            hand.expect("the sync hand").pixel
        })
        .collect()
}

#[test]
fn a_delayed_copy_shows_our_arm_as_it_was_the_delay_ago() {
    // 0.2 s is 6 frames (30 physics ticks): frame k shows what the undelayed copy showed
    // at frame k − 6; before that, our initial arm.
    let (now, late) = (sync_hand_pixels(0.0, 24), sync_hand_pixels(0.2, 24));
    for k in 0..24 {
        assert_eq!(late[k], now[k.saturating_sub(6)], "frame {k}");
    }
    assert_ne!(now[0], now[18], "the arm moved");
    // The default is no delay.
    assert_eq!(SceneConfig::new(SceneKind::Sync, 2).other.copy_delay_s, 0.0);
}

/// Which of `frames` frames of seed `seed` the camera loses with probability `p`.
fn dropped(seed: u64, p: f64, frames: usize) -> Vec<bool> {
    let mut c = SceneConfig::new(SceneKind::Static, seed);
    c.camera.drop_probability = p;
    let mut sim = Sim::new(c).unwrap();
    (0..frames)
        .map(|_| {
            sim.next_wave_frame();
            sim.frame_dropped()
        })
        .collect()
}

#[test]
fn frames_are_dropped_by_seed_at_the_configured_rate() {
    let a = dropped(1, 0.3, 150);
    let fraction = a.iter().filter(|&&d| d).count() as f64 / a.len() as f64;
    assert!((0.2..0.4).contains(&fraction), "{fraction}");
    assert_eq!(
        dropped(1, 0.3, 40),
        a[..40],
        "the same seed drops the same frames"
    );
    assert_ne!(dropped(2, 0.3, 40), a[..40]);
    assert!(dropped(1, 0.0, 20).iter().all(|&d| !d));
    let mut c = SceneConfig::default();
    c.camera.drop_probability = 1.5;
    assert_eq!(c.validate().unwrap_err().field, "camera.drop_probability");
}
