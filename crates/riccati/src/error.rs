use plumb_dense::DenseError;
use thiserror::Error;

/// Errors of plumb-riccati; each names the matrix or the condition at fault.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RiccatiError {
    /// A matrix has the wrong shape for its place in the equation.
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
    /// A matrix that must be symmetric is not, beyond the tolerance:
    /// `asymmetry = ||M - M'||_F / max(||M||_F, tiny)`.
    #[error("matrix {which} is not symmetric: relative asymmetry {asymmetry:.3e}")]
    NotSymmetric { which: &'static str, asymmetry: f64 },
    /// The Hamiltonian has eigenvalues on, or within the tolerance of, the imaginary axis:
    /// `distance = min |Re lambda(H)| / ||H||_F`.
    #[error(
        "Hamiltonian eigenvalues on or near the imaginary axis: min |Re lambda| / ||H|| = {distance:.3e}"
    )]
    ImaginaryAxis { distance: f64 },
    /// The stable invariant subspace of the Hamiltonian is not the graph of a matrix
    /// (U1 singular or ill-conditioned), or the computed solution does not stabilise.
    #[error("no stabilising solution: {detail}")]
    NoStabilizingSolution { detail: String },
    /// A matrix that must be inverted is singular to working precision, or a Sylvester /
    /// Lyapunov equation has no unique solution (lambda_i(A) + lambda_j(B) = 0).
    #[error("singular: {what}")]
    Singular { what: String },
    /// An iteration (sign function, QR algorithm, Newton refinement) did not converge.
    #[error("{what} did not converge in {iterations} iterations")]
    Convergence {
        what: &'static str,
        iterations: usize,
    },
    /// A solution was found but its relative residual exceeds the accepted tolerance.
    #[error("inaccurate solution: relative residual {residual:.3e} exceeds {tol:.3e}")]
    Inaccurate { residual: f64, tol: f64 },
}

impl From<DenseError> for RiccatiError {
    fn from(e: DenseError) -> Self {
        match e {
            DenseError::Dimension {
                what,
                expected_rows,
                expected_cols,
                rows,
                cols,
            } => Self::Dimension {
                what,
                expected_rows,
                expected_cols,
                rows,
                cols,
            },
            DenseError::NonFinite { what, row, col } => Self::NonFinite { what, row, col },
            DenseError::NotSymmetric { what, asymmetry } => Self::NotSymmetric {
                which: what,
                asymmetry,
            },
            DenseError::NoConvergence { what } => Self::Convergence {
                what,
                iterations: 0,
            },
            other => Self::Singular {
                what: other.to_string(),
            },
        }
    }
}
