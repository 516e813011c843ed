//! Self-recognition (paper Sec. 2.3.4 and Alg. 1 lines 25-38): the log-evidence that the
//! forward model generates what is seen, p_self, the self/other verdict, and the learning
//! state machine that decides when to train the forward model.
//!
//! - [`likelihood`]: L_i and ln p(cont);
//! - [`accumulator`]: leaky accumulation of L, p_norm and p_self (why leaky: see there);
//! - [`verdict`]: thresholds held for a minimum time;
//! - [`learning`]: outlier → collect → train → evaluate → the paper's three outcomes;
//! - [`agents`]: is more than one agent in view (which blob is s_v)?
//! - [`blobs`]: the same evidence per tracked blob, once the model predicts (which of two
//!   moving things is me?);
//! - [`config`]: [`EvidenceConfig`] with documented defaults.
//!
//! Pure: no I/O, no clock; time comes in as the observations' `utime`.

pub mod accumulator;
pub mod agents;
pub mod blobs;
pub mod config;
pub mod learning;
pub mod likelihood;
pub mod verdict;

pub use accumulator::{Evidence, EvidenceSample};
pub use agents::AgentsInView;
pub use blobs::{BlobEvidence, BlobSample, Blobs, Prediction};
pub use config::{Accumulation, BlobChoice, EvidenceConfig, Likelihood, NormSpace};
pub use learning::{Decision, Learning, Observation, Phase, Reason, Request, Sample, Status};
pub use verdict::{Decider, Verdict};

/// Why an evidence call was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvidenceError {
    /// A configuration value is out of range.
    #[error("evidence config: `{field}` is out of range")]
    Config { field: &'static str },
    /// An input held NaN, infinity or an out-of-range probability/variance.
    #[error("evidence input `{field}` is not finite or out of range")]
    NonFinite { field: &'static str },
    /// Observations must come in time order.
    #[error("observation at {utime} µs precedes the previous one at {previous} µs")]
    TimeWentBackwards { previous: i64, utime: i64 },
    /// `trained` was called outside the training phase.
    #[error("`trained` called in phase {phase:?}, not Training")]
    NotTraining { phase: learning::Phase },
}
