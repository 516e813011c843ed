//! Parameters of perception: the DIS flow (Kroeger et al. 2016, "Fast Optical Flow using Dense
//! Inverse Search") and the moving-pixel segmentation (Alg. 1 line 4, Sec. 2.3).

use super::error::PerceptionError;
use serde::{Deserialize, Serialize};

/// Dense-inverse-search flow parameters. Defaults are [`DisParams::fast`] (OpenCV's
/// `PRESET_FAST` without variational refinement).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DisParams {
    /// Finest pyramid level the patch search runs on (0 = full resolution); the flow is
    /// bilinearly upsampled from there. Default 2 (a quarter of 640x480: 160x120).
    pub finest_scale: usize,
    /// Coarsest level; `None`: OpenCV's rule, min(round(log2(max(w, h) / (4 patch))),
    /// floor(log2(min(w, h) / patch))) — 4 for 640x480 with 8 px patches. Default `None`.
    pub coarsest_scale: Option<usize>,
    /// Side of the square patches, px. Default 8.
    pub patch_size: usize,
    /// Distance between neighbouring patches, px (≤ `patch_size`: patches overlap or touch).
    /// Default 4.
    pub patch_stride: usize,
    /// Inverse-compositional Gauss-Newton iterations per patch and level (split between the
    /// forward and backward sweeps when propagating). Default 16.
    pub grad_descent_iters: usize,
    /// Zero-mean patch SSD: robust to brightness changes (flicker). Default true.
    pub mean_normalization: bool,
    /// Forward/backward sweeps that try the neighbouring patches' flows as starting points.
    /// Default true.
    pub spatial_propagation: bool,
    /// Stop a patch's iterations when the update is shorter than this, px. Default 0.01.
    pub min_update: f32,
}

impl Default for DisParams {
    fn default() -> Self {
        Self::fast()
    }
}

impl DisParams {
    /// OpenCV `PRESET_ULTRAFAST`: 8 px patches every 6 px, finest level 2, 16 iterations.
    pub fn ultrafast() -> Self {
        Self {
            patch_stride: 6,
            ..Self::fast()
        }
    }

    /// OpenCV `PRESET_FAST` (without its 5 variational-refinement iterations): 8 px patches
    /// every 4 px, finest level 2, 16 iterations.
    pub fn fast() -> Self {
        Self {
            finest_scale: 2,
            coarsest_scale: None,
            patch_size: 8,
            patch_stride: 4,
            grad_descent_iters: 16,
            mean_normalization: true,
            spatial_propagation: true,
            min_update: 0.01,
        }
    }

    /// OpenCV `PRESET_MEDIUM` (without refinement): 12 px patches every 8 px, finest level 1,
    /// 25 iterations.
    pub fn medium() -> Self {
        Self {
            finest_scale: 1,
            patch_size: 12,
            patch_stride: 8,
            grad_descent_iters: 25,
            ..Self::fast()
        }
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), PerceptionError> {
        let bad = |name, reason| Err(PerceptionError::InvalidParameter { name, reason });
        if !(2..=64).contains(&self.patch_size) {
            return bad("patch_size", "must be in 2..=64");
        }
        if self.patch_stride == 0 || self.patch_stride > self.patch_size {
            return bad("patch_stride", "must be in 1..=patch_size");
        }
        if self.grad_descent_iters == 0 {
            return bad("grad_descent_iters", "must be at least 1");
        }
        if self.finest_scale > 8 {
            return bad("finest_scale", "must be at most 8");
        }
        if matches!(self.coarsest_scale, Some(c) if c < self.finest_scale || c > 10) {
            return bad("coarsest_scale", "must be in finest_scale..=10");
        }
        if self.min_update.is_nan() || self.min_update < 0.0 {
            return bad("min_update", "must be a non-negative number");
        }
        Ok(())
    }

    /// The coarsest level used on a `width` x `height` image.
    pub fn coarsest_for(&self, width: usize, height: usize) -> usize {
        let c = self.coarsest_scale.unwrap_or_else(|| {
            let ps = self.patch_size as f64;
            let a = ((width.max(height) as f64 / (4.0 * ps)).log2() + 0.5).floor();
            let b = (width.min(height) as f64 / ps).log2().floor();
            a.min(b).max(0.0) as usize
        });
        c.max(self.finest_scale)
    }
}

/// Everything perception needs: frame size, flow, segmentation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionParams {
    /// Expected frame width, px. Default 640.
    pub width: u32,
    /// Expected frame height, px. Default 480.
    pub height: u32,
    pub dis: DisParams,
    /// A pixel moves when its flow is longer than this, px per frame. Default 1.0 (well above
    /// the flow noise on static textured background; an arm in the wave moves 3–15 px/frame).
    pub moving_threshold: f32,
    /// Blobs smaller than this, in pixels, are dropped. Default 200 (0.07 % of 640x480).
    pub min_blob_pixels: usize,
    /// 8-connected components (else 4-connected). Default true.
    pub eight_connected: bool,
}

impl Default for PerceptionParams {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            dis: DisParams::default(),
            moving_threshold: 1.0,
            min_blob_pixels: 200,
            eight_connected: true,
        }
    }
}

impl PerceptionParams {
    /// Checks the ranges and that the image is large enough for the flow's finest level.
    pub fn validate(&self) -> Result<(), PerceptionError> {
        self.dis.validate()?;
        if self.moving_threshold.is_nan() || self.moving_threshold < 0.0 {
            return Err(PerceptionError::InvalidParameter {
                name: "moving_threshold",
                reason: "must be a non-negative number",
            });
        }
        let s = 1usize << self.dis.finest_scale;
        if (self.width as usize) / s < self.dis.patch_size
            || (self.height as usize) / s < self.dis.patch_size
        {
            return Err(PerceptionError::TooSmall {
                width: self.width,
                height: self.height,
                patch_size: self.dis.patch_size,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_and_ranges() {
        assert_eq!(DisParams::default().coarsest_for(640, 480), 4);
        assert!(DisParams::ultrafast().validate().is_ok());
        assert!(DisParams::medium().validate().is_ok());
        let p = DisParams {
            patch_stride: 9,
            ..DisParams::fast()
        };
        assert!(matches!(
            p.validate(),
            Err(PerceptionError::InvalidParameter {
                name: "patch_stride",
                ..
            })
        ));
        let tiny = PerceptionParams {
            width: 20,
            height: 20,
            ..Default::default()
        };
        assert!(matches!(
            tiny.validate(),
            Err(PerceptionError::TooSmall { .. })
        ));
        assert!(PerceptionParams::default().validate().is_ok());
    }
}
