use faer::Mat;

use crate::{LtiError, StateSpace};
use plumb_dense::check_shape;

/// The blocks of a generalised plant
///
/// ```text
///   x' = A  x + B1 w + B2 u
///   z  = C1 x + D11 w + D12 u
///   y  = C2 x + D21 w + D22 u
/// ```
///
/// as MATLAB's and python-control's `hinfsyn` read it: the last `nmeas` outputs of the plant
/// are the measurements y, the last `ncon` inputs are the controls u.
#[derive(Debug, Clone, PartialEq)]
pub struct Partitioned {
    pub a: Mat<f64>,
    pub b1: Mat<f64>,
    pub b2: Mat<f64>,
    pub c1: Mat<f64>,
    pub c2: Mat<f64>,
    pub d11: Mat<f64>,
    pub d12: Mat<f64>,
    pub d21: Mat<f64>,
    pub d22: Mat<f64>,
}

impl Partitioned {
    /// Number of exogenous inputs w.
    pub fn nw(&self) -> usize {
        self.b1.ncols()
    }
    /// Number of controls u.
    pub fn nu(&self) -> usize {
        self.b2.ncols()
    }
    /// Number of regulated outputs z.
    pub fn nz(&self) -> usize {
        self.c1.nrows()
    }
    /// Number of measurements y.
    pub fn ny(&self) -> usize {
        self.c2.nrows()
    }

    /// Assembles the blocks into one system with inputs [w; u] and outputs [z; y].
    pub fn to_state_space(&self) -> Result<StateSpace, LtiError> {
        let n = self.a.nrows();
        let (nw, nu, nz, ny) = (self.nw(), self.nu(), self.nz(), self.ny());
        check_shape(&self.b1, "B1", n, nw)?;
        check_shape(&self.b2, "B2", n, nu)?;
        check_shape(&self.c1, "C1", nz, n)?;
        check_shape(&self.c2, "C2", ny, n)?;
        check_shape(&self.d11, "D11", nz, nw)?;
        check_shape(&self.d12, "D12", nz, nu)?;
        check_shape(&self.d21, "D21", ny, nw)?;
        check_shape(&self.d22, "D22", ny, nu)?;
        let b = Mat::from_fn(n, nw + nu, |i, j| {
            if j < nw {
                self.b1[(i, j)]
            } else {
                self.b2[(i, j - nw)]
            }
        });
        let c = Mat::from_fn(nz + ny, n, |i, j| {
            if i < nz {
                self.c1[(i, j)]
            } else {
                self.c2[(i - nz, j)]
            }
        });
        let d = Mat::from_fn(nz + ny, nw + nu, |i, j| match (i < nz, j < nw) {
            (true, true) => self.d11[(i, j)],
            (true, false) => self.d12[(i, j - nw)],
            (false, true) => self.d21[(i - nz, j)],
            (false, false) => self.d22[(i - nz, j - nw)],
        });
        StateSpace::new(self.a.clone(), b, c, d)
    }
}

impl StateSpace {
    /// Splits a generalised plant: the last `nmeas` outputs are measurements, the last `ncon`
    /// inputs are controls.
    pub fn partition(&self, nmeas: usize, ncon: usize) -> Result<Partitioned, LtiError> {
        let (p, m) = (self.noutputs(), self.ninputs());
        if nmeas > p {
            return Err(LtiError::Partition {
                what: "nmeas",
                requested: nmeas,
                available: p,
            });
        }
        if ncon > m {
            return Err(LtiError::Partition {
                what: "ncon",
                requested: ncon,
                available: m,
            });
        }
        let (nz, nw) = (p - nmeas, m - ncon);
        let n = self.nstates();
        let block = |mat: &Mat<f64>, r0: usize, nr: usize, c0: usize, nc: usize| {
            mat.as_ref().submatrix(r0, c0, nr, nc).to_owned()
        };
        Ok(Partitioned {
            a: self.a.clone(),
            b1: block(&self.b, 0, n, 0, nw),
            b2: block(&self.b, 0, n, nw, ncon),
            c1: block(&self.c, 0, nz, 0, n),
            c2: block(&self.c, nz, nmeas, 0, n),
            d11: block(&self.d, 0, nz, 0, nw),
            d12: block(&self.d, 0, nz, nw, ncon),
            d21: block(&self.d, nz, nmeas, 0, nw),
            d22: block(&self.d, nz, nmeas, nw, ncon),
        })
    }
}
