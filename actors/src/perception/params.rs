//! Parameters of perception: the DIS flow (Kroeger et al. 2016, "Fast Optical Flow using Dense
//! Inverse Search") and the moving-pixel segmentation (Alg. 1 line 4, Sec. 2.3).

use super::error::PerceptionError;
use serde::{Deserialize, Serialize};

/// Dense-inverse-search flow parameters. The defaults (documented per field) are tuned on the
/// simulator's frames to be faster than OpenCV's `PRESET_ULTRAFAST` at an endpoint error
/// below its `PRESET_FAST` (`cargo bench -p selfother-actors --bench perception`): sparser
/// patches than OpenCV's (every 6 px), few damped Gauss-Newton steps, and the variational
/// refinement on ([`VariationalParams::default`]). [`DisParams::ultrafast`],
/// [`DisParams::fast`] and [`DisParams::medium`] are OpenCV's presets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DisParams {
    /// Finest pyramid level the patch search runs on (0 = full resolution); the flow is
    /// bilinearly upsampled from there. Default 2 (a quarter of 640x480: 160x120).
    pub finest_scale: usize,
    /// Coarsest level; `None`: OpenCV's rule, min(round(log2(max(w, h) / (4 patch))),
    /// floor(log2(min(w, h) / patch))) — 4 for 640x480 with 8 px patches. Default `None`.
    pub coarsest_scale: Option<usize>,
    /// Side of the square patches, px. Default 8 (the size with constant-length loops).
    pub patch_size: usize,
    /// Distance between neighbouring patches, px (≤ `patch_size`: patches overlap or touch).
    /// Default 6 (OpenCV's presets: 4).
    pub patch_stride: usize,
    /// Inverse-compositional Gauss-Newton iterations per patch and level (split between the
    /// forward and backward sweeps when propagating). Default 6.
    pub grad_descent_iters: usize,
    /// Zero-mean patch SSD: robust to brightness changes (flicker). Default true.
    pub mean_normalization: bool,
    /// Forward/backward sweeps that try the neighbouring patches' flows as starting points.
    /// Default true.
    pub spatial_propagation: bool,
    /// Stop a patch's iterations when the update is shorter than this, px. Default 0.01.
    pub min_update: f32,
    /// The fraction of each Gauss-Newton update a patch takes. OpenCV's DIS takes 1/8: its
    /// 3x3 Sobel gradients, 8 times the derivative, enter both the Hessian and the residual
    /// term. Damped steps keep a patch near its (propagated, coarser-level) start unless the
    /// data pull consistently: less noise in the flow. Default 0.125.
    pub descent_step: f32,
    /// The variational refinement of each level's dense flow. Default: on, see
    /// [`VariationalParams::default`].
    pub refinement: VariationalParams,
}

impl Default for DisParams {
    fn default() -> Self {
        Self {
            finest_scale: 2,
            coarsest_scale: None,
            patch_size: 8,
            patch_stride: 6,
            grad_descent_iters: 6,
            mean_normalization: true,
            spatial_propagation: true,
            min_update: 0.01,
            descent_step: 0.125,
            refinement: VariationalParams::default(),
        }
    }
}

impl DisParams {
    /// The defaults without the variational refinement.
    pub fn unrefined() -> Self {
        Self {
            refinement: VariationalParams::off(),
            ..Self::default()
        }
    }

    /// OpenCV's `PRESET_ULTRAFAST` (as OpenCV 4.x/5.x set it): 8 px patches every 4 px,
    /// finest level 2, 12 iterations, no refinement.
    pub fn ultrafast() -> Self {
        Self {
            patch_stride: 4,
            grad_descent_iters: 12,
            refinement: VariationalParams::off(),
            ..Self::default()
        }
    }

    /// OpenCV's `PRESET_FAST`: 8 px patches every 4 px, finest level 2, 16 iterations, and
    /// OpenCV's refinement ([`VariationalParams::opencv`]).
    pub fn fast() -> Self {
        Self {
            patch_stride: 4,
            grad_descent_iters: 16,
            refinement: VariationalParams::opencv(),
            ..Self::default()
        }
    }

