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
pub fn changed_cells(cur: &Plane, prev: &Plane, threshold: f32, out: &mut Vec<bool>) {
    let (w, h) = (cur.width, cur.height);
    out.clear();
    out.resize(w * h, false);
    if (prev.width, prev.height) != (w, h) || cur.data.len() != w * h || prev.data.len() != w * h {
        return;
    }
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if (cur.data[i] - prev.data[i]).abs() > threshold {
                for yy in y.saturating_sub(1)..(y + 2).min(h) {
                    for xx in x.saturating_sub(1)..(x + 2).min(w) {
                        out[yy * w + xx] = true;
                    }
                }
            }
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
