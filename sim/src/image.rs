//! A camera frame: 8-bit colour, interleaved, rows packed (`row_stride = 3 * width`), in the
//! channel order of its [`Encoding`] — as `sensor_msgs/Image` and `selfother.image_t` carry it.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Channel order of a colour frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum Encoding {
    /// Red, green, blue (the real TIAGo's driver).
    #[default]
    #[serde(rename = "rgb8")]
    Rgb8,
    /// Blue, green, red (TIAGo in Gazebo).
    #[serde(rename = "bgr8")]
    Bgr8,
}

impl Encoding {
    /// The ROS encoding string.
    pub fn name(self) -> &'static str {
        match self {
            Encoding::Rgb8 => "rgb8",
            Encoding::Bgr8 => "bgr8",
        }
    }

    /// Byte offsets of red and blue in a pixel (green is always 1).
    pub fn red_blue(self) -> (usize, usize) {
        match self {
            Encoding::Rgb8 => (0, 2),
            Encoding::Bgr8 => (2, 0),
        }
    }
}

impl fmt::Display for Encoding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An encoding string that is neither `rgb8` nor `bgr8`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown image encoding {0:?} (expected rgb8 or bgr8)")]
pub struct UnknownEncoding(pub String);

impl FromStr for Encoding {
    type Err = UnknownEncoding;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "rgb8" => Ok(Encoding::Rgb8),
            "bgr8" => Ok(Encoding::Bgr8),
            other => Err(UnknownEncoding(other.to_string())),
        }
    }
}

/// An 8-bit, 3-channel frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub encoding: Encoding,
    /// `3 * width * height` bytes, row-major, channels in `encoding` order.
    pub data: Vec<u8>,
}

impl Image {
    /// A black frame.
    pub fn new(width: u32, height: u32, encoding: Encoding) -> Self {
        Self {
            width,
            height,
            encoding,
            data: vec![0; 3 * width as usize * height as usize],
        }
    }

    /// Bytes per row.
    pub fn row_stride(&self) -> usize {
        3 * self.width as usize
    }

    /// The pixel at (x, y) as [r, g, b]; `None` outside the frame.
    pub fn rgb(&self, x: i64, y: i64) -> Option<[u8; 3]> {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return None;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        let (r, b) = self.encoding.red_blue();
        Some([self.data[i + r], self.data[i + 1], self.data[i + b]])
    }

    /// Sets the pixel at (x, y) from [r, g, b]; ignored outside the frame.
    pub fn set_rgb(&mut self, x: i64, y: i64, rgb: [u8; 3]) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        let (r, b) = self.encoding.red_blue();
        self.data[i + r] = rgb[0];
        self.data[i + 1] = rgb[1];
        self.data[i + b] = rgb[2];
    }

    /// The same picture in another channel order.
    pub fn to_encoding(&self, encoding: Encoding) -> Image {
        let mut out = self.clone();
        if encoding != self.encoding {
            for px in out.data.chunks_exact_mut(3) {
                px.swap(0, 2);
            }
            out.encoding = encoding;
        }
        out
    }

    /// The `CAMERA_RGB` message for this frame.
    pub fn to_lcm(&self, header: lcmtypes::selfother::Header) -> lcmtypes::selfother::Image {
        self.message(header, self.data.clone())
    }

    /// The encoded `CAMERA_RGB` message of this frame, its pixels copied once: into the
    /// message's bytes (they move into the message for the encoding, and back).
    pub fn encode_lcm(
        &mut self,
        header: lcmtypes::selfother::Header,
    ) -> Result<Vec<u8>, lcmtypes::EncodeError> {
        use lcmtypes::Message;
        let data = std::mem::take(&mut self.data);
        let mut msg = self.message(header, data);
        let bytes = msg.encode();
        self.data = std::mem::take(&mut msg.data);
        bytes
    }

    fn message(
        &self,
        header: lcmtypes::selfother::Header,
        data: Vec<u8>,
    ) -> lcmtypes::selfother::Image {
        lcmtypes::selfother::Image {
            header,
            width: self.width as i32,
            height: self.height as i32,
            row_stride: self.row_stride() as i32,
            encoding: self.encoding.name().to_string(),
            size: data.len() as i32,
            data,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channel_order_round_trips() {
        let mut im = Image::new(4, 2, Encoding::Bgr8);
        im.set_rgb(1, 1, [10, 20, 30]);
        assert_eq!(im.rgb(1, 1), Some([10, 20, 30]));
        let i = 3 * (4 + 1);
        assert_eq!(&im.data[i..i + 3], &[30, 20, 10]);
        let rgb = im.to_encoding(Encoding::Rgb8);
        assert_eq!(&rgb.data[i..i + 3], &[10, 20, 30]);
        assert_eq!(rgb.rgb(1, 1), Some([10, 20, 30]));
        assert_eq!(im.rgb(4, 0), None);
        assert_eq!("bgr8".parse::<Encoding>(), Ok(Encoding::Bgr8));
        assert!("mono8".parse::<Encoding>().is_err());
        let msg = im.to_lcm(Default::default());
        assert_eq!(
            (msg.width, msg.height, msg.row_stride, msg.size),
            (4, 2, 12, 24)
        );
        assert_eq!(msg.encoding, "bgr8");
    }
}
