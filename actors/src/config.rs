//! Every parameter of the algorithms in one TOML file, each section with its documented
//! defaults: `[perception]` (DIS flow, moving mask, blobs), `[contingency]` (the classifier's
//! training), `[timing]` (the temporal-contingency cue), `[forward_model]`
//! (the MDN), `[inference]` (active inference), `[goals]` (the left/right goal schedule), `[evidence]` (evidence and learning).
//! A missing section or field takes its default; an unknown one is an error.
//! `selfother config` prints the defaults; `selfother config FILE` checks a file.

use serde::{Deserialize, Serialize};

use crate::contingency::{ContingencyConfig, TimingConfig};
use crate::evidence::EvidenceConfig;
use crate::forward_model::MdnConfig;
use crate::inference::{GoalConfig, InferenceConfig};
use crate::perception::PerceptionParams;

/// The parameters of every algorithm.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    pub perception: PerceptionParams,
    pub contingency: ContingencyConfig,
    pub timing: TimingConfig,
    pub forward_model: MdnConfig,
    pub inference: InferenceConfig,
    pub goals: GoalConfig,
    pub evidence: EvidenceConfig,
}

/// What is wrong with a configuration.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error(transparent)]
    Parse(#[from] Box<toml::de::Error>),
    #[error("in [perception]")]
    Perception(#[from] crate::perception::PerceptionError),
    #[error("in [inference]")]
    Inference(#[from] crate::inference::InferenceError),
    #[error("in [evidence]")]
    Evidence(#[from] crate::evidence::EvidenceError),
    #[error("in [timing]")]
    Timing(#[from] crate::contingency::timing::TimingError),
}

impl Config {
    /// Parses TOML text and checks every section that has checks.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let c: Self = toml::from_str(text).map_err(Box::new)?;
        c.perception.validate()?;
        c.inference.validate()?;
        c.evidence.validate()?;
        c.timing.validate()?;
        Ok(c)
    }

    /// The configuration as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("every field of the configuration is representable in TOML")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_through_toml() {
        let text = Config::default().to_toml();
        for section in [
            "[perception]",
            "[contingency]",
            "[forward_model]",
            "[inference]",
            "[evidence]",
        ] {
            assert!(text.contains(section), "{section} missing in\n{text}");
        }
        assert_eq!(Config::from_toml(&text).unwrap(), Config::default());
        assert_eq!(Config::from_toml("").unwrap(), Config::default());
    }

    #[test]
    fn a_field_overrides_its_default_and_unknown_fields_are_errors() {
        let c = Config::from_toml("[forward_model]\nepochs = 10\n").unwrap();
        assert_eq!(c.forward_model.epochs, 10);
        assert_eq!(c.inference, InferenceConfig::default());
        let e = Config::from_toml("[forward_model]\nepoch = 10\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `epoch`"), "{e}");
        let e = Config::from_toml("[nonsense]\n").unwrap_err().to_string();
        assert!(e.contains("unknown field `nonsense`"), "{e}");
        let e = Config::from_toml("[inference]\nsigma_p = -1.0\n").unwrap_err();
        assert!(matches!(e, ConfigError::Inference(_)), "{e}");
    }
}
