//! Dense inverse search (Kroeger, Timofte, Dai, Van Gool, ECCV 2016): coarse-to-fine, per level
//! (1) inverse-compositional Gauss-Newton search of each patch's translation, with the
//! template's Hessian inverted once per patch, (2) spatial propagation by forward/backward
//! sweeps, (3) densification: each pixel's flow is the average of the flows of the patches
//! covering it, weighted by 1 / max(1, |photometric error|). The variational refinement of the
//! paper is left out.
//!
//! Convention (as `sim::flow`): the flow is given at the pixels of the *current* frame and is
//! (current position − previous position). Internally the current frame is the template (its
//! gradients and Hessians are computed once) and the previous frame is searched.

use super::params::DisParams;
use super::pyramid::{Plane, Pyramid};

/// Per-patch template statistics: Σgx, Σgy and the inverse of the (mean-normalised) Hessian.
#[derive(Debug, Clone, Copy, Default)]
struct PatchStats {
    sum_gx: f32,
    sum_gy: f32,
    ixx: f32,
    ixy: f32,
    iyy: f32,
}

/// A DIS flow engine with its buffers (reused: no allocation per frame once warmed up).
#[derive(Debug, Clone, Default)]
pub struct DisFlow {
    params: DisParams,
    /// Dense flow of each level (index = level), of the *backward* search (prev − cur).
    level_ux: Vec<Plane>,
    level_uy: Vec<Plane>,
    patch_u: Vec<[f32; 2]>,
    /// SSD of each patch at its current flow (after the forward sweep).
    patch_ssd: Vec<f32>,
    stats: Vec<PatchStats>,
    xs: Vec<usize>,
    ys: Vec<usize>,
    acc_x: Vec<f32>,
    acc_y: Vec<f32>,
    acc_w: Vec<f32>,
    scratch: Vec<f32>,
    cols: Vec<(usize, usize, f32)>,
    width: usize,
    height: usize,
    /// Output: flow of the current frame, px (current − previous).
    dx: Vec<f32>,
    dy: Vec<f32>,
}

impl DisFlow {
    /// An engine with `params` (assumed validated: see [`DisParams::validate`]).
    pub fn new(params: DisParams) -> Self {
        Self {
            params,
            ..Self::default()
        }
    }

    pub fn params(&self) -> &DisParams {
        &self.params
    }

    /// The number of pyramid levels needed for a `width` x `height` image, and the coarsest
    /// level (clamped so that every level used is at least one patch wide).
    pub fn levels_for(&self, width: usize, height: usize) -> (usize, usize) {
        let ps = self.params.patch_size;
        let mut c = self.params.coarsest_for(width, height);
        while c > self.params.finest_scale && ((width >> c) < ps || (height >> c) < ps) {
            c -= 1;
        }
        (c + 1, c)
    }

    /// Flow x component of the last [`DisFlow::compute`], row-major.
    pub fn dx(&self) -> &[f32] {
        &self.dx
    }

