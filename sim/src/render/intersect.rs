//! Ray casting of the solids in camera space. Rays start at the camera centre with direction
//! d = (u, v, 1), u = (x − cx)/fx, v = (y − cy)/fy, so a hit's ray parameter t *is* its depth
//! along the optical axis. Besides the hit, each solid gives conservative screen bounds: a
//! rectangle in (u, v) and, per image row, the u-interval its silhouette can cover.

use super::vec::{Frame32, V3};
use crate::shape::Shape;

/// Hits closer than this (m) are ignored: nothing is drawn inside the camera.
pub const NEAR: f32 = 0.02;

/// A ray hit: depth and unit normal (camera space).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub n: V3,
}

/// Where a solid can appear on screen, in (u, v).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bounds {
    /// Entirely behind the camera or outside the field of view.
    Hidden,
    /// Reaches behind the camera plane: anywhere.
    Anywhere,
    /// Inside [u0, u1] × [v0, v1].
    Within([f32; 4]),
}

impl Bounds {
    fn union(self, o: Bounds) -> Bounds {
        match (self, o) {
            (Bounds::Hidden, b) | (b, Bounds::Hidden) => b,
            (Bounds::Anywhere, _) | (_, Bounds::Anywhere) => Bounds::Anywhere,
            (Bounds::Within(a), Bounds::Within(b)) => Bounds::Within([
                a[0].min(b[0]),
                a[1].max(b[1]),
                a[2].min(b[2]),
                a[3].max(b[3]),
            ]),
        }
    }
}

/// The four side planes of the field of view, as inward unit normals (they pass through the
/// camera centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frustum {
    planes: [V3; 4],
}

impl Frustum {
    /// The rays with u in [u0, u1] and v in [v0, v1].
    pub fn new(u0: f32, u1: f32, v0: f32, v1: f32) -> Self {
        Self {
            planes: [
                V3::new(1.0, 0.0, -u0).normalized(),
                V3::new(-1.0, 0.0, u1).normalized(),
                V3::new(0.0, 1.0, -v0).normalized(),
                V3::new(0.0, -1.0, v1).normalized(),
            ],
        }
    }

    /// Whether all balls of radius `r` around `points` lie outside one of the side planes.
    fn excludes(&self, points: &[V3], r: f32) -> bool {
        self.planes
            .iter()
            .any(|n| points.iter().all(|p| n.dot(*p) < -r))
    }
}

/// The exact screen bounds of a sphere's silhouette.
fn sphere_bounds(c: V3, r: f32) -> Bounds {
    if c.z + r < NEAR {
        return Bounds::Hidden;
    }
    if c.z - r < NEAR {
        return Bounds::Anywhere;
    }
    let den = c.z * c.z - r * r;
    let axis = |a: f32| {
        let s = r * (a * a + den).sqrt();
        ((a * c.z - s) / den, (a * c.z + s) / den)
    };
    let (u0, u1) = axis(c.x);
    let (v0, v1) = axis(c.y);
    Bounds::Within([u0, u1, v0, v1])
}

/// Solutions of a2·u² + a1·u + a0 ≥ 0 as an interval; `None` when not bounded (take all).
/// Returns an empty interval (lo > hi) when there are none.
#[inline]
fn quadratic_interval(a2: f32, a1: f32, a0: f32) -> Option<(f32, f32)> {
    if a2 >= -1e-12 {
        return None;
    }
    let disc = a1 * a1 - 4.0 * a2 * a0;
    if disc < 0.0 {
        return Some((1.0, 0.0));
    }
    let s = disc.sqrt();
    let (r1, r2) = ((-a1 + s) / (2.0 * a2), (-a1 - s) / (2.0 * a2));
    Some((r1.min(r2), r1.max(r2)))
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    c: V3,
    r: f32,
    k: f32,
}

impl Sphere {
    fn new(c: V3, r: f32) -> Self {
        Self {
            c,
            r,
            k: c.norm2() - r * r,
        }
    }

