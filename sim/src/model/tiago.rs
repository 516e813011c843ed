//! TIAGo's appearance as simple solids on its kinematic frames: round base, lifting column,
//! torso with the shoulder mount, head with the camera visor, and the arm as capsules from
//! joint origin to joint origin (in each link's own frame, so the texture turns with the link)
//! ending in an orange hand at the tool frame. Sizes are eyeballed from PAL's photos.

use crate::kinematics::{Frames, ARM, TOOL};
use crate::material::palette;
use crate::shape::{Pose, Primitive, Shape};
use nalgebra::{Isometry3, Point3};
use std::ops::Range;

/// Index of the last link (arm_7, the flange up to the tool frame) among [`arm`]'s solids.
pub const FLANGE: usize = 6;

/// Radius of the hand sphere centred on the tool frame.
pub const HAND_RADIUS: f64 = 0.055;

fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
    Point3::new(x, y, z)
}

/// The parts that do not move while the arm waves: base, column, torso, neck, head.
/// `own`: this is our robot, whose camera is inside its head — the head is then only seen in
/// the mirror. `place` puts the robot's base_footprint in the world.
pub fn body(f: &Frames, place: &Isometry3<f64>, own: bool, out: &mut Vec<Primitive>) {
    let at = |iso: &Isometry3<f64>| place * iso;
    let base = Isometry3::identity();
    out.push(Primitive::new(
        Shape::Cylinder {
            half: 0.13,
            radius: 0.27,
        },
        Pose::from_isometry(&at(&Isometry3::translation(0.0, 0.0, 0.15))),
        palette::TIAGO_DARK,
    ));
    out.push(Primitive::new(
        Shape::Cylinder {
            half: 0.012,
            radius: 0.25,
        },
        Pose::from_isometry(&at(&Isometry3::translation(0.0, 0.0, 0.292))),
        palette::TIAGO_WHITE,
    ));
    out.push(Primitive::link_box(
        &at(&base),
        p(-0.062, 0.0, 0.6),
        [0.08, 0.1, 0.3],
        palette::TIAGO_GREY,
    ));
    let lift = at(&f.torso_lift);
    out.push(Primitive::link_box(
        &lift,
        p(0.0, 0.0, -0.17),
        [0.13, 0.17, 0.2],
        palette::TIAGO_WHITE,
    ));
    // Shoulder mount, from the torso to arm_1's axis.
    out.push(Primitive::link_capsule(
        &lift,
        p(0.1, ARM[0].xyz[1], ARM[0].xyz[2]),
        p(ARM[0].xyz[0], ARM[0].xyz[1], ARM[0].xyz[2]),
        0.06,
        palette::TIAGO_DARK,
    ));
    let head_1 = at(&f.head[0]);
    let neck = Primitive::link_capsule(
        &head_1,
        p(0.0, 0.0, -0.02),
        p(0.0, 0.0, 0.07),
        0.045,
        palette::TIAGO_DARK,
    );
    let head_2 = at(&f.head[1]);
    // head_2's axes: x forward, y up, z to the robot's right (at zero pan and tilt).
    let head = Primitive::link_box(
        &head_2,
        p(-0.0125, 0.05, 0.0),
        [0.0975, 0.1, 0.12],
        palette::TIAGO_WHITE,
    );
    let visor = Primitive::link_box(
        &head_2,
        p(0.088, 0.08, 0.0),
        [0.02, 0.032, 0.1],
        palette::VISOR,
    );
    for part in [neck, head, visor] {
        out.push(if own { part.mirror_only() } else { part });
    }
}

/// The arm's solids; returns the indices (in `out`) of the hand's solids, the first being the
/// hand sphere centred on the tool frame.
pub fn arm(f: &Frames, place: &Isometry3<f64>, out: &mut Vec<Primitive>) -> Range<usize> {
    let radii = [0.055, 0.055, 0.05, 0.048, 0.045, 0.045, 0.04];
    let materials = [
        palette::TIAGO_DARK,
        palette::TIAGO_WHITE,
        palette::TIAGO_WHITE,
        palette::TIAGO_WHITE,
        palette::TIAGO_DARK,
        palette::TIAGO_DARK,
        palette::TIAGO_DARK,
    ];
    for i in 0..7 {
        let link = place * f.arm[i];
        let next = if i + 1 < 7 { ARM[i + 1].xyz } else { TOOL.xyz };
        out.push(Primitive::link_capsule(
            &link,
            Point3::origin(),
            Point3::from(next),
            radii[i],
            materials[i],
        ));
    }
    // A dark joint housing at the elbow.
    out.push(Primitive::link_capsule(
        &(place * f.arm[3]),
        p(0.0, 0.0, -0.035),
        p(0.0, 0.0, 0.035),
        0.06,
        palette::TIAGO_DARK,
    ));
    let tool = place * f.tool;
    out.push(Primitive::link_capsule(
        &tool,
        Point3::origin(),
        Point3::origin(),
        HAND_RADIUS,
        palette::TIAGO_HAND,
    ));
    let hand = out.len() - 1;
    // Fingers beyond the palm, along arm_7's z (the tool frame's approach direction).
    let wrist = place * f.arm[6];
    let z = TOOL.xyz[2];
    for side in [-1.0, 1.0] {
        out.push(Primitive::link_capsule(
            &wrist,
            p(side * 0.025, 0.0, z + 0.03),
            p(side * 0.025, 0.0, z + 0.1),
            0.017,
            palette::TIAGO_HAND,
        ));
    }
    hand..out.len()
}

/// The tool point (the hand's truth point) in the world.
pub fn hand_point(f: &Frames, place: &Isometry3<f64>) -> Point3<f64> {
    place * Point3::from(f.tool.translation.vector)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::WAVE_START;
    use crate::kinematics::{forward, Configuration};
    use crate::render::intersect::Geom;
    use crate::render::vec::Frame32;

    #[test]
    fn arm_solids_follow_the_links_and_the_hand_is_on_the_tool() {
        let f = forward(&Configuration {
            torso: 0.15,
            arm: WAVE_START,
            head: [0.0, 0.0],
        });
        let mut out = Vec::new();
        let hand = arm(&f, &Isometry3::identity(), &mut out);
        assert_eq!(hand.end, out.len());
        assert_eq!(
            out[hand.start].shape,
            Shape::Sphere {
                radius: HAND_RADIUS
            }
        );
        let tool = hand_point(&f, &Isometry3::identity());
        assert!((out[hand.start].pose.origin - tool).norm() < 1e-12);
        // The upper-arm capsule spans arm_3 -> arm_4.
        let a = Point3::from(f.arm[2].translation.vector);
        let b = Point3::from(f.arm[3].translation.vector);
        let mid = Point3::from((a.coords + b.coords) / 2.0);
        assert!((out[2].pose.origin - mid).norm() < 1e-9);
        let mut body_parts = Vec::new();
        body(&f, &Isometry3::identity(), true, &mut body_parts);
        assert_eq!(body_parts.iter().filter(|p| !p.direct).count(), 3);
        // The camera is inside the head (only seen in the mirror), outside every other part.
        let inside = |p: &Primitive| {
            let frame = Frame32::in_camera(&p.pose, &f.camera);
            Geom::new(&p.shape, &frame).is_none()
        };
        assert!(body_parts.iter().any(|p| !p.direct && inside(p)));
        for part in body_parts.iter().chain(&out).filter(|p| p.direct) {
            assert!(!inside(part), "{part:?}");
        }
    }
}