    /// OpenCV's `PRESET_MEDIUM`: 8 px patches every 3 px, finest level 1, 25 iterations, and
    /// OpenCV's refinement.
    pub fn medium() -> Self {
        Self {
            finest_scale: 1,
            patch_stride: 3,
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
        if !(self.descent_step > 0.0 && self.descent_step <= 1.0) {
            return bad("descent_step", "must be in (0, 1]");
        }
        self.refinement.validate()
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

/// Variational refinement of each level's dense flow (Kroeger et al. 2016, Sec. 2.3; OpenCV's
/// `VariationalRefinement`): see [`super::variational`]. The defaults are tuned with the DIS
/// defaults on the simulator's frames (a weaker smoothness α = 12 than OpenCV's 20 keeps the
/// hand's fast flow, over-relaxation ω = 1.9 converges in 3 sweeps, one pre-smoothing pass
/// removes a bias); [`VariationalParams::opencv`] are OpenCV's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VariationalParams {
    /// Fixed-point iterations per pyramid level (0: no refinement). Default 5.
    pub iterations: usize,
    /// Red-black SOR sweeps per fixed-point iteration. Default 3 (OpenCV: 5).
    pub sor_iterations: usize,
    /// SOR relaxation factor, in (0, 2). Default 1.9 (OpenCV: 1.6).
    pub omega: f32,
    /// Weight of the smoothness term. Default 12 (OpenCV: 20).
    pub alpha: f32,
    /// Weight of the brightness-constancy term. Default 5.
    pub delta: f32,
    /// Weight of the gradient-constancy term. Default 10.
    pub gamma: f32,
    /// The robust penalty's ε in Ψ(s²) = sqrt(s² + ε²). Default 0.001 (OpenCV's DIS: 0.01).
    pub epsilon: f32,
    /// The data terms' normalisation ζ: each constraint is divided by |its gradient|² + ζ²,
    /// grey levels per px. Default 0.1.
    pub zeta: f32,
    /// The coarsest pyramid level refined (coarser ones are not). Default 3 (for 640x480,
    /// levels 2 and 3; OpenCV refines every level).
    pub coarsest_level: usize,
    /// Passes of the 3x3 binomial filter over both images before the refinement (each adds a
    /// variance of 1/2 px² per axis). Bilinear warping and derivative stencils under-read
    /// content near the Nyquist frequency, which biases the linearised data terms (a 4.5 px
    /// wave's fixed point is off by 16 %); one pass also cuts the error of fast-moving pixels
    /// on the simulator's frames by a quarter. Default 1 (OpenCV: 0).
    pub presmooth: usize,
}

impl Default for VariationalParams {
    fn default() -> Self {
        Self {
            iterations: 5,
            sor_iterations: 3,
            omega: 1.9,
            alpha: 12.0,
            delta: 5.0,
            gamma: 10.0,
            epsilon: 0.001,
            zeta: 0.1,
            coarsest_level: 3,
            presmooth: 1,
        }
    }
}

impl VariationalParams {
    /// No refinement.
    pub fn off() -> Self {
        Self {
            iterations: 0,
            ..Self::default()
        }
    }

    /// OpenCV's DIS refinement: 5 fixed-point iterations of 5 SOR sweeps (ω = 1.6), α = 20,
    /// δ = 5, γ = 10, ε = 0.01, ζ = 0.1, every level.
    pub fn opencv() -> Self {
        Self {
            iterations: 5,
            sor_iterations: 5,
            omega: 1.6,
            alpha: 20.0,
            delta: 5.0,
            gamma: 10.0,
            epsilon: 0.01,
            zeta: 0.1,
            coarsest_level: 10,
            presmooth: 0,
        }
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), PerceptionError> {
        let bad = |name, reason| Err(PerceptionError::InvalidParameter { name, reason });
        let weight = |v: f32| v.is_finite() && v >= 0.0;
        if self.iterations > 100 {
            return bad("refinement.iterations", "must be at most 100");
        }
        if self.sor_iterations == 0 || self.sor_iterations > 100 {
            return bad("refinement.sor_iterations", "must be in 1..=100");
        }
        if !(self.omega > 0.0 && self.omega < 2.0) {
            return bad("refinement.omega", "must be in (0, 2)");
        }
        if !(weight(self.alpha) && weight(self.delta) && weight(self.gamma)) {
            return bad(
                "refinement.alpha/delta/gamma",
                "must be non-negative numbers",
            );
        }
        if !(self.epsilon.is_finite() && self.epsilon > 0.0) {
            return bad("refinement.epsilon", "must be a positive number");
        }
        if !(self.zeta.is_finite() && self.zeta > 0.0) {
            return bad("refinement.zeta", "must be a positive number");
        }
        if self.presmooth > 16 {
            return bad("refinement.presmooth", "must be at most 16");
        }
        Ok(())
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
    /// A pixel moves when its flow is longer than this, px per frame (and its brightness
    /// changed, `change_threshold`). Default 0.5: the hand seen in a mirror 1–1.4 m away moves
    /// only 0.5–3 px/frame at the start and end of a stroke; the change gate, not this
    /// threshold, keeps static texture out.
    pub moving_threshold: f32,
    /// Blobs smaller than this, in pixels, are dropped. Default 100 (0.03 % of 640x480: the
    /// moving part of the mirrored forearm and hand is 150–3000 px).
    pub min_blob_pixels: usize,
    /// 8-connected components (else 4-connected). Default true.
    pub eight_connected: bool,
    /// A pixel can only move where the image changed ([`super::change`]): the mean grey level
    /// of its cell at the flow's finest level, or of a neighbouring cell, must change by more
    /// than this between the frames (0–255 scale). Vetoes the flow DIS finds on repeating
    /// textures where nothing moves. Default 2.0; 0 turns the gate off.
    pub change_threshold: f32,
    /// Where DIS computes the flow: `changed` (default), around what changed; `frame`, on the
    /// whole frame, every frame. Without the change gate (`change_threshold = 0`) it is the
    /// whole frame.
    pub flow_region: FlowRegion,
    /// With `flow_region = "changed"`, the rectangle holding every changed cell is grown by
    /// this many cells of the flow's finest level on each side ([`super::region`]). Default 8
    /// (32 px).
    pub flow_margin: usize,
}

/// Where DIS computes the flow ([`PerceptionParams::flow_region`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlowRegion {
    /// On the rectangle around the cells whose brightness changed, grown by
    /// [`PerceptionParams::flow_margin`]; a frame where nothing changed has no flow.
    #[default]
    Changed,
    /// On the whole frame, every frame.
    Frame,
}

impl Default for PerceptionParams {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            dis: DisParams::default(),
            moving_threshold: 0.5,
            min_blob_pixels: 100,
            eight_connected: true,
            change_threshold: 2.0,
            flow_region: FlowRegion::Changed,
            flow_margin: 8,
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
        if !(self.change_threshold.is_finite() && self.change_threshold >= 0.0) {
            return Err(PerceptionError::InvalidParameter {
                name: "change_threshold",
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
        for p in [
            DisParams::default(),
            DisParams::unrefined(),
            DisParams::ultrafast(),
            DisParams::fast(),
            DisParams::medium(),
        ] {
            assert!(p.validate().is_ok(), "{p:?}");
        }
        assert!(DisParams::default().refinement.iterations > 0);
        assert_eq!(DisParams::unrefined().refinement.iterations, 0);
        let bad = VariationalParams {
            epsilon: 0.0,
            ..Default::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(PerceptionError::InvalidParameter {
                name: "refinement.epsilon",
                ..
            })
        ));
        let p = DisParams {
            patch_stride: 9,
            ..DisParams::default()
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
