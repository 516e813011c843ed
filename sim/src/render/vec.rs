//! A small f32 3-vector and rigid frame for the inner loops (camera space, metres).

use crate::shape::Pose;
use nalgebra::{Isometry3, Vector3};
use std::ops::{Add, Mul, Neg, Sub};

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct V3 {
    pub x: f32,
    pub y: f32,
    pub z: f32,
}

impl V3 {
    #[inline]
    pub const fn new(x: f32, y: f32, z: f32) -> Self {
        Self { x, y, z }
    }

    #[inline]
    pub fn dot(self, o: V3) -> f32 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    #[inline]
    pub fn norm2(self) -> f32 {
        self.dot(self)
    }

    #[inline]
    pub fn normalized(self) -> V3 {
        let n = self.norm2().sqrt();
        if n > 0.0 {
            self * (1.0 / n)
        } else {
            self
        }
    }

    pub fn from_f64(v: &Vector3<f64>) -> Self {
        Self::new(v.x as f32, v.y as f32, v.z as f32)
    }

    pub fn array(self) -> [f32; 3] {
        [self.x, self.y, self.z]
    }
}

impl Add for V3 {
    type Output = V3;
    #[inline]
    fn add(self, o: V3) -> V3 {
        V3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl Sub for V3 {
    type Output = V3;
    #[inline]
    fn sub(self, o: V3) -> V3 {
        V3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl Mul<f32> for V3 {
    type Output = V3;
    #[inline]
    fn mul(self, s: f32) -> V3 {
        V3::new(self.x * s, self.y * s, self.z * s)
    }
}

impl Neg for V3 {
    type Output = V3;
    #[inline]
    fn neg(self) -> V3 {
        V3::new(-self.x, -self.y, -self.z)
    }
}

/// A solid's frame in camera space: origin and unit axes (possibly left-handed).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Frame32 {
    pub o: V3,
    pub ax: [V3; 3],
}

impl Frame32 {
    /// `pose` (world) as seen from a camera whose optical frame in the world is `camera`.
    pub fn in_camera(pose: &Pose, camera: &Isometry3<f64>) -> Self {
        let inv = camera.inverse();
        let r = inv.rotation.to_rotation_matrix();
        let o = inv * pose.origin;
        let ax = [0, 1, 2].map(|i| V3::from_f64(&(r * pose.axes.column(i).into_owned())));
        Self {
            o: V3::from_f64(&o.coords),
            ax,
        }
    }

    /// Camera-space point -> local coordinates.
    #[inline]
    pub fn to_local(&self, p: V3) -> [f32; 3] {
        let d = p - self.o;
        [d.dot(self.ax[0]), d.dot(self.ax[1]), d.dot(self.ax[2])]
    }

    /// Local coordinates -> camera-space point.
    #[inline]
    pub fn to_camera(&self, l: [f32; 3]) -> V3 {
        self.o + self.ax[0] * l[0] + self.ax[1] * l[1] + self.ax[2] * l[2]
    }
}