    #[inline(always)]
    fn t(&self, d: V3) -> Option<f32> {
        let b = d.dot(self.c);
        let dd = d.norm2();
        let disc = b * b - dd * self.k;
        if disc < 0.0 {
            return None;
        }
        let t = (b - disc.sqrt()) / dd;
        (t > NEAR).then_some(t)
    }

    #[inline(always)]
    pub fn hit(&self, d: V3) -> Option<Hit> {
        let t = self.t(d)?;
        Some(Hit {
            t,
            n: (d * t - self.c) * (1.0 / self.r),
        })
    }

    fn row(&self, v: f32) -> Option<(f32, f32)> {
        let e = self.c.y * v + self.c.z;
        let w = v * v + 1.0;
        let (cx, k) = (self.c.x, self.k);
        quadratic_interval(cx * cx - k, 2.0 * cx * e, e * e - w * k)
    }
}

/// The part of the capsule and cylinder maths that is about their infinite cylinder.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    a: V3,
    b: V3,
    ba: V3,
    r: f32,
    baba: f32,
    baoa: f32,
    c: f32,
}

impl Axis {
    fn new(a: V3, b: V3, r: f32) -> Self {
        let ba = b - a;
        let baba = ba.norm2();
        let baoa = -ba.dot(a);
        Self {
            a,
            b,
            ba,
            r,
            baba,
            baoa,
            c: baba * a.norm2() - baoa * baoa - r * r * baba,
        }
    }

    /// The entry into the infinite cylinder: (t, axial coordinate y in units of baba).
    #[inline(always)]
    fn side(&self, d: V3) -> Option<(f32, f32)> {
        let bard = self.ba.dot(d);
        let rdoa = -d.dot(self.a);
        let aa = self.baba * d.norm2() - bard * bard;
        let bb = self.baba * rdoa - self.baoa * bard;
        let h = bb * bb - aa * self.c;
        if h < 0.0 {
            return None;
        }
        if aa <= 1e-12 {
            return Some((f32::NAN, f32::NAN));
        }
        let t = (-bb - h.sqrt()) / aa;
        Some((t, self.baoa + t * bard))
    }

    #[inline(always)]
    fn side_normal(&self, d: V3, t: f32, y: f32) -> V3 {
        let q = self.a + self.ba * (y / self.baba);
        (d * t - q) * (1.0 / self.r)
    }

