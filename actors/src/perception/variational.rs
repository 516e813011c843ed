//! Variational refinement of a dense flow field, the last step of each pyramid level of DIS
//! (Kroeger, Timofte, Dai, Van Gool, ECCV 2016, Sec. 2.3: "variational refinement"; as
//! OpenCV's `VariationalRefinement`, itself after Brox, Bruhn, Papenberg, Weickert, ECCV 2004).
//!
//! With `I0` the template (the current frame), `I1` the searched image (the previous frame) and
//! `W = (u, v)` the input flow such that `I0(x) ≈ I1(x + W(x))`, the refined flow `F = W + dW`
//! minimises
//!
//! ```text
//! E(F) = Σ_x  δ Ψ(E_I) + γ Ψ(E_G) + α Ψ(E_S) + ζ² |F − W|² / 2,    Ψ(s²) = sqrt(s² + ε²)
//! E_I = (I_z + I_x du + I_y dv)² / (|∇I|² + ζ²)                      brightness constancy
//! E_G = (I_xz + I_xx du + I_xy dv)² / (I_xx² + I_xy² + ζ²)
//!     + (I_yz + I_xy du + I_yy dv)² / (I_xy² + I_yy² + ζ²)            gradient constancy
//! E_S = |∇F_u|² + |∇F_v|²                                              smoothness
//! ```
//!
//! linearised once about `W`: `I_z = I1(x + W) − I0`, the spatial derivatives those of the
//! average `(I0 + I1(x + W)) / 2`. Each of `iterations` fixed-point (lagged non-linearity)
//! iterations freezes the robust weights `Ψ'` at the current `F`, which leaves a sparse linear
//! system, solved approximately by `sor_iterations` red-black successive over-relaxation
//! sweeps started from the current `F`.
//!
//! This is OpenCV's discretisation (forward differences, one smoothness weight per pixel for
//! its right and lower edges, the small ζ² pull towards `W`), written for the flow `F` rather
//! than the increment `dW` (the same equations, fewer terms to assemble). Differences: the
//! spatial derivatives are true central differences (OpenCV's `Sobel(ksize = 1)` is twice that
//! against an unscaled `I_z`, so its linearised optimum lies half way to the data's); no
//! smoothness across the image border. Deterministic: fixed iteration counts, one thread, a
//! fixed order of operations.
//!
//! Layout: red-black sweeps need the pixels of one colour (`(row + column)` even: red) to be
//! independent of each other, so every field is split into a red and a black plane, each
//! `ceil(w / 2)` wide, padded by one zero element on every side: the four neighbours of a pixel
//! are shifted slices of the other colour's plane and the inner loops vectorise. The sweeps run
//! as a wavefront down the rows (sweep t lags sweep t − 1 by two rows), which visits the rows
//! in an order that gives exactly the result of whole sweeps, with a working set of a few rows.

use super::error::PerceptionError;
use super::params::VariationalParams;
use super::plane::{bilinear, Plane};

/// A field split by colour: `[red, black]`, each `(h + 2)` padded rows of `half + 2`.
type Split = [Vec<f32>; 2];

/// The refinement's buffers (reused: no allocation once sized for the largest level).
#[derive(Debug, Clone, Default)]
pub struct VariationalRefinement {
    w: usize,
    h: usize,
    /// Elements per colour row (`ceil(w / 2)`) and the padded row length (`half + 2`).
    half: usize,
    stride: usize,
    /// Natural-layout scratch: warped I1, the average image, then the derivatives I_x, I_y,
    /// I_z, I_xz, I_yz, I_xx, I_xy, I_yy.
    warped: Vec<f32>,
    avg: Vec<f32>,
    /// The pre-smoothed images and the smoothing's scratch row.
    s0: Plane,
    s1: Plane,
    tmp: Vec<f32>,
    /// The warp's per-row scratch: cell index and fractions.
    widx: Vec<u32>,
    wfx: Vec<f32>,
    wfy: Vec<f32>,
    nat: [Vec<f32>; 8],
    /// The nine normalised data-term coefficients, natural layout, before the split.
    coef: [Vec<f32>; 9],
    /// Split: the nine coefficients (brightness x, y, z; x-gradient x, y, z; y-gradient x,
    /// y, z), with the `z` ones relative to `F` (they absorb the linearisation point `W`).
    c: [Split; 9],
    /// The input flow (for the ζ² term) and the refined flow F.
    wu: Split,
    wv: Split,
    fu: Split,
    fv: Split,
    /// Smoothness weights of the edge to the right neighbour and to the one below.
    sx: Split,
    sy: Split,
    /// The linear system of the current fixed-point iteration: 1 / A11, 1 / A22, A12, b.
    a11i: Split,
    a22i: Split,
    a12: Split,
    b1: Split,
    b2: Split,
}

impl VariationalRefinement {
    /// Refines the flow `(u, v)` (`i0(x) ≈ i1(x + (u, v))`, px) in place. `i0`, `i1`, `u` and
    /// `v` must have the same size. Zero iterations leave the flow as it is.
    pub fn refine(
        &mut self,
        params: &VariationalParams,
        i0: &Plane,
        i1: &Plane,
        u: &mut Plane,
        v: &mut Plane,
    ) -> Result<(), PerceptionError> {
        let size = (i0.width, i0.height);
        let ok = |p: &Plane| (p.width, p.height) == size && p.data.len() == size.0 * size.1;
        if !(ok(i0) && ok(i1) && ok(u) && ok(v)) {
            return Err(PerceptionError::InvalidParameter {
                name: "refinement input",
                reason: "images and flow planes must have the same size",
            });
        }
        params.validate()?;
        self.refine_unchecked(params, i0, i1, u, v);
        Ok(())
    }

    /// [`VariationalRefinement::refine`] without the checks (the caller guarantees them).
    /// (The AVX2 copy when the CPU has it: the same results, see [`simd`].)
    pub(crate) fn refine_unchecked(
        &mut self,
        params: &VariationalParams,
        i0: &Plane,
        i1: &Plane,
        u: &mut Plane,
        v: &mut Plane,
    ) {
        simd::dispatch(
            #[inline(always)]
            || self.refine_impl(params, i0, i1, u, v),
        );
    }

