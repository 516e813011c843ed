//! The room: an axis-aligned box around the robot with a plank floor, painted walls carrying
//! posters, a door and a window, a tiled ceiling, and furniture along the walls — all placed
//! by the seed. The walls, floor and ceiling are ray traced once into the background; the
//! furniture is ordinary static solids.

use crate::config::RoomConfig;
use crate::material::{hash3, palette, Material};
use crate::rng::Rng;
use crate::shape::{Pose, Primitive, Shape};
use nalgebra::{Point3, Rotation3, Vector3};

/// A face of the room.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Face {
    Floor,
    Ceiling,
    /// x = min (behind the robot).
    Back,
    /// x = max (ahead).
    Front,
    /// y = min (the robot's right).
    Right,
    /// y = max (the robot's left).
    Left,
}

impl Face {
    /// Unit normal pointing into the room.
    pub fn normal(self) -> Vector3<f64> {
        match self {
            Face::Floor => Vector3::z(),
            Face::Ceiling => -Vector3::z(),
            Face::Back => Vector3::x(),
            Face::Front => -Vector3::x(),
            Face::Right => Vector3::y(),
            Face::Left => -Vector3::y(),
        }
    }

    fn is_wall(self) -> bool {
        !matches!(self, Face::Floor | Face::Ceiling)
    }
}

/// A picture on a wall: a rectangle in (along-wall, height) coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Poster {
    face: Face,
    s: [f64; 2],
    z: [f64; 2],
    style: u32,
    colours: [[f32; 3]; 3],
}

/// The room's box and what is painted on it.
#[derive(Debug, Clone, PartialEq)]
pub struct Room {
    pub min: Point3<f64>,
    pub max: Point3<f64>,
    walls: [[f32; 3]; 4],
    posters: Vec<Poster>,
}

const PAINTS: [[f32; 3]; 6] = [
    [222.0, 214.0, 180.0],
    [190.0, 208.0, 196.0],
    [196.0, 206.0, 222.0],
    [226.0, 204.0, 190.0],
    [214.0, 214.0, 206.0],
    [200.0, 190.0, 214.0],
];

const VIVID: [[f32; 3]; 8] = [
    [200.0, 40.0, 40.0],
    [30.0, 90.0, 180.0],
    [240.0, 190.0, 40.0],
    [40.0, 150.0, 80.0],
    [20.0, 20.0, 30.0],
    [245.0, 245.0, 240.0],
    [150.0, 60.0, 150.0],
    [240.0, 120.0, 30.0],
];

/// Door and window: drawn like posters, with their own styles.
const DOOR: u32 = 100;
const WINDOW: u32 = 101;

fn wall_index(face: Face) -> usize {
    match face {
        Face::Back => 0,
        Face::Front => 1,
        Face::Right => 2,
        _ => 3,
    }
}

impl Room {
    /// A room laid out by `rng`.
    pub fn new(cfg: &RoomConfig, rng: &mut Rng) -> Self {
        let min = Point3::new(cfg.back, -cfg.half_width, 0.0);
        let max = Point3::new(cfg.front, cfg.half_width, cfg.height);
        let walls = std::array::from_fn(|_| PAINTS[rng.below(PAINTS.len())]);
        let mut posters = Vec::new();
        let faces = [Face::Back, Face::Front, Face::Right, Face::Left];
        for face in faces {
            let (lo, hi) = wall_extent(&min, &max, face);
            let n = 2 + rng.below(3);
            let slot = (hi - lo) / n as f64;
            for i in 0..n {
                let w = rng.range([0.35, 0.9]).min(slot * 0.8);
                let h = rng.range([0.4, 0.9]);
                let c = lo + slot * (i as f64 + 0.5) + rng.range([-0.1, 0.1]) * slot;
                let zc = rng.range([1.1, 1.7]).min(cfg.height - 0.2 - h / 2.0);
                posters.push(Poster {
                    face,
                    s: [c - w / 2.0, c + w / 2.0],
                    z: [zc - h / 2.0, zc + h / 2.0],
                    style: rng.below(4) as u32,
                    colours: std::array::from_fn(|_| VIVID[rng.below(VIVID.len())]),
                });
            }
        }
        // A door on one side wall, a window on the other (drawn over any poster there).
        let (door_face, window_face) = if rng.chance(0.5) {
            (Face::Left, Face::Right)
        } else {
            (Face::Right, Face::Left)
        };
        let x = rng.range([cfg.back + 0.8, cfg.front - 1.8]);
        posters.push(Poster {
            face: door_face,
            s: [x, x + 0.9],
            z: [0.0, 2.05f64.min(cfg.height - 0.1)],
            style: DOOR,
            colours: [
                [120.0, 80.0, 50.0],
                [90.0, 60.0, 36.0],
                [200.0, 190.0, 120.0],
            ],
        });
        let x = rng.range([cfg.back + 0.5, cfg.front - 2.0]);
        posters.push(Poster {
            face: window_face,
            s: [x, x + 1.4],
            z: [0.95, 2.1f64.min(cfg.height - 0.15)],
            style: WINDOW,
            colours: [
                [170.0, 205.0, 235.0],
                [235.0, 235.0, 230.0],
                [120.0, 160.0, 110.0],
            ],
        });
        Self {
            min,
            max,
            walls,
            posters,
        }
    }

