//! The perception actor (Alg. 1 line 4): `CAMERA_RGB` frame n → `VISUAL_FEATURES` n, the
//! moving blob s_v and the flow histogram from dense optical flow between frames n−1 and n.
//! The first frame has no predecessor: its features say nothing was detected.

use lcmtypes::selfother::VisualFeatures;
use lcmtypes::view::ImageView;

use super::node::{header, Node, NodeError, Outbox};
use crate::channels::{CAMERA_RGB, VISUAL_FEATURES};
use crate::perception::{Features, Perception, PerceptionError, PerceptionParams};

/// Runs [`Perception`] on every frame.
pub struct PerceptionNode {
    perception: Perception,
    frames: u64,
}

impl PerceptionNode {
    pub fn new(params: PerceptionParams) -> Result<Self, PerceptionError> {
        Ok(Self {
            perception: Perception::new(params)?,
            frames: 0,
        })
    }

    /// The features of one frame (what [`Node::handle`] publishes). The frame is read where
    /// the bus holds it ([`ImageView`]): never copied.
    pub fn features(&mut self, img: &ImageView<'_>) -> Result<VisualFeatures, NodeError> {
        let bad = |why: String| Err(NodeError::rejected(why));
        let (Ok(width), Ok(height)) = (u32::try_from(img.width), u32::try_from(img.height)) else {
            return bad(format!(
                "image size {}x{} is negative",
                img.width, img.height
            ));
        };
        let channels = match img.encoding.as_str() {
            "mono8" => 1,
            _ => 3,
        };
        if i64::from(img.row_stride) != i64::from(img.width) * channels {
            return bad(format!(
                "image rows are padded (row_stride {} for {} {} pixels); only packed rows are read",
                img.row_stride, img.width, img.encoding
            ));
        }
        let h = header(PerceptionNode::NAME, img.header.utime, img.header.seq);
        let features = self
            .perception
            .push(img.data, width, height, &img.encoding)
            .map_err(NodeError::rejected)?;
        self.frames += 1;
        Ok(match features {
            Some(f) => f.to_lcm(h, img.header.utime),
            None => Features::default().to_lcm(h, img.header.utime),
        })
    }
}

impl Node for PerceptionNode {
    const NAME: &'static str = "perception";
    const INPUTS: &'static [&'static str] = &[CAMERA_RGB];
    const OUTPUTS: &'static [&'static str] = &[VISUAL_FEATURES];
    /// Behind the camera, the newest frame is the one to see (flow to it from the last frame
    /// seen).
    const LATEST_ONLY: &'static [&'static str] = &[CAMERA_RGB];

    fn handle(&mut self, _: &str, data: &[u8], out: &mut Outbox) -> Result<(), NodeError> {
        let img = ImageView::decode(data)?;
        let features = self.features(&img)?;
        out.publish(VISUAL_FEATURES, &features)
    }

    fn detail(&self) -> String {
        format!("{} frames", self.frames)
    }
}
