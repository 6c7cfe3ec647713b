//! Zero- and first-order-hold discretisation through block matrix exponentials.
//!
//! ZOH: `exp([[A, B], [0, 0]] dt) = [[Phi, Gamma], [0, I]]` (C. F. Van Loan, "Computing
//! integrals involving the matrix exponential", IEEE TAC 23(3), 1978).
//!
//! FOH (triangle hold, exact for inputs linear between samples): G. F. Franklin, J. D. Powell,
//! M. L. Workman, *Digital Control of Dynamic Systems*, 3rd ed., sec. 6.3.2:
//! `exp([[A, B, 0], [0, 0, I/dt], [0, 0, 0]] dt) = [[Phi, Gamma1, Gamma2], [0, I, I], [0, 0, I]]`
//! with `Gamma1 = int_0^dt e^{A s} ds B` and `Gamma2 = int_0^dt e^{A s} (dt - s)/dt ds B`, so
//! that `x[k+1] = Phi x[k] + (Gamma1 - Gamma2) u[k] + Gamma2 u[k+1]`.
//!
//! B is scaled by a power of two before the exponential (and the result scaled back, which is
//! exact because Gamma is linear in B) so that a large B (forces in N on masses in kg) does
//! not force extra squarings of the A block.

use faer::Mat;

use crate::expm::expm;
use crate::{LtiError, StateSpace};
use plumb_dense::{blocks, eye, norm1};

/// A discrete-time system `x[k+1] = a x[k] + b u[k]`, `y[k] = c x[k] + d u[k]`, sampled at
/// `dt` seconds (by [`StateSpace::c2d_zoh`] or [`StateSpace::c2d_tustin`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Discrete {
    pub a: Mat<f64>,
    pub b: Mat<f64>,
    pub c: Mat<f64>,
    pub d: Mat<f64>,
    pub dt: f64,
}

/// First-order-hold (triangle-hold) sampling of a continuous system, exact when the input is
/// linear between samples:
///
/// ```text
/// x[k+1] = phi x[k] + gamma0 u[k] + gamma1 u[k+1]
/// y[k]   = c x[k] + d u[k]
/// ```
///
/// (the state is the continuous state at the sampling instants; no change of variables).
#[derive(Debug, Clone, PartialEq)]
pub struct Foh {
    pub phi: Mat<f64>,
    pub gamma0: Mat<f64>,
    pub gamma1: Mat<f64>,
    pub c: Mat<f64>,
    pub d: Mat<f64>,
    pub dt: f64,
}

pub(crate) fn check_dt(dt: f64) -> Result<(), LtiError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(LtiError::InvalidArgument {
            what: "dt",
            value: dt,
            expected: "a finite sampling time > 0",
        });
    }
    Ok(())
}

/// A power of two `beta` such that `||B / beta||_1 dt` is about `max(||A||_1 dt, 1)`, used to
/// keep the input block from dominating the norm of the block matrix.
fn input_scale(sys: &StateSpace, dt: f64) -> f64 {
    let nb = norm1(sys.b.as_ref()) * dt;
    let na = (norm1(sys.a.as_ref()) * dt).max(1.0);
    if nb > na && nb.is_finite() {
        2f64.powi((nb / na).log2().round() as i32)
    } else {
        1.0
    }
}

impl StateSpace {
    /// Zero-order-hold discretisation at sampling time `dt` (python-control's
    /// `sample_system(sys, dt, 'zoh')`).
    pub fn c2d_zoh(&self, dt: f64) -> Result<Discrete, LtiError> {
        check_dt(dt)?;
        let (n, m) = (self.nstates(), self.ninputs());
        let beta = input_scale(self, dt);
        let adt = Mat::from_fn(n, n, |i, j| self.a[(i, j)] * dt);
        let bdt = Mat::from_fn(n, m, |i, j| self.b[(i, j)] * dt / beta);
        let big = blocks(
            &[n, m],
            &[n, m],
            &[&[Some(adt.as_ref()), Some(bdt.as_ref())], &[None, None]],
        );
        let e = expm(big.as_ref())?;
        let a = e.as_ref().submatrix(0, 0, n, n).to_owned();
        let b = Mat::from_fn(n, m, |i, j| e[(i, n + j)] * beta);
        Ok(Discrete {
            a,
            b,
            c: self.c.clone(),
            d: self.d.clone(),
            dt,
        })
    }

    /// First-order-hold (triangle-hold) discretisation at sampling time `dt`; exact for
    /// piecewise-linear inputs (Franklin, Powell and Workman, sec. 6.3.2). See [`Foh`].
    pub fn c2d_foh(&self, dt: f64) -> Result<Foh, LtiError> {
        check_dt(dt)?;
        let (n, m) = (self.nstates(), self.ninputs());
        let beta = input_scale(self, dt);
        let adt = Mat::from_fn(n, n, |i, j| self.a[(i, j)] * dt);
        let bdt = Mat::from_fn(n, m, |i, j| self.b[(i, j)] * dt / beta);
        let i_m = eye(m); // (I/dt) * dt
        let big = blocks(
            &[n, m, m],
            &[n, m, m],
            &[
                &[Some(adt.as_ref()), Some(bdt.as_ref()), None],
                &[None, None, Some(i_m.as_ref())],
                &[None, None, None],
            ],
        );
        let e = expm(big.as_ref())?;
        let phi = e.as_ref().submatrix(0, 0, n, n).to_owned();
        let gamma1_full = Mat::from_fn(n, m, |i, j| e[(i, n + j)] * beta);
        let gamma2 = Mat::from_fn(n, m, |i, j| e[(i, n + m + j)] * beta);
        let gamma0 = &gamma1_full - &gamma2;
        Ok(Foh {
            phi,
            gamma0,
            gamma1: gamma2,
            c: self.c.clone(),
            d: self.d.clone(),
            dt,
        })
    }
}
