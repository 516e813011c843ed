//! Perception (Alg. 1 line 4): dense optical flow between consecutive frames, the moving-pixel
//! mask, its blobs, and the features s_v and h.

pub mod histogram;
