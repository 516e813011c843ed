//! Grayscale conversion of interleaved 8-bit colour frames (ITU-R BT.601 luma, as OpenCV's
//! `cvtColor(..., COLOR_RGB2GRAY)`: Y = 0.299 R + 0.587 G + 0.114 B).

use super::error::PerceptionError;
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
