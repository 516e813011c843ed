//! Blobs tracked across frames, each with its own timing cue: when two things move in view —
//! my reflection and a person walking past (the paper's stated limit) — which of them moves
//! with me?
//!
//! Every frame's blobs are matched to the tracks by nearest centroid, closest pairs first,
//! within `gate` (normalised image units) and `max_area_ratio` of the track's area; an unmatched blob starts a track, a track unmatched
//! for longer than `max_missing_s` ends (a hand pausing between strokes stops moving, so its
//! blob disappears for up to a few seconds and comes back where it stopped). Each track's
//! seen motion is its blob's area × |mean flow| (0 while unmatched: nothing moves there),
//! correlated with my speed by a [`Timing`] of its own.
//!
//! Pure: time comes in as `utime`.

use serde::{Deserialize, Serialize};

use super::timing::{Timing, TimingConfig, TimingError, TimingEstimate};

/// How blobs become tracks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackConfig {
    /// A blob joins a track whose centroid is at most this far, normalised units. Default
    /// 0.15 (about 100 px across): a hand moves at most a few tens of pixels between frames,
    /// and restarts near where it paused.
    pub gate: f64,
    /// … and whose area is within this factor of the track's last (a hand's blob grows and
    /// shrinks with its speed; a person walking through is ten times larger). Default 4.
    pub max_area_ratio: f64,
    /// A track unmatched this long ends, s. Default 4 (longer than the wave's pauses, 0–3 s).
    pub max_missing_s: f64,
    /// At most this many tracks at once (the oldest unmatched end first). Default 8.
    pub max_tracks: usize,
}

impl Default for TrackConfig {
    fn default() -> Self {
        Self {
            gate: 0.15,
            max_area_ratio: 4.0,
            max_missing_s: 4.0,
            max_tracks: 8,
        }
    }
}

impl TrackConfig {
    /// A positive gate and missing time, an area ratio of at least 1, at least one track.
    pub fn validate(&self) -> Result<(), TimingError> {
        let bad = |field| Err(TimingError::Config { field });
        if !(self.gate.is_finite() && self.gate > 0.0) {
            return bad("gate");
        }
        if !(self.max_area_ratio.is_finite() && self.max_area_ratio >= 1.0) {
            return bad("max_area_ratio");
        }
        if !(self.max_missing_s.is_finite() && self.max_missing_s > 0.0) {
            return bad("max_missing_s");
        }
        if self.max_tracks == 0 {
            return bad("max_tracks");
        }
        Ok(())
    }
}

/// A blob as perception reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlobObs {
    /// Normalised image coordinates.
    pub centroid: [f64; 2],
    /// Fraction of the image.
    pub area: f64,
    /// Pixels per frame.
    pub mean_flow: [f64; 2],
}

/// One tracked blob.
#[derive(Debug, Clone)]
pub struct Track {
    pub id: u32,
    /// Where it was last seen, and how large it was (fraction of the image).
    pub centroid: [f64; 2],
    pub area: f64,
    pub last_seen_utime: i64,
    /// Matched in the latest frame.
    pub seen: bool,
    timing: Timing,
    /// The latest timing estimate (None while its window is short).
    pub estimate: Option<TimingEstimate>,
}

impl Track {
    /// P(this blob moves with me); ½ while its window says nothing.
    pub fn p_timing(&self) -> f64 {
        self.estimate.as_ref().map_or(0.5, |e| e.p_timing)
    }
}

/// The tracker.
#[derive(Debug, Clone)]
pub struct Tracks {
    cfg: TrackConfig,
    timing: TimingConfig,
    tracks: Vec<Track>,
    next_id: u32,
    /// My recent speeds, replayed into a new track's window.
    speeds: Vec<(i64, f64)>,
}