    /// Where a ray from `o` (inside the room) along `d` leaves it: (t, face).
    pub fn trace(&self, o: &Point3<f64>, d: &Vector3<f64>) -> (f64, Face) {
        let mut best = (f64::INFINITY, Face::Floor);
        let candidates = [
            (
                d.x,
                self.min.x - o.x,
                self.max.x - o.x,
                Face::Back,
                Face::Front,
            ),
            (
                d.y,
                self.min.y - o.y,
                self.max.y - o.y,
                Face::Right,
                Face::Left,
            ),
            (
                d.z,
                self.min.z - o.z,
                self.max.z - o.z,
                Face::Floor,
                Face::Ceiling,
            ),
        ];
        for (di, to_min, to_max, f_min, f_max) in candidates {
            if di.abs() < 1e-12 {
                continue;
            }
            let (t, f) = if di < 0.0 {
                (to_min / di, f_min)
            } else {
                (to_max / di, f_max)
            };
            if t < best.0 {
                best = (t.max(0.0), f);
            }
        }
        best
    }

    /// The albedo at `p` on `face`.
    pub fn albedo(&self, face: Face, p: &Point3<f64>) -> [f32; 3] {
        match face {
            Face::Floor => floor(p),
            Face::Ceiling => ceiling(p),
            wall => {
                let s = if matches!(wall, Face::Back | Face::Front) {
                    p.y
                } else {
                    p.x
                };
                for poster in self.posters.iter().rev() {
                    if poster.face == wall
                        && (poster.s[0]..=poster.s[1]).contains(&s)
                        && (poster.z[0]..=poster.z[1]).contains(&p.z)
                    {
                        return poster_colour(poster, s, p.z);
                    }
                }
                paint(self.walls[wall_index(wall)], s, p.z)
            }
        }
    }

    /// The light falling on `p` (a soft ceiling light; corners and the floor's edges darker).
    pub fn light(&self, face: Face, p: &Point3<f64>) -> f32 {
        let n = face.normal();
        let centre = Point3::new(
            0.5 * (self.min.x + self.max.x),
            0.5 * (self.min.y + self.max.y),
            self.max.z - 0.05,
        );
        let to = centre - p;
        let dist2 = to.norm_squared();
        let cos = (to.dot(&n) / dist2.sqrt()).max(0.0);
        let k = 0.62 + 0.38 * cos * (6.0 / (6.0 + dist2));
        let edge = if face.is_wall() {
            // Darker near the floor.
            0.9 + 0.1 * (p.z / 0.6).min(1.0)
        } else {
            1.0
        };
        (k * edge) as f32
    }
}

fn wall_extent(min: &Point3<f64>, max: &Point3<f64>, face: Face) -> (f64, f64) {
    if matches!(face, Face::Back | Face::Front) {
        (min.y + 0.3, max.y - 0.3)
    } else {
        (min.x + 0.3, max.x - 0.3)
    }
}

fn mix(a: [f32; 3], b: [f32; 3], w: f32) -> [f32; 3] {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * w)
}

fn scale(a: [f32; 3], k: f32) -> [f32; 3] {
    a.map(|v| v * k)
}

fn hash01(x: i32, y: i32, z: i32) -> f32 {
    (hash3(x, y, z) & 0xffff) as f32 / 65535.0
}