    #[inline(always)]
    fn refine_impl(
        &mut self,
        params: &VariationalParams,
        i0: &Plane,
        i1: &Plane,
        u: &mut Plane,
        v: &mut Plane,
    ) {
        if params.iterations == 0 || i0.width == 0 || i0.height == 0 {
            return;
        }
        self.prepare(params, i0, i1, u, v);
        let alpha2 = 0.5 * params.alpha;
        let eps2 = params.epsilon * params.epsilon;
        for _ in 0..params.iterations {
            self.smoothness_weights(alpha2, eps2);
            self.assemble(0, params, eps2);
            self.assemble(1, params, eps2);
            self.sor(params.sor_iterations, params.omega);
        }
        let (w, h, s) = (self.w, self.h, self.stride);
        for i in 0..h {
            let row = (i + 1) * s + 1;
            let (ur, vr) = (&mut u.data[i * w..][..w], &mut v.data[i * w..][..w]);
            for c in 0..2 {
                let p = (i + c) & 1;
                let n = real_count(w, p);
                interleave(&self.fu[c][row..row + n], &mut ur[p..], n);
                interleave(&self.fv[c][row..row + n], &mut vr[p..], n);
            }
        }
    }

    /// Sizes the buffers; warps `i1`; computes, normalises and splits the derivatives.
    #[inline(always)]
    fn prepare(
        &mut self,
        params: &VariationalParams,
        i0: &Plane,
        i1: &Plane,
        u: &Plane,
        v: &Plane,
    ) {
        let (w, h) = (i0.width, i0.height);
        self.w = w;
        self.h = h;
        self.half = w.div_ceil(2);
        self.stride = self.half + 2;
        let n = w * h;
        let split_len = (h + 2) * self.stride;
        for b in [&mut self.warped, &mut self.avg]
            .into_iter()
            .chain(&mut self.nat)
            .chain(&mut self.coef)
        {
            b.resize(n, 0.0);
        }
        for pair in self.c.iter_mut().chain([
            &mut self.wu,
            &mut self.wv,
            &mut self.fu,
            &mut self.fv,
            &mut self.sx,
            &mut self.sy,
            &mut self.a11i,
            &mut self.a22i,
            &mut self.a12,
            &mut self.b1,
            &mut self.b2,
        ]) {
            for b in pair.iter_mut() {
                b.resize(split_len, 0.0);
            }
        }
        // The padding is read as the neighbours beyond the border: it must be 0 (the rest is
        // written before it is read; the slot beyond an odd width by `deinterleave`).
        for pair in [&mut self.fu, &mut self.fv, &mut self.sx, &mut self.sy] {
            for b in pair.iter_mut() {
                zero_padding(b, h, self.stride);
            }
        }

        // Both images pre-smoothed: the interpolation in the warp (and any derivative
        // stencil) under-reads content near the Nyquist frequency, which biases the linearised
        // data terms.
        let (i0, i1) = if params.presmooth > 0 {
            for (src, dst) in [(i0, &mut self.s0), (i1, &mut self.s1)] {
                dst.resize(w, h);
                dst.data.copy_from_slice(&src.data);
                for _ in 0..params.presmooth {
                    binomial(dst, &mut self.tmp);
                }
            }
            (&self.s0, &self.s1)
        } else {
            (i0, i1)
        };
        // I1 warped by W (bilinear, clamped to the border), the average image and I_z.
        warp(
            i1,
            u,
            v,
            &mut self.warped,
            &mut self.widx,
            &mut self.wfx,
            &mut self.wfy,
        );
        let [gx, gy, gz, gzx, gzy, gxx, gxy, gyy] = &mut self.nat;
        for (((a, z), &b), &c) in self
            .avg
            .iter_mut()
            .zip(gz.iter_mut())
            .zip(&i0.data)
            .zip(&self.warped)
        {
            *a = 0.5 * (b + c);
            *z = c - b;
        }
        derivative_x(&self.avg, w, h, gx);
        derivative_y(&self.avg, w, h, gy);
        derivative_x(gz, w, h, gzx);
        derivative_y(gz, w, h, gzy);
        // The second derivatives are those of the first: I_xx = ∂x I_x, I_xy = ∂y I_x,
        // I_yy = ∂y I_y.
        derivative_x(gx, w, h, gxx);
        derivative_y(gx, w, h, gxy);
        derivative_y(gy, w, h, gyy);

        // The normalised coefficients; the `z` ones shifted to be relative to F instead of
        // dW: I_z + I_x du + I_y dv = (I_z − I_x u − I_y v) + I_x F_u + I_y F_v.
        let zeta2 = params.zeta * params.zeta;
        let [cix, ciy, ciz, cxx, cxy, cxz, cyx, cyy, cyz] = &mut self.coef;
        // Slices of length n: no bounds checks, no aliasing, the loop vectorises.
        let [cix, ciy, ciz, cxx, cxy, cxz, cyx, cyy, cyz] =
            [cix, ciy, ciz, cxx, cxy, cxz, cyx, cyy, cyz].map(|c| &mut c[..n]);
        let [gx, gy, gz, gzx, gzy, gxx, gxy, gyy] =
            [gx, gy, gz, gzx, gzy, gxx, gxy, gyy].map(|c| &c[..n]);
        let (uu, vv) = (&u.data[..n], &v.data[..n]);
        for i in 0..n {
            let (wu, wv) = (uu[i], vv[i]);
            let (ix, iy) = (gx[i], gy[i]);
            let r1 = 1.0 / (ix * ix + iy * iy + zeta2).sqrt();
            cix[i] = ix * r1;
            ciy[i] = iy * r1;
            ciz[i] = (gz[i] - ix * wu - iy * wv) * r1;
            let (ixx, ixy, iyy) = (gxx[i], gxy[i], gyy[i]);
            let r2 = 1.0 / (ixx * ixx + ixy * ixy + zeta2).sqrt();
            cxx[i] = ixx * r2;
            cxy[i] = ixy * r2;
            cxz[i] = (gzx[i] - ixx * wu - ixy * wv) * r2;
            let r3 = 1.0 / (ixy * ixy + iyy * iyy + zeta2).sqrt();
            cyx[i] = ixy * r3;
            cyy[i] = iyy * r3;
            cyz[i] = (gzy[i] - ixy * wu - iyy * wv) * r3;
        }
        let (s, half) = (self.stride, self.half);
        for y in 0..h {
            let row = (y + 1) * s + 1;
            for c in 0..2 {
                let p = (y + c) & 1;
                for (dst, src) in self.c.iter_mut().zip(&self.coef) {
                    deinterleave(&src[y * w + p..(y + 1) * w], &mut dst[c][row..row + half]);
                }
                deinterleave(
                    &u.data[y * w + p..(y + 1) * w],
                    &mut self.wu[c][row..row + half],
                );
                deinterleave(
                    &v.data[y * w + p..(y + 1) * w],
                    &mut self.wv[c][row..row + half],
                );
            }
        }
        for c in 0..2 {
            for y in 0..h {
                let row = (y + 1) * s + 1;
                self.fu[c][row..row + half].copy_from_slice(&self.wu[c][row..row + half]);
                self.fv[c][row..row + half].copy_from_slice(&self.wv[c][row..row + half]);
            }
        }
    }

