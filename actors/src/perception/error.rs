//! Why a frame was refused by perception.

/// A frame perception cannot use (never a panic: the caller gets this and drops the frame).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PerceptionError {
    /// The frame is not the size perception was configured for.
    #[error("frame is {width}x{height}, expected {expected_width}x{expected_height}")]
    WrongSize {
        width: u32,
        height: u32,
        expected_width: u32,
        expected_height: u32,
    },
    /// The byte buffer does not hold `3 * width * height` bytes.
    #[error("frame buffer has {len} bytes, {width}x{height} rgb8/bgr8 needs {expected}")]
    WrongLength {
        len: usize,
        width: u32,
        height: u32,
        expected: usize,
    },
    /// Neither `rgb8` nor `bgr8`.
    #[error("unsupported image encoding {0:?} (expected rgb8 or bgr8)")]
    UnsupportedEncoding(String),
    /// The configured size is too small for the patch size (or zero).
    #[error("image size {width}x{height} too small for patches of {patch_size} px")]
    TooSmall {
        width: u32,
        height: u32,
        patch_size: usize,
    },
    /// A parameter is out of its range.
    #[error("invalid perception parameter {name}: {reason}")]
    InvalidParameter {
        name: &'static str,
        reason: &'static str,
    },
}