    /// Flow y component of the last [`DisFlow::compute`], row-major.
    pub fn dy(&self) -> &[f32] {
        &self.dy
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    /// Computes the flow from `prev` to `cur`. `cur` must have gradients for levels
    /// `finest_scale..levels`, both pyramids [`DisFlow::levels_for`] levels of the same size.
    pub fn compute(&mut self, cur: &Pyramid, prev: &Pyramid) {
        let (w0, h0) = (cur.levels[0].width, cur.levels[0].height);
        let (_, coarsest) = self.levels_for(w0, h0);
        let finest = self.params.finest_scale;
        self.level_ux.resize_with(coarsest + 1, Plane::default);
        self.level_uy.resize_with(coarsest + 1, Plane::default);
        let ps = self.params.patch_size;
        self.scratch.resize(ps * ps, 0.0);
        for l in (finest..=coarsest).rev() {
            self.level(cur, prev, l, l == coarsest);
        }
        self.upsample_output(w0, h0, finest);
    }

    /// One pyramid level: patch search then densification into `level_u*[l]`.
    fn level(&mut self, cur: &Pyramid, prev: &Pyramid, l: usize, coarsest: bool) {
        let p = self.params;
        let ps = p.patch_size;
        let (t, gx, gy, img) = (&cur.levels[l], &cur.gx[l], &cur.gy[l], &prev.levels[l]);
        let (w, h) = (t.width, t.height);
        grid(w, ps, p.patch_stride, &mut self.xs);
        grid(h, ps, p.patch_stride, &mut self.ys);
        let (nx, ny) = (self.xs.len(), self.ys.len());
        self.patch_u.resize(nx * ny, [0.0; 2]);
        self.patch_ssd.resize(nx * ny, 0.0);
        self.stats.resize(nx * ny, PatchStats::default());
        let n = (ps * ps) as f32;
        let half = ps as f32 * 0.5 - 0.5;

        // Initialisation from the coarser level (its flow doubled) and the template stats.
        for (j, &py) in self.ys.iter().enumerate() {
            for (i, &px) in self.xs.iter().enumerate() {
                let k = j * nx + i;
                self.patch_u[k] = if coarsest {
                    [0.0; 2]
                } else {
                    let (cx, cy) = (px as f32 + half, py as f32 + half);
                    let (sx, sy) = ((cx + 0.5) * 0.5 - 0.5, (cy + 0.5) * 0.5 - 0.5);
                    [
                        2.0 * bilinear(&self.level_ux[l + 1], sx, sy),
                        2.0 * bilinear(&self.level_uy[l + 1], sx, sy),
                    ]
                };
                self.stats[k] = patch_stats(gx, gy, px, py, ps, n, p.mean_normalization);
            }
        }

        // Search: a forward sweep (neighbours left and above as candidates), then backward.
        let (it1, it2) = if p.spatial_propagation {
            let a = p.grad_descent_iters.div_ceil(2);
            (a, p.grad_descent_iters - a)
        } else {
            (p.grad_descent_iters, 0)
        };
        let ctx = Ctx {
            t,
            gx,
            gy,
            img,
            ps,
            mean: p.mean_normalization,
            min_update2: p.min_update * p.min_update,
        };
        for k in 0..nx * ny {
            let (i, j) = (k % nx, k / nx);
            let mut cands = [self.patch_u[k]; 3];
            let mut nc = 1;
            if p.spatial_propagation {
                if i > 0 {
                    cands[nc] = self.patch_u[k - 1];
                    nc += 1;
                }
                if j > 0 {
                    cands[nc] = self.patch_u[k - nx];
                    nc += 1;
                }
            }
            (self.patch_u[k], self.patch_ssd[k]) = ctx.search(
                self.xs[i],
                self.ys[j],
                &cands[..nc],
                None,
                &self.stats[k],
                it1,
                &mut self.scratch,
            );
        }
        if p.spatial_propagation {
            for k in (0..nx * ny).rev() {
                let (i, j) = (k % nx, k / nx);
                let mut cands = [self.patch_u[k]; 3];
                let mut nc = 1;
                if i + 1 < nx {
                    cands[nc] = self.patch_u[k + 1];
                    nc += 1;
                }
                if j + 1 < ny {
                    cands[nc] = self.patch_u[k + nx];
                    nc += 1;
                }
                (self.patch_u[k], self.patch_ssd[k]) = ctx.search(
                    self.xs[i],
                    self.ys[j],
                    &cands[..nc],
                    Some(self.patch_ssd[k]),
                    &self.stats[k],
                    it2,
                    &mut self.scratch,
                );
            }
        }

        // Densification.
        self.acc_x.clear();
        self.acc_x.resize(w * h, 0.0);
        self.acc_y.clear();
        self.acc_y.resize(w * h, 0.0);
        self.acc_w.clear();
        self.acc_w.resize(w * h, 0.0);
        for (j, &py) in self.ys.iter().enumerate() {
            for (i, &px) in self.xs.iter().enumerate() {
                let u = self.patch_u[j * nx + i];
                warp_patch(img, px, py, ps, u, &mut self.scratch);
                let mut md = 0.0;
                if p.mean_normalization {
                    let mut s = 0.0;
                    for r in 0..ps {
                        let trow = &t.data[(py + r) * w + px..][..ps];
                        for (c, tv) in trow.iter().enumerate() {
                            s += self.scratch[r * ps + c] - tv;
                        }
                    }
                    md = s / n;
                }
                for r in 0..ps {
                    let o = (py + r) * w + px;
                    let trow = &t.data[o..o + ps];
                    let ax = &mut self.acc_x[o..o + ps];
                    let ay = &mut self.acc_y[o..o + ps];
                    let aw = &mut self.acc_w[o..o + ps];
                    for c in 0..ps {
                        let d = self.scratch[r * ps + c] - trow[c] - md;
                        let wt = 1.0 / d.abs().max(1.0);
                        ax[c] += wt * u[0];
                        ay[c] += wt * u[1];
                        aw[c] += wt;
                    }
                }
            }
        }
        let (ux, uy) = (&mut self.level_ux[l], &mut self.level_uy[l]);
        ux.resize(w, h);
        uy.resize(w, h);
        for q in 0..w * h {
            let wt = self.acc_w[q];
            // Every pixel is covered (the grid ends flush with the border).
            let inv = if wt > 0.0 { 1.0 / wt } else { 0.0 };
            ux.data[q] = self.acc_x[q] * inv;
            uy.data[q] = self.acc_y[q] * inv;
        }
    }

    /// Bilinear upsampling of level `finest`'s flow to `w0` x `h0`, scaled and negated into
    /// the (current − previous) convention.
    fn upsample_output(&mut self, w0: usize, h0: usize, finest: usize) {
        self.width = w0;
        self.height = h0;
        self.dx.resize(w0 * h0, 0.0);
        self.dy.resize(w0 * h0, 0.0);
        let (ux, uy) = (&self.level_ux[finest], &self.level_uy[finest]);
        let s = (1usize << finest) as f32;
        let inv = 1.0 / s;
        let (w, h) = (ux.width, ux.height);
        self.cols.clear();
        for x in 0..w0 {
            self.cols.push(axis((x as f32 + 0.5) * inv - 0.5, w));
        }
        for y in 0..h0 {
            let (y0, y1, fy) = axis((y as f32 + 0.5) * inv - 0.5, h);
            let (ax0, ax1) = (&ux.data[y0 * w..][..w], &ux.data[y1 * w..][..w]);
            let (ay0, ay1) = (&uy.data[y0 * w..][..w], &uy.data[y1 * w..][..w]);
            let ox = &mut self.dx[y * w0..][..w0];
            let oy = &mut self.dy[y * w0..][..w0];
            for (x, &(x0, x1, fx)) in self.cols.iter().enumerate() {
                let top = ax0[x0] + fx * (ax0[x1] - ax0[x0]);
                let bot = ax1[x0] + fx * (ax1[x1] - ax1[x0]);
                ox[x] = -s * (top + fy * (bot - top));
                let top = ay0[x0] + fx * (ay0[x1] - ay0[x0]);
                let bot = ay1[x0] + fx * (ay1[x1] - ay1[x0]);
                oy[x] = -s * (top + fy * (bot - top));
            }
        }
    }
}

/// The read-only inputs of one level's patch search.
struct Ctx<'a> {
    t: &'a Plane,
    gx: &'a Plane,
    gy: &'a Plane,
    img: &'a Plane,
    ps: usize,
    mean: bool,
    min_update2: f32,
}