/// Planks along x, 0.16 m wide, staggered joints, grain, dark seams.
fn floor(p: &Point3<f64>) -> [f32; 3] {
    let j = (p.y / 0.16).floor() as i32;
    let offset = f64::from(hash01(j, 7, 1)) * 1.3;
    let i = ((p.x + offset) / 1.3).floor() as i32;
    let fy = (p.y / 0.16).fract().abs();
    let fx = ((p.x + offset) / 1.3).fract().abs();
    if fy < 0.04 || fx < 0.006 {
        return [70.0, 48.0, 30.0];
    }
    let base = [150.0, 106.0, 66.0];
    let k = 0.78 + 0.4 * hash01(i, j, 3);
    let grain = 0.93 + 0.07 * ((p.x * 37.0 + f64::from(hash01(i, j, 5)) * 6.0).sin() as f32);
    scale(base, k * grain)
}

/// Off-white tiles with grey seams and a few light panels.
fn ceiling(p: &Point3<f64>) -> [f32; 3] {
    let (u, v) = (p.x / 0.6, p.y / 0.6);
    if u.fract().abs() < 0.02 || v.fract().abs() < 0.02 {
        return [150.0, 150.0, 150.0];
    }
    let (i, j) = (u.floor() as i32, v.floor() as i32);
    if (i.rem_euclid(4) == 1) && (j.rem_euclid(3) == 1) {
        return [255.0, 255.0, 245.0];
    }
    scale([228.0, 228.0, 222.0], 0.96 + 0.04 * hash01(i, j, 11))
}

/// Paint with faint wallpaper stripes, blotches and a white skirting board.
fn paint(c: [f32; 3], s: f64, z: f64) -> [f32; 3] {
    if z < 0.09 {
        return [236.0, 236.0, 230.0];
    }
    let stripe = if (s / 0.12).floor() as i64 % 2 == 0 {
        1.0
    } else {
        0.95
    };
    let blot = 0.96 + 0.05 * hash01((s / 0.05).floor() as i32, (z / 0.05).floor() as i32, 17);
    scale(c, stripe * blot)
}

fn poster_colour(p: &Poster, s: f64, z: f64) -> [f32; 3] {
    let u = (s - p.s[0]) / (p.s[1] - p.s[0]);
    let v = (z - p.z[0]) / (p.z[1] - p.z[0]);
    let [c0, c1, c2] = p.colours;
    match p.style {
        DOOR => {
            let (du, dv) = (u * 0.9, v * 2.05);
            let in_panel = |u0: f64, u1: f64, v0: f64, v1: f64| {
                (u0..u1).contains(&du) && (v0..v1).contains(&dv)
            };
            if ((du - 0.78).powi(2) + (dv - 1.0).powi(2)).sqrt() < 0.035 {
                c2
            } else if in_panel(0.12, 0.78, 0.15, 0.9) || in_panel(0.12, 0.78, 1.1, 1.9) {
                c1
            } else {
                c0
            }
        }
        WINDOW => {
            let frame = !(0.04..=0.96).contains(&u) || !(0.05..=0.95).contains(&v);
            let bars = (u - 0.5).abs() < 0.015 || (v - 0.55).abs() < 0.02;
            if frame || bars {
                c1
            } else if v < 0.3 {
                // Trees outside.
                mix(
                    c2,
                    scale(c2, 0.7),
                    hash01((u * 40.0) as i32, (v * 30.0) as i32, 3),
                )
            } else {
                mix(c0, [230.0, 240.0, 250.0], v as f32)
            }
        }
        _ if !(0.03..=0.97).contains(&u) || !(0.03..=0.97).contains(&v) => [30.0, 30.0, 30.0],
        0 => {
            if ((u * 6.0).floor() as i64 + (v * 8.0).floor() as i64) % 2 == 0 {
                c0
            } else {
                c1
            }
        }
        1 => {
            let r = ((u - 0.5).powi(2) + (v - 0.5).powi(2)).sqrt();
            match (r * 14.0) as i64 % 3 {
                0 => c0,
                1 => c1,
                _ => c2,
            }
        }
        2 => {
            if ((u + v) * 9.0).floor() as i64 % 2 == 0 {
                c0
            } else {
                c2
            }
        }
        _ => {
            let cell = hash3((u * 4.0) as i32, (v * 5.0) as i32, p.style as i32);
            match cell % 4 {
                0 => c0,
                1 => c1,
                2 => c2,
                _ => [240.0, 240.0, 235.0],
            }
        }
    }
}

