//! The head camera: a pinhole at `xtion_rgb_optical_frame` (z forward, x right, y down).
//! TIAGo's Xtion RGB stream: 640x480, fx = fy ≈ 522.2, cx ≈ 320.5, cy ≈ 240.5 (TIAGO.md).

use nalgebra::{Isometry3, Point2, Point3};

/// Pinhole intrinsics and image size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

impl Default for Intrinsics {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            fx: 522.2,
            fy: 522.2,
            cx: 320.5,
            cy: 240.5,
        }
    }
}

/// A point seen by the camera: its pixel and its depth along the optical axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    pub pixel: Point2<f64>,
    pub depth: f64,
}

impl Intrinsics {
    /// Projects a point given in the optical frame; `None` behind the camera.
    pub fn project_optical(&self, p: &Point3<f64>) -> Option<Projection> {
        (p.z > 1e-9).then(|| Projection {
            pixel: Point2::new(self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy),
            depth: p.z,
        })
    }

    /// Projects a point given in the base frame, the camera at `camera` (optical frame in base).
    pub fn project(&self, camera: &Isometry3<f64>, p: &Point3<f64>) -> Option<Projection> {
        self.project_optical(&camera.inverse_transform_point(p))
    }

    /// Whether a pixel lies inside the image.
    pub fn contains(&self, pixel: &Point2<f64>) -> bool {
        pixel.x >= 0.0
            && pixel.y >= 0.0
            && pixel.x < f64::from(self.width)
            && pixel.y < f64::from(self.height)
    }

    /// The horizontal field of view, radians.
    pub fn horizontal_fov(&self) -> f64 {
        2.0 * (f64::from(self.width) / (2.0 * self.fx)).atan()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn principal_point_and_fov() {
        let k = Intrinsics::default();
        let p = k.project_optical(&Point3::new(0.0, 0.0, 2.0)).unwrap();
        assert_eq!(p.pixel, Point2::new(320.5, 240.5));
        assert_eq!(p.depth, 2.0);
        // TIAGO.md: horizontal FOV 63°.
        assert!((k.horizontal_fov().to_degrees() - 63.0).abs() < 0.5);
        assert!(k.project_optical(&Point3::new(0.0, 0.0, -1.0)).is_none());
        let right = k.project_optical(&Point3::new(0.1, 0.05, 1.0)).unwrap();
        assert!((right.pixel.x - (320.5 + 52.22)).abs() < 1e-9);
        assert!((right.pixel.y - (240.5 + 26.11)).abs() < 1e-9);
    }
}
