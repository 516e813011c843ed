//! Connected components of the moving-pixel mask (one pass with union-find over provisional
//! labels, keeping only the previous row's labels), and per-component statistics: pixel count,
//! centroid, mean flow, bounding box (gathered per provisional label, then merged into the
//! roots).

/// One connected blob of moving pixels, in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Number of pixels.
    pub pixels: usize,
    /// Centroid (x, y), px (pixel centres at integer coordinates).
    pub centroid: [f64; 2],
    /// Mean flow over the blob, px per frame.
    pub mean_flow: [f64; 2],
    /// x0, y0, x1, y1 inclusive.
    pub bbox: [u32; 4],
}

#[derive(Debug, Clone, Copy)]
struct Acc {
    n: usize,
    sx: f64,
    sy: f64,
    su: f64,
    sv: f64,
    bbox: [u32; 4],
}

impl Acc {
    fn pixel(x: u32, y: u32) -> Self {
        Self {
            n: 0,
            sx: 0.0,
            sy: 0.0,
            su: 0.0,
            sv: 0.0,
            bbox: [x, y, x, y],
        }
    }

    fn add(&mut self, x: u32, y: u32, u: f32, v: f32) {
        self.n += 1;
        self.sx += f64::from(x);
        self.sy += f64::from(y);
        self.su += f64::from(u);
        self.sv += f64::from(v);
        self.bbox = [
            self.bbox[0].min(x),
            self.bbox[1].min(y),
            self.bbox[2].max(x),
            self.bbox[3].max(y),
        ];
    }

    fn merge(&mut self, o: &Acc) {
        self.n += o.n;
        self.sx += o.sx;
        self.sy += o.sy;
        self.su += o.su;
        self.sv += o.sv;
        self.bbox = [
            self.bbox[0].min(o.bbox[0]),
            self.bbox[1].min(o.bbox[1]),
            self.bbox[2].max(o.bbox[2]),
            self.bbox[3].max(o.bbox[3]),
        ];
    }
}

/// The labeller and its buffers (reused between frames).
#[derive(Debug, Clone, Default)]
pub struct Components {
    /// Provisional labels of the previous and the current row.
    prev_row: Vec<u32>,
    row: Vec<u32>,
    parent: Vec<u32>,
    acc: Vec<Acc>,
    blobs: Vec<Blob>,
}

const NONE: u32 = u32::MAX;

fn find(parent: &mut [u32], mut a: u32) -> u32 {
    while parent[a as usize] != a {
        let g = parent[parent[a as usize] as usize];
        parent[a as usize] = g; // path halving
        a = g;
    }
    a
}

fn union(parent: &mut [u32], a: u32, b: u32) -> u32 {
    let (ra, rb) = (find(parent, a), find(parent, b));
    let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
    parent[hi as usize] = lo;
    lo
}

/// A rectangle of pixels: columns `cols`, rows `rows`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Window {
    pub cols: std::ops::Range<usize>,
    pub rows: std::ops::Range<usize>,
}

impl Window {
    /// Each row's index range in a row-major plane `width` wide.
    pub fn rows_of(&self, width: usize) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        self.rows
            .clone()
            .map(move |y| y * width + self.cols.start..y * width + self.cols.end)
    }

    /// The index ranges, row by row, of this window's pixels outside `next` (what is left to
    /// clear when `next` is written over a plane that held this window).
    pub fn outside<'a>(
        &'a self,
        next: &'a Window,
        width: usize,
    ) -> impl Iterator<Item = std::ops::Range<usize>> + 'a {
        let (a, b) = (self.cols.start, self.cols.end);
        self.rows.clone().flat_map(move |y| {
            let row = |x0: usize, x1: usize| (x0 < x1).then_some(y * width + x0..y * width + x1);
            let parts = match next.rows.contains(&y) && !next.cols.is_empty() {
                true => [row(a, b.min(next.cols.start)), row(a.max(next.cols.end), b)],
                false => [row(a, b), None],
            };
            parts.into_iter().flatten()
        })
    }
}

impl Components {
    /// Labels `mask` (`width` x `height`, row-major), keeps the components of at least
    /// `min_pixels`, sorted largest first (ties: top-left first). `dx`/`dy` give the flow
    /// averaged per blob.
    #[allow(clippy::too_many_arguments)]
    pub fn label(
        &mut self,
        mask: &[bool],
        dx: &[f32],
        dy: &[f32],
        width: usize,
        height: usize,
        eight: bool,
        min_pixels: usize,
    ) -> &[Blob] {
        let whole = Window {
            cols: 0..width,
            rows: 0..height,
        };
        self.label_within(mask, dx, dy, width, whole, eight, min_pixels)
    }

