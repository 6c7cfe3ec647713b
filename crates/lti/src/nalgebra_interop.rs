//! Conversions between faer's `Mat<f64>` and nalgebra's `DMatrix<f64>` (feature `nalgebra`).

use faer::{Mat, MatRef};
use nalgebra::DMatrix;

use crate::{LtiError, StateSpace};

/// Copies a faer matrix into a nalgebra `DMatrix`.
pub fn to_dmatrix(m: MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Copies a nalgebra `DMatrix` into a faer matrix.
pub fn from_dmatrix(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

impl StateSpace {
    /// The four matrices `(A, B, C, D)` as nalgebra matrices.
    pub fn to_nalgebra(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        (
            to_dmatrix(self.a.as_ref()),
            to_dmatrix(self.b.as_ref()),
            to_dmatrix(self.c.as_ref()),
            to_dmatrix(self.d.as_ref()),
        )
    }

    /// Builds a checked system from nalgebra matrices.
    pub fn from_nalgebra(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
        d: &DMatrix<f64>,
    ) -> Result<StateSpace, LtiError> {
        StateSpace::new(
            from_dmatrix(a),
            from_dmatrix(b),
            from_dmatrix(c),
            from_dmatrix(d),
        )
    }
}
