//! Errors of the forward model.

/// Why an MDN could not be trained or rebuilt.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MdnError {
    #[error("no training samples")]
    Empty,
    #[error("{inputs} inputs but {targets} targets")]
    LengthMismatch { inputs: usize, targets: usize },
    #[error("sample {index} is not finite")]
    NonFinite { index: usize },
    #[error("invalid training configuration: {0}")]
    Config(&'static str),
    #[error("training diverged (non-finite loss) in epoch {epoch}")]
    Diverged { epoch: usize },
    #[error("mdn_model_t field {field}: {reason}")]
    Lcm { field: &'static str, reason: String },
}