fn yawed(x: f64, y: f64, z: f64, yaw: f64) -> Pose {
    Pose {
        origin: Point3::new(x, y, z),
        axes: *Rotation3::from_axis_angle(&Vector3::z_axis(), yaw).matrix(),
    }
}

/// A box in a frame that is turned by `yaw` and placed at (x, y) on the floor.
fn boxed(base: &Pose, c: [f64; 3], half: [f64; 3], m: Material) -> Primitive {
    let pose = Pose {
        origin: base.point(&Point3::from(c)),
        axes: base.axes,
    };
    Primitive::new(Shape::Box { half }, pose, m)
}

fn upright(base: &Pose, c: [f64; 3], shape: Shape, m: Material) -> Primitive {
    let pose = Pose {
        origin: base.point(&Point3::from(c)),
        axes: base.axes,
    };
    Primitive::new(shape, pose, m)
}

/// A table 0.74 m high with a few things on it.
pub fn table(base: &Pose, rng: &mut Rng, out: &mut Vec<Primitive>) {
    let (hx, hy) = (0.6, 0.35);
    out.push(boxed(base, [0.0, 0.0, 0.72], [hx, hy, 0.02], palette::WOOD));
    for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
        out.push(boxed(
            base,
            [sx * (hx - 0.05), sy * (hy - 0.05), 0.35],
            [0.025, 0.025, 0.35],
            palette::METAL,
        ));
    }
    let colour = VIVID[rng.below(VIVID.len())];
    out.push(boxed(
        base,
        [rng.range([-0.4, 0.0]), rng.range([-0.15, 0.15]), 0.82],
        [0.12, 0.08, 0.08],
        Material::checker(colour, scale(colour, 0.6), 0.04),
    ));
    let colour = VIVID[rng.below(VIVID.len())];
    out.push(upright(
        base,
        [rng.range([0.15, 0.45]), rng.range([-0.15, 0.15]), 0.80],
        Shape::Cylinder {
            half: 0.06,
            radius: 0.045,
        },
        Material::bands(colour, [240.0, 240.0, 235.0], 0.03),
    ));
}

/// A bookshelf 0.8 m wide, 1.6 m high, 0.3 m deep; its back along the local −x face.
pub fn shelf(base: &Pose, rng: &mut Rng, out: &mut Vec<Primitive>) {
    let (hw, h) = (0.4, 1.6);
    out.push(boxed(
        base,
        [-0.14, 0.0, h / 2.0],
        [0.01, hw, h / 2.0],
        palette::WOOD,
    ));
    for side in [-1.0, 1.0] {
        out.push(boxed(
            base,
            [0.0, side * hw, h / 2.0],
            [0.15, 0.015, h / 2.0],
            palette::WOOD,
        ));
    }
    for k in 0..5 {
        let z = 0.02 + f64::from(k) * 0.39;
        out.push(boxed(base, [0.0, 0.0, z], [0.15, hw, 0.015], palette::WOOD));
        if k == 4 {
            break;
        }
        let mut y = -hw + 0.03;
        while y < hw - 0.06 {
            let w = rng.range([0.02, 0.05]);
            let bh = rng.range([0.2, 0.33]);
            if rng.chance(0.85) {
                let c = VIVID[rng.below(VIVID.len())];
                out.push(boxed(
                    base,
                    [-0.01, y + w, z + 0.015 + bh / 2.0],
                    [0.11, w, bh / 2.0],
                    Material::bands(c, scale(c, 0.75), 0.05),
                ));
            }
            y += 2.0 * w + 0.005;
        }
    }
}

/// A plant in a pot.
pub fn plant(base: &Pose, rng: &mut Rng, out: &mut Vec<Primitive>) {
    out.push(upright(
        base,
        [0.0, 0.0, 0.2],
        Shape::Cylinder {
            half: 0.2,
            radius: 0.18,
        },
        palette::POT,
    ));
    for _ in 0..4 {
        out.push(upright(
            base,
            [
                rng.range([-0.12, 0.12]),
                rng.range([-0.12, 0.12]),
                rng.range([0.6, 0.95]),
            ],
            Shape::Sphere {
                radius: rng.range([0.16, 0.24]),
            },
            palette::LEAVES,
        ));
    }
}

