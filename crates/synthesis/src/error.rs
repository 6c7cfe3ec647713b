use plumb_dense::DenseError;
use plumb_lti::LtiError;
use plumb_riccati::RiccatiError;
use thiserror::Error;

use crate::verified::LevelDiagnostics;

/// Errors of plumb-synthesis. Each names the failing assumption, matrix or condition.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SynthesisError {
    /// A matrix has the wrong shape for its place in the problem.
    #[error("dimension mismatch: {what}: expected {expected}, found {found}")]
    Dimension {
        what: &'static str,
        expected: String,
        found: String,
    },
    /// A check or factorisation of plumb-dense failed (non-finite entry, singular matrix, no
    /// convergence): its message names the matrix at fault.
    #[error(transparent)]
    Dense(#[from] DenseError),
    /// An option has a value outside its range.
    #[error("invalid option {what} = {value}: {why}")]
    InvalidOption {
        what: &'static str,
        value: f64,
        why: &'static str,
    },
    /// The plant has no controls or no measurements.
    #[error("the plant needs at least one {what}")]
    Empty { what: &'static str },
    /// Assumption (A1a) fails: (A, B2) is not stabilisable; PBH rank test on the unstable
    /// eigenvalue `eigenvalue = re + j im`.
    #[error("(A, B2) is not stabilisable: eigenvalue {re} + {im}j is uncontrollable (PBH sigma_min/||[A B2]|| = {sigma:.3e})")]
    NotStabilisable { re: f64, im: f64, sigma: f64 },
    /// Assumption (A1b) fails: (C2, A) is not detectable.
    #[error("(C2, A) is not detectable: eigenvalue {re} + {im}j is unobservable (PBH sigma_min/||[A; C2]|| = {sigma:.3e})")]
    NotDetectable { re: f64, im: f64, sigma: f64 },
    /// Assumption (A2a) fails: D12 does not have full column rank.
    #[error(
        "D12 ({rows}x{cols}) does not have full column rank: sigma_min/sigma_max = {ratio:.3e}"
    )]
    D12RankDeficient {
        rows: usize,
        cols: usize,
        ratio: f64,
    },
    /// Assumption (A2b) fails: D21 does not have full row rank.
    #[error("D21 ({rows}x{cols}) does not have full row rank: sigma_min/sigma_max = {ratio:.3e}")]
    D21RankDeficient {
        rows: usize,
        cols: usize,
        ratio: f64,
    },
    /// Assumption (A3) fails: [A - jwI, B2; C1, D12] loses column rank at w = `frequency`
    /// (an invariant zero of P12 on the imaginary axis).
    #[error("[A - jwI, B2; C1, D12] loses column rank at w = {frequency} rad/s (zero of P12 on the imaginary axis)")]
    ControlAxisZero { frequency: f64 },
    /// Assumption (A4) fails: [A - jwI, B1; C2, D21] loses row rank at w = `frequency`.
    #[error("[A - jwI, B1; C2, D21] loses row rank at w = {frequency} rad/s (zero of P21 on the imaginary axis)")]
    MeasurementAxisZero { frequency: f64 },
    /// H2 synthesis needs D11 = 0 (otherwise every closed loop has infinite H2 norm).
    #[error("D11 is nonzero (max |entry| = {max_abs:.3e}): the H2 norm of every closed loop is infinite")]
    D11NonzeroH2 { max_abs: f64 },
    /// A fixed level gamma is not achievable, with the diagnostics of the attempt.
    #[error("gamma = {gamma} is infeasible: {}", .diagnostics.failure_text())]
    Infeasible {
        gamma: f64,
        diagnostics: Box<LevelDiagnostics>,
    },
    /// The upward search found no feasible level up to `gamma_max`.
    #[error("no feasible gamma up to gamma_max = {gamma_max:.6e}: {}", .diagnostics.failure_text())]
    NoFeasibleLevel {
        gamma_max: f64,
        diagnostics: Box<LevelDiagnostics>,
    },
    /// The interconnection with D22 is ill-posed: I + D22 Dk (or I - D22 Dk) is singular.
    #[error("ill-posed interconnection: {what} is singular")]
    IllPosed { what: &'static str },
    /// An eigenvalue or singular value computation failed.
    #[error("numerical failure in {what}")]
    Numerical { what: &'static str },
    /// A Riccati equation of the problem has no stabilising solution.
    #[error("Riccati equation {which}: {source}")]
    Riccati {
        which: &'static str,
        source: RiccatiError,
    },
    /// A controller reduction asked for an order the controller cannot be reduced to.
    #[error("controller order {order}: must be below the full order {full} and at least the number of unstable controller poles ({unstable})")]
    ReductionOrder {
        order: usize,
        full: usize,
        unstable: usize,
    },
    /// The closed loop with a reduced controller is unstable.
    #[error("the reduced controller of order {order} destabilises the closed loop (largest real part of its poles {max_real_pole:.3e})")]
    ReducedUnstable { order: usize, max_real_pole: f64 },
    /// An error from plumb-lti (partition, interconnection, norm).
    #[error("plumb-lti: {0}")]
    Lti(#[from] LtiError),
}