    fn row(&self, v: f32) -> Option<(f32, f32)> {
        let (ba, oa) = (self.ba, -self.a);
        let (p1, p0) = (ba.x, ba.y * v + ba.z);
        let (q1, q0) = (oa.x, oa.y * v + oa.z);
        let w = v * v + 1.0;
        let (a2, a1, a0) = (self.baba - p1 * p1, -2.0 * p0 * p1, self.baba * w - p0 * p0);
        let (b1, b0) = (
            self.baba * q1 - self.baoa * p1,
            self.baba * q0 - self.baoa * p0,
        );
        let c = self.c;
        quadratic_interval(b1 * b1 - c * a2, 2.0 * b1 * b0 - c * a1, b0 * b0 - c * a0)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    axis: Axis,
    ends: [Sphere; 2],
}

impl Capsule {
    #[inline(always)]
    pub fn hit(&self, d: V3) -> Option<Hit> {
        let (t, y) = self.axis.side(d)?;
        if t > NEAR && y > 0.0 && y < self.axis.baba {
            return Some(Hit {
                t,
                n: self.axis.side_normal(d, t, y),
            });
        }
        match (self.ends[0].hit(d), self.ends[1].hit(d)) {
            (Some(a), Some(b)) => Some(if a.t <= b.t { a } else { b }),
            (a, b) => a.or(b),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    axis: Axis,
    unit: V3,
}

impl Cylinder {
    #[inline(always)]
    pub fn hit(&self, d: V3) -> Option<Hit> {
        let ax = &self.axis;
        let (t, y) = ax.side(d)?;
        if t > NEAR && y > 0.0 && y < ax.baba {
            return Some(Hit {
                t,
                n: ax.side_normal(d, t, y),
            });
        }
        let bard = ax.ba.dot(d);
        if bard.abs() < 1e-12 {
            return None;
        }
        let r2 = ax.r * ax.r;
        let mut best: Option<Hit> = None;
        for (centre, n) in [(ax.a, -self.unit), (ax.b, self.unit)] {
            let t = centre.dot(ax.ba) / bard;
            if t > NEAR && (d * t - centre).norm2() <= r2 && best.map_or(true, |h| t < h.t) {
                best = Some(Hit { t, n });
            }
        }
        best
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cuboid {
    o: V3,
    ax: [V3; 3],
    ro: [f32; 3],
    half: [f32; 3],
}

impl Cuboid {
    #[inline(always)]
    pub fn hit(&self, d: V3) -> Option<Hit> {
        let mut near = f32::NEG_INFINITY;
        let mut far = f32::INFINITY;
        let mut axis = 0;
        let mut sign = 1.0;
        for i in 0..3 {
            let rd = self.ax[i].dot(d);
            let inv = 1.0 / rd;
            let t1 = (-self.half[i] - self.ro[i]) * inv;
            let t2 = (self.half[i] - self.ro[i]) * inv;
            let (lo, hi) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
            if lo > near {
                near = lo;
                axis = i;
                sign = if rd > 0.0 { -1.0 } else { 1.0 };
            }
            far = far.min(hi);
        }
        (near <= far && near > NEAR).then(|| Hit {
            t: near,
            n: self.ax[axis] * sign,
        })
    }
}

/// A solid prepared for ray casting in camera space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Geom {
    Sphere(Sphere),
    Capsule(Capsule),
    Cylinder(Cylinder),
    Cuboid(Cuboid),
}

impl Geom {
    /// The solid `shape` in the camera-space frame `f`; `None` if the camera is inside it.
    pub fn new(shape: &Shape, f: &Frame32) -> Option<Self> {
        let g = match *shape {
            Shape::Sphere { radius } => Geom::Sphere(Sphere::new(f.o, radius as f32)),
            Shape::Capsule { half, radius } => {
                let (a, b) = ends(f, half as f32);
                let r = radius as f32;
                Geom::Capsule(Capsule {
                    axis: Axis::new(a, b, r),
                    ends: [Sphere::new(a, r), Sphere::new(b, r)],
                })
            }
            Shape::Cylinder { half, radius } => {
                let (a, b) = ends(f, half as f32);
                Geom::Cylinder(Cylinder {
                    axis: Axis::new(a, b, radius as f32),
                    unit: f.ax[2],
                })
            }
            Shape::Box { half } => Geom::Cuboid(Cuboid {
                o: f.o,
                ax: f.ax,
                ro: [-f.o.dot(f.ax[0]), -f.o.dot(f.ax[1]), -f.o.dot(f.ax[2])],
                half: half.map(|h| h as f32),
            }),
        };
        (!g.contains_camera()).then_some(g)
    }

    fn contains_camera(&self) -> bool {
        match self {
            Geom::Sphere(s) => s.k <= 0.0,
            Geom::Capsule(c) => {
                let ax = &c.axis;
                let y = (ax.baoa / ax.baba.max(1e-12)).clamp(0.0, 1.0);
                (ax.a + ax.ba * y).norm2() <= ax.r * ax.r
            }
            Geom::Cylinder(c) => {
                let ax = &c.axis;
                ax.c <= 0.0 && ax.baoa >= 0.0 && ax.baoa <= ax.baba
            }
            Geom::Cuboid(b) => (0..3).all(|i| b.ro[i].abs() <= b.half[i]),
        }
    }

    #[inline(always)]
    pub fn hit(&self, d: V3) -> Option<Hit> {
        match self {
            Geom::Sphere(s) => s.hit(d),
            Geom::Capsule(c) => c.hit(d),
            Geom::Cylinder(c) => c.hit(d),
            Geom::Cuboid(b) => b.hit(d),
        }
    }

    /// Conservative screen bounds in (u, v); `Hidden` if outside the field of view `view`.
    pub fn bounds(&self, view: &Frustum) -> Bounds {
        match self {
            Geom::Sphere(s) if view.excludes(&[s.c], s.r) => Bounds::Hidden,
            Geom::Sphere(s) => sphere_bounds(s.c, s.r),
            Geom::Capsule(Capsule { axis, .. }) | Geom::Cylinder(Cylinder { axis, .. }) => {
                if view.excludes(&[axis.a, axis.b], axis.r) {
                    return Bounds::Hidden;
                }
                sphere_bounds(axis.a, axis.r).union(sphere_bounds(axis.b, axis.r))
            }
            Geom::Cuboid(b) => {
                let corners: [V3; 8] = std::array::from_fn(|corner| {
                    (0..3).fold(b.o, |acc, i| {
                        let l = if corner >> i & 1 == 1 {
                            b.half[i]
                        } else {
                            -b.half[i]
                        };
                        acc + b.ax[i] * l
                    })
                });
                let behind = corners.iter().filter(|p| p.z < NEAR).count();
                if behind == 8 || view.excludes(&corners, 0.0) {
                    return Bounds::Hidden;
                }
                if behind > 0 {
                    return Bounds::Anywhere;
                }
                corners.iter().fold(Bounds::Hidden, |acc, p| {
                    let (u, v) = (p.x / p.z, p.y / p.z);
                    acc.union(Bounds::Within([u, u, v, v]))
                })
            }
        }
    }

    /// The u-interval the silhouette can cover on the image row at `v`; `None`: no bound.
    /// An interval with lo > hi is empty.
    #[inline]
    pub fn row(&self, v: f32) -> Option<(f32, f32)> {
        match self {
            Geom::Sphere(s) => s.row(v),
            Geom::Capsule(Capsule { axis, .. }) | Geom::Cylinder(Cylinder { axis, .. }) => {
                axis.row(v)
            }
            Geom::Cuboid(_) => None,
        }
    }
}

fn ends(f: &Frame32, half: f32) -> (V3, V3) {
    (f.o - f.ax[2] * half, f.o + f.ax[2] * half)
}

#[cfg(test)]
mod tests {
    use super::*;

    const WIDE: Frustum = Frustum {
        planes: [
            V3::new(
                std::f32::consts::FRAC_1_SQRT_2,
                0.0,
                std::f32::consts::FRAC_1_SQRT_2,
            ),
            V3::new(
                -std::f32::consts::FRAC_1_SQRT_2,
                0.0,
                std::f32::consts::FRAC_1_SQRT_2,
            ),
            V3::new(
                0.0,
                std::f32::consts::FRAC_1_SQRT_2,
                std::f32::consts::FRAC_1_SQRT_2,
            ),
            V3::new(
                0.0,
                -std::f32::consts::FRAC_1_SQRT_2,
                std::f32::consts::FRAC_1_SQRT_2,
            ),
        ],
    };

    fn frame(o: V3) -> Frame32 {
        Frame32 {
            o,
            ax: [
                V3::new(1.0, 0.0, 0.0),
                V3::new(0.0, 1.0, 0.0),
                V3::new(0.0, 0.0, 1.0),
            ],
        }
    }

    /// Brute force: is any point of the solid within `eps` of the ray?
    fn check_against_sampling(shape: Shape, f: Frame32) {
        let g = Geom::new(&shape, &f).unwrap();
        let bounds = g.bounds(&WIDE);
        for iu in -40..=40 {
            for iv in -40..=40 {
                let (u, v) = (iu as f32 * 0.02, iv as f32 * 0.02);
                let d = V3::new(u, v, 1.0);
                if let Some(h) = g.hit(d) {
                    // The hit point lies on the surface: its local coordinates satisfy the shape.
                    let p = f.to_local(d * h.t);
                    let on = match shape {
                        Shape::Sphere { radius } => {
                            (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - radius as f32
                        }
                        Shape::Capsule { half, radius } => {
                            let z = p[2].clamp(-(half as f32), half as f32);
                            (p[0] * p[0] + p[1] * p[1] + (p[2] - z) * (p[2] - z)).sqrt()
                                - radius as f32
                        }
                        Shape::Cylinder { half, radius } => {
                            let rr = (p[0] * p[0] + p[1] * p[1]).sqrt() - radius as f32;
                            let zz = p[2].abs() - half as f32;
                            rr.max(zz)
                        }
                        Shape::Box { half } => (0..3)
                            .map(|i| p[i].abs() - half[i] as f32)
                            .fold(f32::NEG_INFINITY, f32::max),
                    };
                    assert!(on.abs() < 1e-3, "{shape:?} {u} {v}: {on}");
                    assert!((h.n.norm2() - 1.0).abs() < 1e-3);
                    assert!(h.n.dot(d) < 1e-4, "normal faces the camera");
                    if let Bounds::Within([u0, u1, v0, v1]) = bounds {
                        assert!(
                            u >= u0 - 1e-4 && u <= u1 + 1e-4 && v >= v0 - 1e-4 && v <= v1 + 1e-4
                        );
                    }
                    if let Some((lo, hi)) = g.row(v) {
                        assert!(
                            u >= lo - 1e-4 && u <= hi + 1e-4,
                            "{shape:?} row {v}: {u} not in {lo}..{hi}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn hits_lie_on_the_surface_and_inside_the_bounds() {
        let tilted = {
            let z = V3::new(0.5, 0.3, 0.8).normalized();
            let x = V3::new(0.8, 0.0, -0.5).normalized();
            let y = V3::new(
                z.y * x.z - z.z * x.y,
                z.z * x.x - z.x * x.z,
                z.x * x.y - z.y * x.x,
            );
            Frame32 {
                o: V3::new(0.1, -0.05, 1.2),
                ax: [x, y, z],
            }
        };
        for f in [frame(V3::new(0.1, 0.2, 1.5)), tilted] {
            check_against_sampling(Shape::Sphere { radius: 0.2 }, f);
            check_against_sampling(
                Shape::Capsule {
                    half: 0.3,
                    radius: 0.1,
                },
                f,
            );
            check_against_sampling(
                Shape::Cylinder {
                    half: 0.3,
                    radius: 0.15,
                },
                f,
            );
            check_against_sampling(
                Shape::Box {
                    half: [0.2, 0.1, 0.3],
                },
                f,
            );
        }
    }

    #[test]
    fn the_camera_inside_a_solid_skips_it_and_out_of_view_is_hidden() {
        let f = frame(V3::new(0.0, 0.0, 0.05));
        for s in [
            Shape::Sphere { radius: 0.2 },
            Shape::Capsule {
                half: 0.3,
                radius: 0.1,
            },
            Shape::Cylinder {
                half: 0.3,
                radius: 0.15,
            },
            Shape::Box {
                half: [0.2, 0.1, 0.3],
            },
        ] {
            assert!(Geom::new(&s, &f).is_none(), "{s:?}");
            let g = Geom::new(&s, &frame(V3::new(0.0, 0.0, -3.0))).unwrap();
            assert_eq!(g.bounds(&WIDE), Bounds::Hidden, "{s:?}");
            // Beside the camera, outside a narrow field of view.
            let g = Geom::new(&s, &frame(V3::new(2.0, 0.0, 0.1))).unwrap();
            assert_eq!(
                g.bounds(&Frustum::new(-0.6, 0.6, -0.5, 0.5)),
                Bounds::Hidden,
                "{s:?}"
            );
            assert_ne!(
                g.bounds(&Frustum::new(-0.6, 100.0, -0.5, 0.5)),
                Bounds::Hidden,
                "{s:?}"
            );
            assert!(g.hit(V3::new(0.0, 0.0, 1.0)).is_none());
        }
    }

    #[test]
    fn sphere_straight_ahead() {
        let g = Geom::new(
            &Shape::Sphere { radius: 0.5 },
            &frame(V3::new(0.0, 0.0, 2.0)),
        )
        .unwrap();
        let h = g.hit(V3::new(0.0, 0.0, 1.0)).unwrap();
        assert!((h.t - 1.5).abs() < 1e-6);
        assert!((h.n.z + 1.0).abs() < 1e-6);
        let Bounds::Within(b) = g.bounds(&WIDE) else {
            panic!()
        };
        let tan = (0.5f32 / 2.0).asin().tan();
        assert!((b[1] - tan).abs() < 1e-5 && (b[0] + tan).abs() < 1e-5);
    }
}