    /// [`Components::label`] of a mask that is false outside `window`: the same blobs,
    /// found by reading the window only.
    #[allow(clippy::too_many_arguments)]
    pub fn label_within(
        &mut self,
        mask: &[bool],
        dx: &[f32],
        dy: &[f32],
        width: usize,
        window: Window,
        eight: bool,
        min_pixels: usize,
    ) -> &[Blob] {
        self.prev_row.clear();
        self.prev_row.resize(width, NONE);
        self.row.clear();
        self.row.resize(width, NONE);
        self.parent.clear();
        self.acc.clear();
        for y in window.rows {
            let m = &mask[y * width..][..width];
            let (u, v) = (&dx[y * width..][..width], &dy[y * width..][..width]);
            let end = window.cols.end;
            let mut x = window.cols.start;
            while x < end {
                if !m[x] {
                    // A run of still pixels at once: most of the window is still.
                    let run = m[x..end].iter().position(|&b| b).map_or(end, |p| x + p);
                    self.row[x..run].fill(NONE);
                    x = run;
                    continue;
                }
                let mut l = NONE;
                let join = |l: &mut u32, n: u32, parent: &mut Vec<u32>| {
                    if n != NONE {
                        *l = if *l == NONE { n } else { union(parent, *l, n) };
                    }
                };
                if x > 0 {
                    join(&mut l, self.row[x - 1], &mut self.parent);
                }
                if y > 0 {
                    join(&mut l, self.prev_row[x], &mut self.parent);
                    if eight {
                        if x > 0 {
                            join(&mut l, self.prev_row[x - 1], &mut self.parent);
                        }
                        if x + 1 < width {
                            join(&mut l, self.prev_row[x + 1], &mut self.parent);
                        }
                    }
                }
                let (xu, yu) = (x as u32, y as u32);
                if l == NONE {
                    l = self.parent.len() as u32;
                    self.parent.push(l);
                    self.acc.push(Acc::pixel(xu, yu));
                }
                self.row[x] = l;
                self.acc[l as usize].add(xu, yu, u[x], v[x]);
                x += 1;
            }
            std::mem::swap(&mut self.prev_row, &mut self.row);
        }
        // Every provisional label's statistics into its root (a root is its set's smallest
        // label, so a root's own entry is never moved).
        for l in 0..self.parent.len() {
            let r = find(&mut self.parent, l as u32) as usize;
            if r != l {
                let a = self.acc[l];
                self.acc[r].merge(&a);
                self.acc[l].n = 0;
            }
        }
        self.blobs.clear();
        for a in &self.acc {
            if a.n > 0 && a.n >= min_pixels.max(1) {
                let n = a.n as f64;
                self.blobs.push(Blob {
                    pixels: a.n,
                    centroid: [a.sx / n, a.sy / n],
                    mean_flow: [a.su / n, a.sv / n],
                    bbox: a.bbox,
                });
            }
        }
        self.blobs.sort_by(|a, b| {
            b.pixels
                .cmp(&a.pixels)
                .then(a.bbox[1].cmp(&b.bbox[1]))
                .then(a.bbox[0].cmp(&b.bbox[0]))
        });
        &self.blobs
    }

