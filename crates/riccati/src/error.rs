use plumb_dense::DenseError;
use thiserror::Error;

/// Errors of plumb-riccati; each names the matrix or the condition at fault.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RiccatiError {
    /// A check or factorisation of plumb-dense failed (shape, non-finite entry, asymmetry):
    /// its message names the matrix at fault.
    #[error(transparent)]
    Dense(#[from] DenseError),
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
