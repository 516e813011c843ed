//! The mirror scene's draw: mirror distance, sideways offset and yaw, and the robot's torso
//! and head, from the configured ranges — redrawn until the arm is visible in the mirror
//! (elbow, wrist and the whole hand inside the glass and the image, not hidden behind the
//! robot's own reflection) at the start and both stroke ends of the wave.

use crate::camera::Intrinsics;
use crate::config::MirrorConfig;
use crate::kinematics::{forward, Configuration};
use crate::material::palette;
use crate::mirror::Mirror;
use crate::model::tiago;
use crate::render::intersect::Geom;
use crate::render::vec::{Frame32, V3};
use crate::rng::Rng;
use crate::shape::{Pose, Primitive, Shape};
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

/// A successful draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub mirror: Mirror,
    pub torso: f64,
    pub head: [f64; 2],
    /// Draws it took (1 = the first was fine).
    pub attempts: u32,
}

/// Draws a placement; `None` when `cfg.max_attempts` draws all failed.
pub fn draw(
    cfg: &MirrorConfig,
    poses: &[[f64; 7]],
    k: &Intrinsics,
    rng: &mut Rng,
) -> Option<Placement> {
    for attempts in 1..=cfg.max_attempts {
        let distance = rng.range(cfg.distance);
        let lateral = rng.range(cfg.lateral);
        let yaw = rng.range(cfg.yaw_deg).to_radians();
        let torso = rng.range(cfg.torso);
        let head = [
            rng.range(cfg.head_pan_deg).to_radians(),
            rng.range(cfg.head_tilt_deg).to_radians(),
        ];
        let mut mirror = Mirror::ahead(
            distance,
            yaw,
            cfg.bottom + cfg.height / 2.0,
            cfg.width,
            cfg.height,
        );
        mirror.centre.y += lateral;
        let ok = poses.iter().all(|arm| {
            let c = Configuration {
                torso,
                arm: *arm,
                head,
            };
            arm_visible(&mirror, &c, k, cfg.margin_px)
        });
        if ok {
            return Some(Placement {
                mirror,
                torso,
                head,
                attempts,
            });
        }
    }
    None
}

/// Whether the arm at `c` is seen in `mirror`: elbow, wrist and the hand's extremes through
/// the glass, inside the image by `margin` pixels, and not behind the reflected body.
pub fn arm_visible(mirror: &Mirror, c: &Configuration, k: &Intrinsics, margin: f64) -> bool {
    let f = forward(c);
    let eye = Point3::from(f.camera.translation.vector);
    let tool = Point3::from(f.tool.translation.vector);
    let r = tiago::HAND_RADIUS;
    // (point, whether it must not be hidden by the body or the arm's other links).
    let mut points = vec![
        (Point3::from(f.arm[3].translation.vector), false),
        (Point3::from(f.arm[5].translation.vector), false),
        (tool, true),
    ];
    for d in [Vector3::y(), -Vector3::y(), Vector3::z(), -Vector3::z()] {
        points.push((tool + d * r, false));
    }
    let mut solids = Vec::new();
    let hand = tiago::arm(&f, &Isometry3::identity(), &mut solids);
    // The last link (the flange) lies inside the hand sphere: it hides nothing.
    let mut keep = (0..solids.len()).map(|i| !hand.contains(&i) && i != tiago::FLANGE);
    solids.retain(|_| keep.next().unwrap_or(false));
    tiago::body(&f, &Isometry3::identity(), true, &mut solids);
    let occluders: Vec<Geom> = solids
        .iter()
        .filter_map(|p| {
            let frame = Frame32::in_camera(&p.pose.reflected(mirror), &f.camera);
            Geom::new(&p.shape, &frame)
        })
        .collect();
    let (w, h) = (f64::from(k.width), f64::from(k.height));
    points.iter().all(|(p, check)| {
        let v = mirror.reflect_point(p);
        if !mirror.sees(&eye, &v) {
            return false;
        }
        let Some(px) = k.project(&f.camera, &v) else {
            return false;
        };
        let inside = px.pixel.x >= margin
            && px.pixel.y >= margin
            && px.pixel.x <= w - 1.0 - margin
            && px.pixel.y <= h - 1.0 - margin;
        let q = f.camera.inverse_transform_point(&v);
        let d = V3::new((q.x / q.z) as f32, (q.y / q.z) as f32, 1.0);
        let hidden = *check
            && occluders
                .iter()
                .any(|g| g.hit(d).is_some_and(|hit| f64::from(hit.t) < q.z - 0.01));
        inside && !hidden
    })
}