    /// Smoothness weights `α/2 Ψ'` of the current flow F (forward differences, none across the
    /// image border): `sx` for the edge to the right neighbour, `sy` to the one below.
    #[inline(always)]
    fn smoothness_weights(&mut self, alpha2: f32, eps2: f32) {
        let (w, h, s, half) = (self.w, self.h, self.stride, self.half);
        for c in 0..2 {
            let o = 1 - c;
            let (fu, fv, fu_o, fv_o) = (&self.fu[c], &self.fv[c], &self.fu[o], &self.fv[o]);
            for i in 0..h {
                let p = (i + c) & 1;
                let row = (i + 1) * s + 1;
                let right = (i + 1) * s + p + 1;
                let down = row + s;
                let (u0, v0) = (at(fu, row, half), at(fv, row, half));
                let (ur, vr) = (at(fu_o, right, half), at(fv_o, right, half));
                let (ud, vd) = (at(fu_o, down, half), at(fv_o, down, half));
                let sx = &mut self.sx[c][row..row + half];
                let sy = &mut self.sy[c][row..row + half];
                // Below the last row the flow repeats: no vertical difference there.
                let g = if i + 1 < h { 1.0 } else { 0.0 };
                for k in 0..half {
                    let (ux, vx) = (ur[k] - u0[k], vr[k] - v0[k]);
                    let (uy, vy) = ((ud[k] - u0[k]) * g, (vd[k] - v0[k]) * g);
                    let ws = alpha2 / (ux * ux + vx * vx + uy * uy + vy * vy + eps2).sqrt();
                    sx[k] = ws;
                    sy[k] = ws * g;
                }
                // The last column: no horizontal difference, no edge to the right.
                let n = real_count(w, p);
                if n > 0 && p + 2 * (n - 1) == w - 1 {
                    let k = n - 1;
                    let (uy, vy) = ((ud[k] - u0[k]) * g, (vd[k] - v0[k]) * g);
                    sx[k] = 0.0;
                    sy[k] = g * alpha2 / (uy * uy + vy * vy + eps2).sqrt();
                }
                // A slot beyond an odd width is no pixel.
                sx[n..].fill(0.0);
                sy[n..].fill(0.0);
            }
        }
    }

    /// The linear system of colour `c` for the current fixed-point iteration: the data terms
    /// at the current F and the smoothness weights of [`Self::smoothness_weights`].
    #[inline(always)]
    fn assemble(&mut self, c: usize, params: &VariationalParams, eps2: f32) {
        let (h, s, half) = (self.h, self.stride, self.half);
        let o = 1 - c;
        let delta2 = 0.5 * params.delta;
        let gamma2 = 0.5 * params.gamma;
        let zeta2 = params.zeta * params.zeta;
        let [ix, iy, iz, xx, xy, xz, yx, yy, yz] = &self.c;
        for i in 0..h {
            let p = (i + c) & 1;
            let r = (i + 1) * s + 1;
            let (l, up) = ((i + 1) * s + p, r - s);
            let (fu, fv) = (at(&self.fu[c], r, half), at(&self.fv[c], r, half));
            let (wu, wv) = (at(&self.wu[c], r, half), at(&self.wv[c], r, half));
            let (ix, iy, iz) = (
                at(&ix[c], r, half),
                at(&iy[c], r, half),
                at(&iz[c], r, half),
            );
            let (xx, xy, xz) = (
                at(&xx[c], r, half),
                at(&xy[c], r, half),
                at(&xz[c], r, half),
            );
            let (yx, yy, yz) = (
                at(&yx[c], r, half),
                at(&yy[c], r, half),
                at(&yz[c], r, half),
            );
            // Edge weights: right and below are this pixel's, left and above the neighbour's.
            let (s_r, s_d) = (at(&self.sx[c], r, half), at(&self.sy[c], r, half));
            let (s_l, s_u) = (at(&self.sx[o], l, half), at(&self.sy[o], up, half));
            let a11i = &mut self.a11i[c][r..r + half];
            let a22i = &mut self.a22i[c][r..r + half];
            let a12 = &mut self.a12[c][r..r + half];
            let b1 = &mut self.b1[c][r..r + half];
            let b2 = &mut self.b2[c][r..r + half];
            for k in 0..half {
                let (u, v) = (fu[k], fv[k]);
                // Brightness constancy.
                let ri = iz[k] + ix[k] * u + iy[k] * v;
                let wi = delta2 / (ri * ri + eps2).sqrt();
                // Gradient constancy (both components share one robust weight).
                let rx = xz[k] + xx[k] * u + xy[k] * v;
                let ry = yz[k] + yx[k] * u + yy[k] * v;
                let wg = gamma2 / (rx * rx + ry * ry + eps2).sqrt();
                let sw = s_r[k] + s_d[k] + s_l[k] + s_u[k] + zeta2;
                let m11 = wi * ix[k] * ix[k] + wg * (xx[k] * xx[k] + yx[k] * yx[k]);
                let m22 = wi * iy[k] * iy[k] + wg * (xy[k] * xy[k] + yy[k] * yy[k]);
                a11i[k] = 1.0 / (m11 + sw);
                a22i[k] = 1.0 / (m22 + sw);
                a12[k] = wi * ix[k] * iy[k] + wg * (xx[k] * xy[k] + yx[k] * yy[k]);
                b1[k] = zeta2 * wu[k] - wi * ix[k] * iz[k] - wg * (xx[k] * xz[k] + yx[k] * yz[k]);
                b2[k] = zeta2 * wv[k] - wi * iy[k] * iz[k] - wg * (xy[k] * xz[k] + yy[k] * yz[k]);
            }
        }
    }

