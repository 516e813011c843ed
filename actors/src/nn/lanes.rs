//! L samples side by side ("lanes": `x[i][l]` is value i of sample l), and e^x and tanh over
//! slices of lanes, written so the compiler turns them into vector code (no calls, no branches:
//! every lane takes the same path and the edge cases are selects). They are `#[inline(always)]`,
//! so a caller run through [`simd::dispatch`] gets them in AVX2. libm evaluates them one
//! value at a time behind a call, which made them the larger half of the MDN's training time
//! (20 tanh and 24 exp per sample and step).
//!
//! Both reduce x = k ln 2 + r with |r| ≤ ln 2 / 2 (Cody & Waite: ln 2 in two parts, so k ln 2 is
//! exact) and evaluate e^r − 1 by its Taylor series to r¹³ (the next term is below 5e-18 · |r|),
//! then e^x = 2^k (1 + (e^r − 1)). Accuracy, checked against libm in the tests: within 2 ulp
//! for e^x from e^-708 to the largest double, and tanh within 4 ulp, relative, everywhere (it is
//! computed from e^(2|a|) − 1 without cancellation). Not bit-identical to libm, and not meant to
//! be: the MDN uses these in training and prediction alike.

/// ln 2's leading 32 bits (the last 21 of its 53 are zero: k · LN2_HI is exact for
/// |k| < 2^21) and the rest (fdlibm's split).
const LN2_HI: f64 = 0.693_147_180_369_123_8; // bits 0x3fe62e42fee00000
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10; // bits 0x3dea39ef35793c76
/// 1.5 · 2^52: adding it rounds a value below 2^51 to an integer, which then sits in the low bits.
const SHIFTER: f64 = 6_755_399_441_055_744.0;
/// Above this e^x overflows.
const EXP_MAX: f64 = 709.782_712_893_384;
/// Below this (e^x < 3.3e-308) e^x is returned as 0: the MDN only adds such terms to 1.
const EXP_MIN: f64 = -708.0;
/// tanh(a) rounds to ±1 for |a| above this.
const TANH_ONE: f64 = 19.1;

/// x = k ln 2 + r: (r, k), k as a two's-complement integer. For |x| ≤ 710 (the callers clamp).
#[inline(always)]
fn reduce(x: f64) -> (f64, u64) {
    let t = x * std::f64::consts::LOG2_E + SHIFTER;
    let k = t - SHIFTER;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // k is in t's low bits.
    (r, t.to_bits().wrapping_sub(SHIFTER.to_bits()))
}

/// 2^(k + offset) for −1022 ≤ k + offset ≤ 1023: the exponent field is k + offset + 1023.
#[inline(always)]
fn pow2(k: u64, offset: i64) -> f64 {
    f64::from_bits(k.wrapping_add((1023 + offset) as u64) << 52)
}

