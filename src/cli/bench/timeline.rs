//! What `selfother bench ros1` heard and when (wall clock, epoch µs), and the latencies it
//! makes: a frame's stamp to each stage's message, and to the trajectory it causes. Pure:
//! the arrival times are passed in.
//!
//! The causal chain of camera frame n: `CAMERA_RGB` n (the bridge forwards the ROS image,
//! `header.utime` = its ROS stamp), `VISUAL_FEATURES` n, `BELIEF` n (the inference has
//! incorporated the frame), then the first `ARM_VELOCITY_CMD` after `BELIEF` n (the
//! inference answers every joint state with its current action: the first answer after the
//! belief carries the frame's action), then the first trajectory on ROS after that command.
//! A joint state's chain: `JOINT_STATE`, the `ARM_VELOCITY_CMD` answering it (its
//! `header.utime` is the joint state's stamp), the first trajectory after that command.

use std::collections::{BTreeMap, HashMap};

/// One camera frame: its stamp and when each stage's message for it arrived.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Frame {
    /// `header.utime` of `CAMERA_RGB` (the ROS stamp), µs.
    pub stamp: Option<i64>,
    pub camera: Option<i64>,
    pub features: Option<i64>,
    pub belief: Option<i64>,
}

/// Everything heard, by arrival.
#[derive(Debug, Clone, Default)]
pub struct Timeline {
    /// By `header.seq` (the bridge's frame number, the same on every stage).
    pub frames: BTreeMap<i64, Frame>,
    /// `JOINT_STATE` arrival by its stamp.
    pub joint_states: HashMap<i64, i64>,
    /// `ARM_VELOCITY_CMD`: (arrival, `header.utime` = the stamp of the joint state answered).
    pub commands: Vec<(i64, i64)>,
    /// Arrivals of trajectories on the arm's ROS topic.
    pub trajectories: Vec<i64>,
    /// `SELF_EVIDENCE` messages heard.
    pub evidence: u64,
}

/// Latencies from a stamp to each stage, µs, one entry per stage (in chain order); each a
/// sample per frame (or joint state) that reached that stage.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Chains {
    /// Frame stamp to `CAMERA_RGB`, `VISUAL_FEATURES`, `BELIEF`, `ARM_VELOCITY_CMD`,
    /// trajectory.
    pub frame: [Vec<i64>; 5],
    /// Joint-state stamp to `JOINT_STATE`, `ARM_VELOCITY_CMD`, trajectory.
    pub joint: [Vec<i64>; 3],
}

/// The first of the sorted `times` at or after `t`.
fn first_after(times: &[i64], t: i64) -> Option<i64> {
    times.get(times.partition_point(|&x| x < t)).copied()
}

impl Timeline {
    /// Each frame's latencies from its stamp to each stage, µs (`None`: the stage was not
    /// heard for it), by seq: `(seq, stamp, [CAMERA_RGB, VISUAL_FEATURES, BELIEF,
    /// ARM_VELOCITY_CMD, trajectory])`.
    pub fn frame_latencies(&self) -> Vec<(i64, i64, [Option<i64>; 5])> {
        let mut commands: Vec<i64> = self.commands.iter().map(|c| c.0).collect();
        commands.sort_unstable();
        let mut trajectories = self.trajectories.clone();
        trajectories.sort_unstable();
        self.frames
            .iter()
            .filter_map(|(&seq, f)| {
                let stamp = f.stamp?;
                let command = f.belief.and_then(|b| first_after(&commands, b));
                let trajectory = command.and_then(|c| first_after(&trajectories, c));
                let stages = [f.camera, f.features, f.belief, command, trajectory];
                Some((seq, stamp, stages.map(|at| at.map(|at| at - stamp))))
            })
            .collect()
    }

