//! What perception reports per frame (Alg. 1 line 4; Sec. 2.3): s_v (the centroid of the
//! largest moving blob, normalised by the image size), the flow-direction histogram h over
//! moving pixels, and the other blobs for later multi-agent work.

use super::blobs::Blob;
use super::histogram::BINS;
use lcmtypes::selfother as lcm;

/// One blob in image-normalised units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BlobFeature {
    /// (x / width, y / height), 0..1.
    pub centroid: [f64; 2],
    /// Fraction of the image's pixels.
    pub area: f64,
    /// Mean flow over the blob, px per frame.
    pub mean_flow: [f64; 2],
    /// x0, y0, x1, y1 in pixels, inclusive.
    pub bbox: [i32; 4],
}

impl BlobFeature {
    /// `b` normalised by a `width` x `height` image.
    pub fn from_blob(b: &Blob, width: usize, height: usize) -> Self {
        Self {
            centroid: [b.centroid[0] / width as f64, b.centroid[1] / height as f64],
            area: b.pixels as f64 / (width * height) as f64,
            mean_flow: b.mean_flow,
            bbox: b.bbox.map(|v| v as i32),
        }
    }

    /// As `selfother.blob_t`.
    pub fn to_lcm(&self) -> lcm::Blob {
        lcm::Blob {
            centroid: self.centroid,
            area: self.area,
            mean_flow: self.mean_flow,
            bbox: self.bbox,
        }
    }
}

/// Perception's output for one pair of frames.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Features {
    /// Every blob of at least the minimum size, largest first (empty: nothing detected).
    pub blobs: Vec<BlobFeature>,
    /// Normalised histogram of flow directions over all moving pixels (all zero if none).
    pub histogram: [f64; BINS],
    /// Mean flow over all moving pixels, px per frame (zero if none).
    pub mean_flow: [f64; 2],
    /// Moving pixels / all pixels.
    pub moving_fraction: f64,
}

impl Features {
    /// A moving blob above the size threshold exists.
    pub fn detected(&self) -> bool {
        !self.blobs.is_empty()
    }

    /// The largest blob.
    pub fn largest(&self) -> Option<&BlobFeature> {
        self.blobs.first()
    }

    /// s_v: the largest blob's normalised centroid.
    pub fn s_v(&self) -> Option<[f64; 2]> {
        self.largest().map(|b| b.centroid)
    }

    /// As `selfother.visual_features_t` (`largest` all zero when nothing is detected).
    pub fn to_lcm(&self, header: lcm::Header, frame_utime: i64) -> lcm::VisualFeatures {
        let blobs: Vec<lcm::Blob> = self.blobs.iter().map(BlobFeature::to_lcm).collect();
        lcm::VisualFeatures {
            header,
            frame_utime,
            detected: self.detected(),
            largest: blobs.first().cloned().unwrap_or_default(),
            histogram: self.histogram,
            mean_flow: self.mean_flow,
            moving_fraction: self.moving_fraction,
            num_blobs: blobs.len() as i32,
            blobs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcmtypes::runtime::Message;

    #[test]
    fn lcm_round_trip_keeps_every_field() {
        let b = Blob {
            pixels: 3072,
            centroid: [320.0, 120.0],
            mean_flow: [1.5, -2.0],
            bbox: [300, 100, 340, 140],
        };
        let f = Features {
            blobs: vec![BlobFeature::from_blob(&b, 640, 480)],
            histogram: [0.1; BINS],
            mean_flow: [1.0, 2.0],
            moving_fraction: 0.02,
        };
        assert_eq!(f.s_v(), Some([0.5, 0.25]));
        assert!((f.blobs[0].area - 0.01).abs() < 1e-15);
        let header = lcm::Header {
            utime: 7,
            seq: 1,
            source: "perception".into(),
        };
        let m = f.to_lcm(header, 42);
        assert!(m.detected && m.num_blobs == 1 && m.frame_utime == 42);
        assert_eq!(m.largest.bbox, [300, 100, 340, 140]);
        let buf = m.encode().unwrap();
        assert_eq!(buf.len(), m.encoded_size());
        let d = lcm::VisualFeatures::decode(&buf).unwrap();
        assert_eq!(d, m);
        let none = Features::default().to_lcm(lcm::Header::default(), 0);
        assert!(!none.detected && none.num_blobs == 0 && none.largest.area == 0.0);
    }
}
