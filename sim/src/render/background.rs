//! The static background, drawn once per scene: the room ray traced per pixel (through the
//! mirror's glass where the ray meets it), then every static solid drawn directly and, in
//! front of the mirror, reflected. Kept are the colour, the depth (of the virtual image where
//! the glass is), the glass depth and the glass's extent per row — what each frame starts from.

use super::raster::{draw, Camera32, Rect, Target};
use super::{prepare, View};
use crate::image::Encoding;
use crate::mirror::Mirror;
use crate::scene::room::Room;
use crate::shape::Primitive;
use nalgebra::{Isometry3, Point3, Vector3};

/// What a reflection multiplies colours by (a slightly green, 90 % silvered glass).
pub const MIRROR_TINT: [f32; 3] = [0.88, 0.92, 0.90];

/// The precomputed background.
#[derive(Debug, Clone)]
pub struct Background {
    pub colour: Vec<u8>,
    pub depth: Vec<f32>,
    pub glass: Vec<f32>,
    pub mirror_rows: Vec<(usize, usize)>,
    pub mirror_rect: Rect,
}

/// Where the ray from `o` along `d` meets the mirror's glass: its ray parameter.
fn glass_hit(m: &Mirror, o: &Point3<f64>, d: &Vector3<f64>) -> Option<f64> {
    let n = m.normal.into_inner();
    let dn = d.dot(&n);
    if dn >= -1e-12 {
        return None;
    }
    let t = (m.centre - o).dot(&n) / dn;
    if t <= 0.0 {
        return None;
    }
    let (h, v) = m.axes();
    let local = o + d * t - m.centre;
    (local.dot(&h).abs() <= m.width / 2.0 && local.dot(&v).abs() <= m.height / 2.0).then_some(t)
}

/// Draws the background seen by a camera at `camera` (optical frame in the world).
pub fn build(
    cam: &Camera32,
    camera: &Isometry3<f64>,
    mirror: Option<&Mirror>,
    room: &Room,
    statics: &[Primitive],
    lights: &[Vector3<f64>; 2],
    encoding: Encoding,
) -> Background {
    let (w, h) = (cam.width, cam.height);
    let mut bg = Background {
        colour: vec![0; 3 * w * h],
        depth: vec![f32::INFINITY; w * h],
        glass: vec![f32::INFINITY; w * h],
        mirror_rows: vec![(1, 0); h],
        mirror_rect: Rect::EMPTY,
    };
    let (red, blue) = encoding.red_blue();
    let eye = Point3::from(camera.translation.vector);
    let rot = camera.rotation.to_rotation_matrix();
    for y in 0..h {
        for x in 0..w {
            let r = cam.ray(x, y);
            let d = rot * Vector3::new(f64::from(r.x), f64::from(r.y), 1.0);
            let i = y * w + x;
            let (colour, depth) = match mirror.and_then(|m| glass_hit(m, &eye, &d).map(|t| (m, t)))
            {
                Some((m, tg)) => {
                    bg.glass[i] = tg as f32;
                    let row = &mut bg.mirror_rows[y];
                    *row = if row.0 > row.1 {
                        (x, x)
                    } else {
                        (row.0.min(x), row.1.max(x))
                    };
                    bg.mirror_rect = bg.mirror_rect.union(Rect {
                        x0: x,
                        x1: x,
                        y0: y,
                        y1: y,
                    });
                    let o2 = eye + d * tg;
                    let d2 = m.reflect_vector(&d);
                    let (t2, face) = room.trace(&o2, &d2);
                    let p = o2 + d2 * t2;
                    let c = room.albedo(face, &p);
                    let k = room.light(face, &p);
                    (std::array::from_fn(|j| c[j] * k * MIRROR_TINT[j]), tg + t2)
                }
                None => {
                    let (t, face) = room.trace(&eye, &d);
                    let p = eye + d * t;
                    let c = room.albedo(face, &p);
                    let k = room.light(face, &p);
                    (c.map(|v| v * k), t)
                }
            };
            bg.depth[i] = depth as f32;
            let c: [u8; 3] = super::shade::to_bytes(colour);
            bg.colour[3 * i + red] = c[0];
            bg.colour[3 * i + 1] = c[1];
            bg.colour[3 * i + blue] = c[2];
        }
    }
    let mut ids = vec![0u16; w * h];
    let mut target = Target {
        colour: &mut bg.colour,
        depth: &mut bg.depth,
        id: &mut ids,
        glass: &bg.glass,
        mirror_rows: &bg.mirror_rows,
        mirror_rect: bg.mirror_rect,
        red,
        blue,
    };
    for prim in statics {
        for view in [View::Direct, View::Mirror] {
            let p = prepare(prim, view, camera, mirror, lights, 0);
            draw(&p, cam, &mut target);
        }
    }
    bg
}
