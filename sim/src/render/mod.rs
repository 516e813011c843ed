//! The CPU renderer, single-threaded: a background drawn once (room, mirror, static solids);
//! the moving solids ray cast within their screen bounds, directly and in the mirror,
//! z-buffered, into a clean picture where only what they touched in the last frame is put
//! back from the background; then flicker and noise, from the clean picture into the frame.
//! Besides the picture it keeps, per pixel, which moving solid is seen there (the id buffer),
//! which gives true hand visibility and, with the solids' previous poses, true optical flow.

pub mod background;
pub mod intersect;
pub mod post;
pub mod raster;
pub mod shade;
pub mod vec;

use crate::camera::Intrinsics;
use crate::config::CameraConfig;
use crate::flow::FlowField;
use crate::image::{Encoding, Image};
use crate::mirror::Mirror;
use crate::scene::room::Room;
use crate::shape::Primitive;
use background::{Background, MIRROR_TINT};
use intersect::Geom;
use nalgebra::{Isometry3, Vector3};
use post::Post;
use raster::{draw, Camera32, Prepared, Rect, Target};
use vec::{Frame32, V3};

/// How a solid is seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    Direct,
    /// Its virtual image behind the mirror.
    Mirror,
}

/// The most moving solids a frame can hold (two ids each).
pub const MAX_DYNAMIC: usize = (u16::MAX as usize - 1) / 2;

/// The id buffer value of moving solid `index` in `view` (0 is the static background).
pub fn slot_id(index: usize, view: View) -> u16 {
    (1 + 2 * index + usize::from(view == View::Mirror)) as u16
}

/// Solid and view of an id buffer value; `None` for the background.
pub fn slot_of(id: u16) -> Option<(usize, View)> {
    let k = usize::from(id).checked_sub(1)?;
    Some((
        k / 2,
        if k % 2 == 1 {
            View::Mirror
        } else {
            View::Direct
        },
    ))
}

/// `prim` prepared for drawing in `view`.
pub(crate) fn prepare(
    prim: &Primitive,
    view: View,
    camera: &Isometry3<f64>,
    mirror: Option<&Mirror>,
    lights: &[Vector3<f64>; 2],
    id: u16,
) -> Prepared {
    let to_camera = |v: &Vector3<f64>| V3::from_f64(&camera.inverse_transform_vector(v));
    let radius = prim.bounding_radius();
    let (frame, geom, lights, tint, check_glass, in_mirror) = match (view, mirror) {
        (View::Mirror, Some(m)) => {
            let frame = Frame32::in_camera(&prim.pose.reflected(m), camera);
            let seen = prim.reflected && m.distance(&prim.pose.origin) > 0.0;
            let geom = seen.then(|| Geom::new(&prim.shape, &frame)).flatten();
            let lights = lights.map(|l| to_camera(&m.reflect_vector(&l)));
            (frame, geom, lights, MIRROR_TINT, false, true)
        }
        _ => {
            let frame = Frame32::in_camera(&prim.pose, camera);
            let seen = prim.direct && view == View::Direct;
            let geom = seen.then(|| Geom::new(&prim.shape, &frame)).flatten();
            let behind = mirror.is_some_and(|m| m.distance(&prim.pose.origin) < radius);
            (
                frame,
                geom,
                lights.map(|l| to_camera(&l)),
                [1.0; 3],
                behind,
                false,
            )
        }
    };
    Prepared {
        geom,
        frame,
        material: prim.material,
        lights,
        tint,
        id,
        check_glass,
        in_mirror,
    }
}

/// The directions towards the lights (world): the key light high, ahead and to the left of
/// the robot; the fill light behind it, to its right.
pub fn light_directions() -> [Vector3<f64>; 2] {
    [
        Vector3::new(0.45, 0.35, 1.0).normalize(),
        Vector3::new(-0.8, -0.3, 0.5).normalize(),
    ]
}