    /// `sweeps` red-black SOR sweeps of the current system, as a wavefront: at step `j`,
    /// sweep `t` relaxes red row `j − 2t` then black row `j − 2t − 1`. Every row then sees
    /// its neighbours in the same state as in whole sweeps (red row r of sweep t needs black
    /// rows r − 1..=r + 1 of sweep t − 1, black row r − 1 of sweep t needs red rows r − 2..=r
    /// of sweep t), so the result is that of whole sweeps, exactly.
    #[inline(always)]
    fn sor(&mut self, sweeps: usize, omega: f32) {
        let h = self.h;
        for j in 0..h + 2 * sweeps {
            for t in 0..sweeps {
                if let Some(r) = j.checked_sub(2 * t).filter(|&r| r < h) {
                    self.sor_row(0, r, omega);
                }
                if let Some(r) = j.checked_sub(2 * t + 1).filter(|&r| r < h) {
                    self.sor_row(1, r, omega);
                }
            }
        }
    }

    /// Relaxes row `i` of colour `c` (its neighbours are all of the other colour).
    #[inline(always)]
    fn sor_row(&mut self, c: usize, i: usize, omega: f32) {
        let (s, half) = (self.stride, self.half);
        let o = 1 - c;
        let p = (i + c) & 1;
        let r = (i + 1) * s + 1;
        let (l, rt, up, dn) = ((i + 1) * s + p, (i + 1) * s + p + 1, r - s, r + s);
        let (fu_c, fu_o) = colours(&mut self.fu, c);
        let (fv_c, fv_o) = colours(&mut self.fv, c);
        let (u_l, u_r, u_u, u_d) = (
            at(fu_o, l, half),
            at(fu_o, rt, half),
            at(fu_o, up, half),
            at(fu_o, dn, half),
        );
        let (v_l, v_r, v_u, v_d) = (
            at(fv_o, l, half),
            at(fv_o, rt, half),
            at(fv_o, up, half),
            at(fv_o, dn, half),
        );
        let (s_r, s_d) = (at(&self.sx[c], r, half), at(&self.sy[c], r, half));
        let (s_l, s_u) = (at(&self.sx[o], l, half), at(&self.sy[o], up, half));
        let (a11i, a22i, a12) = (
            at(&self.a11i[c], r, half),
            at(&self.a22i[c], r, half),
            at(&self.a12[c], r, half),
        );
        let (b1, b2) = (at(&self.b1[c], r, half), at(&self.b2[c], r, half));
        let fu = &mut fu_c[r..r + half];
        let fv = &mut fv_c[r..r + half];
        for k in 0..half {
            let su = s_l[k] * u_l[k] + s_r[k] * u_r[k] + s_u[k] * u_u[k] + s_d[k] * u_d[k];
            let sv = s_l[k] * v_l[k] + s_r[k] * v_r[k] + s_u[k] * v_u[k] + s_d[k] * v_d[k];
            let u = fu[k] + omega * ((su + b1[k] - a12[k] * fv[k]) * a11i[k] - fu[k]);
            let v = fv[k] + omega * ((sv + b2[k] - a12[k] * u) * a22i[k] - fv[k]);
            fu[k] = u;
            fv[k] = v;
        }
    }
}

/// The `n` elements of `v` from `a`.
#[inline(always)]
fn at(v: &[f32], a: usize, n: usize) -> &[f32] {
    &v[a..a + n]
}

/// Colour `c`'s plane of a pair (mutable) and the other colour's.
#[inline(always)]
fn colours(pair: &mut Split, c: usize) -> (&mut [f32], &[f32]) {
    let (red, black) = pair.split_at_mut(1);
    if c == 0 {
        (&mut red[0], &black[0])
    } else {
        (&mut black[0], &red[0])
    }
}

/// The number of pixels of a colour row whose first pixel is at column `p` (0 or 1).
#[inline(always)]
fn real_count(w: usize, p: usize) -> usize {
    (w + 1 - p) / 2
}

/// One pass of the 3x3 binomial filter ([1 2 1] / 4 along x, then along y; the border
/// replicated), in place; `tmp` is scratch.
#[inline(always)]
fn binomial(p: &mut Plane, tmp: &mut Vec<f32>) {
    let (w, h) = (p.width, p.height);
    if w == 0 || h == 0 {
        return;
    }
    tmp.resize(2 * w, 0.0);
    let (prev, cur) = tmp.split_at_mut(w);
    if w > 1 {
        for row in p.data.chunks_exact_mut(w) {
            cur.copy_from_slice(row);
            row[0] = 0.25 * (3.0 * cur[0] + cur[1]);
            for x in 1..w - 1 {
                row[x] = 0.25 * (cur[x - 1] + 2.0 * cur[x] + cur[x + 1]);
            }
            row[w - 1] = 0.25 * (cur[w - 2] + 3.0 * cur[w - 1]);
        }
    }
    // Down the rows, keeping the previous row as it was before filtering.
    prev.copy_from_slice(&p.data[..w]);
    for y in 0..h {
        let (row, rest) = p.data[y * w..].split_at_mut(w);
        cur.copy_from_slice(row);
        let next: &[f32] = if y + 1 < h { &rest[..w] } else { cur };
        for x in 0..w {
            row[x] = 0.25 * (prev[x] + 2.0 * cur[x] + next[x]);
        }
        prev.copy_from_slice(cur);
    }
}

