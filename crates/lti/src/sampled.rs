//! The sampled closed loop of a digital controller, judged in discrete time.
//!
//! A digital controller ([`DigitalController`]) reads the measurements at the sample instants
//! `t_k = k T` and holds its controls between them, so the loop it closes is a discrete-time
//! system at T, not the continuous loop of the controller it was discretised from: a loop can
//! be stable with the continuous controller and unstable sampled (the hold and the delay add
//! phase lag) or the other way round (the held control breaks the algebraic loop through the
//! plant's D22). Its stability is decided by the spectral radius of its state matrix
//! ([`stable_radius`], the discrete counterpart of [`crate::stable_abscissa`]).
//!
//! With the generalised plant `x' = A x + B1 w + B2 u`, `y = C2 x + D21 w + D22 u` and the
//! controller `v_k = Cd xk_k + Dd y_k`, `xk_(k+1) = Ad xk_k + Bd y_k`, its output `v_k`
//! applied (held) from `t_(k + d)` on (`d = delay_samples`), the loop is, exactly (Franklin,
//! Powell and Workman, *Digital Control of Dynamic Systems*, 3rd ed., 1998, sec. 4.3.4 for the
//! ZOH plant, sec. 4.3.5 for whole-sample delays as extra states; Astrom and Wittenmark,
//! *Computer-Controlled Systems*, 3rd ed., 1997, sec. 2.3):
//!
//! ```text
//!   u_k     = v_(k-d)                            (the control held over [t_k, t_(k+1)))
//!   y_k     = C2 x_k + D22 u_(k-1)               (the reading sees the control held before it)
//!   x_(k+1) = Phi x_k + Gamma u_k,   Phi = e^(A T),  Gamma = int_0^T e^(A s) ds B2
//! ```
//!
//! (`Phi`, `Gamma` by [`StateSpace::c2d_zoh`], Van Loan's block exponential), with the state
//! `[x_k; xk_k; m1_k; ...; mL_k]`, `mj_k = v_(k-j)` the controls computed but not yet applied
//! or still held: `L = d`, plus one when `D22 != 0` (the reading's `u_(k-1) = v_(k-1-d)`).
//! These are the equations plumb-sim's `SampledLoop` simulates (its readings see the control
//! held over the previous interval, for the same reason), so a free response of that loop is
//! the powers of this matrix applied to the initial state.

use faer::{c64, Mat, MatRef, Par};
use plumb_dense::{max_abs, mul, DenseError};

use crate::balance::balance_matrix;
use crate::poles::STABILITY_MARGIN;
use crate::{DigitalController, LtiError, StateSpace};

/// The sampled closed loop `s_(k+1) = a s_k` of a digital controller with its plant: state
/// `[x; xk; m1; ...; mL]` (the plant's, the controller's, then `L` remembered controls, one
/// block of `ncon` per delay sample and one more when the plant has `D22 != 0`).
#[derive(Debug, Clone, PartialEq)]
pub struct SampledClosedLoop {
    /// The state matrix over one sample interval.
    pub a: Mat<f64>,
    /// The sample time (s).
    pub dt: f64,
    /// Plant states.
    pub nplant: usize,
    /// Controller states.
    pub ncontroller: usize,
    /// Remembered controls (blocks of `ncon`): the delay samples, plus one with `D22 != 0`.
    pub nmemory: usize,
}

impl SampledClosedLoop {
    /// The poles (eigenvalues of `a` after diagonal balancing, by plumb's eigenvalue entry
    /// point, as [`StateSpace::poles`]).
    pub fn poles(&self) -> Result<Vec<c64>, LtiError> {
        if self.a.nrows() == 0 {
            return Ok(Vec::new());
        }
        let mut a = self.a.clone();
        balance_matrix(&mut a);
        plumb_riccati::schur::eigvals_with(a.as_ref(), plumb_dense::Parallelism::Auto).map_err(
            |e| LtiError::Numerical {
                what: "sampled closed-loop poles (eigenvalues of the discrete state matrix)",
                detail: e.to_string(),
            },
        )
    }

