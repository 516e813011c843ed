//! Each channel as the monitor hears it: rate, bandwidth, totals, its message type (by
//! fingerprint) and who publishes on it (`header.source`).

use std::collections::BTreeSet;
use std::time::Duration;

use lcmtypes::selfother::Header;
use lcmtypes::{Message, Reader};

use super::window::{Rates, Window};

/// At most this many publishers are named per channel (the rest are counted).
const MAX_SOURCES: usize = 8;

/// One channel.
#[derive(Debug, Clone)]
pub struct ChannelRow {
    window: Window,
    pub messages: u64,
    pub bytes: u64,
    /// When its last message arrived (since the monitor started).
    pub seen: Duration,
    /// The selfother type its last message's fingerprint names (`None`: not one of ours).
    pub type_name: Option<&'static str>,
    /// Who published on it, from the messages' headers.
    pub sources: BTreeSet<String>,
    /// Publishers beyond [`MAX_SOURCES`].
    pub more_sources: u64,
}

impl ChannelRow {
    pub fn new(window: Duration) -> Self {
        Self {
            window: Window::new(window),
            messages: 0,
            bytes: 0,
            seen: Duration::ZERO,
            type_name: None,
            sources: BTreeSet::new(),
            more_sources: 0,
        }
    }

    /// A message of `data` arrived at `at`.
    pub fn push(&mut self, at: Duration, data: &[u8]) {
        self.window.push(at, data.len());
        self.messages += 1;
        self.bytes += data.len() as u64;
        self.seen = at;
        self.type_name = lcmtypes::peek_fingerprint(data)
            .and_then(lcmtypes::type_by_fingerprint)
            .map(|t| t.name);
        if self.type_name.is_some() {
            if let Some(source) = source(data) {
                if !self.sources.contains(&source) {
                    if self.sources.len() < MAX_SOURCES {
                        self.sources.insert(source);
                    } else {
                        self.more_sources += 1;
                    }
                }
            }
        }
    }

    /// Its rates over the window ending at `now`.
    pub fn rates(&self, now: Duration) -> Rates {
        self.window.rates(now)
    }
}

/// `header.source` of a selfother message (every type starts with its header).
fn source(data: &[u8]) -> Option<String> {
    let body = data.get(8..)?;
    Header::decode_body(&mut Reader::new(body))
        .ok()
        .map(|h| h.source)
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcmtypes::selfother::JointState;

    #[test]
    fn type_and_publishers_from_the_bytes() {
        let mut c = ChannelRow::new(Duration::from_secs(2));
        let mut bytes = 0;
        for source in ["sim", "ros1-bridge", "sim"] {
            let m = JointState {
                header: Header {
                    source: source.into(),
                    ..Default::default()
                },
                ..Default::default()
            };
            let data = m.encode().unwrap();
            bytes += data.len() as u64;
            c.push(Duration::from_millis(100), &data);
        }
        assert_eq!(c.type_name, Some("selfother.joint_state_t"));
        assert_eq!(
            c.sources.iter().map(String::as_str).collect::<Vec<_>>(),
            ["ros1-bridge", "sim"]
        );
        // Bytes that are no message of ours: counted, typed as nothing, no publisher made up.
        c.push(Duration::from_millis(200), b"\xffgarbage");
        assert_eq!((c.messages, c.bytes, c.type_name), (4, bytes + 8, None));
        assert_eq!(c.sources.len(), 2);
    }
}
