//! Ground-truth optical flow of the moving solids, for perception tests: per pixel of the
//! current frame that shows a moving solid, the displacement (current pixel − the pixel the
//! same surface point had in the previous frame). The renderer fills it
//! ([`crate::render::Renderer::flow`]); the static background has no flow (the camera is still).

/// A dense flow field, row-major.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FlowField {
    pub width: usize,
    pub height: usize,
    /// Pixels showing a moving solid (whose flow is known, possibly zero).
    pub moving: Vec<bool>,
    pub dx: Vec<f32>,
    pub dy: Vec<f32>,
    /// False when there was no previous frame to compare with (all zero then).
    pub valid: bool,
}

impl FlowField {
    /// All zero, `width` x `height` (keeps its allocation).
    pub fn reset(&mut self, width: usize, height: usize) {
        let n = width * height;
        self.width = width;
        self.height = height;
        self.moving.clear();
        self.moving.resize(n, false);
        self.dx.clear();
        self.dx.resize(n, 0.0);
        self.dy.clear();
        self.dy.resize(n, 0.0);
        self.valid = false;
    }

    /// The flow at (x, y) if a moving solid is seen there.
    pub fn at(&self, x: i64, y: i64) -> Option<[f32; 2]> {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return None;
        }
        let i = y as usize * self.width + x as usize;
        self.moving[i].then(|| [self.dx[i], self.dy[i]])
    }

    /// Pixels whose flow is longer than `min_px`.
    pub fn count_moving(&self, min_px: f32) -> usize {
        let m2 = min_px * min_px;
        (0..self.moving.len())
            .filter(|&i| self.moving[i] && self.dx[i] * self.dx[i] + self.dy[i] * self.dy[i] > m2)
            .count()
    }
}
