//! Flow only where it can matter. The moving-pixel mask keeps a pixel only where the image
//! changed ([`super::change`]), so flow outside the changed cells never reaches a feature;
//! the flow is computed on the smallest rectangle that holds every changed cell, grown by a
//! margin (the patch search and the refinement near an edge of the rectangle see only what
//! is inside it), aligned to the coarsest level's cells and to every level's patch grid (so
//! the rectangle's pyramid is the frame's pyramid cut out, level by level, and its patches
//! sit where the frame's do) and at least one patch wide at the coarsest level.
//! A still scene has no rectangle: no flow at all.

/// A rectangle of cells of the flow's finest level: columns `x0..x1`, rows `y0..y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Region {
    pub x0: usize,
    pub y0: usize,
    pub x1: usize,
    pub y1: usize,
}

impl Region {
    pub fn width(&self) -> usize {
        self.x1 - self.x0
    }

    pub fn height(&self) -> usize {
        self.y1 - self.y0
    }

    /// The same rectangle `k` levels coarser: the cells it touches.
    pub fn coarser(&self, k: usize) -> Region {
        let up = |v: usize| (v + (1 << k) - 1) >> k;
        Region {
            x0: self.x0 >> k,
            y0: self.y0 >> k,
            x1: up(self.x1),
            y1: up(self.y1),
        }
    }
}

/// How to grow the changed cells into the flow's rectangle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Growth {
    /// Cells added on every side.
    pub margin: usize,
    /// Edges on multiples of this many cells (the patch stride times 2^(coarsest − finest)).
    pub align: usize,
    /// The least width and height, cells (a patch at the coarsest level).
    pub min_side: usize,
}

/// The flow's rectangle for the changed cells `changed` (`w` x `h`, row-major); `None` when
/// nothing changed. Clamped to the plane.
pub fn flow_region(changed: &[bool], w: usize, h: usize, g: Growth) -> Option<Region> {
    let mut rows = changed
        .chunks(w.max(1))
        .enumerate()
        .filter(|(_, r)| r.contains(&true));
    let (y0, first) = rows.next()?;
    let (mut x0, mut x1) = span(first);
    let mut y1 = y0;
    for (y, row) in rows {
        let (a, b) = span(row);
        (x0, x1, y1) = (x0.min(a), x1.max(b), y);
    }
    let align = g.align.max(1);
    let down = |v: usize| v / align * align;
    let axis = |lo: usize, last: usize, len: usize| {
        let mut lo = down(lo.saturating_sub(g.margin));
        let mut hi = (last + 1 + g.margin).div_ceil(align) * align;
        // A narrow side grows around its centre, then moves back onto the plane.
        let least = g.min_side.div_ceil(align) * align;
        if hi - lo < least {
            lo = down(((lo + hi) / 2).saturating_sub(least / 2));
            hi = lo + least;
        }
        if hi > len {
            lo = down(lo.saturating_sub(hi - len));
            hi = len;
        }
        (lo, hi)
    };
    let (x0, x1) = axis(x0, x1, w);
    let (y0, y1) = axis(y0, y1, h);
    Some(Region { x0, y0, x1, y1 })
}

/// First and last index of `true` in a row that has one.
fn span(row: &[bool]) -> (usize, usize) {
    let first = row.iter().position(|&c| c).unwrap_or(0);
    let last = row.iter().rposition(|&c| c).unwrap_or(first);
    (first, last)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells(w: usize, h: usize, on: &[(usize, usize)]) -> Vec<bool> {
        let mut c = vec![false; w * h];
        for &(x, y) in on {
            c[y * w + x] = true;
        }
        c
    }

    const G: Growth = Growth {
        margin: 2,
        align: 4,
        min_side: 8,
    };

    #[test]
    fn nothing_changed_no_region() {
        assert_eq!(flow_region(&cells(40, 30, &[]), 40, 30, G), None);
    }

    #[test]
    fn the_changed_cells_grown_aligned_and_at_least_a_patch() {
        // Changed cells x 17..=26, y 10..=11: grown by 2 -> x 15..29, y 8..14, aligned to 4.
        let r = flow_region(&cells(40, 30, &[(17, 10), (26, 11)]), 40, 30, G).unwrap();
        assert_eq!((r.x0, r.x1), (12, 32));
        assert!(r.height() >= 8 && r.y0 <= 8 && r.y1 >= 14, "{r:?}");
        for v in [r.x0, r.x1, r.y0, r.y1] {
            assert_eq!(v % 4, 0, "{r:?}");
        }
    }

    #[test]
    fn a_region_at_the_border_stays_on_the_plane_and_keeps_its_size() {
        let r = flow_region(&cells(40, 30, &[(39, 29)]), 40, 30, G).unwrap();
        assert_eq!((r.x1, r.y1), (40, 30));
        assert!(r.width() >= 8 && r.height() >= 8, "{r:?}");
        let r = flow_region(&cells(40, 30, &[(0, 0)]), 40, 30, G).unwrap();
        assert_eq!((r.x0, r.y0), (0, 0));
        assert!(r.width() >= 8 && r.height() >= 8, "{r:?}");
    }

    #[test]
    fn everything_changed_is_the_whole_plane() {
        let r = flow_region(&vec![true; 40 * 30], 40, 30, G).unwrap();
        assert_eq!(
            r,
            Region {
                x0: 0,
                y0: 0,
                x1: 40,
                y1: 30
            }
        );
    }

    #[test]
    fn coarser_levels_cover_the_same_cells() {
        let r = Region {
            x0: 12,
            y0: 4,
            x1: 33,
            y1: 30,
        };
        assert_eq!(
            r.coarser(2),
            Region {
                x0: 3,
                y0: 1,
                x1: 9,
                y1: 8
            }
        );
    }
}
