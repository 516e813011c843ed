//! The renderer against the projection maths: the mirrored hand is drawn where the camera
//! model puts it, the truth agrees with that, the true optical flow agrees with the hand's
//! motion, frames are reproducible by seed, and the channel order is honoured.

use nalgebra::Point3;
use sim::config::{SceneConfig, SceneKind};
use sim::flow::FlowField;
use sim::image::Encoding;
use sim::kinematics::{forward, Configuration};
use sim::world::Sim;

/// A scene without camera noise or flicker.
fn quiet(kind: SceneKind, seed: u64) -> SceneConfig {
    let mut c = SceneConfig::new(kind, seed);
    c.camera.noise_sigma = 0.0;
    c.camera.flicker = 0.0;
    c
}

/// The TIAGO.md setup: torso 0.15 m, head level, a mirror 1.0 m straight ahead.
fn tiago_md() -> SceneConfig {
    let mut c = quiet(SceneKind::Mirror, 0);
    let m = &mut c.mirror;
    m.distance = [1.0, 1.0];
    m.lateral = [0.0, 0.0];
    m.yaw_deg = [0.0, 0.0];
    m.torso = [0.15, 0.15];
    m.head_pan_deg = [0.0, 0.0];
    m.head_tilt_deg = [0.0, 0.0];
    c
}

/// The orange-and-cream hand, shaded and seen through the slightly green glass: warm.
fn hand_coloured(rgb: [u8; 3]) -> bool {
    let [r, g, b] = rgb.map(i32::from);
    r > g && g > b && r - b > 20
}

/// Where the camera model puts our mirrored tool point, from the true joints alone.
fn projected_mirror_hand(sim: &Sim) -> (f64, f64) {
    let truth = sim.truth();
    let c = Configuration {
        arm: truth.true_position,
        ..sim.scene().ours
    };
    let f = forward(&c);
    let m = sim.scene().mirror.expect("a mirror scene");
    let v = m.reflect_point(&Point3::from(f.tool.translation.vector));
    let p = sim.intrinsics().project(&f.camera, &v).expect("in front");
    (p.pixel.x, p.pixel.y)
}

#[test]
fn mirrored_hand_is_drawn_where_the_projection_puts_it() {
    let mut sim = Sim::new(tiago_md()).unwrap();
    for k in 0..45 {
        sim.next_wave_frame();
        let (x, y) = projected_mirror_hand(&sim);
        let hand = *sim
            .truth()
            .hand("mirror")
            .expect("the mirrored hand is listed");
        assert!(hand.visible && hand.is_self, "frame {k}: {hand:?}");
        assert!((hand.pixel[0] - x).abs() < 1e-9 && (hand.pixel[1] - y).abs() < 1e-9);
        // TIAGO.md: with this setup the wave's hand lands near pixels (463–504, 302–325).
        assert!(
            (455.0..=512.0).contains(&x) && (294.0..=333.0).contains(&y),
            "{x} {y}"
        );
        let px = sim.image().rgb(x.round() as i64, y.round() as i64).unwrap();
        assert!(hand_coloured(px), "frame {k}: {px:?} at ({x:.1}, {y:.1})");
    }
}

#[test]
fn mirrored_hand_truth_matches_the_projection_for_random_placements() {
    for seed in 0..6 {
        let mut sim = Sim::new(quiet(SceneKind::Mirror, seed)).unwrap();
        for _ in 0..20 {
            sim.next_wave_frame();
            let (x, y) = projected_mirror_hand(&sim);
            let hand = *sim.truth().hand("mirror").unwrap();
            assert!(hand.visible, "seed {seed}: {hand:?}");
            assert!((hand.pixel[0] - x).abs() < 1e-9 && (hand.pixel[1] - y).abs() < 1e-9);
            let px = sim.image().rgb(x.round() as i64, y.round() as i64).unwrap();
            assert!(hand_coloured(px), "seed {seed}: {px:?}");
        }
    }
}

#[test]
fn same_seed_same_bytes_other_seed_other_bytes() {
    for kind in SceneKind::ALL {
        let run = |seed| {
            let mut sim = Sim::new(SceneConfig::new(kind, seed)).unwrap();
            (0..4)
                .map(|_| sim.next_wave_frame().data.clone())
                .collect::<Vec<_>>()
        };
        let a = run(11);
        assert!(a == run(11), "{kind}: same seed, different frames");
        assert!(a != run(12), "{kind}: another seed, same frames");
        assert!(a[0] != a[1], "{kind}: camera noise differs between frames");
    }
}

#[test]
fn bgr8_is_rgb8_with_red_and_blue_swapped() {
    // Without noise: the noise is drawn per byte, so it lands on other channels in bgr8.
    let mut rgb = Sim::new(quiet(SceneKind::Robot, 2)).unwrap();
    let mut c = quiet(SceneKind::Robot, 2);
    c.camera.encoding = Encoding::Bgr8;
    let mut bgr = Sim::new(c).unwrap();
    for k in 0..3 {
        let a = rgb.next_wave_frame().clone();
        let b = bgr.next_wave_frame();
        assert_eq!(b.encoding, Encoding::Bgr8);
        assert!(
            a.to_encoding(Encoding::Bgr8).data == b.data,
            "frame {k} differs"
        );
        assert!(a.data != b.data, "the channels are swapped");
    }
}

#[test]
fn true_flow_follows_the_projected_hand() {
    let mut sim = Sim::new(tiago_md()).unwrap();
    let mut flow = FlowField::default();
    sim.next_wave_frame();
    sim.flow(&mut flow);
    assert!(!flow.valid, "no previous frame yet");
    let mut before = sim.truth().hand("mirror").unwrap().pixel;
    let mut checked = 0;
    for _ in 0..150 {
        sim.next_wave_frame();
        sim.flow(&mut flow);
        assert!(flow.valid);
        let now = sim.truth().hand("mirror").unwrap().pixel;
        let moved = [now[0] - before[0], now[1] - before[1]];
        let f = flow
            .at(now[0].round() as i64, now[1].round() as i64)
            .expect("the hand pixel is a moving solid");
        // The surface point seen at the hand's centre moves like the centre, up to the
        // hand's own turning (a fraction of a pixel per frame).
        let err =
            ((f64::from(f[0]) - moved[0]).powi(2) + (f64::from(f[1]) - moved[1]).powi(2)).sqrt();
        let speed = moved[0].hypot(moved[1]);
        assert!(
            err < 0.3 + 0.25 * speed,
            "flow {f:?} vs hand motion {moved:?}"
        );
        if speed > 0.7 {
            checked += 1;
        }
        // Flow only where moving solids are drawn.
        for (i, m) in flow.moving.iter().enumerate() {
            assert_eq!(*m, sim.renderer().ids()[i] != 0);
        }
        before = now;
    }
    assert!(
        checked > 10,
        "the hand moved fast enough in only {checked} frames"
    );
}

#[test]
fn flow_is_zero_where_nothing_moves() {
    let mut sim = Sim::new(quiet(SceneKind::Static, 3)).unwrap();
    let mut flow = FlowField::default();
    let first = sim.next_wave_frame().clone();
    for _ in 0..10 {
        let frame = sim.next_wave_frame();
        assert_eq!(
            frame.data, first.data,
            "a still scene without noise does not change"
        );
        sim.flow(&mut flow);
        assert!(flow.valid);
        assert_eq!(flow.count_moving(0.01), 0);
    }
}
