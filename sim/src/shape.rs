//! What the renderer draws: simple solids (spheres, capsules, cylinders, boxes) in a local
//! frame, with a material. A frame is an origin and three orthonormal axes; after a mirror
//! reflection the axes are left-handed, which is why it is not an `Isometry3`.

use crate::material::Material;
use crate::mirror::Mirror;
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

/// A solid in its local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Centred on the origin.
    Sphere { radius: f64 },
    /// Axis along local z from −half to +half, hemispherical ends.
    Capsule { half: f64, radius: f64 },
    /// Axis along local z from −half to +half, flat ends.
    Cylinder { half: f64, radius: f64 },
    /// Centred on the origin, half extents along local x, y, z.
    Box { half: [f64; 3] },
}

impl Shape {
    /// Radius of a sphere about the origin that holds the solid.
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Shape::Sphere { radius } => radius,
            Shape::Capsule { half, radius } => half + radius,
            Shape::Cylinder { half, radius } => half.hypot(radius),
            Shape::Box { half } => Vector3::from(half).norm(),
        }
    }
}

/// An origin and three unit axes (the columns of `axes`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub origin: Point3<f64>,
    pub axes: Matrix3<f64>,
}

impl Pose {
    pub fn identity() -> Self {
        Self {
            origin: Point3::origin(),
            axes: Matrix3::identity(),
        }
    }

    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Self {
            origin: Point3::from(iso.translation.vector),
            axes: *iso.rotation.to_rotation_matrix().matrix(),
        }
    }

    /// A frame whose z axis runs from `a` to `b`, origin at their midpoint; x is chosen
    /// perpendicular to z, as close to `hint` as possible. Returns the frame and half the length.
    pub fn segment(a: &Point3<f64>, b: &Point3<f64>, hint: &Vector3<f64>) -> (Self, f64) {
        let d = b - a;
        let len = d.norm();
        let z = if len > 1e-12 { d / len } else { Vector3::z() };
        let mut x = hint - z * hint.dot(&z);
        if x.norm() < 1e-6 {
            let other = if z.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            x = other - z * other.dot(&z);
        }
        let x = x.normalize();
        let y = z.cross(&x);
        (
            Self {
                origin: Point3::from((a.coords + b.coords) * 0.5),
                axes: Matrix3::from_columns(&[x, y, z]),
            },
            0.5 * len,
        )
    }

    /// This frame moved by `iso` (this frame is given in iso's child frame).
    pub fn placed(&self, iso: &Isometry3<f64>) -> Self {
        Self {
            origin: iso * self.origin,
            axes: iso.rotation.to_rotation_matrix().matrix() * self.axes,
        }
    }

    /// The mirror image of this frame.
    pub fn reflected(&self, mirror: &Mirror) -> Self {
        let n = mirror.normal.into_inner();
        let householder = Matrix3::identity() - 2.0 * n * n.transpose();
        Self {
            origin: mirror.reflect_point(&self.origin),
            axes: householder * self.axes,
        }
    }

    /// A point given in this frame.
    pub fn point(&self, local: &Point3<f64>) -> Point3<f64> {
        self.origin + self.axes * local.coords
    }
}

/// One solid of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Primitive {
    pub shape: Shape,
    pub pose: Pose,
    pub material: Material,
    /// Drawn as seen directly (false for the robot's own head: the camera is inside it).
    pub direct: bool,
    /// Drawn in the mirror (if there is one and the solid is in front of it).
    pub reflected: bool,
}

impl Primitive {
    pub fn new(shape: Shape, pose: Pose, material: Material) -> Self {
        Self {
            shape,
            pose,
            material,
            direct: true,
            reflected: true,
        }
    }

    /// A capsule from `a` to `b` whose texture frame follows `frame` (a link's frame, with
    /// `a` and `b` given in it), so the texture moves rigidly with the link.
    pub fn link_capsule(
        frame: &Isometry3<f64>,
        a: Point3<f64>,
        b: Point3<f64>,
        radius: f64,
        material: Material,
    ) -> Self {
        let (local, half) = Pose::segment(&a, &b, &Vector3::x());
        let shape = if half < 1e-9 {
            Shape::Sphere { radius }
        } else {
            Shape::Capsule { half, radius }
        };
        Self::new(shape, local.placed(frame), material)
    }

    /// A box in a link's frame: centre `c` and half extents, axes those of the link.
    pub fn link_box(frame: &Isometry3<f64>, c: Point3<f64>, half: [f64; 3], m: Material) -> Self {
        let local = Pose {
            origin: c,
            axes: Matrix3::identity(),
        };
        Self::new(Shape::Box { half }, local.placed(frame), m)
    }

    /// Only seen in the mirror.
    pub fn mirror_only(mut self) -> Self {
        self.direct = false;
        self
    }

    /// Never seen in the mirror.
    pub fn not_reflected(mut self) -> Self {
        self.reflected = false;
        self
    }

    pub fn bounding_radius(&self) -> f64 {
        self.shape.bounding_radius()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_frames_are_orthonormal_and_follow_the_link() {
        let a = Point3::new(0.1, 0.2, 0.3);
        let b = Point3::new(0.4, -0.1, 0.9);
        let (p, half) = Pose::segment(&a, &b, &Vector3::x());
        assert!((half - 0.5 * (b - a).norm()).abs() < 1e-12);
        assert!((p.axes.transpose() * p.axes - Matrix3::identity()).norm() < 1e-12);
        assert!((p.point(&Point3::new(0.0, 0.0, half)) - b).norm() < 1e-12);
        assert!(p.axes.determinant() > 0.0);
        let m = Mirror::ahead(1.0, 0.2, 1.0, 1.0, 1.0);
        let r = p.reflected(&m);
        assert!(r.axes.determinant() < 0.0);
        assert!((r.point(&Point3::new(0.0, 0.0, half)) - m.reflect_point(&b)).norm() < 1e-12);
        // Degenerate segments still give a frame.
        let (q, h) = Pose::segment(&a, &a, &Vector3::z());
        assert_eq!(h, 0.0);
        assert!((q.axes.transpose() * q.axes - Matrix3::identity()).norm() < 1e-12);
    }
}
