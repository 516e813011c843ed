//! Drawing one solid into a frame: only the pixels of its screen rectangle, and on each row
//! only the u-interval its silhouette can cover, are ray cast; hits pass a z-test (and, for
//! solids that may lie behind the mirror's plane, a test against the glass), then are shaded.

use super::intersect::{Bounds, Frustum, Geom};
use super::shade::{shade, to_bytes};
use super::vec::{Frame32, V3};
use crate::camera::Intrinsics;
use crate::material::Material;

/// The intrinsics as f32, with pixel centres at integer coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera32 {
    pub width: usize,
    pub height: usize,
    pub fx: f32,
    pub fy: f32,
    pub cx: f32,
    pub cy: f32,
    /// The field of view, a pixel wider than the image on every side.
    pub frustum: Frustum,
}

impl Camera32 {
    pub fn new(k: &Intrinsics) -> Self {
        let (fx, fy, cx, cy) = (k.fx as f32, k.fy as f32, k.cx as f32, k.cy as f32);
        let (w, h) = (k.width as f32, k.height as f32);
        Self {
            width: k.width as usize,
            height: k.height as usize,
            fx,
            fy,
            cx,
            cy,
            frustum: Frustum::new(
                (-1.5 - cx) / fx,
                (w + 0.5 - cx) / fx,
                (-1.5 - cy) / fy,
                (h + 0.5 - cy) / fy,
            ),
        }
    }

    /// The ray through the centre of pixel (x, y).
    #[inline]
    pub fn ray(&self, x: usize, y: usize) -> V3 {
        V3::new(
            (x as f32 - self.cx) / self.fx,
            (y as f32 - self.cy) / self.fy,
            1.0,
        )
    }
}

/// An inclusive pixel rectangle; empty when x0 > x1 or y0 > y1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    pub x0: usize,
    pub x1: usize,
    pub y0: usize,
    pub y1: usize,
}

impl Rect {
    pub const EMPTY: Rect = Rect {
        x0: 1,
        x1: 0,
        y0: 1,
        y1: 0,
    };

    pub fn full(width: usize, height: usize) -> Self {
        Rect {
            x0: 0,
            x1: width.saturating_sub(1),
            y0: 0,
            y1: height.saturating_sub(1),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.x0 > self.x1 || self.y0 > self.y1
    }

    pub fn union(self, o: Rect) -> Rect {
        if self.is_empty() {
            return o;
        }
        if o.is_empty() {
            return self;
        }
        Rect {
            x0: self.x0.min(o.x0),
            x1: self.x1.max(o.x1),
            y0: self.y0.min(o.y0),
            y1: self.y1.max(o.y1),
        }
    }

    pub fn intersect(self, o: Rect) -> Rect {
        let r = Rect {
            x0: self.x0.max(o.x0),
            x1: self.x1.min(o.x1),
            y0: self.y0.max(o.y0),
            y1: self.y1.min(o.y1),
        };
        if r.is_empty() {
            Rect::EMPTY
        } else {
            r
        }
    }
}

/// Pixel range [ceil(c + f·lo) − 1, floor(c + f·hi) + 1] clipped to [0, n−1]; `None` if empty.
#[inline]
fn pixels(lo: f32, hi: f32, f: f32, c: f32, n: usize) -> Option<(usize, usize)> {
    let a = ((c + f * lo).ceil() - 1.0).max(0.0);
    let b = ((c + f * hi).floor() + 1.0).min(n as f32 - 1.0);
    // NaN compares false: no pixels.
    (a <= b).then_some((a as usize, b as usize))
}

/// One solid in one view (directly or in the mirror), ready to draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prepared {
    /// `None`: not drawn (the camera is inside it, or it is not in this view).
    pub geom: Option<Geom>,
    /// Its frame in camera space (also kept for solids not drawn: optical flow needs it).
    pub frame: Frame32,
    pub material: Material,
    /// Unit directions to the key and fill lights in this view's camera space.
    pub lights: [V3; 2],
    pub tint: [f32; 3],
    /// Written to the id buffer (0: static scenery).
    pub id: u16,
    /// Reject hits behind the mirror's glass.
    pub check_glass: bool,
    /// Seen in the mirror: drawn only where the glass is.
    pub in_mirror: bool,
}

impl Prepared {
    /// The pixels the solid can cover.
    pub fn rect(&self, cam: &Camera32) -> Rect {
        let Some(g) = &self.geom else {
            return Rect::EMPTY;
        };
        match g.bounds(&cam.frustum) {
            Bounds::Hidden => Rect::EMPTY,
            Bounds::Anywhere => Rect::full(cam.width, cam.height),
            Bounds::Within([u0, u1, v0, v1]) => {
                match (
                    pixels(u0, u1, cam.fx, cam.cx, cam.width),
                    pixels(v0, v1, cam.fy, cam.cy, cam.height),
                ) {
                    (Some((x0, x1)), Some((y0, y1))) => Rect { x0, x1, y0, y1 },
                    _ => Rect::EMPTY,
                }
            }
        }
    }
}

/// The buffers a solid is drawn into.
pub struct Target<'a> {
    /// 3 bytes per pixel, channels at `red`, 1 and `blue`.
    pub colour: &'a mut [u8],
    pub depth: &'a mut [f32],
    pub id: &'a mut [u16],
    /// Depth of the mirror's glass per pixel (infinite where there is none).
    pub glass: &'a [f32],
    /// Per row, the inclusive x-range of glass pixels (empty: x0 > x1).
    pub mirror_rows: &'a [(usize, usize)],
    /// The rectangle holding every glass pixel.
    pub mirror_rect: Rect,
    pub red: usize,
    pub blue: usize,
}

/// Draws `p`; returns the rectangle it was allowed to touch.
#[inline(always)]
pub fn draw(p: &Prepared, cam: &Camera32, t: &mut Target<'_>) -> Rect {
    let Some(g) = &p.geom else {
        return Rect::EMPTY;
    };
    let mut rect = p.rect(cam);
    if p.in_mirror {
        rect = rect.intersect(t.mirror_rect);
    }
    if rect.is_empty() {
        return rect;
    }
    let w = cam.width;
    for y in rect.y0..=rect.y1 {
        let v = (y as f32 - cam.cy) / cam.fy;
        let (mut xa, mut xb) = (rect.x0, rect.x1);
        if let Some((lo, hi)) = g.row(v) {
            match pixels(lo, hi, cam.fx, cam.cx, w) {
                Some((a, b)) => {
                    xa = xa.max(a);
                    xb = xb.min(b);
                }
                None => continue,
            }
        }
        if p.in_mirror {
            let (a, b) = t.mirror_rows[y];
            xa = xa.max(a);
            xb = xb.min(b);
        }
        if xa > xb {
            continue;
        }
        let row = y * w;
        for x in xa..=xb {
            let d = V3::new((x as f32 - cam.cx) / cam.fx, v, 1.0);
            let Some(hit) = g.hit(d) else { continue };
            let i = row + x;
            if hit.t >= t.depth[i] || (p.check_glass && hit.t >= t.glass[i]) {
                continue;
            }
            t.depth[i] = hit.t;
            t.id[i] = p.id;
            let local = p.frame.to_local(d * hit.t);
            let c = to_bytes(shade(&p.material, local, hit.n, &p.lights, d, p.tint));
            let o = 3 * i;
            t.colour[o + t.red] = c[0];
            t.colour[o + 1] = c[1];
            t.colour[o + t.blue] = c[2];
        }
    }
    rect
}