    /// The blobs of the last [`Components::label`].
    pub fn blobs(&self) -> &[Blob] {
        &self.blobs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_windows_pixels_outside_another() {
        let w = 10;
        let pixels = |r: &mut dyn Iterator<Item = std::ops::Range<usize>>| {
            let mut v: Vec<usize> = r.flatten().collect();
            v.sort();
            v
        };
        let win =
            |x: std::ops::Range<usize>, y: std::ops::Range<usize>| Window { cols: x, rows: y };
        let brute = |a: &Window, b: &Window| {
            let inside =
                |win: &Window, i: usize| win.cols.contains(&(i % w)) && win.rows.contains(&(i / w));
            (0..w * 8)
                .filter(|&i| inside(a, i) && !inside(b, i))
                .collect::<Vec<_>>()
        };
        let cases = [
            (win(2..7, 1..5), win(4..9, 3..7)),
            (win(2..7, 1..5), win(3..5, 2..3)),
            (win(2..7, 1..5), win(0..10, 0..8)),
            (win(2..7, 1..5), win(0..0, 0..0)),
            (win(2..7, 1..5), win(8..9, 1..5)),
            (win(0..0, 0..0), win(1..3, 1..3)),
        ];
        for (a, b) in cases {
            assert_eq!(
                pixels(&mut a.outside(&b, w)),
                brute(&a, &b),
                "{a:?} outside {b:?}"
            );
        }
    }

    fn mask(rows: &[&str]) -> (Vec<bool>, usize, usize) {
        let w = rows[0].len();
        let m = rows
            .iter()
            .flat_map(|r| r.bytes().map(|b| b == b'#'))
            .collect();
        (m, w, rows.len())
    }

    #[test]
    fn u_shape_merges_and_diagonals_depend_on_connectivity() {
        let (m, w, h) = mask(&[
            "#..#....", //
            "#..#..#.", //
            "####...#", //
            "........",
        ]);
        let z = vec![0.0; w * h];
        let mut c = Components::default();
        let b4 = c.label(&m, &z, &z, w, h, false, 1).to_vec();
        assert_eq!(
            b4.iter().map(|b| b.pixels).collect::<Vec<_>>(),
            vec![8, 1, 1]
        );
        assert_eq!(b4[0].bbox, [0, 0, 3, 2]);
        assert!((b4[0].centroid[0] - 1.5).abs() < 1e-12);
        assert!((b4[0].centroid[1] - 10.0 / 8.0).abs() < 1e-12);
        let b8 = c.label(&m, &z, &z, w, h, true, 1).to_vec();
        assert_eq!(b8.iter().map(|b| b.pixels).collect::<Vec<_>>(), vec![8, 2]);
        assert_eq!(b8[1].bbox, [6, 1, 7, 2]);
        assert_eq!(c.label(&m, &z, &z, w, h, true, 3).len(), 1);
    }

    /// Components by flood fill, pixel by pixel: (pixels, bbox, centroid x 1000, mean dx x 1000).
    fn flood(
        m: &[bool],
        dx: &[f32],
        w: usize,
        h: usize,
        eight: bool,
    ) -> Vec<(usize, [u32; 4], [i64; 3])> {
        let mut seen = vec![false; w * h];
        let mut out = Vec::new();
        for s in 0..w * h {
            if !m[s] || seen[s] {
                continue;
            }
            seen[s] = true;
            let (mut stack, mut px) = (vec![s], Vec::new());
            while let Some(i) = stack.pop() {
                px.push(i);
                let (x, y) = ((i % w) as isize, (i / w) as isize);
                for (ox, oy) in [
                    (-1, 0),
                    (1, 0),
                    (0, -1),
                    (0, 1),
                    (-1, -1),
                    (1, -1),
                    (-1, 1),
                    (1, 1),
                ]
                .into_iter()
                .take(if eight { 8 } else { 4 })
                {
                    let (nx, ny) = (x + ox, y + oy);
                    if nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h {
                        let j = ny as usize * w + nx as usize;
                        if m[j] && !seen[j] {
                            seen[j] = true;
                            stack.push(j);
                        }
                    }
                }
            }
            let n = px.len();
            let xs = px.iter().map(|&i| (i % w) as u32);
            let ys = px.iter().map(|&i| (i / w) as u32);
            let bbox = [
                xs.clone().min().unwrap(),
                ys.clone().min().unwrap(),
                xs.clone().max().unwrap(),
                ys.clone().max().unwrap(),
            ];
            let c = |v: f64| (v / n as f64 * 1000.0).round() as i64;
            let sx: f64 = xs.map(f64::from).sum();
            let sy: f64 = ys.map(f64::from).sum();
            let su: f64 = px.iter().map(|&i| f64::from(dx[i])).sum();
            out.push((n, bbox, [c(sx), c(sy), c(su)]));
        }
        out.sort();
        out
    }

    #[test]
    fn matches_a_flood_fill_on_random_masks() {
        let (w, h) = (37, 23);
        let mut state = 12345u64;
        for density in [0.3, 0.45, 0.6] {
            let m: Vec<bool> = (0..w * h)
                .map(|_| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((state >> 33) as f64 / (1u64 << 31) as f64) < density
                })
                .collect();
            let dx: Vec<f32> = (0..w * h).map(|i| (i % 7) as f32 - 3.0).collect();
            for eight in [false, true] {
                let mut c = Components::default();
                let mut got: Vec<_> = c
                    .label(&m, &dx, &dx, w, h, eight, 1)
                    .iter()
                    .map(|b| {
                        let r = |v: f64| (v * 1000.0).round() as i64;
                        (
                            b.pixels,
                            b.bbox,
                            [r(b.centroid[0]), r(b.centroid[1]), r(b.mean_flow[0])],
                        )
                    })
                    .collect();
                got.sort();
                assert_eq!(
                    got,
                    flood(&m, &dx, w, h, eight),
                    "density {density} eight {eight}"
                );
            }
        }
    }

    #[test]
    fn mean_flow_per_blob() {
        let (m, w, h) = mask(&["##.#"]);
        let dx = [1.0, 3.0, 9.0, -4.0];
        let dy = [0.0, 2.0, 9.0, 5.0];
        let mut c = Components::default();
        let b = c.label(&m, &dx, &dy, w, h, true, 1);
        assert_eq!(b[0].mean_flow, [2.0, 1.0]);
        assert_eq!(b[1].mean_flow, [-4.0, 5.0]);
    }
}
