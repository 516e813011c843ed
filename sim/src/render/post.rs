//! Camera effects applied to a finished frame: a global brightness gain (light flicker) and
//! per-pixel, per-channel Gaussian noise. The noise comes from a table of Gaussian samples
//! drawn once; each row of each frame reads it from an offset drawn from that frame's own
//! stream, so frame k's noise depends only on (seed, k) and costs a table read per byte.

use crate::config::CameraConfig;
use crate::rng::Rng;

const TABLE: usize = 1 << 16;

/// Noise and flicker for one run.
#[derive(Debug, Clone)]
pub struct Post {
    table: Vec<i16>,
    sigma: f64,
    flicker: f64,
    flicker_hz: f64,
    phase: f64,
    seed: u64,
}

impl Post {
    /// Effects for rows of `stride` bytes.
    pub fn new(cfg: &CameraConfig, seed: u64, stride: usize) -> Self {
        let mut rng = Rng::stream(seed, "camera-noise-table");
        let table = if cfg.noise_sigma > 0.0 {
            (0..TABLE + stride)
                .map(|_| {
                    (cfg.noise_sigma * rng.gaussian())
                        .round()
                        .clamp(-255.0, 255.0) as i16
                })
                .collect()
        } else {
            Vec::new()
        };
        Self {
            table,
            sigma: cfg.noise_sigma,
            flicker: cfg.flicker,
            flicker_hz: cfg.flicker_hz,
            phase: Rng::stream(seed, "flicker-phase").range([0.0, std::f64::consts::TAU]),
            seed,
        }
    }

    /// The brightness gain of frame `frame` taken at time `t` (1 without flicker).
    pub fn gain(&self, frame: u64, t: f64) -> f64 {
        if self.flicker <= 0.0 {
            return 1.0;
        }
        let jitter = Rng::indexed(self.seed, "flicker", frame)
            .gaussian()
            .clamp(-2.0, 2.0);
        let wave = (std::f64::consts::TAU * self.flicker_hz * t + self.phase).sin();
        1.0 + self.flicker * (0.7 * wave + 0.3 * jitter)
    }

    /// Writes `src` with gain and noise into `dst` (the same length; rows of `stride` bytes).
    #[inline(always)]
    pub fn apply(&self, src: &[u8], dst: &mut [u8], stride: usize, frame: u64, t: f64) {
        let gain = (self.gain(frame, t) * 256.0).round() as i32;
        let noisy = self.sigma > 0.0 && self.table.len() >= TABLE + stride;
        if gain == 256 && !noisy {
            dst.copy_from_slice(src);
            return;
        }
        let mut rng = Rng::indexed(self.seed, "camera-noise", frame);
        for (row, out) in src.chunks_exact(stride).zip(dst.chunks_exact_mut(stride)) {
            if noisy {
                let start = rng.below(TABLE);
                let noise = &self.table[start..start + stride];
                if gain == 256 {
                    // No flicker: the same sums in 16 bits, which the compiler vectorises.
                    for ((o, p), n) in out.iter_mut().zip(row).zip(noise) {
                        *o = (i16::from(*p) + *n).clamp(0, 255) as u8;
                    }
                } else {
                    for ((o, p), n) in out.iter_mut().zip(row).zip(noise) {
                        let v = ((i32::from(*p) * gain) >> 8) + i32::from(*n);
                        *o = v.clamp(0, 255) as u8;
                    }
                }
            } else {
                for (o, p) in out.iter_mut().zip(row) {
                    *o = ((i32::from(*p) * gain) >> 8).clamp(0, 255) as u8;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `data` after [`Post::apply`].
    fn applied(post: &Post, data: &mut [u8], stride: usize, frame: u64, t: f64) {
        let src = data.to_vec();
        post.apply(&src, data, stride, frame, t);
    }

    fn cfg(sigma: f64, flicker: f64) -> CameraConfig {
        CameraConfig {
            noise_sigma: sigma,
            flicker,
            ..Default::default()
        }
    }

    #[test]
    fn noise_has_the_configured_spread_and_is_seeded() {
        let stride = 300;
        let post = Post::new(&cfg(3.0, 0.0), 1, stride);
        let mut a = vec![128u8; stride * 200];
        applied(&post, &mut a, stride, 0, 0.0);
        let n = a.len() as f64;
        let mean = a.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        let var = a
            .iter()
            .map(|&v| (f64::from(v) - mean).powi(2))
            .sum::<f64>()
            / n;
        assert!((mean - 128.0).abs() < 0.2, "{mean}");
        assert!((var.sqrt() - 3.0).abs() < 0.2, "{}", var.sqrt());
        let mut b = vec![128u8; stride * 200];
        applied(&post, &mut b, stride, 0, 0.0);
        assert_eq!(a, b);
        let mut c = vec![128u8; stride * 200];
        applied(&post, &mut c, stride, 1, 0.0);
        assert_ne!(a, c, "another frame, other noise");
        let mut d = vec![128u8; stride * 200];
        applied(
            &Post::new(&cfg(3.0, 0.0), 2, stride),
            &mut d,
            stride,
            0,
            0.0,
        );
        assert_ne!(a, d, "another seed, other noise");
    }

    #[test]
    fn flicker_changes_brightness_and_none_leaves_frames_alone() {
        let stride = 30;
        let quiet = Post::new(&cfg(0.0, 0.0), 1, stride);
        let mut a = vec![100u8; stride * 10];
        applied(&quiet, &mut a, stride, 3, 0.1);
        assert!(a.iter().all(|&v| v == 100));
        let flick = Post::new(&cfg(0.0, 0.1), 1, stride);
        let gains: Vec<f64> = (0..30)
            .map(|k| flick.gain(k, f64::from(k as u32) / 30.0))
            .collect();
        assert!(gains.iter().all(|g| (0.75..=1.25).contains(g)));
        let spread = gains.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - gains.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(spread > 0.05, "{gains:?}");
    }
}