/// `dst[k] = src[2k]` where `2k < src.len()`, 0 beyond (the slot past an odd width).
#[inline(always)]
fn deinterleave(src: &[f32], dst: &mut [f32]) {
    let n = src.len().div_ceil(2).min(dst.len());
    let (head, tail) = dst.split_at_mut(n);
    let pairs = src.chunks_exact(2);
    let last = pairs.remainder().first().copied();
    let full = pairs.len().min(head.len());
    for (d, pair) in head[..full].iter_mut().zip(pairs) {
        *d = pair[0];
    }
    if let (Some(l), Some(d)) = (last, head.get_mut(full)) {
        *d = l;
    }
    tail.fill(0.0);
}

/// Zeroes the padding (first and last rows, first and last columns) of a split plane.
#[inline(always)]
fn zero_padding(b: &mut [f32], h: usize, stride: usize) {
    b[..stride].fill(0.0);
    b[(h + 1) * stride..(h + 2) * stride].fill(0.0);
    for row in b.chunks_exact_mut(stride).take(h + 1).skip(1) {
        row[0] = 0.0;
        row[stride - 1] = 0.0;
    }
}

/// `out = i1(x + u, y + v)`, bilinear, clamped to the border (a non-finite position reads
/// pixel (0, 0)). `idx`, `fx`, `fy` are scratch.
#[inline(always)]
fn warp(
    i1: &Plane,
    u: &Plane,
    v: &Plane,
    out: &mut [f32],
    idx: &mut Vec<u32>,
    fx: &mut Vec<f32>,
    fy: &mut Vec<f32>,
) {
    let (w, h) = (i1.width, i1.height);
    if w < 2 || h < 2 {
        for (i, o) in out.iter_mut().enumerate() {
            let (x, y) = ((i % w) as f32 + u.data[i], (i / w) as f32 + v.data[i]);
            let (x, y) = (
                x.max(0.0).min((w - 1) as f32),
                y.max(0.0).min((h - 1) as f32),
            );
            *o = bilinear(i1, x, y);
        }
        return;
    }
    let (xmax, ymax) = ((w - 1) as f32, (h - 1) as f32);
    let (xlast, ylast) = ((w - 2) as i32, (h - 2) as i32);
    idx.resize(w, 0);
    fx.resize(w, 0.0);
    fy.resize(w, 0.0);
    let data = &i1.data[..w * h];
    for y in 0..h {
        let (ur, vr) = (&u.data[y * w..][..w], &v.data[y * w..][..w]);
        // The cell of each sample (its last row and column folded into the one before, with
        // weight 1 on the far side: every sample then has a right and a lower neighbour).
        // Clamped first, so truncation is the floor (NaN clamps to 0).
        let (idx, fx, fy) = (&mut idx[..w], &mut fx[..w], &mut fy[..w]);
        for x in 0..w {
            let xs = (x as f32 + ur[x]).max(0.0).min(xmax);
            let ys = (y as f32 + vr[x]).max(0.0).min(ymax);
            let (x0, y0) = ((xs as i32).min(xlast), (ys as i32).min(ylast));
            fx[x] = xs - x0 as f32;
            fy[x] = ys - y0 as f32;
            idx[x] = (y0 as u32) * w as u32 + x0 as u32;
        }
        let o = &mut out[y * w..][..w];
        for x in 0..w {
            let q = &data[idx[x] as usize..][..w + 2];
            let top = q[0] + fx[x] * (q[1] - q[0]);
            let bot = q[w] + fx[x] * (q[w + 1] - q[w]);
            o[x] = top + fy[x] * (bot - top);
        }
    }
}

/// `dst[2k] = src[k]` for `k < n`.
#[inline(always)]
fn interleave(src: &[f32], dst: &mut [f32], n: usize) {
    for (d, s) in dst.iter_mut().step_by(2).zip(&src[..n]) {
        *d = *s;
    }
}

/// The derivative along x, fourth-order central differences (−1, 8, 0, −8, 1) / 12, the
/// border replicated. (The three-point difference reads 70 % of the slope of a 4.5 px wave,
/// which makes a linearised step overshoot by 40 %; this one reads 90 %.)
#[inline(always)]
fn derivative_x(src: &[f32], w: usize, h: usize, out: &mut [f32]) {
    let at = |r: &[f32], x: isize| r[x.clamp(0, w as isize - 1) as usize];
    for y in 0..h {
        let r = &src[y * w..][..w];
        let o = &mut out[y * w..][..w];
        let edge = |x: usize| {
            let x = x as isize;
            (8.0 * (at(r, x + 1) - at(r, x - 1)) - (at(r, x + 2) - at(r, x - 2))) * (1.0 / 12.0)
        };
        if w < 5 {
            for (x, v) in o.iter_mut().enumerate() {
                *v = edge(x);
            }
            continue;
        }
        for x in 2..w - 2 {
            o[x] = (8.0 * (r[x + 1] - r[x - 1]) - (r[x + 2] - r[x - 2])) * (1.0 / 12.0);
        }
        for x in [0, 1, w - 2, w - 1] {
            o[x] = edge(x);
        }
    }
}

