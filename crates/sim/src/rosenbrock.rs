//! A stiff integrator: the Rosenbrock W-method ROS34PW2 of Rang & Angermann, "New Rosenbrock
//! W-methods of order 3 for partial differential algebraic equations of index 1", BIT 45
//! (2005) 761-787 (coefficients as published there and in PETSc's `TSROSWRA34PW2`): four
//! stages, order 3 for any approximation of the Jacobian (a W-method), an embedded solution of
//! order 2, stiffly accurate and L-stable (stiff components are damped out in one step, as the
//! exact solution does).
//!
//! Stages (Hairer & Wanner, *Solving Ordinary Differential Equations II*, 2nd ed., 1996,
//! sec. IV.7, eq. 7.4, with the time derivative approximated by zero, which a W-method
//! allows):
//!
//! ```text
//!   (I - h g J) k_i = h f(t + c_i h, x + sum_{j<i} a_ij k_j) + h J sum_{j<i} g_ij k_j
//!   x_new = x + sum b_i k_i,      error estimate sum (b_i - bh_i) k_i
//! ```
//!
//! `J` is a forward-difference Jacobian, refreshed after a rejected step, after a discrete
//! event at a breakpoint and every [`RosenbrockOptions::jacobian_age`] accepted steps (a
//! W-method keeps its order with a stale `J`; stiff stability asks for a recent one). The step-size rule is the standard one for
//! an embedded order 2 (`h_new = h min(5, max(0.2, 0.9 err^(-1/3)))`, Hairer-Wanner II, eq.
//! IV.8.21 without the predictive part). Steps end at every output time and breakpoint, so the
//! outputs need no interpolation.

use crate::ode::{check_divergence, start, OdeFailure, OdeStats, Rhs, Start};
use crate::SimError;

const GAMMA: f64 = 4.358_665_215_084_59e-1;
const A: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [8.717_330_430_169_18e-1, 0.0, 0.0],
    [8.445_706_001_536_942e-1, -1.129_906_423_648_418_5e-1, 0.0],
    [0.0, 0.0, 1.0],
];
const G: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [-8.717_330_430_169_18e-1, 0.0, 0.0],
    [-9.033_805_701_304_408e-1, 5.418_067_238_809_533e-2, 0.0],
    [
        2.421_238_070_609_534_6e-1,
        -1.223_250_583_904_514_7,
        5.452_602_553_351_021e-1,
    ],
];
const C: [f64; 4] = [0.0, 8.717_330_430_169_18e-1, 7.315_799_577_888_524e-1, 1.0];
const B: [f64; 4] = [
    2.421_238_070_609_534_6e-1,
    -1.223_250_583_904_514_7,
    1.545_260_255_335_102,
    4.358_665_215_084_59e-1,
];
const BH: [f64; 4] = [
    3.781_090_314_581_937e-1,
    -9.604_229_221_242_318e-2,
    0.5,
    2.179_332_607_542_295e-1,
];

/// The default relative tolerance of [`rosenbrock`]: the one of [`RosenbrockOptions`] and of
/// the loops that integrate with it (`EvaluationOptions`, `NonlinearOptions`).
pub const ROSENBROCK_RTOL: f64 = 1e-6;

/// Options of [`rosenbrock`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RosenbrockOptions {
    /// Relative tolerance (default [`ROSENBROCK_RTOL`] = 1e-6).
    pub rtol: f64,
    /// Absolute tolerance (default 1e-9).
    pub atol: f64,
    /// Largest step; `None` (default) = the whole interval.
    pub h_max: Option<f64>,
    /// Step budget (accepted + rejected; default 1_000_000).
    pub max_steps: usize,
    /// Divergence bound on the state's infinity-norm; `None` (default) =
    /// `1e10 * max(1, |x0|_inf)`.
    pub divergence_bound: Option<f64>,
    /// Accepted steps a Jacobian is reused for (default 3, at least 1). The method keeps its
    /// order 3 with a reused Jacobian (a W-method; tested), and the steps are cheaper: 3 was
    /// the fastest on the seed loop with saturated, first-order and MR devices (1 and 10
    /// cost 10 to 100 % more).
    pub jacobian_age: usize,
}

