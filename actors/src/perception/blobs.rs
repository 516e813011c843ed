//! Connected components of the moving-pixel mask (two-pass labelling with union-find), and
//! per-component statistics: pixel count, centroid, mean flow, bounding box.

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

#[derive(Debug, Clone, Copy, Default)]
struct Acc {
    n: usize,
    sx: f64,
    sy: f64,
    su: f64,
    sv: f64,
    bbox: [u32; 4],
}

/// The labeller and its buffers (reused between frames).
#[derive(Debug, Clone, Default)]
pub struct Components {
    labels: Vec<u32>,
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
        self.labels.clear();
        self.labels.resize(width * height, NONE);
        self.parent.clear();
        for y in 0..height {
            for x in 0..width {
                let i = y * width + x;
                if !mask[i] {
                    continue;
                }
                let mut l = NONE;
                let join = |l: &mut u32, n: u32, parent: &mut Vec<u32>| {
                    if n != NONE {
                        *l = if *l == NONE { n } else { union(parent, *l, n) };
                    }
                };
                if x > 0 {
                    join(&mut l, self.labels[i - 1], &mut self.parent);
                }
                if y > 0 {
                    let up = i - width;
                    join(&mut l, self.labels[up], &mut self.parent);
                    if eight {
                        if x > 0 {
                            join(&mut l, self.labels[up - 1], &mut self.parent);
                        }
                        if x + 1 < width {
                            join(&mut l, self.labels[up + 1], &mut self.parent);
                        }
                    }
                }
                if l == NONE {
                    l = self.parent.len() as u32;
                    self.parent.push(l);
                }
                self.labels[i] = l;
            }
        }
        self.acc.clear();
        self.acc.resize(self.parent.len(), Acc::default());
        for y in 0..height {
            for x in 0..width {
                let i = y * width + x;
                let l = self.labels[i];
                if l == NONE {
                    continue;
                }
                let r = find(&mut self.parent, l) as usize;
                let a = &mut self.acc[r];
                let (xu, yu) = (x as u32, y as u32);
                if a.n == 0 {
                    a.bbox = [xu, yu, xu, yu];
                } else {
                    a.bbox = [
                        a.bbox[0].min(xu),
                        a.bbox[1].min(yu),
                        a.bbox[2].max(xu),
                        a.bbox[3].max(yu),
                    ];
                }
                a.n += 1;
                a.sx += x as f64;
                a.sy += y as f64;
                a.su += f64::from(dx[i]);
                a.sv += f64::from(dy[i]);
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
