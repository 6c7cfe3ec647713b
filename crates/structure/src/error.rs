use plumb_dense::DenseError;
use plumb_lti::LtiError;
use thiserror::Error;

/// Errors of plumb-structure; each names the quantity or condition at fault.
///
/// Indices in messages are 1-based (floor 1, story 1, mode 1, actuator 1), matrix entries
/// 0-based `(row, col)`.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum StructureError {
    /// A list or matrix that must not be empty is.
    #[error("{what} is empty")]
    Empty { what: &'static str },
    /// Two lists that must match in length do not.
    #[error("{what}: expected {expected} values, found {found}")]
    Length {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    /// A value in a list is NaN or infinite (index 1-based).
    #[error("{what}[{index}] is not finite")]
    NonFinite { what: &'static str, index: usize },
    /// A value that must be strictly positive is not (index 1-based).
    #[error("{what}[{index}] = {value} must be positive")]
    NonPositive {
        what: &'static str,
        index: usize,
        value: f64,
    },
    /// A value that must be non-negative is negative (index 1-based).
    #[error("{what}[{index}] = {value} must be non-negative")]
    Negative {
        what: &'static str,
        index: usize,
        value: f64,
    },
    /// A check or factorisation of plumb-dense failed on a matrix (shape, non-finite entry,
    /// asymmetry, not positive definite): its message names the matrix at fault.
    #[error(transparent)]
    Dense(#[from] DenseError),
    /// A matrix that must be positive semidefinite has a negative eigenvalue.
    #[error("matrix {what} is not positive semidefinite (smallest eigenvalue {min_eigenvalue:e})")]
    NotPositiveSemidefinite {
        what: &'static str,
        min_eigenvalue: f64,
    },
    /// A 1-based mode number is out of range.
    #[error("{what}: mode {mode} does not exist (the building has {nmodes} modes)")]
    Mode {
        what: &'static str,
        mode: usize,
        nmodes: usize,
    },
    /// Rayleigh damping needs two different modes.
    #[error("Rayleigh damping needs two different modes (both are mode {mode})")]
    SameModes { mode: usize },
    /// A 1-based floor or story number is out of range.
    #[error("{what}: floor/story {floor} does not exist (the building has {nfloors})")]
    Floor {
        what: &'static str,
        floor: usize,
        nfloors: usize,
    },
    /// A floor's map names a degree of freedom the model does not have (0-based).
    #[error("floor {floor:?}: degree of freedom {dof} does not exist (the model has {ndof}, numbered from 0)")]
    FloorDof {
        floor: String,
        dof: usize,
        ndof: usize,
    },
    /// Modal damping is not classical where a rule needs it (modal truncation).
    #[error("{what}: the damping is not classical (largest off-diagonal of Phi' C Phi relative to its diagonal: {coupling:e})")]
    NonClassicalDamping { what: &'static str, coupling: f64 },
    /// A field of structural data is invalid (the field as a path, e.g. `elements[3].section`).
    #[error("{field}: {detail}")]
    Field { field: String, detail: String },
    /// A node index is out of range (0-based).
    #[error("{what}: node {node} does not exist (the frame has {nnodes}, numbered from 0)")]
    Node {
        what: &'static str,
        node: usize,
        nnodes: usize,
    },
    /// Fixities and rigid-floor constraints contradict each other.
    #[error("frame constraints: {detail}")]
    Constraint { detail: String },
    /// A floor or story is listed twice.
    #[error("{what}: story {index} is listed twice")]
    Duplicate { what: &'static str, index: usize },
    /// A list of signal names has the wrong length.
    #[error("{what}: {found} names given for {expected} signals")]
    Names {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    /// A numerical kernel failed.
    #[error("numerical failure in {what}: {detail}")]
    Numerical { what: &'static str, detail: String },
    /// A time history is empty, ragged or not finite (plumb-dense's one history rule).
    #[error(transparent)]
    History(#[from] plumb_dense::HistoryError),
    /// A ratio to a baseline is undefined: the baseline is zero where the response is not.
    #[error("{what}[{index}]: baseline is zero but the response is {value}")]
    ZeroBaseline {
        what: &'static str,
        index: usize,
        value: f64,
    },
    /// An uncertainty radius is outside [0, 1) (index 1-based).
    #[error("{what}[{index}] = {value} must be in [0, 1)")]
    Radius {
        what: &'static str,
        index: usize,
        value: f64,
    },
    /// A per-story parametrisation needs a shear building (diagonal M, K assembled from
    /// story stiffnesses).
    #[error("not a shear building: {what}")]
    NotShearBuilding { what: &'static str },
    /// An error of the state-space layer.
    #[error(transparent)]
    Lti(#[from] LtiError),
}
