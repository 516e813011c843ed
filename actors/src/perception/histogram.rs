//! The histogram of flow directions over moving pixels (Sec. 2.3.3: the input of the
//! contingency classifier together with the joint velocities).
//!
//! Bin k of [`BINS`] covers directions [−π + k·2π/BINS, −π + (k+1)·2π/BINS) of
//! `atan2(dy, dx)` in image coordinates (x right, y down); every moving pixel counts once;
//! the histogram is normalised to sum 1 (all zeros when nothing moves).

/// Number of direction bins (the paper's 10).
pub const BINS: usize = 10;

/// The bin of the direction of (dx, dy).
pub fn bin(dx: f32, dy: f32) -> usize {
    let angle = f64::from(dy).atan2(f64::from(dx)); // −π ..= π
    let k = ((angle + std::f64::consts::PI) / std::f64::consts::TAU * BINS as f64) as usize;
    k.min(BINS - 1)
}

/// The normalised direction histogram of the flow vectors `(dx, dy)` given.
pub fn direction_histogram(flow: impl IntoIterator<Item = (f32, f32)>) -> [f64; BINS] {
    let mut h = [0.0; BINS];
    let mut n = 0usize;
    for (dx, dy) in flow {
        if dx.is_finite() && dy.is_finite() {
            h[bin(dx, dy)] += 1.0;
            n += 1;
        }
    }
    if n > 0 {
        for v in &mut h {
            *v /= n as f64;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_fall_in_their_bins() {
        // Bin width 36°: right (0°) is the start of bin 5, left (180°) wraps into bin 9.
        assert_eq!(bin(1.0, 0.0), 5);
        assert_eq!(bin(0.0, 1.0), 7); // down: +90° -> (90 + 180) / 36 = 7.5
        assert_eq!(bin(0.0, -1.0), 2); // up: −90° -> 90 / 36 = 2.5
        assert_eq!(bin(-1.0, 0.0), 9);
        assert_eq!(bin(-1.0, -1e-6), 0);
    }

    #[test]
    fn normalised_and_empty() {
        let h = direction_histogram([(1.0, 0.0), (1.0, 0.01), (0.0, 1.0), (f32::NAN, 0.0)]);
        assert!((h.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((h[5] - 2.0 / 3.0).abs() < 1e-12 && (h[7] - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(direction_histogram([]), [0.0; BINS]);
    }
}