impl Ctx<'_> {
    /// The (mean-normalised) SSD between the template patch at (px, py) and the searched
    /// image at (px, py) + u.
    fn ssd(&self, px: usize, py: usize, u: [f32; 2], scratch: &mut [f32]) -> f32 {
        let ps = self.ps;
        warp_patch(self.img, px, py, ps, u, scratch);
        let (mut s, mut s2) = (0.0f32, 0.0f32);
        for r in 0..ps {
            let trow = &self.t.data[(py + r) * self.t.width + px..][..ps];
            for (c, tv) in trow.iter().enumerate() {
                let d = scratch[r * ps + c] - tv;
                s += d;
                s2 += d * d;
            }
        }
        if self.mean {
            s2 - s * s / (ps * ps) as f32
        } else {
            s2
        }
    }

    /// Best of `cands` by SSD (`first_ssd`: the first one's, if known), refined by `iters`
    /// inverse-compositional Gauss-Newton steps; the refined flow is kept only if its SSD is
    /// not worse than the start's and it stayed within a patch size of it. Returns the flow
    /// and its SSD.
    #[allow(clippy::too_many_arguments)]
    fn search(
        &self,
        px: usize,
        py: usize,
        cands: &[[f32; 2]],
        first_ssd: Option<f32>,
        st: &PatchStats,
        iters: usize,
        scratch: &mut [f32],
    ) -> ([f32; 2], f32) {
        let mut best = cands[0];
        let mut best_ssd = match first_ssd {
            Some(e) => e,
            None => self.ssd(px, py, best, scratch),
        };
        for (k, &c) in cands.iter().enumerate().skip(1) {
            if cands[..k].contains(&c) {
                continue;
            }
            let e = self.ssd(px, py, c, scratch);
            if e < best_ssd {
                best = c;
                best_ssd = e;
            }
        }
        if iters == 0 {
            return (best, best_ssd);
        }
        let ps = self.ps;
        let n = (ps * ps) as f32;
        let w = self.t.width;
        let mut u = best;
        for _ in 0..iters {
            warp_patch(self.img, px, py, ps, u, scratch);
            let (mut sd, mut bx, mut by) = (0.0f32, 0.0f32, 0.0f32);
            for r in 0..ps {
                let o = (py + r) * w + px;
                let trow = &self.t.data[o..o + ps];
                let gxr = &self.gx.data[o..o + ps];
                let gyr = &self.gy.data[o..o + ps];
                let srow = &scratch[r * ps..][..ps];
                for c in 0..ps {
                    let d = srow[c] - trow[c];
                    sd += d;
                    bx += gxr[c] * d;
                    by += gyr[c] * d;
                }
            }
            if self.mean {
                let md = sd / n;
                bx -= st.sum_gx * md;
                by -= st.sum_gy * md;
            }
            let dux = st.ixx * bx + st.ixy * by;
            let duy = st.ixy * bx + st.iyy * by;
            u = [u[0] - dux, u[1] - duy];
            if dux * dux + duy * duy < self.min_update2 {
                break;
            }
        }
        let moved = (u[0] - best[0]).powi(2) + (u[1] - best[1]).powi(2);
        if moved.is_nan() || moved > (ps * ps) as f32 {
            return (best, best_ssd);
        }
        let e = self.ssd(px, py, u, scratch);
        if e <= best_ssd {
            (u, e)
        } else {
            (best, best_ssd)
        }
    }
}

