use plumb_lti::LtiError;
use plumb_synthesis::SynthesisError;
use thiserror::Error;

/// Errors of plumb-robust; each names the argument, option or condition at fault.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RobustError {
    /// The block structure has no blocks, or a block has a zero dimension (index 1-based).
    #[error("block structure: {what}")]
    Structure { what: String },
    /// A matrix or system does not fit the block structure or the problem.
    #[error("dimension mismatch: {what}: expected {expected}, found {found}")]
    Dimension {
        what: &'static str,
        expected: String,
        found: String,
    },
    /// A matrix or frequency holds a NaN or an infinity.
    #[error("{what} is not finite")]
    NonFinite { what: &'static str },
    /// An option has a value outside its range.
    #[error("invalid option {what} = {value}: {why}")]
    InvalidOption {
        what: &'static str,
        value: f64,
        why: &'static str,
    },
    /// The nominal loop seen by the uncertainty is unstable, so mu says nothing about it.
    #[error("{what} is not stable (largest pole real part {abscissa:e})")]
    Unstable { what: &'static str, abscissa: f64 },
    /// A numerical kernel failed.
    #[error("numerical failure in {what}: {detail}")]
    Numerical { what: &'static str, detail: String },
    /// The D-K iteration found no controller (the first K-step failed).
    #[error("D-K iteration: {what}: {source}")]
    Synthesis {
        what: String,
        #[source]
        source: SynthesisError,
    },
    /// An error of the state-space layer.
    #[error(transparent)]
    Lti(#[from] LtiError),
}
