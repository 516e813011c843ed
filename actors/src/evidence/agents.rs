//! Is more than one agent in view? The paper's s_v is the largest moving blob, which is right
//! while one agent moves in front of the camera. When two move at once — my reflection and a
//! person walking past the mirror — the largest blob is often the other, and learning from it
//! teaches the forward model someone else's hand. Two agents show as moving blobs far apart
//! in the same frame: one arm's blobs (hand, forearm, their flicker) lie close together.
//! Once that has been seen for long enough the scene holds two agents for the rest of the
//! trial, and s_v becomes the blob I most likely moved ([`super::BlobChoice::Auto`]).
//!
//! Pure: frames come in as the seen blobs' centroids.

/// Counts the frames whose seen blobs spread wider than one agent's.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentsInView {
    /// Centroids further apart than this (normalised units) are two agents.
    spread: f64,
    /// … in this many frames (not necessarily consecutive).
    frames: usize,
    seen: usize,
}

impl AgentsInView {
    pub fn new(spread: f64, frames: usize) -> Self {
        Self {
            spread,
            frames,
            seen: 0,
        }
    }

    /// One frame's seen blobs. Returns true on the frame two agents are first established.
    pub fn observe(&mut self, centroids: &[[f64; 2]]) -> bool {
        if self.two_agents() {
            return false;
        }
        let wide = centroids.iter().enumerate().any(|(i, a)| {
            centroids[i + 1..]
                .iter()
                .any(|b| (a[0] - b[0]).hypot(a[1] - b[1]) > self.spread)
        });
        self.seen += usize::from(wide);
        self.two_agents()
    }

    /// Two agents have been in view at once.
    pub fn two_agents(&self) -> bool {
        self.seen >= self.frames
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_arm_s_blobs_close_together_never_make_two_agents() {
        let mut a = AgentsInView::new(0.25, 3);
        for _ in 0..1000 {
            assert!(!a.observe(&[[0.5, 0.5], [0.6, 0.55], [0.45, 0.4]]));
            assert!(!a.observe(&[[0.5, 0.5]]));
            assert!(!a.observe(&[]));
        }
        assert!(!a.two_agents());
    }

    #[test]
    fn blobs_far_apart_in_enough_frames_make_two_agents_for_good() {
        let mut a = AgentsInView::new(0.25, 3);
        let apart = [[0.2, 0.5], [0.3, 0.5], [0.7, 0.5]];
        assert!(!a.observe(&apart));
        assert!(!a.observe(&[[0.2, 0.5]]));
        assert!(!a.observe(&apart));
        assert!(a.observe(&apart), "established on the third wide frame");
        assert!(a.two_agents());
        assert!(!a.observe(&[]), "established once");
        assert!(a.two_agents(), "and kept");
    }

    #[test]
    fn the_spread_is_the_widest_pair_and_must_exceed_the_bound() {
        let mut a = AgentsInView::new(0.25, 1);
        assert!(!a.observe(&[[0.0, 0.0], [0.25, 0.0]]));
        assert!(a.observe(&[[0.0, 0.0], [0.1, 0.0], [0.2, 0.2]]));
    }
}
