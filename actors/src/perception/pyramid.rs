//! Image pyramids for coarse-to-fine flow: level 0 is the grayscale frame, level k + 1 the
//! 2x2 box average of level k (OpenCV's `INTER_AREA` halving), with the spatial gradients of
//! the levels the patch search uses.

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
        for y in 0..h {
            let ym = y.saturating_sub(1);
            let yp = (y + 1).min(h - 1);
            let sy = if yp - ym == 2 { 0.5 } else { 1.0 };
            for x in 0..w {
                let xm = x.saturating_sub(1);
                let xp = (x + 1).min(w - 1);
                let sx = if xp - xm == 2 { 0.5 } else { 1.0 };
                let i = y * w + x;
                gx.data[i] = sx * (src.data[y * w + xp] - src.data[y * w + xm]);
                gy.data[i] = sy * (src.data[yp * w + x] - src.data[ym * w + x]);
            }
        }
    }
}

/// A pyramid of `levels.len()` levels; `gx`/`gy` hold gradients for levels `>= grad_from`
/// (empty planes below).
#[derive(Debug, Clone, Default)]
pub struct Pyramid {
    pub levels: Vec<Plane>,
    pub gx: Vec<Plane>,
    pub gy: Vec<Plane>,
}

impl Pyramid {
    /// Builds `count` levels from the level-0 image already in `levels[0]` (which the caller
    /// fills), and gradients for levels `grad_from..count` when `with_gradients`.
    pub fn build(&mut self, count: usize, grad_from: usize, with_gradients: bool) {
        self.levels.resize_with(count, Plane::default);
        self.gx.resize_with(count, Plane::default);
        self.gy.resize_with(count, Plane::default);
        for k in 1..count {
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
}
