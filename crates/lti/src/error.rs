use thiserror::Error;

/// Errors of plumb-lti; each names the matrix or condition at fault.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LtiError {
    /// A matrix has the wrong shape for its place in the system.
    #[error(
        "dimension mismatch: {what}: expected {expected_rows}x{expected_cols}, found {rows}x{cols}"
    )]
    Dimension {
        what: &'static str,
        expected_rows: usize,
        expected_cols: usize,
        rows: usize,
        cols: usize,
    },
    /// A matrix holds a NaN or an infinity.
    #[error("matrix {what} has a non-finite entry at ({row}, {col})")]
    NonFinite {
        what: &'static str,
        row: usize,
        col: usize,
    },
    /// A list of signal names does not match the signal count.
    #[error("{what}: {found} names given for {expected} signals")]
    Names {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    /// A partition asks for more measurements or controls than the system has.
    #[error("partition: {what} = {requested} exceeds the {available} available")]
    Partition {
        what: &'static str,
        requested: usize,
        available: usize,
    },
    /// A numerical kernel (eigenvalues, factorisation, Riccati/Lyapunov solver) failed.
    #[error("numerical failure in {what}: {detail}")]
    Numerical { what: &'static str, detail: String },
}