    /// The spectral radius: the largest modulus of the poles (0 without states; NaN poles
    /// give NaN).
    pub fn spectral_radius(&self) -> Result<f64, LtiError> {
        Ok(self.poles()?.iter().fold(0.0_f64, |r, p| {
            let m = p.norm();
            if m.is_nan() || r.is_nan() {
                f64::NAN
            } else {
                r.max(m)
            }
        }))
    }

    /// Asymptotic stability of the sampled loop by plumb's discrete rule, [`stable_radius`].
    pub fn is_stable(&self) -> Result<bool, LtiError> {
        Ok(stable_radius(self.spectral_radius()?, self.a.as_ref()))
    }
}

/// The stability test of plumb for a discrete-time system `s_(k+1) = a s_k`: asymptotically
/// stable when its spectral radius `radius` is below
/// `1 - STABILITY_MARGIN * max(1, max_ij |a_ij|)` (NaN is unstable; no states, radius 0, is
/// stable). The margin is that of [`crate::stable_abscissa`] for the same reason (the
/// computed eigenvalues carry errors of about `eps ||a||`); the floor of 1 keeps it from
/// vanishing for a small `a` (a deadbeat loop), whose eigenvalues are still measured against
/// the unit circle.
pub fn stable_radius(radius: f64, a: MatRef<'_, f64>) -> bool {
    radius < 1.0 - STABILITY_MARGIN * max_abs(a).max(1.0)
}

fn invalid(what: &'static str, value: f64, expected: &'static str) -> LtiError {
    LtiError::InvalidArgument {
        what,
        value,
        expected,
    }
}