impl Default for RosenbrockOptions {
    fn default() -> Self {
        Self {
            rtol: ROSENBROCK_RTOL,
            atol: 1e-9,
            h_max: None,
            max_steps: 1_000_000,
            divergence_bound: None,
            jacobian_age: 3,
        }
    }
}

/// Builder methods: `Self::default().with_...` sets options in one expression.
impl RosenbrockOptions {
    /// Sets [`rtol`](Self::rtol).
    #[must_use]
    pub fn with_rtol(mut self, rtol: f64) -> Self {
        self.rtol = rtol;
        self
    }

    /// Sets [`atol`](Self::atol).
    #[must_use]
    pub fn with_atol(mut self, atol: f64) -> Self {
        self.atol = atol;
        self
    }
}

/// Dense LU factors with partial pivoting of a small square matrix, column-major (Golub & Van
/// Loan, *Matrix Computations*, 4th ed., alg. 3.4.1): allocation-free after set-up and
/// sequential, for the per-step Rosenbrock matrix.
struct SmallLu {
    n: usize,
    lu: Vec<f64>,
    piv: Vec<usize>,
}

impl SmallLu {
    fn new(n: usize) -> Self {
        Self {
            n,
            lu: vec![0.0; n * n],
            piv: vec![0; n],
        }
    }

    /// Factors `I - s J` (J column-major); `false` if a pivot is zero or not finite.
    fn factor_shifted(&mut self, s: f64, jac: &[f64]) -> bool {
        let n = self.n;
        for (l, j) in self.lu.iter_mut().zip(jac) {
            *l = -s * j;
        }
        for i in 0..n {
            self.lu[i * n + i] += 1.0;
        }
        for k in 0..n {
            let mut p = k;
            let mut best = self.lu[k * n + k].abs();
            for i in k + 1..n {
                let v = self.lu[k * n + i].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            self.piv[k] = p;
            if !(best > 0.0 && best.is_finite()) {
                return false;
            }
            if p != k {
                for j in 0..n {
                    self.lu.swap(j * n + k, j * n + p);
                }
            }
            let d = 1.0 / self.lu[k * n + k];
            for i in k + 1..n {
                self.lu[k * n + i] *= d;
            }
            for j in k + 1..n {
                let ukj = self.lu[j * n + k];
                if ukj != 0.0 {
                    for i in k + 1..n {
                        self.lu[j * n + i] -= self.lu[k * n + i] * ukj;
                    }
                }
            }
        }
        true
    }

    /// Solves in place with the factors.
    fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        for k in 0..n {
            b.swap(k, self.piv[k]);
        }
        for j in 0..n {
            let bj = b[j];
            if bj != 0.0 {
                for i in j + 1..n {
                    b[i] -= self.lu[j * n + i] * bj;
                }
            }
        }
        for j in (0..n).rev() {
            b[j] /= self.lu[j * n + j];
            let bj = b[j];
            if bj != 0.0 {
                for i in 0..j {
                    b[i] -= self.lu[j * n + i] * bj;
                }
            }
        }
    }
}

/// `out = J v` for a column-major n x n `J`.
fn jac_times(jac: &[f64], v: &[f64], out: &mut [f64]) {
    let n = v.len();
    out.fill(0.0);
    for (j, &vj) in v.iter().enumerate() {
        if vj != 0.0 {
            for (o, a) in out.iter_mut().zip(&jac[j * n..(j + 1) * n]) {
                *o += a * vj;
            }
        }
    }
}

/// Forward-difference Jacobian at `(t, x)` with `f0 = f(t, x)`, column-major; increments
/// `sqrt(eps max(1e-5, |x_j|))` (as in Hairer-Wanner's RADAU5).
fn jacobian<R: Rhs>(
    rhs: &mut R,
    t: f64,
    x: &mut [f64],
    f0: &[f64],
    jac: &mut [f64],
    tmp: &mut [f64],
) {
    let n = x.len();
    for j in 0..n {
        let xj = x[j];
        let d = (f64::EPSILON * xj.abs().max(1e-5)).sqrt();
        x[j] = xj + d;
        rhs.rhs(t, x, tmp);
        x[j] = xj;
        let inv = 1.0 / d;
        for i in 0..n {
            jac[j * n + i] = (tmp[i] - f0[i]) * inv;
        }
    }
}

