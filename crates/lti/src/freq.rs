//! Frequency response `G(jw) = C (jw I - A)^-1 B + D`.

use faer::{c64, Mat};
use plumb_dense::{lu_solve_complex, mul_complex, singular_values, Parallelism};

use crate::{LtiError, StateSpace};

/// A frequency argument must be finite.
pub(crate) fn check_frequency(w: f64) -> Result<(), LtiError> {
    if !w.is_finite() {
        return Err(LtiError::InvalidArgument {
            what: "frequency w",
            value: w,
            expected: "a finite frequency in rad/s",
        });
    }
    Ok(())
}

impl StateSpace {
    /// The frequency response `G(jw)` (outputs x inputs, complex) at `w` rad/s. Errors when
    /// `jw` is a pole (the response is infinite).
    pub fn freqresp(&self, w: f64) -> Result<Mat<c64>, LtiError> {
        check_frequency(w)?;
        self.eval_s(c64::new(0.0, w))
    }

    /// The transfer matrix `G(s) = C (s I - A)^-1 B + D` at a complex point `s`.
    pub fn eval_s(&self, s: c64) -> Result<Mat<c64>, LtiError> {
        let (n, m, p) = (self.nstates(), self.ninputs(), self.noutputs());
        let dc = Mat::from_fn(p, m, |i, j| c64::new(self.d[(i, j)], 0.0));
        if n == 0 {
            return Ok(dc);
        }
        let sa = Mat::from_fn(n, n, |i, j| {
            let diag = if i == j { s } else { c64::new(0.0, 0.0) };
            diag - c64::new(self.a[(i, j)], 0.0)
        });
        let bc = Mat::from_fn(n, m, |i, j| c64::new(self.b[(i, j)], 0.0));
        let cc = Mat::from_fn(p, n, |i, j| c64::new(self.c[(i, j)], 0.0));
        let par = Parallelism::Auto.par(n);
        let x = lu_solve_complex(sa.as_ref(), bc.as_ref(), par);
        let g = mul_complex(cc.as_ref(), x.as_ref(), par) + &dc;
        for j in 0..m {
            for i in 0..p {
                if !(g[(i, j)].re.is_finite() && g[(i, j)].im.is_finite()) {
                    return Err(LtiError::Singular {
                        what: "s I - A (s is a pole)",
                        rcond: 0.0,
                        threshold: 0.0,
                    });
                }
            }
        }
        Ok(g)
    }

    /// The singular values of `G(jw)`, largest first (python-control's
    /// `singular_values_response` at one frequency).
    pub fn singular_values_at(&self, w: f64) -> Result<Vec<f64>, LtiError> {
        let g = self.freqresp(w)?;
        let par = Parallelism::Auto.par(g.nrows().max(g.ncols()));
        singular_values(g.as_ref(), par).map_err(|e| LtiError::Numerical {
            what: "singular values of the frequency response",
            detail: e.to_string(),
        })
    }

    /// The largest singular value of `G(jw)`.
    pub fn sigma_max_at(&self, w: f64) -> Result<f64, LtiError> {
        Ok(self.singular_values_at(w)?.first().copied().unwrap_or(0.0))
    }

    /// The DC gain `G(0) = D - C A^-1 B`; errors when A is singular.
    pub fn dcgain(&self) -> Result<Mat<f64>, LtiError> {
        let g = self.freqresp(0.0)?;
        Ok(Mat::from_fn(g.nrows(), g.ncols(), |i, j| g[(i, j)].re))
    }
}
