//! The perception pipeline over a stream of frames: grayscale, pyramid, the cells that
//! changed, DIS flow against the previous frame around them ([`super::region`]), moving-pixel
//! mask (|flow| > threshold where the image changed), connected components, features.

use super::blobs::{Components, Window};
use super::change::changed_cells;
use super::dis::DisFlow;
use super::error::PerceptionError;
use super::features::{BlobFeature, Features};
use super::gray::{check_frame, parse_encoding};
use super::histogram::direction_histogram;
use super::params::{FlowRegion, PerceptionParams};
use super::pyramid::Pyramid;
use super::region::{flow_region, Growth, Region};

/// Where the last flow was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FlowAt {
    /// On the whole frame: the flow is the engine's output.
    Frame,
    /// On a rectangle (cells of the finest level); zero elsewhere.
    Region(Region),
    /// Nowhere: nothing changed, the flow is zero.
    Nowhere,
}

/// Feeds frames one by one; keeps the previous frame's pyramid and every buffer.
#[derive(Debug, Clone)]
pub struct Perception {
    params: PerceptionParams,
    dis: DisFlow,
    cur: Pyramid,
    prev: Pyramid,
    have_prev: bool,
    /// The pyramids cut to the flow's rectangle.
    cur_part: Pyramid,
    prev_part: Pyramid,
    flow_at: FlowAt,
    /// The flow of the whole frame when it was computed on a part (zero outside it).
    dx: Vec<f32>,
    dy: Vec<f32>,
    /// The moving pixels, set only in the flow's window (`flow` clears the
    /// last one's outside it).
    mask: Vec<bool>,
    /// The flow at the mask's pixels, row by row.
    moving: Vec<(f32, f32)>,
    /// The change gate at the pixels of one row of the flow's window.
    gate: Vec<bool>,
    /// Cells of the finest flow level whose brightness changed ([`super::change`]).
    changed: Vec<bool>,
    components: Components,
    features: Features,
}

impl Perception {
    /// A pipeline with `params` (validated).
    pub fn new(params: PerceptionParams) -> Result<Self, PerceptionError> {
        params.validate()?;
        Ok(Self {
            params,
            dis: DisFlow::new(params.dis),
            cur: Pyramid::default(),
            prev: Pyramid::default(),
            have_prev: false,
            cur_part: Pyramid::default(),
            prev_part: Pyramid::default(),
            flow_at: FlowAt::Frame,
            dx: Vec::new(),
            dy: Vec::new(),
            mask: Vec::new(),
            moving: Vec::new(),
            gate: Vec::new(),
            changed: Vec::new(),
            components: Components::default(),
            features: Features::default(),
        })
    }

    pub fn params(&self) -> &PerceptionParams {
        &self.params
    }

    /// Forgets the previous frame (the next push starts a new sequence).
    pub fn reset(&mut self) {
        self.have_prev = false;
    }

    /// Takes the next frame (`rgb8` or `bgr8`, packed rows). Returns the features of the flow
    /// from the previous frame to this one, or `None` for the first frame of a sequence.
    /// A refused frame leaves the state as it was.
    pub fn push(
        &mut self,
        data: &[u8],
        width: u32,
        height: u32,
        encoding: &str,
    ) -> Result<Option<&Features>, PerceptionError> {
        let p = &self.params;
        if (width, height) != (p.width, p.height) {
            return Err(PerceptionError::WrongSize {
                width,
                height,
                expected_width: p.width,
                expected_height: p.height,
            });
        }
        check_frame(data, width, height)?;
        let encoding = parse_encoding(encoding)?;
        let (w, h) = (width as usize, height as usize);
        let (levels, _) = self.dis.levels_for(w, h);
        self.cur.build_from_frame(
            data,
            width,
            height,
            encoding,
            levels,
            self.params.dis.finest_scale,
        )?;
        let out = if self.have_prev {
            self.flow();
            self.segment();
            true
        } else {
            false
        };
        std::mem::swap(&mut self.cur, &mut self.prev);
        self.have_prev = true;
        Ok(out.then_some(&self.features))
    }

