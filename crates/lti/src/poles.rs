//! Poles (eigenvalues of A after `dgebal`-style diagonal balancing, by plumb-riccati's
//! `eigvals`: its unblocked double-shift QR below order 128, faer's blocked QR above) and
//! stability, decided for all of plumb by [`stable_abscissa`] (continuous time) and
//! [`crate::stable_radius`] (discrete time: a digital controller's sampled loop).

use faer::{c64, MatRef};
use plumb_dense::{max_abs, Parallelism};

use crate::balance::balance_matrix;

use crate::{LtiError, StateSpace};

impl StateSpace {
    /// The poles of the system: the eigenvalues of A (complex pairs adjacent) by plumb's
    /// eigenvalue entry point, `plumb_riccati::schur::eigvals`, in the order it returns them.
    /// A is balanced by a diagonal similarity first (Parlett-Reinsch), which matters for badly
    /// scaled models (stiffness 1e8 next to 1).
    pub fn poles(&self) -> Result<Vec<c64>, LtiError> {
        if self.nstates() == 0 {
            return Ok(Vec::new());
        }
        let mut a = self.a.clone();
        balance_matrix(&mut a);
        plumb_riccati::schur::eigvals_with(a.as_ref(), Parallelism::Auto).map_err(|e| {
            LtiError::Numerical {
                what: "poles (eigenvalues of A)",
                detail: e.to_string(),
            }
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

    /// Asymptotic stability by plumb's one rule, [`stable_abscissa`]. A static gain is stable.
    pub fn is_stable(&self) -> Result<bool, LtiError> {
        Ok(stable_abscissa(self.spectral_abscissa()?, self.a.as_ref()))
    }
}

/// Relative margin of the stability rule [`stable_abscissa`]: poles closer to the imaginary
/// axis than this fraction of A's size are not trusted to be stable (the eigenvalues of A
/// carry rounding errors of about `eps ||A||`, more for defective ones).
pub const STABILITY_MARGIN: f64 = 1e-12;

/// The stability test of plumb: a system with state matrix `a` whose poles have the largest
/// real part `abscissa` is asymptotically stable when
/// `abscissa < -STABILITY_MARGIN * max_ij |a_ij|` (NaN is unstable; no states, abscissa
/// `-inf`, is stable). Its discrete-time counterpart, for the sampled loop of a digital
/// controller, is [`crate::stable_radius`]: spectral radius below
/// `1 - STABILITY_MARGIN * max(1, max_ij |a_ij|)`.
pub fn stable_abscissa(abscissa: f64, a: MatRef<'_, f64>) -> bool {
    abscissa < -STABILITY_MARGIN * max_abs(a)
}
