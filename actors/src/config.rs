//! Every parameter of the algorithms in one TOML file, each section with its documented
//! defaults: `[perception]` (DIS flow, moving mask, blobs), `[contingency]` (the classifier's
//! training), `[timing]` (the temporal-contingency cue), `[tracks]` (blobs across frames),
//! `[forward_model]`
//! (the MDN), `[inference]` (active inference), `[goals]` (the left/right goal schedule), `[evidence]` (evidence and learning).
//! A missing section or field takes its default; an unknown one is an error.
//! `selfother config` prints the defaults; `selfother config FILE` checks a file.

use serde::{Deserialize, Serialize};

use crate::contingency::{ContingencyConfig, TimingConfig, TrackConfig};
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
    pub tracks: TrackConfig,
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
    #[error("in [timing] or [tracks]")]
    Timing(#[from] crate::contingency::timing::TimingError),
}

impl Config {
    /// The paper's rules (Alg. 1 taken literally, in our units), each departure of the
    /// README's table set back. What no parameter can set back — DIS rather than Simoncelli
    /// flow, the joint states' velocities rather than the action as the classifier's input,
    /// the classifier's input standardisation (fixed when it is trained) — is listed there.
    pub fn paper() -> Self {
        use crate::evidence::{Accumulation, BlobChoice, Likelihood, NormSpace};
        let d = Config::default();
        Config {
            // The classifier alone decides contingency (no timing cue).
            timing: TimingConfig {
                enabled: false,
                ..d.timing
            },
            forward_model: crate::forward_model::MdnConfig {
                keep_best: false,
                ..d.forward_model
            },
            inference: crate::inference::InferenceConfig {
                // The iCub code's 1e4 px², normalised.
                sigma_v: 0.02,
                // a_dot carries one dt (Alg. 1 lines 12, 17), no damping; the iCub code's
                // attractor gain and 10 °/s cap; the belief's speed unbounded.
                action_gain: 1.0,
                action_damping: 0.0,
                attractor_gain: 1.0,
                max_velocity: 10f64.to_radians(),
                max_mu_dot: 1e6,
                ..d.inference
            },
            goals: crate::inference::GoalConfig {
                in_image: true,
                ..d.goals
            },
            evidence: crate::evidence::EvidenceConfig {
                likelihood: Likelihood::Kernel,
                blob: BlobChoice::Largest,
                outlier_probability: 0.0,
                accumulation: Accumulation::Sum,
                norm_space: NormSpace::Linear,
                // L = 0 at the start, so p_self starts at p_norm(0).
                p_self_prior: 0.0,
                // recognized(p_self): the threshold, no hold, and no "other" verdict from the
                // evidence (only outcomes 1 and 2 say "other").
                hold: 0.0,
                hold_samples: 1,
                other_threshold: 0.0,
                // Learning from whatever was collected, again at every outlier.
                min_samples: 1,
                relearn: true,
                // Outcome 2 is the live error alone ("big visual prediction errors").
                fit_ratio_bound: None,
                ..d.evidence
            },
            ..d
        }
    }

    /// Parses TOML text and checks every section that has checks.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let c: Self = toml::from_str(text).map_err(Box::new)?;
        c.perception.validate()?;
        c.inference.validate()?;
        c.evidence.validate()?;
        c.timing.validate()?;
        c.tracks.validate()?;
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
    fn the_papers_rules_set_every_departure_back_and_are_valid() {
        use crate::evidence::{Accumulation, BlobChoice, Likelihood, NormSpace};
        let p = Config::paper();
        assert_eq!(Config::from_toml(&p.to_toml()).unwrap(), p);
        let e = &p.evidence;
        assert_eq!(
            (e.likelihood, e.blob, e.accumulation, e.norm_space),
            (
                Likelihood::Kernel,
                BlobChoice::Largest,
                Accumulation::Sum,
                NormSpace::Linear
            )
        );
        assert_eq!(
            (e.outlier_probability, e.p_self_prior, e.hold),
            (0.0, 0.0, 0.0)
        );
        assert_eq!((e.hold_samples, e.min_samples, e.relearn), (1, 1, true));
        assert!(!p.timing.enabled && !p.forward_model.keep_best && p.goals.in_image);
        assert_eq!(
            (p.inference.action_gain, p.inference.action_damping),
            (1.0, 0.0)
        );
        // Everything else is ours.
        assert_eq!(p.perception, Config::default().perception);
        assert_eq!(p.tracks, Config::default().tracks);
    }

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
    fn a_file_asks_for_the_whole_frames_flow_by_name() {
        use crate::perception::FlowRegion;
        let c = Config::from_toml("[perception]\nflow_region = \"frame\"\n").unwrap();
        assert_eq!(c.perception.flow_region, FlowRegion::Frame);
        assert_eq!(c.perception.flow_margin, 8);
        let c = Config::from_toml("[perception]\nflow_margin = 3\n").unwrap();
        assert_eq!(
            (c.perception.flow_region, c.perception.flow_margin),
            (FlowRegion::Changed, 3)
        );
        let e = Config::from_toml("[perception]\nflow_region = \"none\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("changed") && e.contains("frame"), "{e}");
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
