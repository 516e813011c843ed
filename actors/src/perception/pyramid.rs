//! Image pyramids for coarse-to-fine flow: level 0 is the grayscale frame, level k + 1 the
//! 2x2 box average of level k (OpenCV's `INTER_AREA` halving), with the spatial gradients of
//! the levels the patch search uses.

use super::error::PerceptionError;
use super::gray::to_gray_box;
use super::plane::Plane;
use super::region::Region;
use sim::image::Encoding;

/// A pyramid of `levels.len()` levels of a `width` x `height` frame; `gx`/`gy` hold gradients
/// for levels `>= grad_from` (empty planes below).
#[derive(Debug, Clone, Default)]
pub struct Pyramid {
    /// The frame's size (level 0's, even when level 0 itself is not built).
    pub width: usize,
    pub height: usize,
    pub levels: Vec<Plane>,
    pub gx: Vec<Plane>,
    pub gy: Vec<Plane>,
    /// Scratch of [`Pyramid::build_from_frame`].
    acc: Vec<u16>,
}

impl Pyramid {
    /// Builds `count` levels from the level-0 image already in `levels[0]` (which the caller
    /// fills), and gradients for levels `grad_from..count` when `with_gradients`.
    pub fn build(&mut self, count: usize, grad_from: usize, with_gradients: bool) {
        self.levels.resize_with(count.max(1), Plane::default);
        (self.width, self.height) = (self.levels[0].width, self.levels[0].height);
        self.finish(count, 1, grad_from, with_gradients);
    }

    /// Builds levels `first..count` (and the gradients of levels `first..count`) straight from
    /// a packed `rgb8`/`bgr8` frame: level `first` is the luma averaged over 2^first boxes
    /// (the same values as halving `first` times, rounded once), the coarser ones by halving.
    /// The finer levels, which a search starting at `first` never reads, are left empty.
    pub fn build_from_frame(
        &mut self,
        data: &[u8],
        width: u32,
        height: u32,
        encoding: Encoding,
        count: usize,
        first: usize,
    ) -> Result<(), PerceptionError> {
        let first = first.min(count.saturating_sub(1));
        self.levels.resize_with(count.max(1), Plane::default);
        to_gray_box(
            data,
            width,
            height,
            encoding,
            first,
            &mut self.levels[first],
            &mut self.acc,
        )?;
        (self.width, self.height) = (width as usize, height as usize);
        for l in &mut self.levels[..first] {
            l.resize(0, 0);
        }
        self.finish(count, first + 1, first, true);
        Ok(())
    }

    /// Writes into `out` the part of this pyramid under `region` (cells of level `first`),
    /// levels `first..` with their gradients: what [`Pyramid::build_from_frame`] would give
    /// for the cut-out frame, except that the gradients at its edges see across them. The
    /// region's edges must lie on cells of every level (aligned to the coarsest).
    pub fn crop_into(&self, region: &Region, first: usize, out: &mut Pyramid) {
        let count = self.levels.len();
        out.width = (region.x1 << first).min(self.width) - (region.x0 << first);
        out.height = (region.y1 << first).min(self.height) - (region.y0 << first);
        for planes in [&mut out.levels, &mut out.gx, &mut out.gy] {
            planes.resize_with(count, Plane::default);
        }
        for l in first..count {
            let r = region.coarser(l - first);
            let src = &self.levels[l];
            let (x1, y1) = (r.x1.min(src.width), r.y1.min(src.height));
            let (w, h) = (x1.saturating_sub(r.x0), y1.saturating_sub(r.y0));
            let (x0, y0) = (r.x0.min(x1), r.y0.min(y1));
            out.levels[l].crop_from(src, x0, y0, w, h);
            if self.gx[l].width == src.width {
                out.gx[l].crop_from(&self.gx[l], x0, y0, w, h);
                out.gy[l].crop_from(&self.gy[l], x0, y0, w, h);
            }
        }
        for l in 0..first {
            for planes in [&mut out.levels, &mut out.gx, &mut out.gy] {
                planes[l].resize(0, 0);
            }
        }
    }

    /// Halves into levels `from..count`, then the gradients of `grad_from..count`.
    fn finish(&mut self, count: usize, from: usize, grad_from: usize, with_gradients: bool) {
        self.gx.resize_with(count, Plane::default);
        self.gy.resize_with(count, Plane::default);
        for k in from..count {
            let (lo, hi) = self.levels.split_at_mut(k);
            hi[0].halve_from(&lo[k - 1]);
        }
        if with_gradients {
            for k in grad_from..count {
                Plane::gradients(&self.levels[k], &mut self.gx[k], &mut self.gy[k]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn building_from_the_frame_equals_halving_the_grey_image() {
        let (w, h) = (37u32, 22u32);
        let data: Vec<u8> = (0..w * h * 3)
            .map(|i| ((i * 29 + i * i / 7) % 256) as u8)
            .collect();
        let mut a = Pyramid::default();
        a.levels.resize_with(4, Plane::default);
        (a.levels[0].width, a.levels[0].height) = (w as usize, h as usize);
        super::super::gray::to_gray(&data, w, h, Encoding::Rgb8, &mut a.levels[0].data).unwrap();
        a.build(4, 2, true);
        let mut b = Pyramid::default();
        b.build_from_frame(&data, w, h, Encoding::Rgb8, 4, 2)
            .unwrap();
        assert_eq!((b.width, b.height), (37, 22));
        assert!(b.levels[0].data.is_empty() && b.levels[1].data.is_empty());
        for k in 2..4 {
            assert_eq!(
                (a.levels[k].width, a.levels[k].height),
                (b.levels[k].width, b.levels[k].height)
            );
            for (x, y) in a.levels[k]
                .data
                .iter()
                .zip(&b.levels[k].data)
                .chain(a.gx[k].data.iter().zip(&b.gx[k].data))
            {
                assert!((x - y).abs() < 1e-3, "level {k}: {x} vs {y}");
            }
        }
    }
}
