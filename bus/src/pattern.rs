use regex::Regex;

use crate::BusError;

/// A subscription pattern: a regular expression that must match the whole channel name,
/// as in `lcm_subscribe` (`"CAMERA_RGB"`, `"CAMERA_.*"`, `".*"`).
#[derive(Debug, Clone)]
pub struct ChannelPattern {
    source: String,
    regex: Regex,
    /// The pattern has no metacharacter: a channel matches when it is the pattern, and is
    /// compared as a string (what almost every subscription is, once per message).
    literal: bool,
}

impl ChannelPattern {
    /// Compiles `pattern`, anchored at both ends.
    pub fn new(pattern: &str) -> Result<Self, BusError> {
        let bad = |e: regex::Error| BusError::BadPattern {
            pattern: pattern.to_owned(),
            reason: e.to_string(),
        };
        // Checked alone first: `A)|(B` is invalid, though `^(?:A)|(B)$` would compile.
        Regex::new(pattern).map_err(bad)?;
        let regex = Regex::new(&format!("^(?:{pattern})$")).map_err(bad)?;
        Ok(Self {
            source: pattern.to_owned(),
            regex,
            literal: regex::escape(pattern) == pattern,
        })
    }

    /// Whether `channel` matches the whole pattern.
    pub fn matches(&self, channel: &str) -> bool {
        match self.literal {
            true => channel == self.source,
            false => self.regex.is_match(channel),
        }
    }

    /// The pattern as written.
    pub fn as_str(&self) -> &str {
        &self.source
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_name_match() {
        let p = ChannelPattern::new("CAMERA_.*").unwrap();
        assert!(p.matches("CAMERA_RGB"));
        assert!(!p.matches("X_CAMERA_RGB"));
        let exact = ChannelPattern::new("BELIEF").unwrap();
        assert!(exact.matches("BELIEF") && !exact.matches("BELIEFS"));
        let alt = ChannelPattern::new("A|B").unwrap();
        assert!(alt.matches("A") && alt.matches("B") && !alt.matches("AB"));
        // Literal or not, a pattern means what the regex means.
        for (pattern, literal) in [
            ("BELIEF", true),
            ("CAM_2", true),
            ("a-b", false),
            ("A.B", false),
            ("", true),
        ] {
            let p = ChannelPattern::new(pattern).unwrap();
            assert_eq!(p.literal, literal, "{pattern}");
            for channel in ["BELIEF", "CAM_2", "a-b", "A.B", "AxB", "", "BELIEF2"] {
                assert_eq!(
                    p.matches(channel),
                    p.regex.is_match(channel),
                    "{pattern} {channel}"
                );
            }
        }
    }

    #[test]
    fn bad_regex_is_an_error() {
        for bad in ["(", "A)|(B"] {
            assert!(
                matches!(ChannelPattern::new(bad), Err(BusError::BadPattern { .. })),
                "{bad}"
            );
        }
    }
}