    /// The last flow's x components (current − previous position, px), row-major; zero
    /// where it was not computed (outside the changed region, [`super::region`]).
    pub fn flow_dx(&self) -> &[f32] {
        self.flow_xy().0
    }

    /// The last flow's y components.
    pub fn flow_dy(&self) -> &[f32] {
        self.flow_xy().1
    }

    fn flow_xy(&self) -> (&[f32], &[f32]) {
        flow_xy(self.flow_at, &self.dis, &self.dx, &self.dy)
    }

    /// The level whose cells the change gate and the flow's rectangle are counted in.
    fn cell_level(&self) -> usize {
        self.params
            .dis
            .finest_scale
            .min(self.cur.levels.len().saturating_sub(1))
    }

    /// The changed cells, then the flow on the whole frame, around them or nowhere.
    fn flow(&mut self) {
        let p = &self.params;
        let level = self.cell_level();
        if p.change_threshold > 0.0 {
            let (cur, prev) = (&self.cur.levels[level], &self.prev.levels[level]);
            changed_cells(cur, prev, p.change_threshold, &mut self.changed);
        }
        let (_, coarsest) = self.dis.levels_for(self.cur.width, self.cur.height);
        let plane = &self.cur.levels[level];
        let gated = p.change_threshold > 0.0;
        let at = match p.flow_region {
            FlowRegion::Frame => FlowAt::Frame,
            FlowRegion::Changed if !gated => FlowAt::Frame,
            FlowRegion::Changed => {
                let up = coarsest.saturating_sub(level);
                // On the coarsest level's cells and on the patch grid of every level, so the
                // rectangle's patches are the frame's, up to the rectangle's far edges.
                let growth = Growth {
                    margin: p.flow_margin,
                    align: p.dis.patch_stride << up,
                    min_side: p.dis.patch_size << up,
                };
                match flow_region(&self.changed, plane.width, plane.height, growth) {
                    None => FlowAt::Nowhere,
                    Some(r) if (r.width(), r.height()) == (plane.width, plane.height) => {
                        FlowAt::Frame
                    }
                    Some(r) => FlowAt::Region(r),
                }
            }
        };
        let (w, h) = (self.cur.width, self.cur.height);
        let (last, next) = (self.flow_at.window(level, w, h), at.window(level, w, h));
        // `segment` writes the mask in the new window whole: what the last one set outside it
        // goes.
        match self.mask.len() == w * h {
            true => {
                for y in last.outside(&next, w) {
                    self.mask[y].fill(false);
                }
            }
            false => {
                self.mask.clear();
                self.mask.resize(w * h, false);
            }
        }
        if at != FlowAt::Frame {
            // Zero what the last flow set, once the buffers are the frame's size.
            match self.flow_at {
                FlowAt::Region(_) if self.dx.len() == w * h => {
                    for y in last.outside(&next, w) {
                        self.dx[y.clone()].fill(0.0);
                        self.dy[y].fill(0.0);
                    }
                }
                FlowAt::Nowhere if self.dx.len() == w * h => {}
                _ => {
                    self.dx.clear();
                    self.dx.resize(w * h, 0.0);
                    self.dy.clear();
                    self.dy.resize(w * h, 0.0);
                }
            }
        }
        match at {
            FlowAt::Frame => self.dis.compute(&self.cur, &self.prev),
            FlowAt::Region(r) => {
                self.cur.crop_into(&r, level, &mut self.cur_part);
                self.prev.crop_into(&r, level, &mut self.prev_part);
                self.dis
                    .compute_from(&self.cur_part, &self.prev_part, coarsest);
                // The engine's flow of the rectangle into the frame's (rows of the same width).
                let (dis, rw) = (&self.dis, next.cols.len());
                for (k, y) in next.rows_of(w).enumerate() {
                    self.dx[y.clone()].copy_from_slice(&dis.dx()[k * rw..][..rw]);
                    self.dy[y].copy_from_slice(&dis.dy()[k * rw..][..rw]);
                }
            }
            FlowAt::Nowhere => {}
        }
        self.flow_at = at;
    }