/// Renders frames of one scene seen from one camera pose.
#[derive(Debug, Clone)]
pub struct Renderer {
    cam: Camera32,
    camera: Isometry3<f64>,
    mirror: Option<Mirror>,
    lights: [Vector3<f64>; 2],
    background: Background,
    post: Post,
    image: Image,
    /// The frame before flicker and noise: the background with the moving solids drawn in.
    clean: Vec<u8>,
    depth: Vec<f32>,
    id: Vec<u16>,
    /// Where moving solids may have touched the clean picture, depth and ids in the last
    /// frame.
    dirty: Rect,
    current: Vec<Prepared>,
    previous: Vec<Prepared>,
    has_previous: bool,
}

impl Renderer {
    /// A renderer for a camera at `camera` (optical frame in the world), drawing the
    /// background — room, mirror and `statics` — now.
    pub fn new(
        k: &Intrinsics,
        camera: Isometry3<f64>,
        mirror: Option<Mirror>,
        room: &Room,
        statics: &[Primitive],
        cfg: &CameraConfig,
        seed: u64,
    ) -> Self {
        let cam = Camera32::new(k);
        let lights = light_directions();
        let background = background::build(
            &cam,
            &camera,
            mirror.as_ref(),
            room,
            statics,
            &lights,
            cfg.encoding,
        );
        let mut image = Image::new(k.width, k.height, cfg.encoding);
        image.data.copy_from_slice(&background.colour);
        Self {
            clean: background.colour.clone(),
            cam,
            camera,
            mirror,
            lights,
            depth: background.depth.clone(),
            id: vec![0; cam.width * cam.height],
            post: Post::new(cfg, seed, 3 * cam.width),
            background,
            image,
            dirty: Rect::EMPTY,
            current: Vec::new(),
            previous: Vec::new(),
            has_previous: false,
        }
    }

    pub fn encoding(&self) -> Encoding {
        self.image.encoding
    }

    /// Draws frame number `frame`, taken at time `t`, with the moving solids `dynamics`
    /// (beyond [`MAX_DYNAMIC`] they are ignored). Keep their order from frame to frame:
    /// optical flow pairs solid k now with solid k in the previous frame. The ray casting
    /// and the camera's effects run in their AVX2 copy where the CPU has it ([`simd`]: the
    /// same bytes).
    pub fn render(&mut self, dynamics: &[Primitive], frame: u64, t: f64) -> &Image {
        self.prepare_all(dynamics);
        simd::dispatch(
            #[inline(always)]
            || self.draw_and_develop(frame, t),
        );
        &self.image
    }

    /// The moving solids of this frame prepared in `current`, last frame's in `previous`.
    fn prepare_all(&mut self, dynamics: &[Primitive]) {
        let dynamics = &dynamics[..dynamics.len().min(MAX_DYNAMIC)];
        std::mem::swap(&mut self.current, &mut self.previous);
        self.has_previous = self.previous.len() == 2 * dynamics.len();
        self.current.clear();
        for (k, prim) in dynamics.iter().enumerate() {
            for view in [View::Direct, View::Mirror] {
                self.current.push(prepare(
                    prim,
                    view,
                    &self.camera,
                    self.mirror.as_ref(),
                    &self.lights,
                    slot_id(k, view),
                ));
            }
        }
    }

    /// What the solids touched last frame put back from the background, `current` drawn into
    /// the clean picture, then flicker and noise from it into the frame.
    #[inline(always)]
    fn draw_and_develop(&mut self, frame: u64, t: f64) {
        let w = self.cam.width;
        let d = self.dirty;
        if !d.is_empty() {
            for y in d.y0..=d.y1 {
                let (a, b) = (y * w + d.x0, y * w + d.x1 + 1);
                self.clean[3 * a..3 * b].copy_from_slice(&self.background.colour[3 * a..3 * b]);
                self.depth[a..b].copy_from_slice(&self.background.depth[a..b]);
                self.id[a..b].fill(0);
            }
        }
        let (red, blue) = self.image.encoding.red_blue();
        let mut target = Target {
            colour: &mut self.clean,
            depth: &mut self.depth,
            id: &mut self.id,
            glass: &self.background.glass,
            mirror_rows: &self.background.mirror_rows,
            mirror_rect: self.background.mirror_rect,
            red,
            blue,
        };
        let mut dirty = Rect::EMPTY;
        for p in &self.current {
            dirty = dirty.union(draw(p, &self.cam, &mut target));
        }
        self.dirty = dirty;
        self.post
            .apply(&self.clean, &mut self.image.data, 3 * w, frame, t);
    }

