//! Dense inverse search (Kroeger, Timofte, Dai, Van Gool, ECCV 2016): coarse-to-fine, per level
//! (1) inverse-compositional Gauss-Newton search of each patch's translation, with the
//! template's Hessian inverted once per patch and each step damped by `descent_step` (as
//! OpenCV's, see [`DisParams::descent_step`]), (2) spatial propagation by forward/backward
//! sweeps, (3) densification: each pixel's flow is the average of the flows of the patches
//! covering it, weighted by 1 / max(1, |photometric error|), (4) the variational refinement
//! of that dense flow (Sec. 2.3, see [`super::variational`]) on the levels up to
//! `refinement.coarsest_level`, when its iterations are not 0. The finest level's flow is
//! upsampled bilinearly to the frame.
//!
//! Convention (as `sim::flow`): the flow is given at the pixels of the *current* frame and is
//! (current position − previous position). Internally the current frame is the template (its
//! gradients and Hessians are computed once) and the previous frame is searched.
//!
//! Speed: the patch kernels are compiled for 8 px patches with constant loop lengths (other
//! sizes take the same code with run-time lengths), warp and accumulate row by row with
//! per-column sums, and the whole search has an AVX2 copy ([`simd`]). Single-threaded
//! and deterministic.

use super::params::DisParams;
use super::plane::{axis, bilinear, Plane};
use super::pyramid::Pyramid;
use super::variational::VariationalRefinement;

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
    /// One output row of each component, before the expansion along x.
    row_x: Vec<f32>,
    row_y: Vec<f32>,
    refinement: VariationalRefinement,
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
    /// (The AVX2 copy when the CPU has it: the same results, see [`simd`].)
    pub fn compute(&mut self, cur: &Pyramid, prev: &Pyramid) {
        let (_, coarsest) = self.levels_for(cur.width, cur.height);
        self.compute_from(cur, prev, coarsest);
    }

    /// [`DisFlow::compute`] starting at level `coarsest` whatever the pyramids' size (a part
    /// of a frame is searched from the level the whole frame would start at; each of its
    /// levels must be at least a patch wide).
    pub fn compute_from(&mut self, cur: &Pyramid, prev: &Pyramid, coarsest: usize) {
        simd::dispatch(
            #[inline(always)]
            || self.compute_impl(cur, prev, coarsest),
        );
    }

    #[inline(always)]
    fn compute_impl(&mut self, cur: &Pyramid, prev: &Pyramid, coarsest: usize) {
        let (w0, h0) = (cur.width, cur.height);
        let finest = self.params.finest_scale;
        self.level_ux.resize_with(coarsest + 1, Plane::default);
        self.level_uy.resize_with(coarsest + 1, Plane::default);
        let ps = self.params.patch_size;
        self.scratch.resize(ps * ps, 0.0);
        for l in (finest..=coarsest).rev() {
            // OpenCV's (and every preset's) 8 px patches get loops of constant length.
            if ps == PS_FIXED {
                self.level::<PS_FIXED>(cur, prev, l, l == coarsest);
            } else {
                self.level::<0>(cur, prev, l, l == coarsest);
            }
        }
        self.upsample_output(w0, h0, finest);
    }

    /// One pyramid level: patch search, densification into `level_u*[l]`, refinement. `N`: the
    /// patch size if it is known at compile time, else 0.
    #[inline(always)]
    fn level<const N: usize>(&mut self, cur: &Pyramid, prev: &Pyramid, l: usize, coarsest: bool) {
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
            step: p.descent_step,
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
            (self.patch_u[k], self.patch_ssd[k]) = ctx.search::<N>(
                self.xs[i],
                self.ys[j],
                &cands[..nc],
                None,
                &self.stats[k],
                it1,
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
                (self.patch_u[k], self.patch_ssd[k]) = ctx.search::<N>(
                    self.xs[i],
                    self.ys[j],
                    &cands[..nc],
                    Some(self.patch_ssd[k]),
                    &self.stats[k],
                    it2,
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
                // The patch's photometric errors (kept: the weights need their mean first).
                let mut sd = 0.0;
                // Inlined: in the AVX2 copy too (out of line, it was baseline code).
                ctx.rows::<N>(
                    px,
                    py,
                    u,
                    #[inline(always)]
                    |r, warped, trow| {
                        let d = &mut self.scratch[r * ps..][..ps];
                        for c in 0..ps {
                            d[c] = warped[c] - trow[c];
                        }
                        sd += d.iter().sum::<f32>();
                    },
                );
                let md = if p.mean_normalization { sd / n } else { 0.0 };
                for r in 0..ps {
                    let o = (py + r) * w + px;
                    let d = &self.scratch[r * ps..][..ps];
                    let ax = &mut self.acc_x[o..o + ps];
                    let ay = &mut self.acc_y[o..o + ps];
                    let aw = &mut self.acc_w[o..o + ps];
                    for c in 0..ps {
                        let wt = 1.0 / (d[c] - md).abs().max(1.0);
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
        if l <= p.refinement.coarsest_level {
            self.refinement
                .refine_unchecked(&p.refinement, t, img, ux, uy);
        }
    }

    /// Bilinear upsampling of level `finest`'s flow to `w0` x `h0`, scaled and negated into
    /// the (current − previous) convention: each output row is the vertical interpolation of
    /// two source rows (into `row_x`, `row_y`), then expanded along x.
    #[inline(always)]
    fn upsample_output(&mut self, w0: usize, h0: usize, finest: usize) {
        self.width = w0;
        self.height = h0;
        self.dx.resize(w0 * h0, 0.0);
        self.dy.resize(w0 * h0, 0.0);
        let (ux, uy) = (&self.level_ux[finest], &self.level_uy[finest]);
        let s = 1usize << finest;
        let inv = 1.0 / s as f32;
        let (w, h) = (ux.width, ux.height);
        self.row_x.resize(w, 0.0);
        self.row_y.resize(w, 0.0);
        for y in 0..h0 {
            let (y0, y1, fy) = axis((y as f32 + 0.5) * inv - 0.5, h);
            for (src, row) in [(ux, &mut self.row_x), (uy, &mut self.row_y)] {
                let (a, b) = (&src.data[y0 * w..][..w], &src.data[y1 * w..][..w]);
                for ((r, &a), &b) in row.iter_mut().zip(a).zip(b) {
                    *r = -(s as f32) * (a + fy * (b - a));
                }
            }
            expand(&self.row_x, &mut self.dx[y * w0..][..w0], s);
            expand(&self.row_y, &mut self.dy[y * w0..][..w0], s);
        }
    }
}

/// Linear interpolation of `src` (one value per `s` output pixels, sample centres aligned as
/// in `cv::resize`) onto `out`, clamped at the ends.
#[inline(always)]
fn expand(src: &[f32], out: &mut [f32], s: usize) {
    let w = src.len();
    let inv = 1.0 / s as f32;
    let generic = |x: usize| {
        let (x0, x1, f) = axis((x as f32 + 0.5) * inv - 0.5, w);
        src[x0] + f * (src[x1] - src[x0])
    };
    if !(w >= 3 && out.len() >= w * s && matches!(s, 2 | 4 | 8)) {
        for (x, o) in out.iter_mut().enumerate() {
            *o = generic(x);
        }
        return;
    }
    match s {
        2 => expand_fixed::<2>(src, out),
        4 => expand_fixed::<4>(src, out),
        _ => expand_fixed::<8>(src, out),
    }
    // The first and last source intervals (clamped there), and any columns past w s.
    for x in (0..s).chain((w - 1) * s..out.len()) {
        out[x] = generic(x);
    }
}

/// The outputs `S..(w − 1) S` of [`expand`]: output `m S + j` mixes the same two neighbours
/// of `src[m]` with the same weight for every `m` (no per-pixel lookups).
#[inline(always)]
fn expand_fixed<const S: usize>(src: &[f32], out: &mut [f32]) {
    let w = src.len();
    // Output j of a block sits at m + d, d = (j + 0.5) / S − 0.5 in (−0.5, 0.5).
    let mut left = [false; S];
    let mut f = [0.0f32; S];
    for j in 0..S {
        let d = (j as f32 + 0.5) / S as f32 - 0.5;
        left[j] = d < 0.0;
        f[j] = if d < 0.0 { 1.0 + d } else { d };
    }
    for m in 1..w - 1 {
        let (a, b, c) = (src[m - 1], src[m], src[m + 1]);
        let o = &mut out[m * S..][..S];
        for j in 0..S {
            o[j] = if left[j] {
                a + f[j] * (b - a)
            } else {
                b + f[j] * (c - b)
            };
        }
    }
}

/// The patch size whose kernels are compiled with constant loop lengths.
const PS_FIXED: usize = 8;

/// The largest patch side (see [`DisParams::validate`]).
const PS_MAX: usize = 64;

/// The read-only inputs of one level's patch search.
struct Ctx<'a> {
    t: &'a Plane,
    gx: &'a Plane,
    gy: &'a Plane,
    img: &'a Plane,
    ps: usize,
    mean: bool,
    min_update2: f32,
    step: f32,
}

impl Ctx<'_> {
    /// The patch side: `N` when known at compile time.
    #[inline(always)]
    fn size<const N: usize>(&self) -> usize {
        if N > 0 {
            N
        } else {
            self.ps
        }
    }

    /// Calls `f(r, warped, template)` for each row `r` of the patch at (px, py): the searched
    /// image's row sampled bilinearly at (px, py) + u (clamped to the border), and the
    /// template's row. The fractional offset is the same for the whole patch, so the inner
    /// loop has fixed weights.
    #[inline(always)]
    fn rows<const N: usize>(
        &self,
        px: usize,
        py: usize,
        u: [f32; 2],
        mut f: impl FnMut(usize, &[f32], &[f32]),
    ) {
        let ps = self.size::<N>();
        let (img, w) = (self.img, self.t.width);
        let (x, y) = (px as f32 + u[0], py as f32 + u[1]);
        let mut row = [0.0f32; PS_MAX];
        if !(x.is_finite() && y.is_finite()) {
            for r in 0..ps {
                f(r, &row[..ps], &self.t.data[(py + r) * w + px..][..ps]);
            }
            return;
        }
        let (ix, iy) = (floor(x), floor(y));
        let (fx, fy) = (x - ix as f32, y - iy as f32);
        let (w00, w01, w10, w11) = (
            (1.0 - fx) * (1.0 - fy),
            fx * (1.0 - fy),
            (1.0 - fx) * fy,
            fx * fy,
        );
        let (iw, ih) = (img.width as isize, img.height as isize);
        let inside = ix >= 0 && iy >= 0 && ix + (ps as isize) < iw && iy + (ps as isize) < ih;
        for r in 0..ps {
            let out = &mut row[..ps];
            if inside {
                let o = (iy as usize + r) * img.width + ix as usize;
                let a = &img.data[o..][..ps + 1];
                let b = &img.data[o + img.width..][..ps + 1];
                for c in 0..ps {
                    out[c] = w00 * a[c] + w01 * a[c + 1] + w10 * b[c] + w11 * b[c + 1];
                }
            } else {
                let yy = iy + r as isize;
                for (c, o) in out.iter_mut().enumerate() {
                    let xx = ix + c as isize;
                    *o = w00 * img.at_clamped(xx, yy)
                        + w01 * img.at_clamped(xx + 1, yy)
                        + w10 * img.at_clamped(xx, yy + 1)
                        + w11 * img.at_clamped(xx + 1, yy + 1);
                }
            }
            f(r, &row[..ps], &self.t.data[(py + r) * w + px..][..ps]);
        }
    }

    /// The (mean-normalised) SSD between the template patch at (px, py) and the searched
    /// image at (px, py) + u.
    #[inline(always)]
    fn ssd<const N: usize>(&self, px: usize, py: usize, u: [f32; 2]) -> f32 {
        let ps = self.size::<N>();
        // Per-column sums (vectorisable), added up in column order at the end.
        let (mut s, mut s2) = ([0.0f32; PS_MAX], [0.0f32; PS_MAX]);
        self.rows::<N>(
            px,
            py,
            u,
            #[inline(always)]
            |_, warped, trow| {
                for c in 0..ps {
                    let d = warped[c] - trow[c];
                    s[c] += d;
                    s2[c] += d * d;
                }
            },
        );
        let (s, s2) = (sum(&s[..ps]), sum(&s2[..ps]));
        if self.mean {
            s2 - s * s / (ps * ps) as f32
        } else {
            s2
        }
    }

    /// Best of `cands` by SSD (`first_ssd`: the first one's, if known), refined by `iters`
    /// (damped) inverse-compositional Gauss-Newton steps; the refined flow is kept only if its
    /// SSD is not worse than the start's and it stayed within a patch size of it. Returns the
    /// flow and its SSD.
    #[inline(always)]
    fn search<const N: usize>(
        &self,
        px: usize,
        py: usize,
        cands: &[[f32; 2]],
        first_ssd: Option<f32>,
        st: &PatchStats,
        iters: usize,
    ) -> ([f32; 2], f32) {
        let mut best = cands[0];
        let mut best_ssd = match first_ssd {
            Some(e) => e,
            None => self.ssd::<N>(px, py, best),
        };
        for (k, &c) in cands.iter().enumerate().skip(1) {
            if cands[..k].contains(&c) {
                continue;
            }
            let e = self.ssd::<N>(px, py, c);
            if e < best_ssd {
                best = c;
                best_ssd = e;
            }
        }
        if iters == 0 {
            return (best, best_ssd);
        }
        let ps = self.size::<N>();
        let n = (ps * ps) as f32;
        let w = self.t.width;
        let mut u = best;
        for _ in 0..iters {
            let (mut sd, mut bx, mut by) = ([0.0f32; PS_MAX], [0.0f32; PS_MAX], [0.0f32; PS_MAX]);
            self.rows::<N>(
                px,
                py,
                u,
                #[inline(always)]
                |r, warped, trow| {
                    let o = (py + r) * w + px;
                    let (gxr, gyr) = (&self.gx.data[o..][..ps], &self.gy.data[o..][..ps]);
                    for c in 0..ps {
                        let d = warped[c] - trow[c];
                        sd[c] += d;
                        bx[c] += gxr[c] * d;
                        by[c] += gyr[c] * d;
                    }
                },
            );
            let (sd, mut bx, mut by) = (sum(&sd[..ps]), sum(&bx[..ps]), sum(&by[..ps]));
            if self.mean {
                let md = sd / n;
                bx -= st.sum_gx * md;
                by -= st.sum_gy * md;
            }
            let dux = self.step * (st.ixx * bx + st.ixy * by);
            let duy = self.step * (st.ixy * bx + st.iyy * by);
            u = [u[0] - dux, u[1] - duy];
            if dux * dux + duy * duy < self.min_update2 {
                break;
            }
        }
        let moved = (u[0] - best[0]).powi(2) + (u[1] - best[1]).powi(2);
        if moved.is_nan() || moved > (ps * ps) as f32 {
            return (best, best_ssd);
        }
        let e = self.ssd::<N>(px, py, u);
        if e <= best_ssd {
            (u, e)
        } else {
            (best, best_ssd)
        }
    }
}

/// Σ `v`, in order.
#[inline(always)]
fn sum(v: &[f32]) -> f32 {
    v.iter().fold(0.0, |a, &b| a + b)
}

/// ⌊x⌋ of a finite `x` (saturating far outside the image), without a libm call.
#[inline(always)]
fn floor(x: f32) -> isize {
    let i = x as isize;
    if (i as f32) > x {
        i - 1
    } else {
        i
    }
}

/// Template statistics of the patch at (px, py): Σg and the inverse (mean-normalised)
/// Hessian, regularised so flat patches do not move.
#[inline(always)]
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 copy and the baseline one give the same flow, bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_and_baseline_agree_bit_for_bit() {
        if !simd::avx2() {
            return;
        }
        let (w, h) = (200u32, 150u32);
        let frame = |t: f32| -> Vec<u8> {
            (0..w * h)
                .flat_map(|i| {
                    let (x, y) = ((i % w) as f32 - t, (i / w) as f32 + 0.4 * t);
                    let g = 128.0
                        + 60.0 * (x / 5.0).sin() * (y / 7.0).cos()
                        + 30.0 * ((x + y) / 11.0).sin();
                    [g as u8, (g * 0.9) as u8, (255.0 - g) as u8]
                })
                .collect()
        };
        let (mut a, mut b) = (Pyramid::default(), Pyramid::default());
        let enc = sim::image::Encoding::Rgb8;
        for params in [
            DisParams::default(),
            DisParams::ultrafast(),
            DisParams {
                patch_size: 7,
                ..DisParams::default()
            },
        ] {
            let mut base = DisFlow::new(params);
            let (levels, coarsest) = base.levels_for(w as usize, h as usize);
            a.build_from_frame(&frame(0.0), w, h, enc, levels, params.finest_scale)
                .unwrap();
            b.build_from_frame(&frame(2.3), w, h, enc, levels, params.finest_scale)
                .unwrap();
            let mut fast = base.clone();
            base.compute_impl(&b, &a, coarsest);
            // SAFETY: AVX2 is present (checked above).
            unsafe {
                simd::with_avx2(
                    #[inline(always)]
                    || fast.compute_impl(&b, &a, coarsest),
                )
            };
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert!(base.dx().iter().any(|&v| v.abs() > 1.0));
            assert_eq!(bits(base.dx()), bits(fast.dx()));
            assert_eq!(bits(base.dy()), bits(fast.dy()));
        }
    }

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
    fn expansion_is_the_clamped_linear_interpolation() {
        for (w, s, n) in [
            (10, 4, 40),
            (10, 4, 43),
            (7, 2, 14),
            (9, 8, 72),
            (5, 3, 15),
            (2, 4, 8),
            (6, 1, 6),
        ] {
            let src: Vec<f32> = (0..w)
                .map(|i| ((i * 7) % 5) as f32 - 0.3 * i as f32)
                .collect();
            let mut out = vec![f32::NAN; n];
            expand(&src, &mut out, s);
            for (x, &o) in out.iter().enumerate() {
                let v = (x as f32 + 0.5) / s as f32 - 0.5;
                let v = v.clamp(0.0, (w - 1) as f32);
                let (i0, f) = (v.floor() as usize, v - v.floor());
                let want = src[i0] + f * (src[(i0 + 1).min(w - 1)] - src[i0]);
                assert!((o - want).abs() < 1e-5, "w {w} s {s} x {x}: {o} vs {want}");
            }
        }
    }

    #[test]
    fn patch_rows_are_bilinear_and_clamped() {
        let mut p = Plane::default();
        p.resize(6, 6);
        for (i, v) in p.data.iter_mut().enumerate() {
            *v = i as f32;
        }
        let ctx = Ctx {
            t: &p,
            gx: &p,
            gy: &p,
            img: &p,
            ps: 2,
            mean: false,
            min_update2: 0.0,
            step: 1.0,
        };
        let rows = |px, py, u| {
            let mut out = Vec::new();
            ctx.rows::<0>(px, py, u, |_, warped, _| out.extend_from_slice(warped));
            out
        };
        assert_eq!(rows(1, 1, [1.0, 2.0]), [20.0, 21.0, 26.0, 27.0]);
        assert_eq!(rows(1, 1, [0.5, 0.0]), [7.5, 8.5, 13.5, 14.5]);
        // Clamped at the border: x = -1 reads column 0; y = -0.5 half row 0, half row 0.
        assert_eq!(rows(0, 0, [-1.0, 0.0]), [0.0, 0.0, 6.0, 6.0]);
        assert_eq!(rows(0, 0, [0.0, -0.5]), [0.0, 1.0, 3.0, 4.0]);
        // Far outside and non-finite: no panic.
        assert_eq!(rows(0, 0, [1e9, -1e9]), [5.0, 5.0, 5.0, 5.0]);
        assert_eq!(rows(0, 0, [f32::NAN, 0.0]), [0.0; 4]);
        assert_eq!(
            (floor(-0.5), floor(2.0), floor(2.7), floor(-3.0)),
            (-1, 2, 2, -3)
        );
        // Lane-wise sums: the same SSD for the constant and the run-time patch size.
        let big = Plane {
            width: 20,
            height: 20,
            data: (0..400).map(|i| ((i * 37) % 23) as f32).collect(),
        };
        let c = Ctx {
            t: &big,
            gx: &big,
            gy: &big,
            img: &big,
            ps: 8,
            mean: true,
            min_update2: 0.0,
            step: 1.0,
        };
        let (a, b) = (c.ssd::<8>(3, 4, [0.3, -1.2]), c.ssd::<0>(3, 4, [0.3, -1.2]));
        assert!(a > 0.0 && a.to_bits() == b.to_bits(), "{a} {b}");
    }
}
