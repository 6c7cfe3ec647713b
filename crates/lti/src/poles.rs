//! Poles (eigenvalues of A after `dgebal`-style diagonal balancing, by plumb-riccati's
//! `eigvals`: its unblocked double-shift QR below order 128, faer's blocked QR above) and
//! stability.

use faer::c64;

use crate::balance::balance_matrix;

use crate::{LtiError, StateSpace};

impl StateSpace {
    /// The poles of the system: the eigenvalues of A (complex pairs adjacent), in the order
    /// the eigenvalue solver returns them. A is balanced by a diagonal similarity first
    /// (Parlett-Reinsch), which matters for badly scaled models (stiffness 1e8 next to 1).
    pub fn poles(&self) -> Result<Vec<c64>, LtiError> {
        if self.nstates() == 0 {
            return Ok(Vec::new());
        }
        let mut a = self.a.clone();
        balance_matrix(&mut a);
        plumb_riccati::schur::eigvals(a.as_ref()).map_err(|e| LtiError::Numerical {
            what: "poles (eigenvalues of A)",
            detail: e.to_string(),
        })
    }

    /// The largest real part of the poles (`-inf` for a static gain).
    pub fn spectral_abscissa(&self) -> Result<f64, LtiError> {
        Ok(self
            .poles()?
            .iter()
            .map(|p| p.re)
            .fold(f64::NEG_INFINITY, f64::max))
    }

    /// True when every pole has a strictly negative real part (asymptotic stability). A
    /// static gain is stable.
    pub fn is_stable(&self) -> Result<bool, LtiError> {
        Ok(self.spectral_abscissa()? < 0.0)
    }
}
