//! DIS flow on image pairs with known flow: sub-pixel translations, a small rotation, a moving
//! textured patch on a static background. Prints the endpoint error (EPE) of each case.

use actors::perception::{DisParams, FlowRegion, Perception, PerceptionParams};

const W: usize = 640;
const H: usize = 480;

/// A smooth, band-limited texture (wavelengths 18–140 px in several directions), 0..255:
/// the fast presets search at a quarter of the resolution, where shorter waves alias.
/// The global translations (px) the known-flow tests shift a texture by: subpixel to large.
const TRANSLATIONS: [(f64, f64); 5] = [
    (0.5, 0.0),
    (1.3, -0.6),
    (-2.7, 1.9),
    (6.2, 3.1),
    (14.0, -8.5),
];

fn texture(x: f64, y: f64, seed: u32) -> f64 {
    const WAVES: [(f64, f64, f64); 8] = [
        (9.0, 0.3, 0.0),
        (13.0, 1.9, 1.0),
        (17.0, 2.6, 2.0),
        (23.0, 0.9, 0.5),
        (31.0, 4.0, 1.7),
        (41.0, 5.1, 2.9),
        (53.0, 3.3, 0.2),
        (70.0, 1.2, 4.1),
    ];
    let s = f64::from(seed);
    let mut v = 0.0;
    for (k, &(lambda, dir, phase)) in WAVES.iter().enumerate() {
        let a = dir + 0.7 * s;
        let t = (x * a.cos() + y * a.sin()) * std::f64::consts::TAU / (2.0 * lambda);
        v += (t + phase + s * k as f64).sin();
    }
    // A product term breaks the aperture problem of single gratings.
    v += 2.0 * ((x / 38.0 + s).sin() * (y / 30.0 - s).cos());
    128.0 + 11.0 * v
}

/// An rgb8 frame whose grey value at pixel (x, y) is `f(x, y)` (slightly tinted channels).
fn frame(f: impl Fn(f64, f64) -> f64) -> Vec<u8> {
    let mut out = Vec::with_capacity(3 * W * H);
    for y in 0..H {
        for x in 0..W {
            let g = f(x as f64, y as f64);
            out.push((g + 6.0).clamp(0.0, 255.0).round() as u8);
            out.push(g.clamp(0.0, 255.0).round() as u8);
            out.push((g - 9.0).clamp(0.0, 255.0).round() as u8);
        }
    }
    out
}

/// Mean endpoint error over the pixels `keep` selects (away from a 16 px border), and the
/// mean estimated flow there.
fn epe(
    p: &Perception,
    truth: impl Fn(usize, usize) -> [f64; 2],
    keep: impl Fn(usize, usize) -> bool,
) -> (f64, [f64; 2]) {
    let (dx, dy) = (p.flow_dx(), p.flow_dy());
    let (mut e, mut n, mut m) = (0.0, 0usize, [0.0; 2]);
    for y in 16..H - 16 {
        for x in 16..W - 16 {
            if !keep(x, y) {
                continue;
            }
            let i = y * W + x;
            let t = truth(x, y);
            let (u, v) = (f64::from(dx[i]), f64::from(dy[i]));
            e += ((u - t[0]).powi(2) + (v - t[1]).powi(2)).sqrt();
            m[0] += u;
            m[1] += v;
            n += 1;
        }
    }
    let n = n as f64;
    (e / n, [m[0] / n, m[1] / n])
}

/// The flow of `prev` -> `cur` on every pixel (these tests measure the flow engine everywhere,
/// not only where the image changed: `flow_region = "frame"`).
fn run(params: PerceptionParams, prev: &[u8], cur: &[u8]) -> Perception {
    let params = PerceptionParams {
        flow_region: FlowRegion::Frame,
        ..params
    };
    let mut p = Perception::new(params).unwrap();
    assert!(p.push(prev, W as u32, H as u32, "rgb8").unwrap().is_none());
    assert!(p.push(cur, W as u32, H as u32, "rgb8").unwrap().is_some());
    p
}

