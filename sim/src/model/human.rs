//! A person as simple solids: legs, torso, neck, head with hair, arms of upper arm, forearm and
//! a hand (palm and fingers). Proportions scale with the body height. The person's frame has
//! x forward, y to their left, z up, origin on the floor between the feet.

use crate::material::{palette, Material};
use crate::shape::{Pose, Primitive, Shape};
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use std::ops::Range;

/// Which of the person's arms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arm {
    Left,
    Right,
}

impl Arm {
    /// +1 for the left side (local +y), −1 for the right.
    pub fn sign(self) -> f64 {
        match self {
            Arm::Left => 1.0,
            Arm::Right => -1.0,
        }
    }
}

/// Where an arm's joints are (world) and how the hand is turned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmPose {
    pub shoulder: Point3<f64>,
    pub elbow: Point3<f64>,
    pub wrist: Point3<f64>,
    /// Unit direction of the fingers.
    pub fingers: Vector3<f64>,
    /// Unit normal of the palm (the side it faces).
    pub palm: Vector3<f64>,
}

/// A person standing at `place` with body height `height`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Person {
    pub place: Isometry3<f64>,
    pub height: f64,
    pub shirt: Material,
}

/// The elbow of a two-bone arm from `shoulder` to `wrist` with bone lengths `l1`, `l2`,
/// bent towards `pole` (a direction); the wrist is pulled in if out of reach.
pub fn two_bone(
    shoulder: &Point3<f64>,
    wrist: &Point3<f64>,
    l1: f64,
    l2: f64,
    pole: &Vector3<f64>,
) -> (Point3<f64>, Point3<f64>) {
    let to = wrist - shoulder;
    let dist = to.norm().clamp((l1 - l2).abs() + 1e-6, l1 + l2 - 1e-6);
    let dir = if to.norm() > 1e-9 {
        to.normalize()
    } else {
        Vector3::z()
    };
    let wrist = shoulder + dir * dist;
    let a = (l1 * l1 - l2 * l2 + dist * dist) / (2.0 * dist);
    let h = (l1 * l1 - a * a).max(0.0).sqrt();
    let mut perp = pole - dir * pole.dot(&dir);
    if perp.norm() < 1e-9 {
        perp = dir.cross(&Vector3::x());
    }
    (shoulder + dir * a + perp.normalize() * h, wrist)
}

impl Person {
    /// Scale relative to a 1.75 m person.
    pub fn s(&self) -> f64 {
        self.height / 1.75
    }

    /// A point given in the person's frame, in the world.
    pub fn at(&self, x: f64, y: f64, z: f64) -> Point3<f64> {
        self.place * Point3::new(x, y, z)
    }

    /// A direction given in the person's frame, in the world.
    pub fn dir(&self, x: f64, y: f64, z: f64) -> Vector3<f64> {
        self.place * Vector3::new(x, y, z)
    }

    pub fn shoulder(&self, arm: Arm) -> Point3<f64> {
        self.at(0.0, arm.sign() * 0.19 * self.s(), 0.815 * self.height)
    }

    /// Upper arm and forearm (shoulder–wrist) lengths.
    pub fn arm_lengths(&self) -> (f64, f64) {
        (0.29 * self.s(), 0.26 * self.s())
    }

    /// Torso, neck, head (with hair and eyes) and shoulders.
    pub fn trunk(&self, out: &mut Vec<Primitive>) {
        let (s, h) = (self.s(), self.height);
        let axes = *self.place.rotation.to_rotation_matrix().matrix();
        let posed = |c: Point3<f64>| Pose { origin: c, axes };
        let (z0, z1) = (0.51 * h, 0.835 * h);
        out.push(Primitive::new(
            Shape::Box {
                half: [0.1 * s, 0.17 * s, (z1 - z0) / 2.0],
            },
            posed(self.at(0.0, 0.0, (z0 + z1) / 2.0)),
            self.shirt,
        ));
        for arm in [Arm::Left, Arm::Right] {
            out.push(Primitive::new(
                Shape::Sphere { radius: 0.065 * s },
                posed(self.shoulder(arm)),
                self.shirt,
            ));
        }
        out.push(capsule(
            self.at(0.0, 0.0, 0.82 * h),
            self.at(0.0, 0.0, 0.88 * h),
            0.05 * s,
            &self.dir(1.0, 0.0, 0.0),
            palette::SKIN,
        ));
        out.push(Primitive::new(
            Shape::Sphere { radius: 0.105 * s },
            posed(self.at(0.0, 0.0, 0.93 * h)),
            palette::SKIN,
        ));
        out.push(Primitive::new(
            Shape::Sphere { radius: 0.108 * s },
            posed(self.at(-0.018 * s, 0.0, 0.935 * h + 0.012 * s)),
            palette::HAIR,
        ));
        for side in [-1.0, 1.0] {
            out.push(Primitive::new(
                Shape::Sphere { radius: 0.014 * s },
                posed(self.at(0.094 * s, side * 0.035 * s, 0.93 * h + 0.012 * s)),
                palette::SHOES,
            ));
        }
    }

