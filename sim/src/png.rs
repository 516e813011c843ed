//! Frames to PNG files, and contact sheets: several frames reduced and tiled in one picture,
//! optionally with the true hand positions marked (green: self, red: other).

use crate::image::{Encoding, Image};
use crate::truth::Truth;
use std::io::Write;
use std::path::Path;

/// Writing a PNG failed.
#[derive(Debug, thiserror::Error)]
pub enum PngError {
    #[error("cannot write {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("cannot encode PNG: {0}")]
    Encode(#[from] ::png::EncodingError),
}

/// The PNG file of `image` (always stored as RGB).
pub fn encode(image: &Image) -> Result<Vec<u8>, PngError> {
    let rgb;
    let data = if image.encoding == Encoding::Rgb8 {
        &image.data
    } else {
        rgb = image.to_encoding(Encoding::Rgb8);
        &rgb.data
    };
    let mut out = Vec::new();
    {
        let mut enc = ::png::Encoder::new(&mut out, image.width, image.height);
        enc.set_color(::png::ColorType::Rgb);
        enc.set_depth(::png::BitDepth::Eight);
        enc.set_compression(::png::Compression::Fast);
        let mut w = enc.write_header()?;
        w.write_image_data(data)?;
        w.finish()?;
    }
    Ok(out)
}

/// Writes `image` to `path` as PNG.
pub fn write(path: &Path, image: &Image) -> Result<(), PngError> {
    let bytes = encode(image)?;
    let io = |source| PngError::Io {
        path: path.display().to_string(),
        source,
    };
    let mut f = std::fs::File::create(path).map_err(io)?;
    f.write_all(&bytes).map_err(io)
}

/// Marks pixel (x, y) with a cross of `rgb`, `arm` pixels long, on a dark outline.
pub fn mark(image: &mut Image, x: f64, y: f64, rgb: [u8; 3], arm: i64) {
    let (cx, cy) = (x.round() as i64, y.round() as i64);
    for d in -arm..=arm {
        for o in [-1, 1] {
            image.set_rgb(cx + d, cy + o, [0, 0, 0]);
            image.set_rgb(cx + o, cy + d, [0, 0, 0]);
        }
    }
    for d in -arm..=arm {
        image.set_rgb(cx + d, cy, rgb);
        image.set_rgb(cx, cy + d, rgb);
    }
}

/// Marks every visible hand of `truth` on `image`.
pub fn mark_hands(image: &mut Image, truth: &Truth) {
    for h in truth.hands.iter().filter(|h| h.visible) {
        let rgb = if h.is_self {
            [40, 255, 40]
        } else {
            [255, 40, 40]
        };
        mark(image, h.pixel[0], h.pixel[1], rgb, 6);
    }
}

/// Tiles `frames`, each reduced by `factor` (box filter), `columns` per row, with 4-pixel
/// white gutters. All frames must be the size of the first; the sheet is RGB.
pub fn contact_sheet(frames: &[Image], columns: usize, factor: u32) -> Image {
    let Some(first) = frames.first() else {
        return Image::new(0, 0, Encoding::Rgb8);
    };
    let factor = factor.max(1);
    let columns = columns.clamp(1, frames.len());
    let rows = frames.len().div_ceil(columns);
    let (tw, th) = (first.width / factor, first.height / factor);
    let gutter = 4;
    let width = columns as u32 * (tw + gutter) + gutter;
    let height = rows as u32 * (th + gutter) + gutter;
    let mut sheet = Image::new(width, height, Encoding::Rgb8);
    sheet.data.fill(255);
    let n = f64::from(factor * factor);
    for (k, frame) in frames.iter().enumerate() {
        let ox = gutter + (k % columns) as u32 * (tw + gutter);
        let oy = gutter + (k / columns) as u32 * (th + gutter);
        for y in 0..th.min(frame.height / factor) {
            for x in 0..tw.min(frame.width / factor) {
                let mut sum = [0.0f64; 3];
                for dy in 0..factor {
                    for dx in 0..factor {
                        let px = frame
                            .rgb(i64::from(x * factor + dx), i64::from(y * factor + dy))
                            .unwrap_or([0; 3]);
                        for c in 0..3 {
                            sum[c] += f64::from(px[c]);
                        }
                    }
                }
                let rgb = sum.map(|s| (s / n).round() as u8);
                sheet.set_rgb(i64::from(ox + x), i64::from(oy + y), rgb);
            }
        }
    }
    sheet
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trips_and_bgr_is_stored_as_rgb() {
        let mut im = Image::new(5, 3, Encoding::Bgr8);
        im.set_rgb(2, 1, [200, 100, 50]);
        let bytes = encode(&im).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let dec = ::png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (5, 3));
        let i = 3 * (5 + 2);
        assert_eq!(&buf[i..i + 3], &[200, 100, 50]);
    }

    #[test]
    fn contact_sheet_tiles_reduced_frames() {
        let mut a = Image::new(8, 4, Encoding::Rgb8);
        a.data.fill(100);
        let mut b = Image::new(8, 4, Encoding::Bgr8);
        b.set_rgb(0, 0, [255, 0, 0]);
        b.set_rgb(1, 0, [255, 0, 0]);
        b.set_rgb(0, 1, [255, 0, 0]);
        b.set_rgb(1, 1, [255, 0, 0]);
        let sheet = contact_sheet(&[a, b.clone(), b], 2, 2);
        assert_eq!(
            (sheet.width, sheet.height),
            (2 * (4 + 4) + 4, 2 * (2 + 4) + 4)
        );
        assert_eq!(sheet.rgb(4, 4), Some([100, 100, 100]));
        assert_eq!(sheet.rgb(12, 4), Some([255, 0, 0]));
        assert_eq!(sheet.rgb(13, 4), Some([0, 0, 0]));
        assert_eq!(sheet.rgb(0, 0), Some([255, 255, 255]));
    }
}
