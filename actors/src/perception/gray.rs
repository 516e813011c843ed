//! Grayscale conversion of interleaved 8-bit colour frames (ITU-R BT.601 luma, as OpenCV's
//! `cvtColor(..., COLOR_RGB2GRAY)`: Y = 0.299 R + 0.587 G + 0.114 B), at full resolution or
//! averaged over 2^k x 2^k boxes (the pyramid level k directly, as OpenCV's DIS resizes the
//! frame straight to its finest scale with `INTER_AREA`).

use super::error::PerceptionError;
use super::plane::Plane;
use sim::image::Encoding;

/// Parses a ROS/LCM encoding string: `rgb8` or `bgr8`.
pub fn parse_encoding(name: &str) -> Result<Encoding, PerceptionError> {
    name.parse()
        .map_err(|_| PerceptionError::UnsupportedEncoding(name.to_string()))
}

/// Checks that `data` is a packed `width` x `height` 3-channel frame.
pub fn check_frame(data: &[u8], width: u32, height: u32) -> Result<(), PerceptionError> {
    let expected = 3 * width as usize * height as usize;
    if data.len() != expected {
        return Err(PerceptionError::WrongLength {
            len: data.len(),
            width,
            height,
            expected,
        });
    }
    Ok(())
}

/// Writes the luma of the packed frame `data` (channels in `encoding` order) into `out`
/// (resized to `width * height`, values 0..=255 as f32).
pub fn to_gray(
    data: &[u8],
    width: u32,
    height: u32,
    encoding: Encoding,
    out: &mut Vec<f32>,
) -> Result<(), PerceptionError> {
    check_frame(data, width, height)?;
    let (r, b) = encoding.red_blue();
    out.resize(width as usize * height as usize, 0.0);
    // Fixed point 1/1024: 306 + 601 + 117 = 1024.
    for (o, px) in out.iter_mut().zip(data.chunks_exact(3)) {
        let y = 306 * u32::from(px[r]) + 601 * u32::from(px[1]) + 117 * u32::from(px[b]);
        *o = y as f32 * (1.0 / 1024.0);
    }
    Ok(())
}

/// Writes into `out` the luma of the packed frame `data` averaged over boxes of
/// 2^`shift` x 2^`shift` pixels: `(width >> shift)` x `(height >> shift)` values (the last
/// rows and columns that do not fill a box are dropped, as repeated halving does). The sums
/// are exact integers (the same fixed-point luma as [`to_gray`], which is linear: the box's
/// 306 ΣR + 601 ΣG + 117 ΣB), scaled once: for shifts up to 3 the result is the exact mean of
/// [`to_gray`]'s values, rounded once. `acc` is scratch. `shift` must be at most 8. (The AVX2
/// copy when the CPU has it: the same results, see [`simd`].)
pub fn to_gray_box(
    data: &[u8],
    width: u32,
    height: u32,
    encoding: Encoding,
    shift: usize,
    out: &mut Plane,
    acc: &mut Vec<u16>,
) -> Result<(), PerceptionError> {
    simd::dispatch(
        #[inline(always)]
        || to_gray_box_impl(data, width, height, encoding, shift, out, acc),
    )
}

#[inline(always)]
fn to_gray_box_impl(
    data: &[u8],
    width: u32,
    height: u32,
    encoding: Encoding,
    shift: usize,
    out: &mut Plane,
    acc: &mut Vec<u16>,
) -> Result<(), PerceptionError> {
    check_frame(data, width, height)?;
    let (w, h) = (width as usize, height as usize);
    // Up to 256 rows of bytes fit a u16 sum.
    let s = 1usize << shift.min(8);
    let (ow, oh) = (w / s, h / s);
    out.resize(ow, oh);
    let used = 3 * ow * s;
    acc.resize(used, 0);
    // 1 / (1024 s²), a power of two: exact.
    let scale = 1.0 / (1024.0 * (s * s) as f32);
    let weights = luma_weights(encoding);
    for oy in 0..oh {
        // The box's rows, byte by byte (channels still interleaved): the first one sets.
        let mut rows = (oy * s..(oy + 1) * s).map(|iy| &data[3 * iy * w..][..used]);
        if s >= 2 {
            // Two rows a pass: half the passes over `acc`.
            let (r0, r1) = (rows.next().expect("row"), rows.next().expect("row"));
            for ((a, &u), &v) in acc.iter_mut().zip(r0).zip(r1) {
                *a = u16::from(u) + u16::from(v);
            }
            while let (Some(r0), Some(r1)) = (rows.next(), rows.next()) {
                for ((a, &u), &v) in acc.iter_mut().zip(r0).zip(r1) {
                    *a += u16::from(u) + u16::from(v);
                }
            }
        } else {
            for (a, &v) in acc.iter_mut().zip(rows.next().expect("row")) {
                *a = u16::from(v);
            }
        }
        let o = &mut out.data[oy * ow..][..ow];
        // A box's luma is its sums weighted by channel: fixed-length dot products for the
        // usual box sizes, which the compiler vectorises.
        match s {
            1 => box_luma::<3>(acc, o, &weights, scale),
            2 => box_luma::<6>(acc, o, &weights, scale),
            4 => box_luma::<12>(acc, o, &weights, scale),
            8 => box_luma::<24>(acc, o, &weights, scale),
            _ => {
                for (v, block) in o.iter_mut().zip(acc.chunks_exact(3 * s)) {
                    let y: u32 = block
                        .iter()
                        .zip(weights.iter().cycle())
                        .map(|(&a, &w)| u32::from(a) * w)
                        .sum();
                    *v = y as f32 * scale;
                }
            }
        }
    }
    Ok(())
}