fn distance(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

impl Tracks {
    pub fn new(cfg: TrackConfig, timing: TimingConfig) -> Result<Self, TimingError> {
        timing.validate()?;
        cfg.validate()?;
        Ok(Self {
            cfg,
            timing,
            tracks: Vec::new(),
            next_id: 1,
            speeds: Vec::new(),
        })
    }

    /// The current tracks, oldest first.
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// My arm's speed at `utime`.
    pub fn push_speed(&mut self, utime: i64, speed: f64) {
        if !speed.is_finite() || self.speeds.last().is_some_and(|&(t, _)| utime < t) {
            return;
        }
        self.speeds.push((utime, speed));
        // Kept generously (twice the timing horizon behind the newest): a new track's window
        // is filled from these, and its own timing forgets them relative to its frames.
        let horizon =
            ((self.timing.window_s + self.timing.max_lag_s + self.timing.lag_step_s) * 1e6) as i64;
        let keep = self
            .speeds
            .partition_point(|&(t, _)| t < utime - 2 * horizon)
            .saturating_sub(1);
        self.speeds.drain(..keep);
        for t in &mut self.tracks {
            t.timing.push_speed(utime, speed);
        }
    }

    /// One frame's blobs at `utime`; returns the tracks after it.
    pub fn push_frame(&mut self, utime: i64, blobs: &[BlobObs]) -> &[Track] {
        let blobs: Vec<&BlobObs> = blobs
            .iter()
            .filter(|b| {
                b.centroid.iter().chain(&b.mean_flow).all(|v| v.is_finite()) && b.area.is_finite()
            })
            .collect();
        // Closest pairs first.
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (ti, t) in self.tracks.iter().enumerate() {
            for (bi, b) in blobs.iter().enumerate() {
                let d = distance(&t.centroid, &b.centroid);
                let ratio = (b.area.max(1e-12) / t.area.max(1e-12)).ln().abs();
                if d <= self.cfg.gate && ratio <= self.cfg.max_area_ratio.ln() {
                    pairs.push((d, ti, bi));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut track_blob: Vec<Option<usize>> = vec![None; self.tracks.len()];
        let mut blob_taken = vec![false; blobs.len()];
        for (_, ti, bi) in pairs {
            if track_blob[ti].is_none() && !blob_taken[bi] {
                track_blob[ti] = Some(bi);
                blob_taken[bi] = true;
            }
        }
        for (t, matched) in self.tracks.iter_mut().zip(&track_blob) {
            let y = match matched {
                Some(bi) => {
                    let b = blobs[*bi];
                    t.centroid = b.centroid;
                    t.area = b.area;
                    t.last_seen_utime = utime;
                    b.area * b.mean_flow[0].hypot(b.mean_flow[1])
                }
                None => 0.0,
            };
            t.seen = matched.is_some();
            t.estimate = t.timing.push_seen(utime, y);
        }
        let max_missing = (self.cfg.max_missing_s * 1e6) as i64;
        self.tracks
            .retain(|t| utime - t.last_seen_utime <= max_missing);
        for (bi, b) in blobs.iter().enumerate() {
            if blob_taken[bi] {
                continue;
            }
            if self.tracks.len() >= self.cfg.max_tracks {
                // The longest unseen makes room.
                if let Some(i) = (0..self.tracks.len())
                    .filter(|&i| !self.tracks[i].seen)
                    .min_by_key(|&i| self.tracks[i].last_seen_utime)
                {
                    self.tracks.remove(i);
                } else {
                    continue;
                }
            }
            let mut timing =
                Timing::new(self.timing).expect("the timing config was validated in new");
            for &(t, s) in &self.speeds {
                timing.push_speed(t, s);
            }
            let y = b.area * b.mean_flow[0].hypot(b.mean_flow[1]);
            let estimate = timing.push_seen(utime, y);
            self.tracks.push(Track {
                id: self.next_id,
                centroid: b.centroid,
                area: b.area,
                last_seen_utime: utime,
                seen: true,
                timing,
                estimate,
            });
            self.next_id += 1;
        }
        &self.tracks
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blob(x: f64, y: f64, speed: f64) -> BlobObs {
        BlobObs {
            centroid: [x, y],
            area: 0.01,
            mean_flow: [speed, 0.0],
        }
    }

    /// My speed: strokes of 1 s with pauses.
    fn my_speed(t: f64) -> f64 {
        let tau = t % 1.7;
        if tau < 1.0 {
            30.0 * tau * tau * (1.0 - tau) * (1.0 - tau)
        } else {
            0.0
        }
    }

    #[test]
    fn the_blob_that_moves_with_me_is_told_from_a_passer() {
        let mut tracks = Tracks::new(TrackConfig::default(), TimingConfig::default()).unwrap();
        let (mut tj, mut tf) = (0.0, 0.0);
        while tf < 8.0 {
            while tj <= tf {
                tracks.push_speed((tj * 1e6) as i64, my_speed(tj));
                tj += 0.02;
            }
            let mut blobs = Vec::new();
            let mine = my_speed(tf - 0.01);
            if mine > 0.05 {
                // My reflection: left half, moving when I move.
                blobs.push(blob(0.3 + 0.05 * (tf * 2.0).sin(), 0.5, 10.0 * mine));
            }
            // A passer walking steadily across the right half, at a speed of its own.
            let passer = 3.0 + 2.0 * (tf * 0.7).sin();
            blobs.push(blob(0.6 + 0.03 * tf, 0.4, passer));
            tracks.push_frame((tf * 1e6) as i64, &blobs);
            tf += 1.0 / 30.0;
        }
        let t = tracks.tracks();
        assert_eq!(t.len(), 2, "{t:?}");
        let (mine, passer) = if t[0].centroid[0] < 0.5 {
            (&t[0], &t[1])
        } else {
            (&t[1], &t[0])
        };
        assert!(mine.p_timing() > 0.9, "{:?}", mine.estimate);
        // Unrelated to my speed: no evidence either way (about ½), far below mine.
        assert!(passer.p_timing() < 0.6, "{:?}", passer.estimate);
        assert_ne!(mine.id, passer.id);
    }

    #[test]
    fn tracks_survive_pauses_and_end_after_max_missing() {
        let mut tracks = Tracks::new(TrackConfig::default(), TimingConfig::default()).unwrap();
        tracks.push_frame(0, &[blob(0.5, 0.5, 1.0)]);
        let id = tracks.tracks()[0].id;
        tracks.push_frame(2_000_000, &[]);
        assert_eq!(tracks.tracks().len(), 1);
        assert!(!tracks.tracks()[0].seen);
        tracks.push_frame(3_000_000, &[blob(0.55, 0.5, 1.0)]);
        assert_eq!(tracks.tracks()[0].id, id, "the same blob again");
        tracks.push_frame(7_100_000, &[]);
        assert!(tracks.tracks().is_empty());
        // A blob ten times larger where the track was is not the same thing.
        tracks.push_frame(7_200_000, &[blob(0.1, 0.1, 1.0)]);
        let small = tracks.tracks()[0].id;
        let large = BlobObs {
            area: 0.1,
            ..blob(0.12, 0.1, 1.0)
        };
        tracks.push_frame(7_300_000, &[large]);
        assert_eq!(tracks.tracks().len(), 2);
        assert!(!tracks.tracks()[0].seen && tracks.tracks()[0].id == small);
        let mut tracks = Tracks::new(TrackConfig::default(), TimingConfig::default()).unwrap();
        // A blob far away is a new track; NaN blobs are ignored.
        tracks.push_frame(8_000_000, &[blob(0.5, 0.5, 1.0)]);
        tracks.push_frame(8_100_000, &[blob(0.9, 0.9, 1.0), blob(f64::NAN, 0.5, 1.0)]);
        assert_eq!(tracks.tracks().len(), 2);
        assert!(tracks.tracks()[1].id > tracks.tracks()[0].id);
    }
}