#[test]
fn subpixel_translations() {
    // (The defaults without their refinement, `DisParams::unrefined`, take few damped steps and
    // lean on it: they are compared with the defaults in `refinement_on_known_flows`.)
    let presets = [
        ("default", DisParams::default()),
        ("ultrafast", DisParams::ultrafast()),
        ("fast", DisParams::fast()),
        ("medium", DisParams::medium()),
    ];
    let mut failures = Vec::new();
    for (tx, ty) in TRANSLATIONS {
        let prev = frame(|x, y| texture(x, y, 0));
        // The content moved by (tx, ty): the current frame at p shows what was at p − t.
        let cur = frame(|x, y| texture(x - tx, y - ty, 0));
        for (name, dis) in presets {
            let params = PerceptionParams {
                dis,
                ..Default::default()
            };
            let p = run(params, &prev, &cur);
            let (e, m) = epe(&p, |_, _| [tx, ty], |_, _| true);
            println!(
                "translation ({tx:+.1}, {ty:+.1}) {name:9}: EPE {e:.3} px, mean flow ({:+.3}, {:+.3})",
                m[0], m[1]
            );
            if !(e < 0.2 && (m[0] - tx).abs() < 0.1 && (m[1] - ty).abs() < 0.1) {
                failures.push(format!("{name} ({tx}, {ty}): EPE {e}, mean {m:?}"));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn small_rotation() {
    let (cx, cy) = (W as f64 / 2.0, H as f64 / 2.0);
    let a = 1.5f64.to_radians();
    let (c, s) = (a.cos(), a.sin());
    // Current pixel p shows the point that was at R(−a)(p − c) + c.
    let back = |x: f64, y: f64| {
        let (u, v) = (x - cx, y - cy);
        (cx + c * u + s * v, cy - s * u + c * v)
    };
    let prev = frame(|x, y| texture(x, y, 1));
    let cur = frame(|x, y| {
        let (px, py) = back(x, y);
        texture(px, py, 1)
    });
    let p = run(PerceptionParams::default(), &prev, &cur);
    let truth = |x: usize, y: usize| {
        let (px, py) = back(x as f64, y as f64);
        [x as f64 - px, y as f64 - py]
    };
    let (e, _) = epe(&p, truth, |_, _| true);
    // Up to 1.5° · 300 px ≈ 7.9 px at the corners.
    println!("rotation 1.5° about the centre: EPE {e:.3} px");
    assert!(e < 0.3, "EPE {e}");
    // The sense of rotation: right of centre moves down (y grows), left moves up.
    let at = |x: usize, y: usize| p.flow_dy()[y * W + x];
    assert!(
        at(600, 240) > 5.0 && at(40, 240) < -5.0,
        "{} {}",
        at(600, 240),
        at(40, 240)
    );
}

#[test]
fn moving_patch_on_static_background() {
    // A 120 x 90 patch of another texture, at (300, 200) now, moved by (4.4, -1.5).
    let (x0, y0, pw, ph) = (300.0, 200.0, 120.0, 90.0);
    let (tx, ty) = (4.4, -1.5);
    let scene = |ox: f64, oy: f64| {
        move |x: f64, y: f64| {
            let (u, v) = (x - ox, y - oy);
            if (0.0..pw).contains(&u) && (0.0..ph).contains(&v) {
                255.0 - texture(u * 1.3, v * 1.3, 2)
            } else {
                texture(x, y, 3)
            }
        }
    };
    let prev = frame(scene(x0 - tx, y0 - ty));
    let cur = frame(scene(x0, y0));
    let p = run(PerceptionParams::default(), &prev, &cur);
    let inside = |x: usize, y: usize| {
        let (u, v) = (x as f64 - x0, y as f64 - y0);
        (8.0..pw - 8.0).contains(&u) && (8.0..ph - 8.0).contains(&v)
    };
    let far = |x: usize, y: usize| {
        let (u, v) = (x as f64 - x0, y as f64 - y0);
        !((-24.0..pw + 24.0).contains(&u) && (-24.0..ph + 24.0).contains(&v))
    };
    let (e_in, m_in) = epe(&p, |_, _| [tx, ty], inside);
    let (e_out, _) = epe(&p, |_, _| [0.0, 0.0], far);
    println!(
        "moving patch: EPE inside {e_in:.3} px (mean ({:+.2}, {:+.2})), static background {e_out:.3} px",
        m_in[0], m_in[1]
    );
    assert!(e_in < 0.5, "inside {e_in}");
    assert!(e_out < 0.1, "background {e_out}");

    // The segmentation finds one blob on the patch.
    let f = p.features();
    assert_eq!(f.blobs.len(), 1, "{:?}", f.blobs);
    let b = f.largest().unwrap();
    let (cx, cy) = (
        (x0 + pw / 2.0 - 0.5) / W as f64,
        (y0 + ph / 2.0 - 0.5) / H as f64,
    );
    println!(
        "patch blob: centroid ({:.4}, {:.4}) (patch centre ({cx:.4}, {cy:.4})), area {:.4}, bbox {:?}",
        b.centroid[0], b.centroid[1], b.area, b.bbox
    );
    assert!((b.centroid[0] - cx).abs() < 0.02 && (b.centroid[1] - cy).abs() < 0.02);
    let true_area = pw * ph / (W * H) as f64;
    // Patches of 8 px at a quarter resolution smear the flow ~16 px beyond the edges.
    let r = b.area / true_area;
    assert!((0.8..1.6).contains(&r), "{} vs {true_area}", b.area);
    let tb = [300, 200, 419, 289];
    assert!(
        b.bbox.iter().zip(tb).all(|(a, t)| (a - t).abs() <= 20),
        "{:?}",
        b.bbox
    );
    // The smeared rim has smaller flow: the blob's mean is a little short of the patch's.
    println!(
        "patch blob mean flow ({:+.2}, {:+.2})",
        b.mean_flow[0], b.mean_flow[1]
    );
    let [u, v] = b.mean_flow;
    let ratio = u.hypot(v) / tx.hypot(ty);
    let angle = (v.atan2(u) - ty.atan2(tx)).to_degrees();
    assert!(
        (0.6..1.05).contains(&ratio) && angle.abs() < 5.0,
        "{ratio} {angle}"
    );
    // Moving right and a little up: atan2(-1.5, 4.4) = −18.8°, bin (−18.8 + 180) / 36 = 4.48.
    println!("patch histogram {:.3?}", f.histogram);
    assert!(f.histogram[4] > 0.8, "{:?}", f.histogram);
    assert!((f.histogram.iter().sum::<f64>() - 1.0).abs() < 1e-9);
}

/// Frames whose content moved by `(tx, ty)` px, of a texture smooth at the searched levels (its
/// shortest period 45 px: 11 px at a quarter of the resolution), plus sensor noise of
/// amplitude `noise` grey levels (deterministic).
fn smooth_pair(tx: f64, ty: f64, noise: f64) -> (Vec<u8>, Vec<u8>) {
    let jitter = |x: f64, y: f64, s: f64| {
        let v = ((x * 12.9898 + y * 78.233 + s) * 0.5).sin() * 43758.5453;
        noise * 2.0 * (v - v.floor() - 0.5)
    };
    let prev = frame(|x, y| texture(0.4 * x, 0.4 * y, 5) + jitter(x, y, 0.0));
    let cur = frame(|x, y| texture(0.4 * (x - tx), 0.4 * (y - ty), 5) + jitter(x, y, 1.0));
    (prev, cur)
}

/// The variational refinement (DIS's last step per level) against the same search without it:
/// it must not add error on smooth translations, and it must remove error where the patches
/// alone are noisy: a rotation, sensor noise, a moving patch.
#[test]
fn refinement_on_known_flows() {
    let refined = PerceptionParams::default();
    let unrefined = PerceptionParams {
        dis: DisParams::unrefined(),
        ..Default::default()
    };
    let both = |prev: &[u8],
                cur: &[u8],
                truth: &dyn Fn(usize, usize) -> [f64; 2],
                keep: &dyn Fn(usize, usize) -> bool| {
        let a = epe(&run(refined, prev, cur), truth, keep).0;
        let b = epe(&run(unrefined, prev, cur), truth, keep).0;
        (a, b)
    };
    let all = |_: usize, _: usize| true;
    let mut failures = Vec::new();
    for (tx, ty) in TRANSLATIONS {
        let (prev, cur) = smooth_pair(tx, ty, 0.0);
        let (a, b) = both(&prev, &cur, &|_, _| [tx, ty], &all);
        println!(
            "smooth translation ({tx:+.1}, {ty:+.1}): EPE refined {a:.4} px, unrefined {b:.4} px"
        );
        if !(a <= b + 0.002 && a < 0.06) {
            failures.push(format!(
                "translation ({tx}, {ty}): refined {a}, unrefined {b}"
            ));
        }
    }
    for (tx, ty) in [(0.7, -0.4), (3.3, 2.1)] {
        let (prev, cur) = smooth_pair(tx, ty, 6.0);
        let (a, b) = both(&prev, &cur, &|_, _| [tx, ty], &all);
        println!("noisy translation ({tx:+.1}, {ty:+.1}), ±6 grey: EPE refined {a:.4} px, unrefined {b:.4} px");
        let better = a < 0.85 * b;
        if !better {
            failures.push(format!("noisy ({tx}, {ty}): refined {a}, unrefined {b}"));
        }
    }
    // A rotation of 2° about a point off the centre (a smooth, non-uniform field).
    let (cx, cy, ang) = (260.0, 300.0, 2.0f64.to_radians());
    let back = move |x: f64, y: f64| {
        let (u, v) = (x - cx, y - cy);
        (
            cx + ang.cos() * u + ang.sin() * v,
            cy - ang.sin() * u + ang.cos() * v,
        )
    };
    let prev = frame(|x, y| texture(0.6 * x, 0.6 * y, 6));
    let cur = frame(|x, y| {
        let (px, py) = back(x, y);
        texture(0.6 * px, 0.6 * py, 6)
    });
    let truth = move |x: usize, y: usize| {
        let (px, py) = back(x as f64, y as f64);
        [x as f64 - px, y as f64 - py]
    };
    let (a, b) = both(&prev, &cur, &truth, &all);
    println!("rotation 2°: EPE refined {a:.4} px, unrefined {b:.4} px");
    let better = a < 0.8 * b;
    if !better {
        failures.push(format!("rotation: refined {a}, unrefined {b}"));
    }
    // A textured patch moving over a static background: the patches that straddle its edge
    // smear the flow; the refinement's data terms pull it back.
    let (x0, y0, pw, ph, tx, ty) = (260.0, 170.0, 140.0, 110.0, 2.6, 1.7);
    let scene = |ox: f64, oy: f64| {
        move |x: f64, y: f64| {
            let (u, v) = (x - ox, y - oy);
            if (0.0..pw).contains(&u) && (0.0..ph).contains(&v) {
                255.0 - texture(0.7 * u, 0.7 * v, 7)
            } else {
                texture(0.6 * x, 0.6 * y, 8)
            }
        }
    };
    let (prev, cur) = (frame(scene(x0 - tx, y0 - ty)), frame(scene(x0, y0)));
    let inside = |x: usize, y: usize| {
        let (u, v) = (x as f64 - x0, y as f64 - y0);
        (0.0..pw).contains(&u) && (0.0..ph).contains(&v)
    };
    let truth = |x: usize, y: usize| if inside(x, y) { [tx, ty] } else { [0.0, 0.0] };
    let (a, b) = both(&prev, &cur, &truth, &inside);
    let (a_all, b_all) = both(&prev, &cur, &truth, &all);
    println!(
        "moving patch: EPE inside refined {a:.4} px, unrefined {b:.4} px; everywhere {a_all:.4}, {b_all:.4}"
    );
    if !(a < 0.9 * b && a_all < b_all) {
        failures.push(format!("patch: inside {a} vs {b}, all {a_all} vs {b_all}"));
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn identical_frames_have_no_motion() {
    let a = frame(|x, y| texture(x, y, 4));
    let p = run(PerceptionParams::default(), &a, &a);
    let f = p.features();
    assert!(!f.detected() && f.moving_fraction == 0.0 && f.histogram == [0.0; 10]);
    assert!(p
        .flow_dx()
        .iter()
        .chain(p.flow_dy())
        .all(|v| v.abs() < 1e-3));
}
