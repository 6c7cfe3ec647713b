use std::fmt;

/// Errors of the checks and factorisations of plumb-dense. Each crate maps them into its own
/// error type (`From<DenseError>`), keeping the name of the matrix at fault.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum DenseError {
    /// A matrix has the wrong shape.
    Dimension {
        what: &'static str,
        expected_rows: usize,
        expected_cols: usize,
        rows: usize,
        cols: usize,
    },
    /// A matrix holds a NaN or an infinity (the first one in column-major order).
    NonFinite {
        what: &'static str,
        row: usize,
        col: usize,
    },
    /// A matrix that must be symmetric is not: `asymmetry` as [`crate::asymmetry`].
    NotSymmetric { what: &'static str, asymmetry: f64 },
    /// A matrix to invert is singular to working precision: its reciprocal 2-norm condition
    /// number `rcond` is at most [`crate::INVERSE_MIN_RCOND`].
    Singular { what: &'static str, rcond: f64 },
    /// A Cholesky factorisation met a non-positive pivot.
    NotPositiveDefinite { what: &'static str },
    /// An iterative decomposition (SVD, eigenvalues) did not converge.
    NoConvergence { what: &'static str },
}

impl fmt::Display for DenseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Dimension {
                what,
                expected_rows,
                expected_cols,
                rows,
                cols,
            } => write!(
                f,
                "dimension mismatch: {what}: expected {expected_rows}x{expected_cols}, found {rows}x{cols}"
            ),
            Self::NonFinite { what, row, col } => {
                write!(f, "matrix {what} has a non-finite entry at ({row}, {col})")
            }
            Self::NotSymmetric { what, asymmetry } => write!(
                f,
                "matrix {what} is not symmetric: relative asymmetry {asymmetry:.3e}"
            ),
            Self::Singular { what, rcond } => write!(
                f,
                "matrix {what} is singular to working precision (reciprocal condition {rcond:.3e})"
            ),
            Self::NotPositiveDefinite { what } => {
                write!(f, "matrix {what} is not positive definite")
            }
            Self::NoConvergence { what } => write!(f, "{what} did not converge"),
        }
    }
}

impl std::error::Error for DenseError {}