/// The mirror's wooden frame around the glass and its two feet (static, not reflected).
pub fn frame(m: &Mirror, out: &mut Vec<Primitive>) {
    let (hz, vt) = m.axes();
    let n = m.normal.into_inner();
    // Frame axes: x along the normal, y horizontal, z vertical.
    let axes = Matrix3::from_columns(&[n, hz, vt]);
    let bar = 0.05;
    let depth = 0.03;
    let (hw, hh) = (m.width / 2.0, m.height / 2.0);
    let at = |y: f64, z: f64, x: f64| m.centre + n * x + hz * y + vt * z;
    let mut push = |c: Point3<f64>, half: [f64; 3]| {
        out.push(
            Primitive::new(
                Shape::Box { half },
                Pose { origin: c, axes },
                palette::MIRROR_FRAME,
            )
            .not_reflected(),
        );
    };
    push(at(0.0, hh + bar / 2.0, 0.0), [depth, hw + bar, bar / 2.0]);
    push(at(0.0, -hh - bar / 2.0, 0.0), [depth, hw + bar, bar / 2.0]);
    push(at(hw + bar / 2.0, 0.0, 0.0), [depth, bar / 2.0, hh]);
    push(at(-hw - bar / 2.0, 0.0, 0.0), [depth, bar / 2.0, hh]);
    // Backing board behind the glass, and the feet on the floor.
    push(at(0.0, 0.0, -depth - 0.01), [0.01, hw + bar, hh + bar]);
    let bottom = m.centre.z - hh - bar;
    for side in [-1.0, 1.0] {
        let c = m.centre + hz * (side * (hw - 0.05)) - n * 0.1;
        push(
            Point3::new(c.x, c.y, bottom / 2.0),
            [0.2, 0.03, bottom / 2.0],
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{MirrorConfig, WAVE_LEFT, WAVE_RIGHT, WAVE_START};

    #[test]
    fn tiago_md_setup_is_visible_and_a_far_turned_mirror_is_not() {
        let k = Intrinsics::default();
        let c = Configuration {
            torso: 0.15,
            arm: WAVE_START,
            head: [0.0, 0.0],
        };
        let m = Mirror::ahead(1.0, 0.0, 1.0, 0.9, 1.7);
        assert!(arm_visible(&m, &c, &k, 20.0));
        let turned = Mirror::ahead(1.0, 0.7, 1.0, 0.9, 1.7);
        assert!(!arm_visible(&turned, &c, &k, 20.0));
        let narrow = Mirror::ahead(1.0, 0.0, 1.0, 0.2, 1.7);
        assert!(!arm_visible(&narrow, &c, &k, 20.0));
    }

    #[test]
    fn draws_are_seeded_inside_the_ranges_and_visible() {
        let cfg = MirrorConfig::default();
        let k = Intrinsics::default();
        let poses = [WAVE_START, WAVE_LEFT, WAVE_RIGHT];
        let mut seen = Vec::new();
        for seed in 0..10 {
            let a = draw(&cfg, &poses, &k, &mut Rng::new(seed)).unwrap();
            let b = draw(&cfg, &poses, &k, &mut Rng::new(seed)).unwrap();
            assert_eq!(a, b);
            let d = a.mirror.centre.x;
            assert!((cfg.distance[0]..=cfg.distance[1]).contains(&d));
            assert!((cfg.torso[0]..=cfg.torso[1]).contains(&a.torso));
            for arm in poses {
                let c = Configuration {
                    torso: a.torso,
                    arm,
                    head: a.head,
                };
                assert!(arm_visible(&a.mirror, &c, &k, cfg.margin_px));
            }
            seen.push(a.mirror.centre.x);
        }
        seen.dedup();
        assert_eq!(seen.len(), 10, "ten different positions");
        let impossible = MirrorConfig {
            width: 0.05,
            max_attempts: 5,
            ..cfg
        };
        assert!(draw(&impossible, &poses, &k, &mut Rng::new(0)).is_none());
    }
}
