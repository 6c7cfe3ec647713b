//! Newmark's average-acceleration step (Newmark 1959, beta = 1/4, gamma = 1/2; Chopra,
//! *Dynamics of Structures*, 4th ed., table 15.3.3), the one step of the two loops that take a
//! control law: [`crate::simulate_linear_building`] (one solve with K^ factorised once) and
//! [`crate::simulate_plastic_frame`] (Newton on the tangent), and their shared checks.
//!
//! A step `t0 -> t1 = t0 + h` solves `M a1 + C v1 + f_s(u1) = p1` with
//!
//! ```text
//!   v1 = 2/h (u1 - u0) - v0,   a1 = 4/h^2 (u1 - u0) - 4/h v0 - a0,
//! ```
//!
//! that is `K^_0 (u1 - u0) + f_s(u1) = p1 + M (4/h v0 + a0) + C v0`, `K^_0 = 4/h^2 M + 2/h C`:
//! the loops differ only in how they solve it for u1 (`f_s(u) = K u` in one linear solve, or
//! the hinges' restoring force by Newton). On an undamped oscillator the step is the
//! trapezoidal rule on (u, v), a rotation by `2 atan(w h / 2)`: no amplitude decay and the
//! period lengthened by `(w h / 2) / atan(w h / 2)` (Chopra, section 5.5.2).

use crate::skyline::Skyline;
use crate::{IntegrationFailure, SimError};

/// The coefficients of the average-acceleration step of size `h`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct AverageAcceleration {
    /// `2 / h`: C's weight in K^, and v1's in `u1 - u0`.
    pub(crate) c1: f64,
    /// `4 / h^2`: M's weight in K^, and a1's in `u1 - u0`.
    pub(crate) c2: f64,
    /// `4 / h`: v0's weight in the known force and in a1.
    c3: f64,
}

impl AverageAcceleration {
    /// The step of size `h` (positive).
    pub(crate) fn new(h: f64) -> Self {
        Self {
            c1: 2.0 / h,
            c2: 4.0 / (h * h),
            c3: 4.0 / h,
        }
    }

    /// `K^_0 = 4/h^2 M + 2/h C`, plus `K` when given (`m`, `c` and `k` of one profile): the
    /// linear loop's K^, or the constant part of the yielding frame's.
    pub(crate) fn effective_stiffness(
        &self,
        m: &Skyline,
        c: &Skyline,
        k: Option<&Skyline>,
    ) -> Skyline {
        let mut out = m.clone();
        for (o, cv) in out.val.iter_mut().zip(&c.val) {
            *o = self.c2 * *o + self.c1 * cv;
        }
        if let Some(k) = k {
            for (o, kv) in out.val.iter_mut().zip(&k.val) {
                *o += kv;
            }
        }
        out
    }

    /// The step's force known from the state at t0, `M (4/h v0 + a0) + C v0` (`cv0` = C v0),
    /// into `out`; `tmp` is scratch of the same length.
    pub(crate) fn known_force(
        &self,
        mass: &dyn Fn(&[f64], &mut [f64]),
        v0: &[f64],
        a0: &[f64],
        cv0: &[f64],
        tmp: &mut [f64],
        out: &mut [f64],
    ) {
        for i in 0..tmp.len() {
            tmp[i] = self.c3 * v0[i] + a0[i];
        }
        mass(tmp, out);
        for i in 0..out.len() {
            out[i] += cv0[i];
        }
    }

    /// The velocity and acceleration at t1 of the step from `(u0, v0, a0)` to `u1`.
    pub(crate) fn velocity_acceleration(
        &self,
        (u0, v0, a0): (&[f64], &[f64], &[f64]),
        u1: &[f64],
        v1: &mut [f64],
        a1: &mut [f64],
    ) {
        for i in 0..u1.len() {
            v1[i] = self.c1 * (u1[i] - u0[i]) - v0[i];
            a1[i] = self.c2 * (u1[i] - u0[i]) - self.c3 * v0[i] - a0[i];
        }
    }
}

