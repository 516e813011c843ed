//! Image pyramids for coarse-to-fine flow: level 0 is the grayscale frame, level k + 1 the
//! 2x2 box average of level k (OpenCV's `INTER_AREA` halving), with the spatial gradients of
//! the levels the patch search uses.

use super::error::PerceptionError;
use super::gray::to_gray_box;
use sim::image::Encoding;

/// A single-channel f32 image, row-major.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Plane {
    pub width: usize,
    pub height: usize,
    pub data: Vec<f32>,
}

impl Plane {
    /// Resizes to `width` x `height` (keeps the allocation; contents unspecified).
    pub fn resize(&mut self, width: usize, height: usize) {
        self.width = width;
        self.height = height;
        self.data.resize(width * height, 0.0);
    }

    /// The value at integer (x, y), clamped to the border.
    #[inline]
    pub fn at_clamped(&self, x: isize, y: isize) -> f32 {
        let x = x.clamp(0, self.width as isize - 1) as usize;
        let y = y.clamp(0, self.height as isize - 1) as usize;
        self.data[y * self.width + x]
    }

    /// Writes the 2x2 box average of `src` (odd last rows/columns dropped) into `self`.
    pub fn halve_from(&mut self, src: &Plane) {
        let (w, h) = (src.width / 2, src.height / 2);
        self.resize(w, h);
        for y in 0..h {
            let r0 = &src.data[2 * y * src.width..][..2 * w];
            let r1 = &src.data[(2 * y + 1) * src.width..][..2 * w];
            let out = &mut self.data[y * w..][..w];
            for (x, o) in out.iter_mut().enumerate() {
                *o = 0.25 * (r0[2 * x] + r0[2 * x + 1] + r1[2 * x] + r1[2 * x + 1]);
            }
        }
    }

    /// Writes the central-difference gradients of `src` into `gx`, `gy` (one-sided at the
    /// border), in intensity per pixel.
    pub fn gradients(src: &Plane, gx: &mut Plane, gy: &mut Plane) {
        let (w, h) = (src.width, src.height);
        gx.resize(w, h);
        gy.resize(w, h);
        if w == 0 || h == 0 {
            return;
        }
        for y in 0..h {
            let r = &src.data[y * w..][..w];
            let o = &mut gx.data[y * w..][..w];
            if w == 1 {
                o[0] = 0.0;
            } else {
                o[0] = r[1] - r[0];
                for x in 1..w - 1 {
                    o[x] = 0.5 * (r[x + 1] - r[x - 1]);
                }
                o[w - 1] = r[w - 1] - r[w - 2];
            }
            let (ym, yp) = (y.saturating_sub(1), (y + 1).min(h - 1));
            let sy = if yp - ym == 2 { 0.5 } else { 1.0 };
            let (a, b) = (&src.data[ym * w..][..w], &src.data[yp * w..][..w]);
            let o = &mut gy.data[y * w..][..w];
            for x in 0..w {
                o[x] = sy * (b[x] - a[x]);
            }
        }
    }
}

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
    fn halving_averages_and_gradients_are_central() {
        let mut p = Plane::default();
        p.resize(4, 2);
        p.data = vec![0.0, 2.0, 4.0, 6.0, 2.0, 4.0, 6.0, 8.0];
        let mut q = Plane::default();
        q.halve_from(&p);
        assert_eq!((q.width, q.height), (2, 1));
        assert_eq!(q.data, vec![2.0, 6.0]);
        let (mut gx, mut gy) = (Plane::default(), Plane::default());
        Plane::gradients(&p, &mut gx, &mut gy);
        assert_eq!(gx.data, vec![2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]);
        assert_eq!(gy.data, vec![2.0; 8]);
        assert_eq!(p.at_clamped(-3, 9), 2.0);
    }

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