/// [`rosenbrock_with`] with the default [`RosenbrockOptions`]: rtol 1e-6, atol 1e-9, no
/// largest step, a budget of 1e6 steps, each Jacobian reused for 3 steps.
pub fn rosenbrock<R, F>(
    rhs: &mut R,
    x0: &[f64],
    t_out: &[f64],
    observe: F,
) -> Result<OdeStats, SimError>
where
    R: Rhs,
    F: FnMut(&mut R, usize, f64, &[f64]),
{
    rosenbrock_with(rhs, x0, t_out, &RosenbrockOptions::default(), observe)
}

/// Integrates `x' = f(t, x)` with ROS34PW2 from `t_out[0]` to the last output time, with
/// `observe(rhs, k, t_out[k], x(t_out[k]))` at every output time (`k = 0` first, with `x0`).
/// Steps end at every output time and at the right-hand side's breakpoints
/// ([`Rhs::next_breakpoint`], where [`Rhs::breakpoint`] may switch `f`). Errors as
/// [`crate::dopri45_with`]: step-size underflow, step budget, divergence, bad options.
pub fn rosenbrock_with<R, F>(
    rhs: &mut R,
    x0: &[f64],
    t_out: &[f64],
    opts: &RosenbrockOptions,
    observe: F,
) -> Result<OdeStats, SimError>
where
    R: Rhs,
    F: FnMut(&mut R, usize, f64, &[f64]),
{
    rosenbrock_detailed(rhs, x0, t_out, opts, observe).map_err(|f| f.error)
}