/// Template statistics of the patch at (px, py): Σg and the inverse (mean-normalised)
/// Hessian, regularised so flat patches do not move.
fn patch_stats(
    gx: &Plane,
    gy: &Plane,
    px: usize,
    py: usize,
    ps: usize,
    n: f32,
    mean: bool,
) -> PatchStats {
    let w = gx.width;
    let (mut sx, mut sy, mut xx, mut xy, mut yy) = (0.0f32, 0.0f32, 0.0f32, 0.0f32, 0.0f32);
    for r in 0..ps {
        let o = (py + r) * w + px;
        for (&a, &b) in gx.data[o..o + ps].iter().zip(&gy.data[o..o + ps]) {
            sx += a;
            sy += b;
            xx += a * a;
            xy += a * b;
            yy += b * b;
        }
    }
    if mean {
        xx -= sx * sx / n;
        xy -= sx * sy / n;
        yy -= sy * sy / n;
    }
    // A small ridge (0.01 per pixel, i.e. gradients of 0.1 grey levels are noise).
    let reg = 0.01 * n;
    xx += reg;
    yy += reg;
    let det = xx * yy - xy * xy;
    let inv = if det > 0.0 { 1.0 / det } else { 0.0 };
    PatchStats {
        sum_gx: sx,
        sum_gy: sy,
        ixx: yy * inv,
        ixy: -xy * inv,
        iyy: xx * inv,
    }
}

/// Patch origins along an axis of `len` px: every `stride` px, the last flush with the end.
fn grid(len: usize, ps: usize, stride: usize, out: &mut Vec<usize>) {
    out.clear();
    let last = len - ps;
    let mut p = 0;
    while p < last {
        out.push(p);
        p += stride;
    }
    out.push(last);
}

