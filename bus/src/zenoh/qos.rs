//! Quality of service per channel, by the channel naming convention of DESIGN.md.
//!
//! | class | channels | congestion | priority | express |
//! |---|---|---|---|---|
//! | [`ChannelQos::Command`] | `*_CMD` (`ARM_VELOCITY_CMD`) | block | real time | yes |
//! | [`ChannelQos::Frame`] | `CAMERA_*` (`CAMERA_RGB`) | drop | data low | no |
//! | [`ChannelQos::Data`] | everything else | block | data | no |
//!
//! Every class is reliable (TCP/TLS, in order). Under congestion a command or a data message
//! waits for room (Zenoh blocks the publisher, at most its `congestion_control.block`
//! timeout) and is sent ahead of frames; a camera frame that finds the link's queue full is
//! dropped by Zenoh at the publisher instead of delaying the rest, so the newest frame that
//! fits goes out (perception, with `--frames newest`, skips to the newest frame it has).
//! A bus opened with `frames=block` ([`FrameCongestion::Block`]) makes its frames wait
//! instead: for a replay or an experiment, where every frame is to arrive.

use zenoh::qos::{CongestionControl, Priority};

/// What a camera frame does when the link's queue is full (the URL's `frames=drop|block`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrameCongestion {
    /// Dropped at the publisher: the newest frame that fits goes out (a live robot).
    #[default]
    Drop,
    /// Waits for room like any data message: every frame arrives (a replay, an experiment).
    Block,
}

/// How a channel's messages travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelQos {
    /// Commands to the robot: never dropped, first in line.
    Command,
    /// Camera frames: dropped under congestion rather than delaying anything else.
    Frame,
    /// Everything else: never dropped.
    Data,
}

impl ChannelQos {
    /// The class of `channel`.
    pub fn of(channel: &str) -> Self {
        if channel.ends_with("_CMD") {
            Self::Command
        } else if channel.starts_with("CAMERA_") {
            Self::Frame
        } else {
            Self::Data
        }
    }

    /// What Zenoh does when the link's queue is full, camera frames as `frames` says.
    pub fn congestion_control(self, frames: FrameCongestion) -> CongestionControl {
        match (self, frames) {
            (Self::Frame, FrameCongestion::Drop) => CongestionControl::Drop,
            (Self::Frame, FrameCongestion::Block) | (Self::Command | Self::Data, _) => {
                CongestionControl::Block
            }
        }
    }

    /// Zenoh's priority (its queues are served highest first).
    pub fn priority(self) -> Priority {
        match self {
            Self::Command => Priority::RealTime,
            Self::Frame => Priority::DataLow,
            Self::Data => Priority::Data,
        }
    }

    /// Whether a message goes out at once instead of being batched with others.
    pub fn express(self) -> bool {
        self == Self::Command
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_by_name() {
        assert_eq!(ChannelQos::of("ARM_VELOCITY_CMD"), ChannelQos::Command);
        assert_eq!(ChannelQos::of("CAMERA_RGB"), ChannelQos::Frame);
        for data in [
            "JOINT_STATE",
            "BELIEF",
            "SELF_EVIDENCE",
            "MY_CAMERA_RGB",
            "CMD_LOG",
        ] {
            assert_eq!(ChannelQos::of(data), ChannelQos::Data, "{data}");
        }
        let drop = FrameCongestion::Drop;
        assert_eq!(
            ChannelQos::Frame.congestion_control(drop),
            CongestionControl::Drop
        );
        assert_eq!(
            ChannelQos::Frame.congestion_control(FrameCongestion::Block),
            CongestionControl::Block
        );
        assert_eq!(
            ChannelQos::Command.congestion_control(drop),
            CongestionControl::Block
        );
        // Zenoh serves lower numbers first.
        let rank = |q: ChannelQos| q.priority() as u8;
        assert!(rank(ChannelQos::Command) < rank(ChannelQos::Data));
        assert!(rank(ChannelQos::Data) < rank(ChannelQos::Frame));
    }
}