/// [`rosenbrock`] with the failure details of [`OdeFailure`].
#[allow(clippy::result_large_err)]
pub(crate) fn rosenbrock_detailed<R, F>(
    rhs: &mut R,
    x0: &[f64],
    t_out: &[f64],
    opts: &RosenbrockOptions,
    mut observe: F,
) -> Result<OdeStats, OdeFailure>
where
    R: Rhs,
    F: FnMut(&mut R, usize, f64, &[f64]),
{
    let n = rhs.dim();
    let (rtol, atol) = (opts.rtol, opts.atol);
    let mut stats = OdeStats::default();
    let Some(Start {
        bound,
        t_start,
        t_end,
        h_max,
    }) = start(
        rhs,
        x0,
        t_out,
        (rtol, atol),
        opts.h_max,
        opts.divergence_bound,
        &mut observe,
    )?
    else {
        return Ok(stats);
    };
    let mut x = x0.to_vec();
    let mut x1 = vec![0.0; n];
    let mut f0 = vec![0.0; n];
    let mut arg = vec![0.0; n];
    let mut acc = vec![0.0; n];
    let mut jv = vec![0.0; n];
    let mut k = [(); 4].map(|_| vec![0.0; n]);
    let mut jac = vec![0.0; n * n];
    let mut lu = SmallLu::new(n);
    let weight = |a: f64, b: f64| atol + rtol * a.abs().max(b.abs());

    let mut t = t_start;
    rhs.breakpoint(t, &x);
    rhs.rhs(t, &x, &mut f0);
    stats.evaluations += 1;
    // Starting step: 1 % of |x| / |f| in the weighted norm, at most the first interval.
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..n {
        let w = weight(x[i], x[i]);
        dnf += (f0[i] / w).powi(2);
        dny += (x[i] / w).powi(2);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        0.01 * (dny / dnf).sqrt()
    }
    .min(h_max);
    let mut jac_fresh = false;
    let mut jac_age = usize::MAX;
    let mut next_out = 1;
    let mut worst: Option<usize> = None;
    let mut last_rejected = false;

    loop {
        if stats.accepted + stats.rejected >= opts.max_steps {
            return Err(OdeFailure::max_steps(t, opts.max_steps, x, worst, false));
        }
        let mut stop = t_out[next_out];
        let mut at_breakpoint = false;
        if let Some(b) = rhs.next_breakpoint(t) {
            if b <= stop {
                stop = b;
                at_breakpoint = true;
            }
        }
        let mut landing = false;
        if t + 1.01 * h >= stop {
            h = stop - t;
            landing = true;
        }
        if h <= 16.0 * f64::EPSILON * t.abs().max(1e-300) {
            return Err(OdeFailure::underflow(t, h, (rtol, atol), x, worst, false));
        }
        let t_new = if landing { stop } else { t + h };
        if jac_age >= opts.jacobian_age.max(1) {
            jacobian(rhs, t, &mut x, &f0, &mut jac, &mut arg);
            stats.evaluations += n;
            jac_age = 0;
            jac_fresh = true;
        }
        let factored = lu.factor_shifted(h * GAMMA, &jac);
        // Stages.
        let mut ok = factored;
        if ok {
            for s in 0..4 {
                if s == 0 {
                    arg.copy_from_slice(&f0);
                } else {
                    for i in 0..n {
                        let mut v = x[i];
                        for j in 0..s {
                            v += A[s][j] * k[j][i];
                        }
                        acc[i] = v;
                    }
                    rhs.rhs(t + C[s] * h, &acc, &mut arg);
                    stats.evaluations += 1;
                    for i in 0..n {
                        let mut v = 0.0;
                        for j in 0..s {
                            v += G[s][j] * k[j][i];
                        }
                        acc[i] = v;
                    }
                    jac_times(&jac, &acc, &mut jv);
                    for i in 0..n {
                        arg[i] += jv[i];
                    }
                }
                for v in arg.iter_mut() {
                    *v *= h;
                }
                lu.solve(&mut arg);
                k[s].copy_from_slice(&arg);
            }
        }
        let mut err = f64::INFINITY;
        if ok {
            let mut sum = 0.0;
            let mut worst_e = -1.0;
            for i in 0..n {
                let mut xi = x[i];
                let mut ei = 0.0;
                for s in 0..4 {
                    xi += B[s] * k[s][i];
                    ei += (B[s] - BH[s]) * k[s][i];
                }
                x1[i] = xi;
                let e = (ei / weight(x[i], xi)).powi(2);
                let e = if e.is_nan() { f64::INFINITY } else { e };
                if e > worst_e {
                    worst_e = e;
                    worst = Some(i);
                }
                sum += e;
            }
            err = (sum / n.max(1) as f64).sqrt();
            ok = err.is_finite();
        }
        let fac = if err > 0.0 {
            (0.9 * err.powf(-1.0 / 3.0)).clamp(0.2, 5.0)
        } else {
            5.0
        };
        if ok && err <= 1.0 {
            stats.accepted += 1;
            jac_age += 1;
            jac_fresh = false;
            if let Err(error) = check_divergence(&x1, t_new, bound) {
                return Err(OdeFailure::diverged(error, x1, false));
            }
            std::mem::swap(&mut x, &mut x1);
            t = t_new;
            let mut h_new = (h * fac).min(h_max);
            if last_rejected {
                h_new = h_new.min(h);
            }
            last_rejected = false;
            let mut refresh = false;
            if landing {
                if at_breakpoint && t < t_end {
                    refresh = rhs.breakpoint(t, &x);
                }
                if next_out < t_out.len() && t_out[next_out] <= t {
                    observe(rhs, next_out, t, &x);
                    next_out += 1;
                }
            }
            if next_out >= t_out.len() {
                return Ok(stats);
            }
            rhs.rhs(t, &x, &mut f0);
            stats.evaluations += 1;
            if refresh {
                // A switched right-hand side: its Jacobian may differ.
                jac_age = usize::MAX;
            }
            h = h_new;
        } else {
            stats.rejected += 1;
            last_rejected = true;
            if !jac_fresh {
                jac_age = usize::MAX;
            }
            h *= if ok { fac.min(1.0) } else { 0.25 };
        }
    }
}