impl DigitalController {
    /// The sampled closed loop of this controller with `plant` (a generalised plant: the last
    /// `nmeas` outputs are the measurements y, the last `ncon` inputs the controls u), exact
    /// at the controller's sample time: see the module documentation. Errors: the plant's
    /// partition, a controller whose shapes do not fit it (or hold a non-finite entry), the
    /// matrix exponential.
    pub fn closed_loop(
        &self,
        plant: &StateSpace,
        nmeas: usize,
        ncon: usize,
    ) -> Result<SampledClosedLoop, LtiError> {
        let p = plant.partition(nmeas, ncon)?;
        // The controller's own checks of shapes and finiteness, on its discrete matrices.
        let k = StateSpace::new(
            self.a.clone(),
            self.b.clone(),
            self.c.clone(),
            self.d.clone(),
        )?;
        if k.ninputs() != nmeas || k.noutputs() != ncon {
            return Err(DenseError::Dimension {
                what: "digital controller (outputs = ncon x inputs = nmeas)",
                expected_rows: ncon,
                expected_cols: nmeas,
                rows: k.noutputs(),
                cols: k.ninputs(),
            }
            .into());
        }
        let (nx, nk, nu) = (p.a.nrows(), k.nstates(), ncon);
        let t = self.sample_time_s;
        let zoh = StateSpace::new(
            p.a.clone(),
            p.b2.clone(),
            Mat::zeros(0, nx),
            Mat::zeros(0, nu),
        )?
        .c2d_zoh(t)
        .map_err(|e| match e {
            LtiError::InvalidArgument {
                what: "dt",
                value,
                expected,
            } => invalid("sample_time_s", value, expected),
            e => e,
        })?;
        let (phi, gamma) = (zoh.a, zoh.b);
        let d = self.delay_samples;
        let with_d22 = max_abs(p.d22.as_ref()) > 0.0;
        let nmem = d + usize::from(with_d22);
        let n = nx + nk + nmem * nu;
        let (ox, ok, om) = (0, nx, nx + nk);
        // Column offset of the remembered control m_j (1-based j).
        let mcol = |j: usize| om + (j - 1) * nu;
        let par = Par::Seq;

        // v_k = Dd C2 x + Cd xk + Dd D22 m_(d+1);  xk_(k+1) = Bd C2 x + Ad xk + Bd D22 m_(d+1)
        let v_x = mul(&k.d, &p.c2, par);
        let v_m = mul(&k.d, &p.d22, par);
        let xk_x = mul(&k.b, &p.c2, par);
        let xk_m = mul(&k.b, &p.d22, par);
        let mut a = Mat::<f64>::zeros(n, n);
        let mut add = |r0: usize, c0: usize, m: MatRef<'_, f64>| {
            for j in 0..m.ncols() {
                for i in 0..m.nrows() {
                    a[(r0 + i, c0 + j)] += m[(i, j)];
                }
            }
        };
        // The controls v_k as rows over the state: [v_x, Cd, 0.., v_m at m_(d+1)].
        let mut v = Mat::<f64>::zeros(nu, n);
        for j in 0..nx {
            for i in 0..nu {
                v[(i, ox + j)] = v_x[(i, j)];
            }
        }
        for j in 0..nk {
            for i in 0..nu {
                v[(i, ok + j)] = k.c[(i, j)];
            }
        }
        if with_d22 {
            for j in 0..nu {
                for i in 0..nu {
                    v[(i, mcol(d + 1) + j)] = v_m[(i, j)];
                }
            }
        }
        // x_(k+1) = Phi x + Gamma u_k, u_k = v_k (no delay) or m_d.
        add(ox, ox, phi.as_ref());
        if d == 0 {
            add(ox, 0, mul(&gamma, &v, par).as_ref());
        } else {
            add(ox, mcol(d), gamma.as_ref());
        }
        add(ok, ox, xk_x.as_ref());
        add(ok, ok, k.a.as_ref());
        if with_d22 {
            add(ok, mcol(d + 1), xk_m.as_ref());
        }
        // m_1 <- v_k, m_j <- m_(j-1).
        if nmem > 0 {
            add(mcol(1), 0, v.as_ref());
        }
        for j in 2..=nmem {
            for i in 0..nu {
                a[(mcol(j) + i, mcol(j - 1) + i)] = 1.0;
            }
        }
        Ok(SampledClosedLoop {
            a,
            dt: t,
            nplant: nx,
            ncontroller: nk,
            nmemory: nmem,
        })
    }

    /// Refuses a controller that would never act on a record of `duration_s` seconds:
    /// [`check_record_duration`] with this controller's sample time and delay.
    pub fn check_record_duration(&self, duration_s: f64) -> Result<(), LtiError> {
        check_record_duration(self.sample_time_s, self.delay_samples, duration_s)
    }
}

/// Refuses a digital controller of sample time `sample_time_s` and `delay_samples` that
/// would never act on a record of `duration_s` seconds: its sample time, or its delay
/// (`delay_samples` times the sample time, when the first control is applied), not shorter
/// than the record. Errors name `sample_time_s` or `delay_samples` with the offending time
/// in s; a duration that is not finite and positive is refused too. (A check before the
/// controller exists, e.g. of a config.)
pub fn check_record_duration(
    sample_time_s: f64,
    delay_samples: usize,
    duration_s: f64,
) -> Result<(), LtiError> {
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(invalid(
            "record duration",
            duration_s,
            "a finite duration > 0 s",
        ));
    }
    let t = sample_time_s;
    if t.is_nan() || t >= duration_s {
        return Err(invalid(
            "sample_time_s",
            t,
            "must be shorter than the record: the controller would read only its first sample and never act",
        ));
    }
    let delay = delay_samples as f64 * t;
    if delay.is_nan() || delay >= duration_s {
        return Err(invalid(
            "delay_samples",
            delay,
            "the delay (delay_samples x sample_time_s, in s) must be shorter than the record: its first control would come after the record's end",
        ));
    }
    Ok(())
}
