//! A planar mirror: what the camera sees in it is the reflection of the world through the
//! plane, p' = p - 2 ((p - m) · n) n, visible where the ray from the camera to p' crosses the
//! plane inside the mirror's rectangle.

use nalgebra::{Point3, Unit, Vector3};

/// A rectangular planar mirror.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mirror {
    /// Centre of the reflecting rectangle, base frame, metres.
    pub centre: Point3<f64>,
    /// Unit normal, pointing to the side the robot is on.
    pub normal: Unit<Vector3<f64>>,
    /// Width (horizontal) and height, metres.
    pub width: f64,
    pub height: f64,
}

impl Mirror {
    /// A vertical mirror `distance` metres ahead of the base (along +x), turned by `yaw` about
    /// the vertical axis, centred at `centre_height`, `width` x `height`.
    pub fn ahead(distance: f64, yaw: f64, centre_height: f64, width: f64, height: f64) -> Self {
        Self {
            centre: Point3::new(distance, 0.0, centre_height),
            normal: Unit::new_normalize(Vector3::new(-yaw.cos(), -yaw.sin(), 0.0)),
            width,
            height,
        }
    }

    /// Signed distance of `p` from the plane (positive on the robot's side).
    pub fn distance(&self, p: &Point3<f64>) -> f64 {
        (p - self.centre).dot(&self.normal)
    }

    /// The mirror image of `p`.
    pub fn reflect_point(&self, p: &Point3<f64>) -> Point3<f64> {
        p - self.normal.into_inner() * (2.0 * self.distance(p))
    }

    /// The mirror image of a direction.
    pub fn reflect_vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        v - self.normal.into_inner() * (2.0 * v.dot(&self.normal))
    }

    /// Whether the virtual point `virtual_p` (behind the mirror) is seen from `eye` through
    /// the mirror's rectangle.
    pub fn sees(&self, eye: &Point3<f64>, virtual_p: &Point3<f64>) -> bool {
        let (de, dp) = (self.distance(eye), self.distance(virtual_p));
        if de <= 0.0 || dp >= 0.0 {
            return false;
        }
        let hit = eye + (virtual_p - eye) * (de / (de - dp));
        let (horizontal, vertical) = self.axes();
        let local = hit - self.centre;
        local.dot(&horizontal).abs() <= self.width / 2.0
            && local.dot(&vertical).abs() <= self.height / 2.0
    }

    /// Unit axes of the rectangle: horizontal (in the plane, level) and vertical-ish.
    pub fn axes(&self) -> (Vector3<f64>, Vector3<f64>) {
        let horizontal = Vector3::z().cross(&self.normal).normalize();
        let vertical = self.normal.cross(&horizontal);
        (horizontal, vertical)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::kinematics::{forward, Configuration};

    #[test]
    fn reflection_is_an_involution_across_the_plane() {
        let m = Mirror::ahead(1.0, 0.3, 1.0, 1.0, 1.8);
        let p = Point3::new(0.2, -0.4, 0.9);
        let q = m.reflect_point(&p);
        assert!((m.distance(&q) + m.distance(&p)).abs() < 1e-12);
        assert!((m.reflect_point(&q) - p).norm() < 1e-12);
        assert!(((q - p).normalize() + m.normal.into_inner()).norm() < 1e-12);
    }

    /// TIAGO.md: torso 0.15 m, a mirror 1.0 m ahead, PAL's `wave` keypoints -> the mirrored
    /// hand lands near pixels (463–504, 302–325).
    #[test]
    fn mirrored_wave_lands_where_tiago_md_says() {
        let m = Mirror::ahead(1.0, 0.0, 1.0, 1.2, 2.0);
        let k = Intrinsics::default();
        let keypoints = [
            [0.09, -0.680, -3.109, 2.088, -1.120, -0.031, -2.0],
            [0.09, -0.735, -2.940, 1.834, -1.120, -0.031, -2.0],
            [0.09, -0.723, -2.939, 2.18, -1.120, -0.031, -2.04],
        ];
        for arm in keypoints {
            let f = forward(&Configuration {
                torso: 0.15,
                arm,
                head: [0.0, 0.0],
            });
            let eye = Point3::from(f.camera.translation.vector);
            let hand = m.reflect_point(&Point3::from(f.tool.translation.vector));
            assert!(m.sees(&eye, &hand));
            let px = k.project(&f.camera, &hand).unwrap().pixel;
            assert!((460.0..=507.0).contains(&px.x), "{px:?}");
            assert!((299.0..=328.0).contains(&px.y), "{px:?}");
        }
    }

    #[test]
    fn a_small_mirror_misses_what_lies_outside_it() {
        let m = Mirror::ahead(1.0, 0.0, 1.0, 0.1, 0.1);
        let eye = Point3::new(0.0, 0.0, 1.0);
        assert!(m.sees(&eye, &Point3::new(2.0, 0.0, 1.0)));
        assert!(!m.sees(&eye, &Point3::new(2.0, 0.5, 1.0)));
        assert!(
            !m.sees(&eye, &Point3::new(0.5, 0.0, 1.0)),
            "in front of the mirror"
        );
    }
}