    /// The last frame drawn.
    pub fn image(&self) -> &Image {
        &self.image
    }

    /// The last frame drawn, mutable: the next [`Renderer::render`] overwrites every byte.
    pub fn image_mut(&mut self) -> &mut Image {
        &mut self.image
    }

    /// The id buffer value at pixel (x, y) of the last frame; 0 outside the image.
    pub fn id_at(&self, x: i64, y: i64) -> u16 {
        let (w, h) = (self.cam.width as i64, self.cam.height as i64);
        if x < 0 || y < 0 || x >= w || y >= h {
            return 0;
        }
        self.id[(y * w + x) as usize]
    }

    /// The id buffer of the last frame (row-major).
    pub fn ids(&self) -> &[u16] {
        &self.id
    }

    /// Whether the mirror's glass covers pixel (x, y).
    pub fn glass_at(&self, x: i64, y: i64) -> bool {
        let (w, h) = (self.cam.width as i64, self.cam.height as i64);
        x >= 0
            && y >= 0
            && x < w
            && y < h
            && self.background.glass[(y * w + x) as usize].is_finite()
    }

    /// The true optical flow of the last frame: for every pixel showing a moving solid, the
    /// displacement (pixels) from where that surface point was in the previous frame.
    /// All zero (and `valid` false) when there is no previous frame with the same solids.
    pub fn flow(&self, out: &mut FlowField) {
        out.reset(self.cam.width, self.cam.height);
        out.valid = self.has_previous;
        if !self.has_previous {
            return;
        }
        let cam = &self.cam;
        for y in 0..cam.height {
            for x in 0..cam.width {
                let i = y * cam.width + x;
                let Some(slot) = usize::from(self.id[i]).checked_sub(1) else {
                    continue;
                };
                let now = &self.current[slot];
                let Some(hit) = now.geom.as_ref().and_then(|g| g.hit(cam.ray(x, y))) else {
                    continue;
                };
                let local = now.frame.to_local(cam.ray(x, y) * hit.t);
                let before = self.previous[slot].frame.to_camera(local);
                if before.z <= intersect::NEAR {
                    continue;
                }
                let px = cam.cx + cam.fx * before.x / before.z;
                let py = cam.cy + cam.fy * before.y / before.z;
                out.moving[i] = true;
                out.dx[i] = x as f32 - px;
                out.dy[i] = y as f32 - py;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::config::{SceneConfig, SceneKind};
    use crate::world::Sim;

    /// The AVX2 copy of the drawing and of the camera's effects gives the baseline copy's
    /// frames, byte for byte: picture, depth and ids (with and without flicker: both of the
    /// noise's loops).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_and_baseline_draw_the_same_bytes() {
        if !simd::avx2() {
            return;
        }
        for (kind, flicker) in [(SceneKind::Mirror, 0.0), (SceneKind::Human, 0.08)] {
            let mut cfg = SceneConfig::new(kind, 7);
            cfg.camera.flicker = flicker;
            let sim = Sim::new(cfg).unwrap();
            let (mut fast, mut base) = (sim.renderer().clone(), sim.renderer().clone());
            let (mut world, _) = sim.into_parts();
            let mut drawn = 0;
            for _ in 0..12 {
                loop {
                    world.wave_command();
                    if world.step().camera {
                        break;
                    }
                }
                let e = world.expose();
                // SAFETY: AVX2 is present (checked above).
                unsafe {
                    simd::with_avx2(
                        #[inline(always)]
                        || {
                            fast.prepare_all(&e.dynamics);
                            fast.draw_and_develop(e.frame, e.t);
                        },
                    )
                };
                base.prepare_all(&e.dynamics);
                base.draw_and_develop(e.frame, e.t);
                assert_eq!(
                    fast.image.data, base.image.data,
                    "{kind:?} frame {}",
                    e.frame
                );
                assert_eq!(fast.id, base.id);
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fast.depth), bits(&base.depth));
                drawn += fast.id.iter().filter(|&&i| i != 0).count();
            }
            assert!(
                drawn > 1000,
                "{kind:?}: the arm was hardly drawn ({drawn} px)"
            );
        }
    }
}
