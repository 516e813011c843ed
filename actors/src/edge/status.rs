//! An edge's `ACTOR_STATUS`: its per-channel counters (from [`ChannelStats`], with the
//! messages the edge dropped), its state and a line of detail, like every actor's heartbeat.

use bus::ChannelStats;
use lcmtypes::selfother::{ActorStatus, ChannelCounters, Header};

/// What an edge reports besides its channel counters.
#[derive(Debug, Clone)]
pub struct EdgeReport<'a> {
    pub actor: &'a str,
    pub header: Header,
    /// Something went wrong since the start (rejected commands, bad frames, …).
    pub degraded: bool,
    /// Its last status: the edge is stopping (a monitor then expects its silence).
    pub stopping: bool,
    /// The stamp of the newest input handled.
    pub last_input_utime: i64,
    /// Messages dropped per channel (bad images, refused commands, …).
    pub dropped: &'a [(&'a str, u64)],
    pub detail: String,
}

/// The status message for `report`, with `stats`' counters.
pub fn actor_status(stats: &ChannelStats, report: EdgeReport<'_>) -> ActorStatus {
    let mut channels: Vec<ChannelCounters> = stats
        .snapshot()
        .into_iter()
        .map(|(channel, c)| ChannelCounters {
            channel,
            received: c.received as i64,
            published: c.published as i64,
            decode_errors: c.decode_errors as i64,
            ..Default::default()
        })
        .collect();
    for &(channel, n) in report.dropped {
        match channels.iter_mut().find(|c| c.channel == channel) {
            Some(c) => c.dropped += n as i64,
            None => channels.push(ChannelCounters {
                channel: channel.to_owned(),
                dropped: n as i64,
                ..Default::default()
            }),
        }
    }
    let sum = |f: fn(&ChannelCounters) -> i64| channels.iter().map(f).sum::<i64>();
    let decode_errors = sum(|c| c.decode_errors);
    ActorStatus {
        header: report.header,
        actor: report.actor.to_owned(),
        host: crate::actor::shell::hostname().to_owned(),
        pid: std::process::id() as i32,
        state: if report.stopping {
            ActorStatus::STATE_STOPPING
        } else if report.degraded || decode_errors > 0 {
            ActorStatus::STATE_DEGRADED
        } else {
            ActorStatus::STATE_RUNNING
        },
        last_input_utime: report.last_input_utime,
        messages_in: sum(|c| c.received),
        messages_out: sum(|c| c.published),
        decode_errors,
        num_channels: channels.len() as i32,
        channels,
        detail: report.detail,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_drops_per_channel() {
        let stats = ChannelStats::new();
        stats.published("JOINT_STATE");
        stats.published("JOINT_STATE");
        stats.received("ARM_VELOCITY_CMD");
        let s = actor_status(
            &stats,
            EdgeReport {
                actor: "ros1-bridge",
                header: Header::default(),
                degraded: false,
                stopping: false,
                last_input_utime: 7,
                dropped: &[("ARM_VELOCITY_CMD", 1), ("/xtion/rgb/image_raw", 3)],
                detail: "x".into(),
            },
        );
        assert_eq!((s.messages_in, s.messages_out), (1, 2));
        assert_eq!(s.num_channels, 3);
        let dropped: Vec<_> = s
            .channels
            .iter()
            .map(|c| (c.channel.as_str(), c.dropped))
            .collect();
        assert!(dropped.contains(&("ARM_VELOCITY_CMD", 1)));
        assert!(dropped.contains(&("/xtion/rgb/image_raw", 3)));
        assert_eq!(s.state, ActorStatus::STATE_RUNNING);
        assert_eq!(s.last_input_utime, 7);
    }
}
