//! Perception (Alg. 1 line 4): dense optical flow between consecutive frames, the moving-pixel
//! mask, its blobs, and the features s_v and h.

pub mod blobs;
pub mod change;
pub mod dis;
pub mod error;
pub mod features;
pub mod gray;
pub mod histogram;
pub mod params;
pub mod plane;
pub mod pyramid;
pub mod region;
pub mod stream;
pub mod variational;

pub use error::PerceptionError;
pub use features::{BlobFeature, Features};
pub use params::{DisParams, FlowRegion, PerceptionParams, VariationalParams};
pub use stream::Perception;