/// A sofa 1.8 m wide, its back along the local −x side.
pub fn sofa(base: &Pose, rng: &mut Rng, out: &mut Vec<Primitive>) {
    let c = VIVID[rng.below(4)];
    let m = Material::mottled(c, scale(c, 0.8), 0.05);
    out.push(boxed(base, [0.0, 0.0, 0.22], [0.4, 0.9, 0.2], m));
    out.push(boxed(base, [-0.3, 0.0, 0.6], [0.1, 0.9, 0.25], m));
    for side in [-1.0, 1.0] {
        out.push(boxed(base, [0.0, side * 0.9, 0.45], [0.4, 0.1, 0.1], m));
    }
}

/// Furniture along the walls, out of the robot's working space and of the corridor in front
/// of it (mirror, other agents) and behind it (the passer's path).
pub fn furnish(room: &Room, with_table_ahead: bool, rng: &mut Rng, out: &mut Vec<Primitive>) {
    let (min, max) = (room.min, room.max);
    let turn = std::f64::consts::FRAC_PI_2;
    // Against the back wall, facing the robot: a shelf and a sofa.
    let y = rng.range([-1.8, -0.8]);
    shelf(&yawed(min.x + 0.16, y, 0.0, 0.0), rng, out);
    sofa(
        &yawed(min.x + 0.45, rng.range([0.6, 1.4]), 0.0, 0.0),
        rng,
        out,
    );
    // Along the left wall: a table. Along the right wall: a shelf.
    table(
        &yawed(
            rng.range([0.9, (max.x - 1.0).max(1.0)]),
            max.y - 0.45,
            0.0,
            turn,
        ),
        rng,
        out,
    );
    shelf(
        &yawed(
            rng.range([0.8, (max.x - 0.8).max(0.9)]),
            min.y + 0.16,
            0.0,
            turn,
        ),
        rng,
        out,
    );
    // Plants in two corners.
    for (x, y) in [(max.x - 0.35, max.y - 0.35), (min.x + 0.35, min.y + 0.35)] {
        plant(&yawed(x, y, 0.0, 0.0), rng, out);
    }
    if with_table_ahead {
        table(&yawed(2.4f64.min(max.x - 0.8), 0.0, 0.0, turn), rng, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_leave_by_the_right_face() {
        let mut rng = Rng::new(1);
        let room = Room::new(&RoomConfig::default(), &mut rng);
        let o = Point3::new(0.0, 0.0, 1.0);
        let cases = [
            (Vector3::x(), Face::Front, 4.5),
            (-Vector3::x(), Face::Back, 3.5),
            (Vector3::y(), Face::Left, 3.0),
            (-Vector3::z(), Face::Floor, 1.0),
            (Vector3::z(), Face::Ceiling, 1.7),
        ];
        for (d, face, t) in cases {
            let (tt, f) = room.trace(&o, &d);
            assert_eq!(f, face);
            assert!((tt - t).abs() < 1e-12);
        }
        // Albedo is defined everywhere and not flat.
        let a = room.albedo(Face::Floor, &Point3::new(0.3, 0.1, 0.0));
        let b = room.albedo(Face::Floor, &Point3::new(0.3, 0.5, 0.0));
        assert_ne!(a, b);
        assert!(room.light(Face::Front, &Point3::new(4.5, 0.0, 1.0)) > 0.5);
    }

    #[test]
    fn furniture_is_seeded_and_keeps_out_of_the_robot_s_way() {
        let build = |seed| {
            let mut rng = Rng::new(seed);
            let room = Room::new(&RoomConfig::default(), &mut rng);
            let mut out = Vec::new();
            furnish(&room, false, &mut rng, &mut out);
            (room, out)
        };
        let (r1, a) = build(4);
        let (r2, b) = build(4);
        assert_eq!(r1, r2);
        assert_eq!(a, b);
        assert_ne!(a, build(5).1);
        for p in &a {
            let o = p.pose.origin;
            let r = p.bounding_radius();
            // Nothing within 0.8 m of the robot or in the corridor ahead.
            assert!(o.coords.xy().norm() - r > 0.8, "{p:?}");
            assert!(!(o.x > 0.0 && o.x < 3.0 && o.y.abs() < 1.0), "{p:?}");
        }
    }
}