    /// The latencies of every frame and every command heard.
    pub fn chains(&self) -> Chains {
        let mut trajectories = self.trajectories.clone();
        trajectories.sort_unstable();
        let mut out = Chains::default();
        for (_, _, stages) in self.frame_latencies() {
            for (samples, latency) in out.frame.iter_mut().zip(stages) {
                samples.extend(latency);
            }
        }
        for &(at, stamp) in &self.commands {
            if let Some(js) = self.joint_states.get(&stamp) {
                out.joint[0].push(js - stamp);
            }
            out.joint[1].push(at - stamp);
            if let Some(t) = first_after(&trajectories, at) {
                out.joint[2].push(t - stamp);
            }
        }
        out
    }

    /// Messages missing between the first and the last of `stamps` (µs, any order): the gaps
    /// wider than the typical (median) spacing, each counted in spacings, minus one.
    pub fn missing_between(stamps: impl IntoIterator<Item = i64>) -> u64 {
        let mut s: Vec<i64> = stamps.into_iter().collect();
        s.sort_unstable();
        s.dedup();
        let mut gaps: Vec<i64> = s.windows(2).map(|w| w[1] - w[0]).collect();
        let Some(&period) = ({
            gaps.sort_unstable();
            gaps.get(gaps.len() / 2)
        }) else {
            return 0;
        };
        let period = period.max(1) as f64;
        gaps.iter()
            .map(|&g| ((g as f64 / period).round() as u64).saturating_sub(1))
            .sum()
    }

    /// Frames missing between the first and the last heard (by their stamps).
    pub fn frames_missing(&self) -> u64 {
        Self::missing_between(self.frames.values().filter_map(|f| f.stamp))
    }

    /// Joint states missing between the first and the last heard.
    pub fn joint_states_missing(&self) -> u64 {
        Self::missing_between(self.joint_states.keys().copied())
    }

    /// The frame record for `seq`.
    pub fn frame(&mut self, seq: i64) -> &mut Frame {
        self.frames.entry(seq).or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_is_answered_by_the_first_command_and_trajectory_after_its_belief() {
        let mut t = Timeline::default();
        *t.frame(0) = Frame {
            stamp: Some(1000),
            camera: Some(1010),
            features: Some(1030),
            belief: Some(1050),
        };
        // Seen by the camera and perception only (e.g. the run ended).
        *t.frame(1) = Frame {
            stamp: Some(1033),
            camera: Some(1040),
            features: Some(1060),
            belief: None,
        };
        // Joint states at 990 and 1010 (µs stamps), answered at 1005 and 1060.
        t.joint_states.insert(990, 992);
        t.joint_states.insert(1010, 1012);
        t.commands = vec![(1060, 1010), (1005, 990)];
        t.trajectories = vec![1070, 1008, 1100];
        let c = t.chains();
        assert_eq!(c.frame[0], [10, 7]);
        assert_eq!(c.frame[1], [30, 27]);
        assert_eq!(c.frame[2], [50]);
        // The command before the belief (1005) is not the frame's.
        assert_eq!(c.frame[3], [60]);
        assert_eq!(c.frame[4], [70]);
        assert_eq!(c.joint[0], [2, 2]);
        assert_eq!(c.joint[1], [50, 15]);
        assert_eq!(c.joint[2], [60, 18]);
    }

    #[test]
    fn missing_messages_are_counted_from_the_gaps() {
        let period = 33_333;
        let stamps = [0, 1, 2, 3, 5, 6, 9, 10].map(|k| 1_000_000 + k * period);
        assert_eq!(Timeline::missing_between(stamps), 3);
        assert_eq!(Timeline::missing_between([7]), 0);
        assert_eq!(Timeline::missing_between([]), 0);
        // Jitter of a third of a period is no gap.
        assert_eq!(Timeline::missing_between([0, 30, 70, 100, 130]), 0);
    }

    #[test]
    fn nothing_after_the_last_trajectory() {
        let mut t = Timeline::default();
        *t.frame(3) = Frame {
            stamp: Some(0),
            camera: Some(5),
            features: Some(6),
            belief: Some(7),
        };
        t.commands = vec![(9, -20)];
        t.trajectories = vec![8];
        let c = t.chains();
        assert_eq!(c.frame[3], [9]);
        assert!(c.frame[4].is_empty());
        assert!(c.joint[0].is_empty() && c.joint[2].is_empty());
        assert_eq!(c.joint[1], [29]);
    }
}