/// Indices and weight of the linear interpolation at coordinate `v` on an axis of `len`.
#[inline]
fn axis(v: f32, len: usize) -> (usize, usize, f32) {
    let v = v.clamp(0.0, (len - 1) as f32);
    let i0 = v.floor() as usize;
    let i1 = (i0 + 1).min(len - 1);
    (i0, i1, v - i0 as f32)
}

/// Bilinear sample of `p` at (x, y), clamped to the border.
pub fn bilinear(p: &Plane, x: f32, y: f32) -> f32 {
    let (x0, x1, fx) = axis(x, p.width);
    let (y0, y1, fy) = axis(y, p.height);
    let w = p.width;
    let top = p.data[y0 * w + x0] + fx * (p.data[y0 * w + x1] - p.data[y0 * w + x0]);
    let bot = p.data[y1 * w + x0] + fx * (p.data[y1 * w + x1] - p.data[y1 * w + x0]);
    top + fy * (bot - top)
}

/// Samples the `ps` x `ps` patch of `img` at (px, py) + u bilinearly into `out` (row-major);
/// the fractional offset is the same for every pixel, so the inner loop has fixed weights.
fn warp_patch(img: &Plane, px: usize, py: usize, ps: usize, u: [f32; 2], out: &mut [f32]) {
    let (x, y) = (px as f32 + u[0], py as f32 + u[1]);
    let (fx0, fy0) = (x.floor(), y.floor());
    let (fx, fy) = (x - fx0, y - fy0);
    let (w00, w01, w10, w11) = (
        (1.0 - fx) * (1.0 - fy),
        fx * (1.0 - fy),
        (1.0 - fx) * fy,
        fx * fy,
    );
    let (ix, iy) = (fx0 as isize, fy0 as isize);
    let (w, h) = (img.width as isize, img.height as isize);
    if ix >= 0 && iy >= 0 && ix + (ps as isize) < w && iy + (ps as isize) < h {
        let (ix, iy, w) = (ix as usize, iy as usize, img.width);
        for r in 0..ps {
            let a = &img.data[(iy + r) * w + ix..][..ps + 1];
            let b = &img.data[(iy + r + 1) * w + ix..][..ps + 1];
            let o = &mut out[r * ps..][..ps];
            for c in 0..ps {
                o[c] = w00 * a[c] + w01 * a[c + 1] + w10 * b[c] + w11 * b[c + 1];
            }
        }
    } else if !(x.is_finite() && y.is_finite()) {
        out[..ps * ps].fill(0.0);
    } else {
        for r in 0..ps {
            let yy = iy + r as isize;
            for c in 0..ps {
                let xx = ix + c as isize;
                out[r * ps + c] = w00 * img.at_clamped(xx, yy)
                    + w01 * img.at_clamped(xx + 1, yy)
                    + w10 * img.at_clamped(xx, yy + 1)
                    + w11 * img.at_clamped(xx + 1, yy + 1);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_covers_the_axis() {
        let mut g = Vec::new();
        grid(160, 8, 6, &mut g);
        assert_eq!(g[0], 0);
        assert_eq!(*g.last().unwrap(), 152);
        assert!(g.windows(2).all(|p| p[1] > p[0] && p[1] - p[0] <= 6));
        grid(8, 8, 4, &mut g);
        assert_eq!(g, vec![0]);
    }

    #[test]
    fn warp_by_whole_pixels_shifts() {
        let mut p = Plane::default();
        p.resize(6, 6);
        for (i, v) in p.data.iter_mut().enumerate() {
            *v = i as f32;
        }
        let mut out = [0.0; 4];
        warp_patch(&p, 1, 1, 2, [1.0, 2.0], &mut out);
        assert_eq!(out, [20.0, 21.0, 26.0, 27.0]);
        warp_patch(&p, 1, 1, 2, [0.5, 0.0], &mut out);
        assert_eq!(out, [7.5, 8.5, 13.5, 14.5]);
        // Clamped at the border: x = -1 reads column 0.
        warp_patch(&p, 0, 0, 2, [-1.0, 0.0], &mut out);
        assert_eq!(out, [0.0, 0.0, 6.0, 6.0]);
        assert!((bilinear(&p, 0.5, 0.5) - 3.5).abs() < 1e-6);
    }
}
