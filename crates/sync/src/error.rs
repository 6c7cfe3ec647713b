use thiserror::Error;

/// Errors of plumb-sync; each names the quantity or condition at fault.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SyncError {
    /// The number of floors (or controls) is zero where it must not be.
    #[error("{what} must be at least 1")]
    Empty { what: &'static str },
    /// A vector or list has the wrong length.
    #[error("{what}: expected {expected} values, found {found}")]
    Length {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    /// A matrix has the wrong shape (plumb-dense's shape check: names the matrix).
    #[error(transparent)]
    Dense(#[from] plumb_dense::DenseError),
    /// A value is NaN or infinite.
    #[error("{what} has a non-finite value")]
    NonFinite { what: &'static str },
    /// A weight is negative.
    #[error("{what} weight {value} must be non-negative")]
    NegativeWeight { what: &'static str, value: f64 },
    /// I + alpha T is singular or too badly conditioned to invert.
    #[error(
        "I + alpha T is singular to working precision (condition number estimate {condition:e})"
    )]
    Singular { condition: f64 },
    /// The builder was given no rows.
    #[error("the regulated output has no rows")]
    NoRows,
    /// A numerical kernel failed.
    #[error("numerical failure in {what}: {detail}")]
    Numerical { what: &'static str, detail: String },
    /// A time history is empty, ragged or not finite (plumb-dense's one history rule).
    #[error(transparent)]
    History(#[from] plumb_dense::HistoryError),
}
