//! The histogram of flow directions over moving pixels (Sec. 2.3.3: the input of the
//! contingency classifier together with the joint velocities).
//!
//! Bin k of [`BINS`] covers directions [−π + k·2π/BINS, −π + (k+1)·2π/BINS) of
//! `atan2(dy, dx)` in image coordinates (x right, y down); every moving pixel counts once;
//! the histogram is normalised to sum 1 (all zeros when nothing moves).

use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Number of direction bins (the paper's 10).
pub const BINS: usize = 10;

/// The bin of the direction of (dx, dy): `atan2`'s, found without it where that is certain.
pub fn bin(dx: f32, dy: f32) -> usize {
    let (x, y) = (f64::from(dx), f64::from(dy));
    let (ax, ay) = (x.abs(), y.abs());
    // Zeros (signed: ±π are different bins) and non-finite values go the exact way.
    if !(ax > 0.0 && ay > 0.0 && ax.is_finite() && ay.is_finite()) {
        return bin_exact(dx, dy);
    }
    let z = ax.min(ay) / ax.max(ay);
    let mut angle = atan_unit(z);
    if ay > ax {
        angle = FRAC_PI_2 - angle;
    }
    if x < 0.0 {
        angle = PI - angle;
    }
    if y < 0.0 {
        angle = -angle;
    }
    let s = (angle + PI) / TAU * BINS as f64;
    // The approximation is within 2e-5 rad, 3.2e-5 of a bin: further than `EDGE` from a
    // bin's edge, `atan2`'s angle lies in the same bin.
    const EDGE: f64 = 1e-3;
    let f = s - s.floor();
    if !(EDGE..=1.0 - EDGE).contains(&f) {
        return bin_exact(dx, dy);
    }
    (s as usize).min(BINS - 1)
}

/// The bin by `atan2` (the definition).
fn bin_exact(dx: f32, dy: f32) -> usize {
    let angle = f64::from(dy).atan2(f64::from(dx)); // −π ..= π
    let k = ((angle + PI) / TAU * BINS as f64) as usize;
    k.min(BINS - 1)
}

/// atan(z) for z in [0, 1] within 2e-5 rad (Abramowitz & Stegun 4.4.49: 1.15e-5 here).
fn atan_unit(z: f64) -> f64 {
    let z2 = z * z;
    z * (0.999_866_0
        + z2 * (-0.330_299_5 + z2 * (0.180_141_0 + z2 * (-0.085_133_0 + z2 * 0.020_835_1))))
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
    fn the_fast_bin_is_atan2_s_everywhere() {
        // Directions on a fine circle (every bin edge among them), random vectors of every
        // length, and the axes with signed zeros.
        let mut cases: Vec<(f32, f32)> = (0..36_000)
            .map(|k| {
                let a = k as f64 * TAU / 36_000.0;
                (a.cos() as f32, a.sin() as f32)
            })
            .collect();
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..200_000 {
            let scale = 10f64.powf(6.0 * next());
            cases.push(((next() * scale) as f32, (next() * scale) as f32));
        }
        for z in [0.0f32, -0.0] {
            cases.extend([(1.0, z), (-1.0, z), (z, 1.0), (z, -1.0), (z, z), (z, -z)]);
        }
        cases.extend([(f32::MIN_POSITIVE, 1e-45), (3e38, -3e38), (-1e-40, 2e-40)]);
        for (dx, dy) in cases {
            assert_eq!(bin(dx, dy), bin_exact(dx, dy), "({dx:e}, {dy:e})");
        }
    }

    #[test]
    fn the_approximation_is_within_its_bound() {
        for k in 0..=100_000 {
            let z = k as f64 / 100_000.0;
            assert!((atan_unit(z) - z.atan()).abs() < 2e-5, "{z}");
        }
    }

    #[test]
    fn normalised_and_empty() {
        let h = direction_histogram([(1.0, 0.0), (1.0, 0.01), (0.0, 1.0), (f32::NAN, 0.0)]);
        assert!((h.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((h[5] - 2.0 / 3.0).abs() < 1e-12 && (h[7] - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(direction_histogram([]), [0.0; BINS]);
    }
}