/// The fixed-point luma weights of a pixel's three bytes in `encoding`'s order.
fn luma_weights(encoding: Encoding) -> [u32; 3] {
    let (r, b) = encoding.red_blue();
    let mut w = [601; 3];
    w[r] = 306;
    w[b] = 117;
    w
}

/// `out[i]` = the weighted sum of the `N` (3 per pixel) box sums `acc[N i..N (i + 1)]`, times
/// `scale`: integers, so in any order the same.
#[inline(always)]
fn box_luma<const N: usize>(acc: &[u16], out: &mut [f32], weights: &[u32; 3], scale: f32) {
    let w: [u32; N] = std::array::from_fn(|j| weights[j % 3]);
    for (v, block) in out.iter_mut().zip(acc.chunks_exact(N)) {
        let block: &[u16; N] = block.try_into().expect("chunks of N");
        let y: u32 = block.iter().zip(&w).map(|(&a, &w)| u32::from(a) * w).sum();
        *v = y as f32 * scale;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channel_order_is_honoured() {
        let mut g = Vec::new();
        // Pure red then pure blue.
        let data = [255, 0, 0, 0, 0, 255];
        to_gray(&data, 2, 1, Encoding::Rgb8, &mut g).unwrap();
        assert!(
            (g[0] - 76.2).abs() < 0.5 && (g[1] - 29.1).abs() < 0.5,
            "{g:?}"
        );
        to_gray(&data, 2, 1, Encoding::Bgr8, &mut g).unwrap();
        assert!(
            (g[1] - 76.2).abs() < 0.5 && (g[0] - 29.1).abs() < 0.5,
            "{g:?}"
        );
        to_gray(&[255; 3], 1, 1, Encoding::Rgb8, &mut g).unwrap();
        assert_eq!(g[0], 255.0);
    }

    #[test]
    fn box_luma_is_the_mean_of_the_pixels_luma() {
        // 9 x 5 pixels, varied colours; boxes of 1, 2 and 4 (odd remainders dropped).
        let data: Vec<u8> = (0..9 * 5 * 3)
            .map(|i| ((i * 37 + i * i) % 256) as u8)
            .collect();
        let mut full = Vec::new();
        to_gray(&data, 9, 5, Encoding::Bgr8, &mut full).unwrap();
        let (mut out, mut acc) = (Plane::default(), Vec::new());
        for shift in 0..3 {
            to_gray_box(&data, 9, 5, Encoding::Bgr8, shift, &mut out, &mut acc).unwrap();
            let s = 1 << shift;
            assert_eq!((out.width, out.height), (9 / s, 5 / s));
            for oy in 0..out.height {
                for ox in 0..out.width {
                    let mut m = 0.0f64;
                    for y in oy * s..(oy + 1) * s {
                        for x in ox * s..(ox + 1) * s {
                            m += f64::from(full[y * 9 + x]);
                        }
                    }
                    m /= (s * s) as f64;
                    let got = f64::from(out.data[oy * out.width + ox]);
                    assert!(
                        (got - m).abs() < 1e-4,
                        "shift {shift} ({ox}, {oy}): {got} vs {m}"
                    );
                }
            }
        }
        assert!(matches!(
            to_gray_box(&data, 9, 6, Encoding::Rgb8, 1, &mut out, &mut acc),
            Err(PerceptionError::WrongLength { .. })
        ));
    }

    /// The AVX2 copy and the baseline one give the same values, bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_and_baseline_agree_bit_for_bit() {
        if !simd::avx2() {
            return;
        }
        let data: Vec<u8> = (0..67 * 41 * 3)
            .map(|i| ((i * 131 + i / 7) % 256) as u8)
            .collect();
        let (mut a, mut b, mut acc) = (Plane::default(), Plane::default(), Vec::new());
        for shift in 0..4 {
            to_gray_box_impl(&data, 67, 41, Encoding::Rgb8, shift, &mut a, &mut acc).unwrap();
            // SAFETY: AVX2 is present (checked above).
            unsafe {
                simd::with_avx2(
                    #[inline(always)]
                    || to_gray_box_impl(&data, 67, 41, Encoding::Rgb8, shift, &mut b, &mut acc),
                )
            }
            .unwrap();
            assert_eq!(a, b);
        }
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let mut g = Vec::new();
        assert!(matches!(
            to_gray(&[0; 5], 1, 2, Encoding::Rgb8, &mut g),
            Err(PerceptionError::WrongLength { expected: 6, .. })
        ));
        assert!(matches!(
            parse_encoding("mono8"),
            Err(PerceptionError::UnsupportedEncoding(_))
        ));
        assert_eq!(parse_encoding("bgr8").unwrap(), Encoding::Bgr8);
    }
}