    /// Legs with the thighs pitched by `swing` (rad, + forward) for the left leg and −swing
    /// for the right, knees bent by `knee` (rad) each.
    pub fn legs(&self, swing: f64, knee: [f64; 2], out: &mut Vec<Primitive>) {
        let (s, h) = (self.s(), self.height);
        let forward = self.dir(1.0, 0.0, 0.0);
        for (k, side) in [1.0, -1.0].into_iter().enumerate() {
            let th = side * swing;
            let hip = self.at(0.0, side * 0.09 * s, 0.52 * h);
            let (l1, l2) = (0.245 * h, 0.235 * h);
            let knee_p = hip + self.dir(th.sin(), 0.0, -th.cos()) * l1;
            let sh = th - knee[k];
            let ankle = knee_p + self.dir(sh.sin(), 0.0, -sh.cos()) * l2;
            out.push(capsule(hip, knee_p, 0.07 * s, &forward, palette::TROUSERS));
            out.push(capsule(
                knee_p,
                ankle,
                0.055 * s,
                &forward,
                palette::TROUSERS,
            ));
            let foot = Pose {
                origin: ankle + self.dir(0.06 * s, 0.0, -0.02 * s),
                axes: *self.place.rotation.to_rotation_matrix().matrix(),
            };
            out.push(Primitive::new(
                Shape::Box {
                    half: [0.13 * s, 0.05 * s, 0.035 * s],
                },
                foot,
                palette::SHOES,
            ));
        }
    }

    /// An arm hanging, swung forward by `swing` rad at the shoulder, elbow slightly bent.
    pub fn hanging(&self, arm: Arm, swing: f64) -> ArmPose {
        let (l1, l2) = self.arm_lengths();
        let shoulder = self.shoulder(arm);
        let out = arm.sign() * 0.06;
        let elbow = shoulder + self.dir(swing.sin(), out, -swing.cos()).normalize() * l1;
        let fore = swing + 0.25;
        let wrist = elbow + self.dir(fore.sin(), out * 0.5, -fore.cos()).normalize() * l2;
        ArmPose {
            shoulder,
            elbow,
            wrist,
            fingers: (wrist - elbow).normalize(),
            palm: self.dir(0.0, -arm.sign(), 0.0),
        }
    }

    /// An arm raised so that the palm's centre is at `palm_centre`, palm facing forward.
    pub fn raised(&self, arm: Arm, palm_centre: &Point3<f64>) -> ArmPose {
        let (l1, l2) = self.arm_lengths();
        let shoulder = self.shoulder(arm);
        // Fingers up and a little outwards, palm facing forward.
        let fingers = self.dir(0.0, arm.sign() * 0.15, 1.0).normalize();
        let forward = self.dir(1.0, 0.0, 0.0);
        let palm = (forward - fingers * forward.dot(&fingers)).normalize();
        let wrist_target = palm_centre - fingers * (0.05 * self.s());
        let pole = self.dir(0.2, arm.sign() * 0.7, -0.7);
        let (elbow, wrist) = two_bone(&shoulder, &wrist_target, l1, l2, &pole);
        ArmPose {
            shoulder,
            elbow,
            wrist,
            fingers,
            palm,
        }
    }