/// The forces of a step at its two ends: the load `p` (ground and control), the control
/// forces in it, and the damping force `C v`.
pub(crate) struct StepForces<'a> {
    pub(crate) load: (&'a [f64], &'a [f64]),
    pub(crate) control: (&'a [f64], &'a [f64]),
    pub(crate) damping: (&'a [f64], &'a [f64]),
}

/// The work of a step of displacement `du`: trapezoidal in each force, `du' (f0 + f1) / 2`,
/// exact for average acceleration since `du = h (v0 + v1) / 2`.
pub(crate) struct StepWork {
    /// Of the load (ground and control).
    pub(crate) input: f64,
    /// Of the control forces.
    pub(crate) control: f64,
    /// Dissipated by damping.
    pub(crate) damping: f64,
}

impl StepWork {
    pub(crate) fn of(du: &[f64], f: &StepForces<'_>) -> Self {
        let work = |(f0, f1): (&[f64], &[f64])| 0.5 * (dot(du, f0) + dot(du, f1));
        Self {
            input: work(f.load),
            control: work(f.control),
            damping: work(f.damping),
        }
    }
}

pub(crate) fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// A lumped (diagonal) matrix's diagonal, which multiplies in O(n); None when `m` is not
/// diagonal.
pub(crate) fn lumped(m: &faer::Mat<f64>) -> Option<Vec<f64>> {
    let n = m.nrows();
    (0..n)
        .all(|j| (0..n).all(|i| i == j || m[(i, j)] == 0.0))
        .then(|| (0..n).map(|i| m[(i, i)]).collect())
}

/// `y = M x` by the diagonal when M is lumped, else by its skyline.
pub(crate) fn mass_mul(diag: Option<&[f64]>, ms: &Skyline, x: &[f64], y: &mut [f64]) {
    match diag {
        Some(d) => {
            for i in 0..x.len() {
                y[i] = d[i] * x[i];
            }
        }
        None => ms.mul(x, y),
    }
}

/// The record step and substeps of a Newmark loop: `dt` positive and finite, `substeps` in
/// 1..=1000.
pub(crate) fn check_step(dt: f64, substeps: usize) -> Result<(), SimError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(SimError::TimeStep {
            what: "dt",
            value: dt,
        });
    }
    if !(1..=1000).contains(&substeps) {
        return Err(SimError::InvalidOption {
            what: "substeps",
            detail: format!("{substeps} is not in 1..=1000"),
        });
    }
    Ok(())
}

/// A ground acceleration a Newmark loop can run: at least two samples, all finite.
pub(crate) fn check_ground(ag: &[f64]) -> Result<(), SimError> {
    if ag.len() < 2 {
        return Err(SimError::InputLength {
            what: "ground acceleration",
            channel: 0,
            expected: 2,
            found: ag.len(),
        });
    }
    match ag.iter().position(|v| !v.is_finite()) {
        Some(k) => Err(SimError::NonFinite {
            what: "ground acceleration",
            channel: 0,
            sample: k,
        }),
        None => Ok(()),
    }
}

/// A divergence bound must be positive (or absent).
pub(crate) fn check_bound(bound: Option<f64>) -> Result<(), SimError> {
    match bound {
        Some(b) if !(b > 0.0) => Err(SimError::InvalidOption {
            what: "divergence_bound",
            detail: format!("{b} must be positive"),
        }),
        _ => Ok(()),
    }
}

/// The first displacement beyond `bound`.
pub(crate) struct Beyond {
    dof: usize,
    value: f64,
    bound: f64,
}

impl Beyond {
    pub(crate) fn at(&self, run: &str, time: f64, name: &dyn Fn(usize) -> String) -> SimError {
        SimError::Integration {
            run: run.to_owned(),
            failure: IntegrationFailure::Diverged,
            time,
            state: name(self.dof),
            value: self.value,
            detail: format!(
                "the displacement exceeded the divergence bound of {} m",
                self.bound
            ),
        }
    }
}

/// Whether some displacement of `u` exceeds `bound` in magnitude.
pub(crate) fn diverged(u: &[f64], bound: Option<f64>) -> Option<Beyond> {
    let bound = bound?;
    u.iter().position(|x| x.abs() > bound).map(|i| Beyond {
        dof: i,
        value: u[i],
        bound,
    })
}