/// e^r − 1 for |r| ≤ ln 2 / 2: Taylor to r¹³ by Horner.
#[inline(always)]
fn expm1_reduced(r: f64) -> f64 {
    const C: [f64; 13] = [
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let mut p = C[12];
    for c in C[..12].iter().rev() {
        p = p * r + c;
    }
    p * r
}

/// e^x for every lane: +∞ above the overflow threshold, 0 below the normal range, NaN for NaN.
#[inline(always)]
pub fn exp_in_place(x: &mut [f64]) {
    for x in x.iter_mut() {
        // NaN stays NaN through the clamp and the arithmetic.
        let clamped = x.clamp(EXP_MIN, EXP_MAX);
        let (r, k) = reduce(clamped);
        // 2^k as 2 · 2^(k−1): k reaches 1024 just below the overflow threshold.
        let half = pow2(k, -1);
        let e = 2.0 * (half + half * expm1_reduced(r));
        *x = if *x > EXP_MAX {
            f64::INFINITY
        } else if *x < EXP_MIN {
            0.0
        } else {
            e
        };
    }
}

/// tanh for every lane in place: tanh(a) = sign(a) · m / (m + 2) with m = e^(2|a|) − 1
/// (= 2^k (e^r − 1) + (2^k − 1), exact in sign and size for small |a|); ±1 beyond ±19.1; NaN
/// for NaN.
#[inline(always)]
pub fn tanh_in_place(a: &mut [f64]) {
    for a in a.iter_mut() {
        let x = 2.0 * a.abs();
        let (r, k) = reduce(if x > 2.0 * TANH_ONE { 0.0 } else { x });
        let scale = pow2(k, 0);
        let m = scale * expm1_reduced(r) + (scale - 1.0);
        let t = if x > 2.0 * TANH_ONE {
            1.0
        } else {
            m / (m + 2.0)
        };
        *a = t.copysign(*a);
    }
}

/// L samples' values side by side: `out[i][l] = rows[l][i]`.
#[inline(always)]
pub fn side_by_side<const N: usize, const L: usize>(rows: &[[f64; N]; L]) -> [[f64; L]; N] {
    std::array::from_fn(|i| std::array::from_fn(|l| rows[l][i]))
}

/// Sample `l`'s values out of lanes.
#[inline(always)]
pub fn lane<const N: usize, const L: usize>(x: &[[f64; L]; N], l: usize) -> [f64; N] {
    std::array::from_fn(|i| x[i][l])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place between two finite doubles of the same sign.
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        assert_eq!(a.is_sign_negative(), b.is_sign_negative(), "{a} vs {b}");
        a.to_bits().abs_diff(b.to_bits())
    }

    /// 200,001 points evenly over [lo, hi], and the libm values.
    fn grid(lo: f64, hi: f64) -> Vec<f64> {
        (0..=200_000)
            .map(|i| lo + (hi - lo) * i as f64 / 200_000.0)
            .collect()
    }

    fn exp(x: &[f64]) -> Vec<f64> {
        let mut e = x.to_vec();
        exp_in_place(&mut e);
        e
    }

    #[test]
    fn ln2_is_split_as_fdlibm_splits_it() {
        assert_eq!(LN2_HI.to_bits(), 0x3fe6_2e42_fee0_0000);
        assert_eq!(LN2_LO.to_bits(), 0x3dea_39ef_3579_3c76);
        assert_eq!(
            LN2_HI.to_bits() & 0x1f_ffff,
            0,
            "k · LN2_HI exact for |k| < 2^21"
        );
    }

    #[test]
    fn lanes_transpose() {
        let rows = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]];
        let x = side_by_side(&rows);
        assert_eq!(x, [[1.0, 4.0], [2.0, 5.0], [3.0, 6.0]]);
        assert_eq!((lane(&x, 0), lane(&x, 1)), (rows[0], rows[1]));
    }

    #[test]
    fn exp_is_within_2_ulp_of_libm_from_e_minus_708_to_overflow() {
        for (lo, hi) in [(-708.0, 709.78), (-1.0, 1.0), (-1e-6, 1e-6)] {
            let x = grid(lo, hi);
            let worst = x.iter().zip(exp(&x)).map(|(x, e)| ulps(e, x.exp())).max();
            assert!(worst <= Some(2), "[{lo}, {hi}]: {worst:?} ulp");
        }
        assert_eq!(exp(&[0.0]), [1.0]);
        assert!(ulps(exp(&[1.0])[0], std::f64::consts::E) <= 1);
    }

    #[test]
    fn exp_edges_overflow_underflow_and_nan() {
        let e = exp(&[
            710.0,
            f64::INFINITY,
            -708.1,
            -1e300,
            f64::NEG_INFINITY,
            f64::NAN,
        ]);
        assert_eq!(e[..5], [f64::INFINITY, f64::INFINITY, 0.0, 0.0, 0.0]);
        assert!(e[5].is_nan());
        assert!(exp(&[EXP_MAX])[0].is_finite() && exp(&[EXP_MIN])[0] > 0.0);
    }

    #[test]
    fn tanh_is_within_4_ulp_of_libm_everywhere() {
        for (lo, hi) in [(-25.0, 25.0), (-0.5, 0.5), (-1e-8, 1e-8), (18.0, 20.0)] {
            let x = grid(lo, hi);
            let mut t = x.clone();
            tanh_in_place(&mut t);
            let worst = t
                .iter()
                .zip(&x)
                .map(|(t, x)| ulps(*t, x.tanh()))
                .max()
                .unwrap();
            assert!(worst <= 4, "[{lo}, {hi}]: {worst} ulp");
        }
        let mut a = [
            0.0,
            -0.0,
            1e-300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        tanh_in_place(&mut a);
        assert_eq!(a[..5], [0.0, -0.0, 1e-300, 1.0, -1.0]);
        assert!(a[1].is_sign_negative() && a[5].is_nan());
    }
}