    /// An arm's solids; returns the indices (in `out`) of the hand's solids, the first being
    /// the palm, whose centre is the hand's truth point ([`Person::palm_centre`]).
    pub fn arm(&self, pose: &ArmPose, out: &mut Vec<Primitive>) -> Range<usize> {
        let s = self.s();
        // An orthonormal hand frame: fingers, the palm's normal made square to them, the side.
        let fingers = pose.fingers.normalize();
        let palm = (pose.palm - fingers * pose.palm.dot(&fingers)).normalize();
        let pose = &ArmPose {
            fingers,
            palm,
            ..*pose
        };
        let side = pose.palm.cross(&pose.fingers);
        out.push(capsule(
            pose.shoulder,
            pose.elbow,
            0.05 * s,
            &side,
            self.shirt,
        ));
        out.push(capsule(
            pose.elbow,
            pose.wrist,
            0.037 * s,
            &side,
            palette::SKIN,
        ));
        let axes = Matrix3::from_columns(&[pose.palm, side, pose.fingers]);
        out.push(Primitive::new(
            Shape::Box {
                half: [0.014 * s, 0.043 * s, 0.05 * s],
            },
            Pose {
                origin: self.palm_centre(pose),
                axes,
            },
            palette::SKIN,
        ));
        let palm = out.len() - 1;
        let base = pose.wrist + pose.fingers * (0.1 * s);
        for k in 0..4 {
            let off = (f64::from(k) - 1.5) * 0.022 * s;
            let len = [0.07, 0.08, 0.075, 0.06][k as usize] * s;
            let a = base + side * off;
            out.push(capsule(
                a,
                a + pose.fingers * len,
                0.0095 * s,
                &pose.palm,
                palette::SKIN,
            ));
        }
        let thumb_dir = (pose.fingers + side * 1.2).normalize();
        let a = pose.wrist + pose.fingers * (0.03 * s) + side * (0.035 * s);
        out.push(capsule(
            a,
            a + thumb_dir * (0.065 * s),
            0.011 * s,
            &pose.palm,
            palette::SKIN,
        ));
        palm..out.len()
    }

    /// The centre of the palm (the hand's truth point).
    pub fn palm_centre(&self, pose: &ArmPose) -> Point3<f64> {
        pose.wrist + pose.fingers * (0.05 * self.s())
    }
}

fn capsule(a: Point3<f64>, b: Point3<f64>, r: f64, hint: &Vector3<f64>, m: Material) -> Primitive {
    let (pose, half) = Pose::segment(&a, &b, hint);
    let shape = if half < 1e-9 {
        Shape::Sphere { radius: r }
    } else {
        Shape::Capsule { half, radius: r }
    };
    Primitive::new(shape, pose, m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_bone_keeps_the_bone_lengths() {
        let s = Point3::new(0.0, 0.0, 1.4);
        for target in [Point3::new(0.3, 0.2, 1.6), Point3::new(2.0, 0.0, 1.4), s] {
            let (e, w) = two_bone(&s, &target, 0.29, 0.26, &Vector3::new(0.0, 0.5, -1.0));
            assert!(((e - s).norm() - 0.29).abs() < 1e-9);
            assert!(((w - e).norm() - 0.26).abs() < 1e-9);
        }
        let (e, _) = two_bone(&s, &Point3::new(0.3, 0.2, 1.6), 0.29, 0.26, &-Vector3::z());
        assert!(e.z < 1.5, "the elbow bends towards the pole");
    }

    #[test]
    fn a_raised_hand_reaches_its_target_and_faces_forward() {
        let p = Person {
            place: Isometry3::translation(1.2, 0.0, 0.0)
                * Isometry3::rotation(Vector3::z() * std::f64::consts::PI),
            height: 1.75,
            shirt: palette::SHIRT,
        };
        let target = p.at(0.25, 0.3, 1.6);
        let pose = p.raised(Arm::Left, &target);
        assert!((p.palm_centre(&pose) - target).norm() < 1e-9);
        // Facing −x (towards the robot at the origin): the palm faces −x too.
        assert!(pose.palm.x < -0.9);
        let mut out = Vec::new();
        let palm = p.arm(&pose, &mut out);
        assert!((out[palm.start].pose.origin - target).norm() < 1e-9);
        assert_eq!(palm.len(), 6);
        p.trunk(&mut out);
        p.legs(0.0, [0.0; 2], &mut out);
        let lowest = out
            .iter()
            .map(|q| q.pose.origin.z - q.bounding_radius())
            .fold(f64::INFINITY, f64::min);
        assert!(lowest > -0.1 && lowest < 0.1, "{lowest}");
    }
}
