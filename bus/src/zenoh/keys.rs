//! Channels as Zenoh keys: `selfother/<robot>/<CHANNEL>` (DESIGN.md).
//!
//! A channel is one or more key chunks: it may contain `/` but no empty chunk, and none of
//! Zenoh's wildcard or reserved characters (`*`, `$`, `?`, `#`). A subscription pattern is a
//! regular expression over whole channel names, which Zenoh's key expressions cannot say in
//! general: a pattern made only of literal names (`BELIEF`, `A|B`) subscribes to exactly those
//! keys; any other (`CAMERA_.*`, `.*`) subscribes to the robot's every key
//! (`selfother/<robot>/**`) and the bus filters with the pattern.

use crate::{BusError, ChannelPattern};

/// The key of `channel` under `prefix`, or why the channel cannot be one.
pub fn key_of(prefix: &str, channel: &str) -> Result<String, BusError> {
    let bad = |reason: &str| BusError::BadChannel {
        channel: channel.to_owned(),
        reason: reason.to_owned(),
    };
    if channel.is_empty() {
        return Err(bad("it is empty"));
    }
    if let Some(c) = channel.chars().find(|c| "*$?#".contains(*c)) {
        return Err(bad(&format!(
            "'{c}' is a wildcard or reserved character in Zenoh keys"
        )));
    }
    if channel.split('/').any(str::is_empty) {
        return Err(bad(
            "a Zenoh key cannot have an empty chunk (a leading, trailing or double '/')",
        ));
    }
    let key = format!("{prefix}/{channel}");
    zenoh::key_expr::KeyExpr::new(key.as_str()).map_err(|e| bad(&e.to_string()))?;
    Ok(key)
}

/// The channel a received key names, if it lies under `prefix`.
pub fn channel_of<'k>(prefix: &str, key: &'k str) -> Option<&'k str> {
    key.strip_prefix(prefix)?.strip_prefix('/')
}

/// The key expressions to declare for `pattern`: the literal names' keys, or the prefix's
/// every key when the pattern is more than a list of names.
pub fn key_exprs_for(prefix: &str, pattern: &ChannelPattern) -> Vec<String> {
    let names: Vec<&str> = pattern.as_str().split('|').collect();
    let literal = names
        .iter()
        .all(|n| !n.is_empty() && regex::escape(n) == *n);
    if literal {
        if let Ok(keys) = names.iter().map(|n| key_of(prefix, n)).collect() {
            return keys;
        }
    }
    vec![format!("{prefix}/**")]
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: &str = "selfother/tiago";

    #[test]
    fn channel_keys_round_trip() {
        let key = key_of(P, "CAMERA_RGB").unwrap();
        assert_eq!(key, "selfother/tiago/CAMERA_RGB");
        assert_eq!(channel_of(P, &key), Some("CAMERA_RGB"));
        assert_eq!(channel_of(P, "selfother/tiago/a/b"), Some("a/b"));
        assert_eq!(channel_of(P, "selfother/tiago2/X"), None);
    }

    #[test]
    fn channels_zenoh_cannot_carry_are_refused() {
        for bad in ["", "A*", "$X", "a//b", "/A", "A/", "Q?", "#"] {
            assert!(
                matches!(key_of(P, bad), Err(BusError::BadChannel { .. })),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn literal_patterns_subscribe_to_their_keys_and_the_rest_to_all() {
        let exprs = |p: &str| key_exprs_for(P, &ChannelPattern::new(p).unwrap());
        assert_eq!(exprs("BELIEF"), ["selfother/tiago/BELIEF"]);
        assert_eq!(exprs("A|B_C"), ["selfother/tiago/A", "selfother/tiago/B_C"]);
        for wide in ["CAMERA_.*", ".*", r"N\d+", "(A|B)", "A|", "A$B"] {
            assert_eq!(exprs(wide), ["selfother/tiago/**"], "{wide}");
        }
    }
}
