//! Which tracked blob is mine, by the simulator's truth: `SIM_TRUTH` says where my hands (and
//! their reflections) are in each frame, `CONTINGENCY` where each track is; a track whose
//! median distance from the nearest of them, over the frames it was seen in, is under
//! [`MINE_WITHIN`] is my hand. A robot has no `SIM_TRUTH`: nothing is known.

use std::collections::BTreeMap;

use actors::robust::median;
use lcmtypes::selfother::{Contingency, SimTruth};

use super::trace::MINE_WITHIN;

/// The image size `SIM_TRUTH`'s pixels are normalised by (the camera's, TIAGO.md).
const IMAGE_W: f64 = 640.0;
const IMAGE_H: f64 = 480.0;

/// Tracks against my hands, frame by frame.
#[derive(Debug, Default, Clone)]
pub struct BlobTruth {
    /// My hands visible at each frame not yet matched with its `CONTINGENCY`, normalised.
    hands: BTreeMap<i64, Vec<[f64; 2]>>,
    /// Each track's distance from the nearest of them, at every frame it was seen in.
    distances: BTreeMap<i32, Vec<f64>>,
}

impl BlobTruth {
    /// Where my hands are in `t`'s frame.
    pub fn sim_truth(&mut self, t: &SimTruth) {
        let hands = t
            .hands
            .iter()
            .filter(|h| h.is_self && h.visible)
            .map(|h| [h.pixel[0] / IMAGE_W, h.pixel[1] / IMAGE_H])
            .collect();
        self.hands.insert(t.header.seq, hands);
    }

    /// The distance of each seen track of `c` from my nearest hand at its frame (infinite
    /// when none is in view), if the simulator said where they were. Earlier frames' hands
    /// are dropped.
    pub fn contingency(&mut self, c: &Contingency) {
        let later = self.hands.split_off(&(c.header.seq + 1));
        let Some(hands) = std::mem::replace(&mut self.hands, later).remove(&c.header.seq) else {
            return;
        };
        for t in c.tracks.iter().filter(|t| t.seen) {
            let d = hands
                .iter()
                .map(|h| (t.centroid[0] - h[0]).hypot(t.centroid[1] - h[1]))
                .fold(f64::INFINITY, f64::min);
            self.distances.entry(t.id).or_default().push(d);
        }
    }

    /// Is track `id` my hand? `None`: no truth about it.
    pub fn is_mine(&self, id: i32) -> Option<bool> {
        let mut d = self.distances.get(&id)?.clone();
        median(&mut d).map(|d| d < MINE_WITHIN)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use lcmtypes::selfother::{HandTruth, Track};

    /// The simulator's truth at frame `seq`: one hand at `pixel`.
    pub(crate) fn truth(seq: i64, pixel: [f64; 2], is_self: bool) -> SimTruth {
        let mut t = SimTruth::default();
        t.header.seq = seq;
        t.hands = vec![HandTruth {
            pixel,
            is_self,
            visible: true,
            ..Default::default()
        }];
        t
    }

    /// Frame `seq`'s tracks, by id and centroid, all seen.
    pub(crate) fn tracks(seq: i64, at: &[(i32, [f64; 2])]) -> Contingency {
        let mut c = Contingency::default();
        c.header.seq = seq;
        c.tracks = at
            .iter()
            .map(|&(id, centroid)| Track {
                id,
                centroid,
                seen: true,
                ..Default::default()
            })
            .collect();
        c
    }

    #[test]
    fn a_track_on_my_hand_is_mine_one_elsewhere_or_on_another_s_hand_is_not() {
        let mut b = BlobTruth::default();
        for seq in 0..5 {
            b.sim_truth(&truth(seq, [320.0, 240.0], true));
            b.contingency(&tracks(seq, &[(1, [0.51, 0.5]), (2, [0.1, 0.1])]));
        }
        b.sim_truth(&truth(5, [64.0, 48.0], false));
        b.contingency(&tracks(5, &[(3, [0.1, 0.1])]));
        assert_eq!(b.is_mine(1), Some(true));
        assert_eq!(b.is_mine(2), Some(false));
        assert_eq!(b.is_mine(3), Some(false), "another's hand is not mine");
        assert_eq!(b.is_mine(4), None, "never seen");
    }

    #[test]
    fn without_the_simulator_s_truth_nothing_is_known() {
        let mut b = BlobTruth::default();
        b.contingency(&tracks(0, &[(1, [0.5, 0.5])]));
        assert_eq!(b.is_mine(1), None);
    }
}