    /// The last moving-pixel mask.
    pub fn mask(&self) -> &[bool] {
        &self.mask
    }

    /// The last features.
    pub fn features(&self) -> &Features {
        &self.features
    }

    /// Mask, components and features of the flow just computed.
    fn segment(&mut self) {
        let p = &self.params;
        let (w, h) = (self.cur.width, self.cur.height);
        let level = self.cell_level();
        // Outside the flow's rectangle nothing moves: only the rectangle is read.
        let window = self.flow_at.window(level, w, h);
        let (dx, dy) = flow_xy(self.flow_at, &self.dis, &self.dx, &self.dy);
        let t2 = p.moving_threshold * p.moving_threshold;
        let cells = &self.cur.levels[level];
        let (cw, ch) = (cells.width.max(1), cells.height.max(1));
        let gate = p.change_threshold > 0.0;
        // The change gate at the pixels of the window's columns (redone when the cell row
        // changes).
        let cols = window.cols.clone();
        self.gate.clear();
        self.gate.resize(cols.len(), true);
        let mut gate_row = None;
        // Per row, the mask in one branch-free pass, then the moving pixels' flow for the mean
        // and the histogram (in row-major order, as a pass over the mask would visit them).
        self.moving.clear();
        for y in window.rows.clone() {
            let row = y * w + cols.start..y * w + cols.end;
            let cy = (y >> level).min(ch - 1);
            if gate && gate_row != Some(cy) {
                let changed = &self.changed[cy * cw..][..cw];
                for (g, x) in self.gate.iter_mut().zip(cols.clone()) {
                    *g = changed[(x >> level).min(cw - 1)];
                }
                gate_row = Some(cy);
            }
            let (mask, u, v) = (&mut self.mask[row.clone()], &dx[row.clone()], &dy[row]);
            let mut any = false;
            for (((m, &u), &v), &g) in mask.iter_mut().zip(u).zip(v).zip(&self.gate) {
                *m = (u * u + v * v > t2) & g;
                any |= *m;
            }
            if any {
                let flows = u.iter().zip(v).zip(mask.iter());
                self.moving
                    .extend(flows.filter(|(_, &m)| m).map(|((&u, &v), _)| (u, v)));
            }
        }
        let (mut su, mut sv) = (0.0f64, 0.0f64);
        for (u, v) in &self.moving {
            su += f64::from(*u);
            sv += f64::from(*v);
        }
        let n = self.moving.len();
        let f = &mut self.features;
        f.moving_fraction = n as f64 / (w * h) as f64;
        f.mean_flow = if n > 0 {
            [su / n as f64, sv / n as f64]
        } else {
            [0.0; 2]
        };
        f.histogram = direction_histogram(self.moving.iter().copied());
        let mask = &self.mask;
        let blobs = self.components.label_within(
            mask,
            dx,
            dy,
            w,
            window,
            p.eight_connected,
            p.min_blob_pixels,
        );
        f.blobs.clear();
        f.blobs
            .extend(blobs.iter().map(|b| BlobFeature::from_blob(b, w, h)));
    }
}

impl FlowAt {
    /// The pixels the flow was computed on, in a `w` x `h` frame whose cells are of `level`.
    fn window(self, level: usize, w: usize, h: usize) -> Window {
        match self {
            FlowAt::Frame => Window {
                cols: 0..w,
                rows: 0..h,
            },
            FlowAt::Region(r) => Window {
                cols: (r.x0 << level)..(r.x1 << level).min(w),
                rows: (r.y0 << level)..(r.y1 << level).min(h),
            },
            FlowAt::Nowhere => Window {
                cols: 0..0,
                rows: 0..0,
            },
        }
    }
}

/// The frame's flow: the engine's (computed on the whole frame) or the pasted one.
fn flow_xy<'a>(
    at: FlowAt,
    dis: &'a DisFlow,
    dx: &'a [f32],
    dy: &'a [f32],
) -> (&'a [f32], &'a [f32]) {
    match at {
        FlowAt::Frame => (dis.dx(), dis.dy()),
        FlowAt::Region(_) | FlowAt::Nowhere => (dx, dy),
    }
}
