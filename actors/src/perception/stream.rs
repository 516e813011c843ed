//! The perception pipeline over a stream of frames: grayscale, pyramid, DIS flow against the
//! previous frame, moving-pixel mask (|flow| > threshold), connected components, features.

use super::blobs::Components;
use super::change::changed_cells;
use super::dis::DisFlow;
use super::error::PerceptionError;
use super::features::{BlobFeature, Features};
use super::gray::{check_frame, parse_encoding};
use super::histogram::direction_histogram;
use super::params::PerceptionParams;
use super::pyramid::Pyramid;

/// Feeds frames one by one; keeps the previous frame's pyramid and every buffer.
#[derive(Debug, Clone)]
pub struct Perception {
    params: PerceptionParams,
    dis: DisFlow,
    cur: Pyramid,
    prev: Pyramid,
    have_prev: bool,
    mask: Vec<bool>,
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
            mask: Vec::new(),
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
            self.dis.compute(&self.cur, &self.prev);
            self.segment();
            true
        } else {
            false
        };
        std::mem::swap(&mut self.cur, &mut self.prev);
        self.have_prev = true;
        Ok(out.then_some(&self.features))
    }

    /// The last flow's x components (current − previous position, px), row-major.
    pub fn flow_dx(&self) -> &[f32] {
        self.dis.dx()
    }

    /// The last flow's y components.
    pub fn flow_dy(&self) -> &[f32] {
        self.dis.dy()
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
        let (w, h) = (self.dis.width(), self.dis.height());
        let (dx, dy) = (self.dis.dx(), self.dis.dy());
        let t2 = p.moving_threshold * p.moving_threshold;
        self.mask.clear();
        self.mask
            .extend(dx.iter().zip(dy).map(|(u, v)| u * u + v * v > t2));
        if p.change_threshold > 0.0 {
            let level = p
                .dis
                .finest_scale
                .min(self.cur.levels.len().saturating_sub(1));
            let (cur, prev) = (&self.cur.levels[level], &self.prev.levels[level]);
            changed_cells(cur, prev, p.change_threshold, &mut self.changed);
            let (cw, ch) = (cur.width.max(1), cur.height.max(1));
            for (y, row) in self.mask.chunks_mut(w.max(1)).enumerate() {
                let cells = &self.changed[((y >> level).min(ch - 1) * cw)..][..cw];
                for (x, m) in row.iter_mut().enumerate() {
                    *m &= cells[(x >> level).min(cw - 1)];
                }
            }
        }
        let (mut n, mut su, mut sv) = (0usize, 0.0f64, 0.0f64);
        for ((&m, &u), &v) in self.mask.iter().zip(dx).zip(dy) {
            if m {
                n += 1;
                su += f64::from(u);
                sv += f64::from(v);
            }
        }
        let f = &mut self.features;
        f.moving_fraction = n as f64 / (w * h) as f64;
        f.mean_flow = if n > 0 {
            [su / n as f64, sv / n as f64]
        } else {
            [0.0; 2]
        };
        f.histogram = direction_histogram(
            self.mask
                .iter()
                .zip(dx.iter().zip(dy))
                .filter(|(m, _)| **m)
                .map(|(_, (&u, &v))| (u, v)),
        );
        let blobs = self.components.label(
            &self.mask,
            dx,
            dy,
            w,
            h,
            p.eight_connected,
            p.min_blob_pixels,
        );
        f.blobs.clear();
        f.blobs
            .extend(blobs.iter().map(|b| BlobFeature::from_blob(b, w, h)));
    }
}