/// The derivative along y, as [`derivative_x`].
#[inline(always)]
fn derivative_y(src: &[f32], w: usize, h: usize, out: &mut [f32]) {
    let row = |y: isize| &src[y.clamp(0, h as isize - 1) as usize * w..][..w];
    for y in 0..h {
        let yi = y as isize;
        let (a, b, c, d) = (row(yi - 2), row(yi - 1), row(yi + 1), row(yi + 2));
        let o = &mut out[y * w..][..w];
        for x in 0..w {
            o[x] = (8.0 * (c[x] - b[x]) - (d[x] - a[x])) * (1.0 / 12.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth texture (wavelengths 14–60 px), grey levels around 128.
    fn texture(x: f32, y: f32) -> f32 {
        128.0
            + 40.0 * (x / 7.0).sin() * (y / 9.0).cos()
            + 30.0 * ((x + 0.6 * y) / 11.0).sin()
            + 20.0 * ((0.3 * x - y) / 5.0).cos()
    }

    fn plane(w: usize, h: usize, f: impl Fn(f32, f32) -> f32) -> Plane {
        let mut p = Plane::default();
        p.resize(w, h);
        for y in 0..h {
            for x in 0..w {
                p.data[y * w + x] = f(x as f32, y as f32);
            }
        }
        p
    }

    /// Mean endpoint error and mean flow over the pixels at least `b` from the border.
    fn epe(
        u: &Plane,
        v: &Plane,
        truth: impl Fn(usize, usize) -> [f32; 2],
        b: usize,
    ) -> (f32, [f32; 2]) {
        let (mut e, mut m, mut n) = (0.0, [0.0; 2], 0.0);
        for y in b..u.height - b {
            for x in b..u.width - b {
                let i = y * u.width + x;
                let t = truth(x, y);
                e += (u.data[i] - t[0]).hypot(v.data[i] - t[1]);
                m[0] += u.data[i];
                m[1] += v.data[i];
                n += 1.0;
            }
        }
        (e / n, [m[0] / n, m[1] / n])
    }

    /// `i0` and `i1 = i0` moved by `t`: the flow with `i0(x) = i1(x + W)` is `W = t`.
    fn translated(w: usize, h: usize, t: [f32; 2]) -> (Plane, Plane) {
        (
            plane(w, h, texture),
            plane(w, h, |x, y| texture(x - t[0], y - t[1])),
        )
    }

    fn refine(params: &VariationalParams, i0: &Plane, i1: &Plane, u: &mut Plane, v: &mut Plane) {
        VariationalRefinement::default()
            .refine(params, i0, i1, u, v)
            .unwrap();
    }

    #[test]
    fn recovers_a_subpixel_translation_from_zero_flow() {
        let t = [0.35, -0.2];
        let (i0, i1) = translated(96, 72, t);
        let (mut u, mut v) = (plane(96, 72, |_, _| 0.0), plane(96, 72, |_, _| 0.0));
        let before = epe(&u, &v, |_, _| t, 4).0;
        refine(&VariationalParams::default(), &i0, &i1, &mut u, &mut v);
        let (after, m) = epe(&u, &v, |_, _| t, 4);
        // A sign error in a derivative (or in the right-hand side) moves the flow the wrong
        // way: the error would grow instead. (The strong smoothness of a flat flow, α / 2ε per
        // edge, slows the uniform mode down: 5 x 5 sweeps get 80 % of the way.)
        assert!(after < 0.25 * before, "{before} -> {after}, mean {m:?}");
        assert!(m[0] > 0.75 * t[0] && m[1] < 0.75 * t[1], "{m:?}");
    }

    #[test]
    fn each_data_term_alone_pulls_the_right_way() {
        let t = [-0.3, 0.25];
        let (i0, i1) = translated(96, 72, t);
        // A weaker smoothness term and more iterations, so that the data term decides (one
        // brightness constraint per pixel leaves the flow along the isophotes to the
        // smoothness term: it converges more slowly).
        for (name, delta, gamma) in [("brightness", 5.0, 0.0), ("gradient", 0.0, 10.0)] {
            let params = VariationalParams {
                delta,
                gamma,
                alpha: 2.0,
                iterations: 10,
                sor_iterations: 10,
                ..Default::default()
            };
            let (mut u, mut v) = (plane(96, 72, |_, _| 0.0), plane(96, 72, |_, _| 0.0));
            let before = epe(&u, &v, |_, _| t, 4).0;
            refine(&params, &i0, &i1, &mut u, &mut v);
            let (after, m) = epe(&u, &v, |_, _| t, 4);
            assert!(
                after < 0.05 * before,
                "{name}: EPE {before} -> {after}, mean {m:?}"
            );
            assert!(
                (m[0] - t[0]).abs() < 0.02 && (m[1] - t[1]).abs() < 0.02,
                "{name}: {m:?}"
            );
        }
    }

    #[test]
    fn the_exact_flow_stays_and_noise_is_smoothed() {
        let t = [1.4, -0.7];
        let (i0, i1) = translated(96, 72, t);
        let (mut u, mut v) = (plane(96, 72, |_, _| t[0]), plane(96, 72, |_, _| t[1]));
        refine(&VariationalParams::default(), &i0, &i1, &mut u, &mut v);
        let (e, _) = epe(&u, &v, |_, _| t, 4);
        assert!(e < 0.02, "exact flow moved: EPE {e}");

        // Deterministic noise of ±0.3 px on the true flow.
        let noise = |x: f32, y: f32, s: f32| {
            0.3 * ((x * 12.9898 + y * 78.233 + s).sin() * 43758.547).fract()
        };
        let mut u = plane(96, 72, |x, y| t[0] + noise(x, y, 0.0));
        let mut v = plane(96, 72, |x, y| t[1] + noise(x, y, 1.0));
        let before = epe(&u, &v, |_, _| t, 4).0;
        refine(&VariationalParams::default(), &i0, &i1, &mut u, &mut v);
        let after = epe(&u, &v, |_, _| t, 4).0;
        assert!(after < 0.3 * before, "noise {before} -> {after}");
    }

    /// The AVX2 copy and the baseline one give the same flow, bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_and_baseline_agree_bit_for_bit() {
        if !simd::avx2() {
            return;
        }
        for (w, h) in [(96, 72), (37, 21)] {
            let (i0, i1) = translated(w, h, [0.8, -0.3]);
            let u0 = plane(w, h, |x, y| 0.5 + 0.01 * x - 0.02 * y);
            let v0 = plane(w, h, |x, _| if x > 20.0 { -0.4 } else { 0.1 });
            let p = VariationalParams::default();
            let (mut ua, mut va, mut ub, mut vb) = (u0.clone(), v0.clone(), u0.clone(), v0.clone());
            VariationalRefinement::default().refine_impl(&p, &i0, &i1, &mut ua, &mut va);
            // SAFETY: AVX2 is present (checked above).
            unsafe {
                simd::with_avx2(
                    #[inline(always)]
                    || VariationalRefinement::default().refine_impl(&p, &i0, &i1, &mut ub, &mut vb),
                )
            };
            let bits = |p: &Plane| p.data.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_ne!(bits(&ua), bits(&u0));
            assert_eq!((bits(&ua), bits(&va)), (bits(&ub), bits(&vb)), "{w}x{h}");
        }
    }

    #[test]
    fn zero_iterations_and_bad_sizes() {
        let (i0, i1) = translated(20, 10, [0.5, 0.0]);
        let (mut u, mut v) = (plane(20, 10, |x, _| x), plane(20, 10, |_, y| y));
        let (u0, v0) = (u.clone(), v.clone());
        refine(&VariationalParams::off(), &i0, &i1, &mut u, &mut v);
        assert_eq!((&u, &v), (&u0, &v0));
        let mut small = plane(19, 10, |_, _| 0.0);
        let e = VariationalRefinement::default().refine(
            &VariationalParams::default(),
            &i0,
            &i1,
            &mut small,
            &mut v,
        );
        assert!(matches!(e, Err(PerceptionError::InvalidParameter { .. })));
        let bad = VariationalParams {
            omega: 2.0,
            ..Default::default()
        };
        let e = VariationalRefinement::default().refine(&bad, &i0, &i1, &mut u, &mut v);
        assert!(matches!(e, Err(PerceptionError::InvalidParameter { .. })));
    }

    #[test]
    fn binomial_smoothing_keeps_ramps_and_spreads_a_spike() {
        let mut ramp = plane(7, 5, |x, y| 2.0 * x - 3.0 * y);
        let orig = ramp.clone();
        let mut tmp = Vec::new();
        binomial(&mut ramp, &mut tmp);
        for y in 1..4 {
            for x in 1..6 {
                assert!((ramp.data[y * 7 + x] - orig.data[y * 7 + x]).abs() < 1e-5);
            }
        }
        let mut spike = plane(5, 5, |x, y| if (x, y) == (2.0, 2.0) { 16.0 } else { 0.0 });
        binomial(&mut spike, &mut tmp);
        let want = [1.0, 2.0, 1.0, 2.0, 4.0, 2.0, 1.0, 2.0, 1.0];
        for (k, &v) in want.iter().enumerate() {
            assert_eq!(spike.data[(1 + k / 3) * 5 + 1 + k % 3], v);
        }
        assert_eq!(spike.data.iter().sum::<f32>(), 16.0);
        // Degenerate sizes: no panic.
        for (w, h) in [(1, 4), (4, 1), (1, 1)] {
            let mut p = plane(w, h, |x, y| x + y);
            binomial(&mut p, &mut tmp);
        }
    }

    #[test]
    fn derivatives_are_exact_on_cubics_inside_and_replicated_at_borders() {
        let (w, h) = (9, 7);
        let p = plane(w, h, |x, y| {
            x * x * x - 2.0 * x * x + 3.0 * y * y * y + 5.0 * y
        });
        let mut gx = vec![0.0; w * h];
        let mut gy = vec![0.0; w * h];
        derivative_x(&p.data, w, h, &mut gx);
        derivative_y(&p.data, w, h, &mut gy);
        for y in 2..h - 2 {
            for x in 2..w - 2 {
                let (xf, yf) = (x as f32, y as f32);
                let i = y * w + x;
                assert!((gx[i] - (3.0 * xf * xf - 4.0 * xf)).abs() < 1e-3, "{x} {y}");
                assert!((gy[i] - (9.0 * yf * yf + 5.0)).abs() < 1e-3, "{x} {y}");
            }
        }
        // Replicated border: a ramp's derivative at x = 0 uses f(-1) = f(-2) = f(0).
        let ramp = plane(6, 1, |x, _| 12.0 * x);
        let mut g = vec![0.0; 6];
        derivative_x(&ramp.data, 6, 1, &mut g);
        assert_eq!(g, [6.0, 13.0, 12.0, 12.0, 13.0, 6.0]);
        // Narrow planes: no panic, the same stencil with clamped taps.
        derivative_x(&ramp.data[..3], 3, 1, &mut g[..3]);
        derivative_y(&ramp.data, 1, 6, &mut g);
        assert_eq!(g, [6.0, 13.0, 12.0, 12.0, 13.0, 6.0]);
    }

    /// The same discretisation in the natural layout, pixel by pixel, red then black.
    /// Calls `f(j, s)` for each 4-neighbour j of pixel i = (x, y) in a w x h image, with the
    /// smoothness weight s of the edge between them (`sx`: to the right, `sy`: below).
    fn neighbours(
        i: usize,
        (x, y): (usize, usize),
        (w, h): (usize, usize),
        (sx, sy): (&[f32], &[f32]),
        mut f: impl FnMut(usize, f32),
    ) {
        if x > 0 {
            f(i - 1, sx[i - 1]);
        }
        if x + 1 < w {
            f(i + 1, sx[i]);
        }
        if y > 0 {
            f(i - w, sy[i - w]);
        }
        if y + 1 < h {
            f(i + w, sy[i]);
        }
    }

    fn reference(p: &VariationalParams, i0: &Plane, i1: &Plane, u: &mut Plane, v: &mut Plane) {
        let (w, h) = (i0.width, i0.height);
        let (mut s0, mut s1, mut tmp) = (i0.clone(), i1.clone(), Vec::new());
        for _ in 0..p.presmooth {
            binomial(&mut s0, &mut tmp);
            binomial(&mut s1, &mut tmp);
        }
        let (i0, i1) = (&s0, &s1);
        let n = w * h;
        let warped: Vec<f32> = (0..n)
            .map(|i| bilinear(i1, (i % w) as f32 + u.data[i], (i / w) as f32 + v.data[i]))
            .collect();
        let avg: Vec<f32> = (0..n).map(|i| 0.5 * (i0.data[i] + warped[i])).collect();
        let iz: Vec<f32> = (0..n).map(|i| warped[i] - i0.data[i]).collect();
        let d = |src: &[f32], along_x: bool| {
            let mut o = vec![0.0; n];
            if along_x {
                derivative_x(src, w, h, &mut o);
            } else {
                derivative_y(src, w, h, &mut o);
            }
            o
        };
        let (ix, iy, izx, izy) = (d(&avg, true), d(&avg, false), d(&iz, true), d(&iz, false));
        let (ixx, ixy, iyy) = (d(&ix, true), d(&ix, false), d(&iy, false));
        let (z2, e2) = (p.zeta * p.zeta, p.epsilon * p.epsilon);
        let (w0, v0) = (u.data.clone(), v.data.clone());
        let (mut du, mut dv) = (vec![0.0f32; n], vec![0.0f32; n]);
        for _ in 0..p.iterations {
            let mut sx = vec![0.0f32; n];
            let mut sy = vec![0.0f32; n];
            for y in 0..h {
                for x in 0..w {
                    let i = y * w + x;
                    let (tu, tv) = (w0[i] + du[i], v0[i] + dv[i]);
                    let (mut ux, mut vx, mut uy, mut vy) = (0.0, 0.0, 0.0, 0.0);
                    if x + 1 < w {
                        ux = w0[i + 1] + du[i + 1] - tu;
                        vx = v0[i + 1] + dv[i + 1] - tv;
                    }
                    if y + 1 < h {
                        uy = w0[i + w] + du[i + w] - tu;
                        vy = v0[i + w] + dv[i + w] - tv;
                    }
                    let ws = 0.5 * p.alpha / (ux * ux + vx * vx + uy * uy + vy * vy + e2).sqrt();
                    sx[i] = if x + 1 < w { ws } else { 0.0 };
                    sy[i] = if y + 1 < h { ws } else { 0.0 };
                }
            }
            let mut a = vec![[0.0f32; 5]; n];
            for y in 0..h {
                for x in 0..w {
                    let i = y * w + x;
                    let r1 = 1.0 / (ix[i] * ix[i] + iy[i] * iy[i] + z2).sqrt();
                    let (nx, ny, nz) = (ix[i] * r1, iy[i] * r1, iz[i] * r1);
                    let r2 = 1.0 / (ixx[i] * ixx[i] + ixy[i] * ixy[i] + z2).sqrt();
                    let (xx, xy, xz) = (ixx[i] * r2, ixy[i] * r2, izx[i] * r2);
                    let r3 = 1.0 / (ixy[i] * ixy[i] + iyy[i] * iyy[i] + z2).sqrt();
                    let (yx, yy, yz) = (ixy[i] * r3, iyy[i] * r3, izy[i] * r3);
                    let ri = nz + nx * du[i] + ny * dv[i];
                    let wi = 0.5 * p.delta / (ri * ri + e2).sqrt();
                    let rx = xz + xx * du[i] + xy * dv[i];
                    let ry = yz + yx * du[i] + yy * dv[i];
                    let wg = 0.5 * p.gamma / (rx * rx + ry * ry + e2).sqrt();
                    let mut e = [
                        wi * nx * nx + wg * (xx * xx + yx * yx) + z2,
                        wi * nx * ny + wg * (xx * xy + yx * yy),
                        wi * ny * ny + wg * (xy * xy + yy * yy) + z2,
                        -wi * nx * nz - wg * (xx * xz + yx * yz),
                        -wi * ny * nz - wg * (xy * xz + yy * yz),
                    ];
                    neighbours(i, (x, y), (w, h), (&sx, &sy), |j, s| {
                        e[0] += s;
                        e[2] += s;
                        e[3] += s * (w0[j] - w0[i]);
                        e[4] += s * (v0[j] - v0[i]);
                    });
                    a[i] = e;
                }
            }
            for _ in 0..p.sor_iterations {
                for colour in 0..2 {
                    for y in 0..h {
                        for x in 0..w {
                            if (x + y) & 1 != colour {
                                continue;
                            }
                            let i = y * w + x;
                            let (mut su, mut sv) = (0.0, 0.0);
                            neighbours(i, (x, y), (w, h), (&sx, &sy), |j, s| {
                                su += s * du[j];
                                sv += s * dv[j];
                            });
                            let e = a[i];
                            du[i] += p.omega * ((su + e[3] - e[1] * dv[i]) / e[0] - du[i]);
                            dv[i] += p.omega * ((sv + e[4] - e[1] * du[i]) / e[2] - dv[i]);
                        }
                    }
                }
            }
        }
        for i in 0..n {
            u.data[i] = w0[i] + du[i];
            v.data[i] = v0[i] + dv[i];
        }
    }

    #[test]
    fn matches_the_natural_layout_reference_on_odd_and_even_sizes() {
        for (w, h) in [(23, 17), (24, 9), (1, 5), (6, 1), (2, 2)] {
            let (i0, i1) = translated(w, h, [0.6, -0.4]);
            // A flow with structure: a step and a ramp.
            let u0 = plane(w, h, |x, y| if x > 0.4 * w as f32 { 0.8 } else { 0.1 * y });
            let v0 = plane(w, h, |x, y| -0.05 * x + 0.02 * y);
            let params = VariationalParams {
                iterations: 3,
                sor_iterations: 4,
                ..Default::default()
            };
            let (mut u, mut v) = (u0.clone(), v0.clone());
            refine(&params, &i0, &i1, &mut u, &mut v);
            let (mut ur, mut vr) = (u0.clone(), v0.clone());
            reference(&params, &i0, &i1, &mut ur, &mut vr);
            let diff = u
                .data
                .iter()
                .zip(&ur.data)
                .chain(v.data.iter().zip(&vr.data))
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max);
            let moved = u
                .data
                .iter()
                .zip(&u0.data)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max);
            assert!(
                diff < 1e-4 && moved > 1e-2,
                "{w}x{h}: differs by {diff}, moved {moved}"
            );
        }
    }
}
