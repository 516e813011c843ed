//! Change gating of the moving-pixel mask: a pixel can only move where the image changed.
//!
//! Dense flow of the DIS kind fills every pixel, and on repeating textures (tiles, stripes,
//! concentric rings) the patch search can lock onto a neighbouring period and report several
//! pixels of flow where nothing moves. The brightness there does not change between the two
//! frames, so the temporal difference vetoes it: the mask keeps a pixel only if the mean grey
//! level of its cell (a pixel of the flow's finest pyramid level, a 2^s x 2^s box average) or
//! of a neighbouring cell changed by more than a threshold. The dilation by one cell keeps the
//! inside of a moving object whose own texture is uniform.

use super::plane::Plane;

/// Marks the cells of `cur` and `prev` (same size) whose value changed by more than
/// `threshold` grey levels, or that touch such a cell (8-neighbourhood). `out` gets one entry
/// per cell, row-major; planes of different sizes mark nothing as changed.
///
/// Branch-free and in place: the cells that changed, then the dilation as two sweeps per axis
/// (towards the end, each entry takes its predecessor, still as it was; then towards the start,
/// each takes its successor, which holds both of theirs by then).
pub fn changed_cells(cur: &Plane, prev: &Plane, threshold: f32, out: &mut Vec<bool>) {
    let (w, h) = (cur.width, cur.height);
    out.clear();
    out.resize(w * h, false);
    if (prev.width, prev.height) != (w, h) || cur.data.len() != w * h || prev.data.len() != w * h {
        return;
    }
    for (o, (c, p)) in out.iter_mut().zip(cur.data.iter().zip(&prev.data)) {
        *o = (c - p).abs() > threshold;
    }
    for line in out.chunks_exact_mut(w) {
        for x in (1..w).rev() {
            line[x] |= line[x - 1];
        }
        for x in 1..w {
            line[x - 1] |= line[x];
        }
    }
    for y in (1..h).rev() {
        let (above, rest) = out.split_at_mut(y * w);
        for (o, a) in rest[..w].iter_mut().zip(&above[(y - 1) * w..]) {
            *o |= *a;
        }
    }
    for y in 1..h {
        let (above, rest) = out.split_at_mut(y * w);
        for (a, o) in above[(y - 1) * w..].iter_mut().zip(&rest[..w]) {
            *a |= *o;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(w: usize, h: usize, f: impl Fn(usize, usize) -> f32) -> Plane {
        Plane {
            width: w,
            height: h,
            data: (0..w * h).map(|i| f(i % w, i / w)).collect(),
        }
    }

    #[test]
    fn a_changed_cell_marks_itself_and_its_neighbours_only() {
        let prev = plane(6, 5, |x, y| (x * 7 + y * 3) as f32);
        let mut cur = prev.clone();
        cur.data[2 * 6 + 3] += 10.0; // (3, 2)
        cur.data[0] += 1.0; // below the threshold
        let mut out = Vec::new();
        changed_cells(&cur, &prev, 2.0, &mut out);
        let marked: Vec<(usize, usize)> = (0..30)
            .filter(|&i| out[i])
            .map(|i| (i % 6, i / 6))
            .collect();
        let want: Vec<(usize, usize)> = (1..4).flat_map(|y| (2..5).map(move |x| (x, y))).collect();
        assert_eq!(marked, want);
    }

    /// The sweeps mark what the definition does: every cell within one cell of a change.
    #[test]
    fn the_sweeps_are_the_dilation_by_definition() {
        for (w, h) in [(1, 1), (1, 7), (9, 1), (13, 8), (40, 30)] {
            let prev = plane(w, h, |_, _| 0.0);
            let cur = plane(w, h, |x, y| {
                if (x * 31 + y * 17) % 11 == 0 {
                    9.0
                } else {
                    0.0
                }
            });
            let mut out = Vec::new();
            changed_cells(&cur, &prev, 2.0, &mut out);
            for y in 0..h {
                for x in 0..w {
                    let near = (y.saturating_sub(1)..(y + 2).min(h)).any(|yy| {
                        (x.saturating_sub(1)..(x + 2).min(w)).any(|xx| cur.data[yy * w + xx] > 0.0)
                    });
                    assert_eq!(out[y * w + x], near, "{w}x{h} at ({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn an_unchanged_image_marks_nothing_and_corners_stay_in_bounds() {
        let p = plane(4, 3, |x, y| (x + y) as f32);
        let mut out = Vec::new();
        changed_cells(&p, &p, 0.5, &mut out);
        assert!(out.iter().all(|c| !c));
        let mut cur = p.clone();
        cur.data[11] = 100.0; // the last cell
        changed_cells(&cur, &p, 0.5, &mut out);
        assert_eq!(out.iter().filter(|c| **c).count(), 4);
        let other = plane(3, 3, |_, _| 0.0);
        changed_cells(&cur, &other, 0.5, &mut out);
        assert!(out.iter().all(|c| !c), "sizes differ: nothing changed");
    }
}
