//! Single-channel f32 images and the sampling every stage of the flow shares: border-clamped
//! reads, bilinear interpolation, 2x2 box halving (OpenCV's `INTER_AREA` halving) and
//! central-difference gradients.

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

    /// Copies the `width` x `height` rectangle of `src` at (x0, y0) (which must lie inside it).
    pub fn crop_from(&mut self, src: &Plane, x0: usize, y0: usize, width: usize, height: usize) {
        self.resize(width, height);
        for (y, row) in self.data.chunks_exact_mut(width.max(1)).enumerate() {
            row.copy_from_slice(&src.data[(y0 + y) * src.width + x0..][..width]);
        }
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

/// Indices and weight of the linear interpolation at coordinate `v` on an axis of `len`.
#[inline(always)]
pub(crate) fn axis(v: f32, len: usize) -> (usize, usize, f32) {
    let v = v.clamp(0.0, (len - 1) as f32);
    let i0 = v.floor() as usize;
    let i1 = (i0 + 1).min(len - 1);
    (i0, i1, v - i0 as f32)
}

/// Bilinear sample of `p` at (x, y), clamped to the border.
#[inline(always)]
pub fn bilinear(p: &Plane, x: f32, y: f32) -> f32 {
    let (x0, x1, fx) = axis(x, p.width);
    let (y0, y1, fy) = axis(y, p.height);
    let w = p.width;
    let top = p.data[y0 * w + x0] + fx * (p.data[y0 * w + x1] - p.data[y0 * w + x0]);
    let bot = p.data[y1 * w + x0] + fx * (p.data[y1 * w + x1] - p.data[y1 * w + x0]);
    top + fy * (bot - top)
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
    fn bilinear_interpolates_and_clamps() {
        let mut p = Plane::default();
        p.resize(6, 6);
        for (i, v) in p.data.iter_mut().enumerate() {
            *v = i as f32;
        }
        assert!((bilinear(&p, 0.5, 0.5) - 3.5).abs() < 1e-6);
        assert_eq!(axis(-2.0, 6), (0, 1, 0.0));
        assert_eq!(axis(7.5, 6), (5, 5, 0.0));
    }
}
