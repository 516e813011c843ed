//! Messages read in place: the big byte array borrowed from the encoded bytes instead of
//! copied into a `Vec`. A 640x480 `CAMERA_RGB` frame is 921,600 bytes; perception only reads
//! it (into its grey pyramid), so it reads it through [`ImageView`] and the frame the bus
//! delivered is the only copy there is.
//!
//! A view accepts exactly the bytes [`Message::decode`] accepts, with the same errors (the
//! tests below check both on every truncation and on corrupted size fields).

use crate::runtime::{expect_end, read_fingerprint, string, Primitive, Reader};
use crate::selfother::{Header, Image};
use crate::{DecodeError, Message};

/// `selfother.image_t` with `data` borrowed from the encoded message.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageView<'a> {
    pub header: Header,
    pub width: i32,
    pub height: i32,
    /// Bytes per row.
    pub row_stride: i32,
    /// `rgb8`, `bgr8` or `mono8`.
    pub encoding: String,
    /// The pixels, `size` bytes.
    pub data: &'a [u8],
}

impl<'a> ImageView<'a> {
    /// Reads an encoded `image_t` (fingerprint first), borrowing its pixels from `bytes`.
    pub fn decode(bytes: &'a [u8]) -> Result<Self, DecodeError> {
        let field = |name| move |k| DecodeError::new(Image::TYPE_NAME, name, k);
        let mut r = Reader::new(bytes);
        read_fingerprint::<Image>(&mut r)?;
        let header = Header::decode_body(&mut r)?;
        let width = i32::decode(&mut r).map_err(field("width"))?;
        let height = i32::decode(&mut r).map_err(field("height"))?;
        let row_stride = i32::decode(&mut r).map_err(field("row_stride"))?;
        let encoding = string::decode(&mut r).map_err(field("encoding"))?;
        let size = i32::decode(&mut r).map_err(field("size"))?;
        let n = r.array_len(i64::from(size), 1).map_err(field("data"))?;
        let data = r.take(n).map_err(field("data"))?;
        expect_end::<Image>(&r)?;
        Ok(Self {
            header,
            width,
            height,
            row_stride,
            encoding,
            data,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image() -> Image {
        Image {
            header: Header {
                utime: 1_234_567,
                seq: 42,
                source: "sim".into(),
            },
            width: 4,
            height: 3,
            row_stride: 12,
            encoding: "rgb8".into(),
            size: 36,
            data: (0..36).collect(),
        }
    }

    fn same(view: &ImageView<'_>, msg: &Image) {
        assert_eq!(view.header, msg.header);
        assert_eq!(
            (view.width, view.height, view.row_stride, view.data.len()),
            (msg.width, msg.height, msg.row_stride, msg.size as usize)
        );
        assert_eq!(view.encoding, msg.encoding);
        assert_eq!(view.data, &msg.data[..]);
    }

    #[test]
    fn reads_what_decode_reads_and_borrows_the_pixels() {
        let bytes = image().encode().unwrap();
        let view = ImageView::decode(&bytes).unwrap();
        same(&view, &Image::decode(&bytes).unwrap());
        let at = view.data.as_ptr() as usize - bytes.as_ptr() as usize;
        assert_eq!(
            at,
            bytes.len() - 36,
            "the pixels are the message's last bytes, in place"
        );
    }

    #[test]
    fn refuses_what_decode_refuses_with_the_same_error() {
        let good = image().encode().unwrap();
        let mut cases: Vec<Vec<u8>> = (0..good.len()).map(|n| good[..n].to_vec()).collect();
        cases.push([&good[..], &[0]].concat()); // a trailing byte
        let mut fingerprint = good.clone();
        fingerprint[0] ^= 1;
        cases.push(fingerprint);
        let size_at = good.len() - 36 - 4;
        for size in [-1i32, 37, i32::MAX] {
            let mut bad = good.clone();
            bad[size_at..size_at + 4].copy_from_slice(&size.to_be_bytes());
            cases.push(bad);
        }
        for bytes in &cases {
            let want = Image::decode(bytes).expect_err("a broken message");
            let got = ImageView::decode(bytes).expect_err("a broken message");
            assert_eq!(got.to_string(), want.to_string(), "{} bytes", bytes.len());
        }
    }
}
