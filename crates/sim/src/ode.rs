//! Integrators for nonlinear or time-varying systems `x' = f(t, x)`.
//!
//! - [`rk4`]: the classical fixed-step fourth-order Runge-Kutta method (Hairer, Norsett,
//!   Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., 1993, sec. II.1, Table 1.2 right).
//! - [`dopri45`]: the adaptive embedded Runge-Kutta pair of Dormand & Prince, "A family of
//!   embedded Runge-Kutta formulae", J. Comp. Appl. Math. 6 (1980) 19-26, as in Hairer, Norsett,
//!   Wanner I, sec. II.4 (Table 4.6, the coefficients; FSAL) and II.5 (eq. 5.7 dense output of
//!   order 4; the PI step-size control of sec. IV.2, eq. 2.43c, with beta = 0.04 as in DOPRI5;
//!   the starting step of sec. II.4, "Starting step size"). The local error is measured in the
//!   RMS norm with weights `atol + rtol * max(|x_old|, |x_new|)` (eq. 4.11).

use crate::SimError;

/// A right-hand side `x' = f(t, x)` supplied by the user.
pub trait Rhs {
    /// Number of states.
    fn dim(&self) -> usize;
    /// Writes `f(t, x)` into `dx` (both `dim()` long).
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]);
    /// The first time strictly after `t` where `f` is not smooth (for sampled inputs: the next
    /// sample time). [`dopri45`] ends its steps there so the kinks cost no accuracy.
    fn next_breakpoint(&self, _t: f64) -> Option<f64> {
        None
    }
    /// Called by [`dopri45`] at the start time and whenever a step lands on a breakpoint, with
    /// the state there: a chance for discrete events (a sampled controller's decisions) to
    /// switch the right-hand side for the next interval. Return `true` if it changed, so the
    /// integrator re-evaluates `f` instead of reusing the last stage (FSAL).
    fn breakpoint(&mut self, _t: f64, _x: &[f64]) -> bool {
        false
    }
}

/// The default relative tolerance of [`dopri45`]: the one of [`Dopri45Options`] and of the
/// loops that integrate with it (`EvaluationOptions`, `NonlinearOptions`).
pub const DOPRI45_RTOL: f64 = 1e-6;

/// Options of [`dopri45`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Dopri45Options {
    /// Relative tolerance (default [`DOPRI45_RTOL`] = 1e-6).
    pub rtol: f64,
    /// Absolute tolerance (default 1e-9).
    pub atol: f64,
    /// Initial step; `None` (default) chooses it (Hairer-Norsett-Wanner II.4).
    pub h0: Option<f64>,
    /// Largest step; `None` (default) = the whole interval.
    pub h_max: Option<f64>,
    /// Step budget (accepted + rejected; default 1_000_000).
    pub max_steps: usize,
    /// Divergence bound on the state's infinity-norm; `None` (default) =
    /// `1e10 * max(1, |x0|_inf)`.
    pub divergence_bound: Option<f64>,
}

impl Default for Dopri45Options {
    fn default() -> Self {
        Self {
            rtol: DOPRI45_RTOL,
            atol: 1e-9,
            h0: None,
            h_max: None,
            max_steps: 1_000_000,
            divergence_bound: None,
        }
    }
}

/// Builder methods: `Self::default().with_...` sets options in one expression.
impl Dopri45Options {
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

/// Work counters of an integration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OdeStats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
}

fn inf_norm(x: &[f64]) -> f64 {
    // NaN propagates to +inf so that `norm <= bound` fails for it.
    x.iter().fold(0.0_f64, |m, v| {
        if v.is_nan() {
            f64::INFINITY
        } else {
            m.max(v.abs())
        }
    })
}

fn check_times(t_out: &[f64]) -> Result<(), SimError> {
    if t_out.is_empty() {
        return Err(SimError::InvalidOption {
            what: "output times",
            detail: "at least one output time (the initial time) is needed".into(),
        });
    }
    for (k, w) in t_out.windows(2).enumerate() {
        if !(w[1] > w[0]) || !w[1].is_finite() {
            return Err(SimError::InvalidOption {
                what: "output times",
                detail: format!(
                    "must be finite and strictly increasing; t[{k}] = {}, t[{}] = {}",
                    w[0],
                    k + 1,
                    w[1]
                ),
            });
        }
    }
    if !t_out[0].is_finite() {
        return Err(SimError::InvalidOption {
            what: "output times",
            detail: "t[0] is not finite".into(),
        });
    }
    Ok(())
}

fn check_x0(x0: &[f64], n: usize) -> Result<(), SimError> {
    if x0.len() != n {
        return Err(SimError::InitialState {
            expected: n,
            detail: format!("{} entries given", x0.len()),
        });
    }
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return Err(SimError::InitialState {
            expected: n,
            detail: format!("entry {i} is not finite"),
        });
    }
    Ok(())
}

/// Checks a pair of tolerances: finite, non-negative, not both zero, `rtol` not below ten
/// machine epsilons.
fn check_tolerances(rtol: f64, atol: f64) -> Result<(), SimError> {
    if !(rtol >= 0.0 && atol >= 0.0 && rtol.is_finite() && atol.is_finite() && rtol + atol > 0.0) {
        return Err(SimError::InvalidOption {
            what: "rtol/atol",
            detail: format!("tolerances must be finite, non-negative and not both zero (rtol = {rtol}, atol = {atol})"),
        });
    }
    if rtol > 0.0 && rtol < 10.0 * f64::EPSILON {
        return Err(SimError::InvalidOption {
            what: "rtol",
            detail: format!("rtol = {rtol:e} is below 10 machine epsilons"),
        });
    }
    Ok(())
}

fn default_bound(x0: &[f64], bound: Option<f64>) -> f64 {
    bound.unwrap_or_else(|| 1e10 * inf_norm(x0).max(1.0))
}

/// The divergence test after every accepted step: `|x|_inf <= bound` at `time`, else
/// [`SimError::Diverged`] (a NaN state fails it, see [`inf_norm`]).
pub(crate) fn check_divergence(x: &[f64], time: f64, bound: f64) -> Result<(), SimError> {
    let norm = inf_norm(x);
    if !(norm <= bound) {
        return Err(SimError::Diverged { time, norm, bound });
    }
    Ok(())
}

/// Classical RK4 with `substeps` equal steps between consecutive output times `t_out`.
/// `observe(rhs, k, t_out[k], x)` is called at every output time, `k = 0` first with `x0`.
/// Errors: bad times or `x0`, or divergence (`|x|_inf > divergence_bound`, default
/// `1e10 * max(1, |x0|_inf)`).
pub fn rk4<R, F>(
    rhs: &mut R,
    x0: &[f64],
    t_out: &[f64],
    substeps: usize,
    divergence_bound: Option<f64>,
    mut observe: F,
) -> Result<OdeStats, SimError>
where
    R: Rhs,
    F: FnMut(&mut R, usize, f64, &[f64]),
{
    let n = rhs.dim();
    check_x0(x0, n)?;
    check_times(t_out)?;
    if substeps == 0 {
        return Err(SimError::InvalidOption {
            what: "substeps",
            detail: "must be at least 1".into(),
        });
    }
    let bound = default_bound(x0, divergence_bound);
    let mut x = x0.to_vec();
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    let mut stats = OdeStats::default();
    observe(rhs, 0, t_out[0], &x);
    for (k, w) in t_out.windows(2).enumerate() {
        let h = (w[1] - w[0]) / substeps as f64;
        for s in 0..substeps {
            let t = w[0] + s as f64 * h;
            rhs.rhs(t, &x, &mut k1);
            for i in 0..n {
                tmp[i] = x[i] + 0.5 * h * k1[i];
            }
            rhs.rhs(t + 0.5 * h, &tmp, &mut k2);
            for i in 0..n {
                tmp[i] = x[i] + 0.5 * h * k2[i];
            }
            rhs.rhs(t + 0.5 * h, &tmp, &mut k3);
            for i in 0..n {
                tmp[i] = x[i] + h * k3[i];
            }
            rhs.rhs(t + h, &tmp, &mut k4);
            for i in 0..n {
                x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
            stats.evaluations += 4;
            stats.accepted += 1;
            check_divergence(&x, t + h, bound)?;
        }
        observe(rhs, k + 1, w[1], &x);
    }
    Ok(stats)
}

// Dormand-Prince 5(4) coefficients (Hairer-Norsett-Wanner I, Table 4.6).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error estimate: b (5th order) - b_hat (4th order).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output of order 4 (Hairer-Norsett-Wanner I, sec. II.6, as coded in DOPRI5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// [`dopri45_with`] with the default [`Dopri45Options`]: rtol 1e-6, atol 1e-9, the first
/// step chosen, no largest step, a budget of 1e6 steps.
pub fn dopri45<R, F>(
    rhs: &mut R,
    x0: &[f64],
    t_out: &[f64],
    observe: F,
) -> Result<OdeStats, SimError>
where
    R: Rhs,
    F: FnMut(&mut R, usize, f64, &[f64]),
{
    dopri45_with(rhs, x0, t_out, &Dopri45Options::default(), observe)
}

/// Adaptive Dormand-Prince 5(4) from `t_out[0]` to the last output time, with dense output at
/// every `t_out[k]`: `observe(rhs, k, t_out[k], x(t_out[k]))`, `k = 0` first with `x0`.
/// Steps end at the right-hand side's breakpoints ([`Rhs::next_breakpoint`]) and never step
/// past the final time. Errors: step-size underflow (the tolerance cannot be met), step budget,
/// divergence (`|x|_inf` above the bound), bad options.
pub fn dopri45_with<R, F>(
    rhs: &mut R,
    x0: &[f64],
    t_out: &[f64],
    opts: &Dopri45Options,
    observe: F,
) -> Result<OdeStats, SimError>
where
    R: Rhs,
    F: FnMut(&mut R, usize, f64, &[f64]),
{
    dopri45_detailed(rhs, x0, t_out, opts, None, observe).map_err(|f| f.error)
}

/// Why and where an integration stopped: the error, the state there, the component to blame
/// (largest weighted local error for underflow and step budget, largest magnitude or first
/// non-finite entry for divergence) and whether DOPRI5's stiffness test had classified the
/// problem as stiff (Hairer-Wanner II, sec. IV.2, "Stiffness detection": `h |lambda|`
/// estimated as `h |f(x1) - f(x6)| / |x1 - x6|` above 3.25 on 15 accepted steps).
#[derive(Debug, Clone)]
pub(crate) struct OdeFailure {
    pub error: SimError,
    pub state: Vec<f64>,
    pub component: Option<usize>,
    pub stiff: bool,
}

impl From<SimError> for OdeFailure {
    fn from(error: SimError) -> Self {
        Self {
            error,
            state: Vec::new(),
            component: None,
            stiff: false,
        }
    }
}

/// The time span, largest step and divergence bound of an adaptive integration.
pub(crate) struct Start {
    pub bound: f64,
    pub t_start: f64,
    pub t_end: f64,
    pub h_max: f64,
}

/// The start of every adaptive integration: checks `x0`, the output times and the tolerances,
/// observes `x0` at `t_out[0]`; `None` when there is nothing more to integrate.
pub(crate) fn start<R, F>(
    rhs: &mut R,
    x0: &[f64],
    t_out: &[f64],
    (rtol, atol): (f64, f64),
    h_max: Option<f64>,
    bound: Option<f64>,
    observe: &mut F,
) -> Result<Option<Start>, SimError>
where
    R: Rhs,
    F: FnMut(&mut R, usize, f64, &[f64]),
{
    check_x0(x0, rhs.dim())?;
    check_times(t_out)?;
    check_tolerances(rtol, atol)?;
    let t_start = t_out[0];
    let t_end = *t_out.last().unwrap_or(&t_start);
    observe(rhs, 0, t_start, x0);
    Ok((t_out.len() > 1).then(|| Start {
        bound: default_bound(x0, bound),
        t_start,
        t_end,
        h_max: h_max.unwrap_or(t_end - t_start).abs(),
    }))
}

impl OdeFailure {
    /// The step budget ran out at `time` in state `x`.
    pub(crate) fn max_steps(
        time: f64,
        max_steps: usize,
        x: Vec<f64>,
        component: Option<usize>,
        stiff: bool,
    ) -> Self {
        Self {
            error: SimError::MaxSteps { time, max_steps },
            state: x,
            component,
            stiff,
        }
    }

    /// The step `step` at `time` is too small to advance the time.
    pub(crate) fn underflow(
        time: f64,
        step: f64,
        (rtol, atol): (f64, f64),
        x: Vec<f64>,
        component: Option<usize>,
        stiff: bool,
    ) -> Self {
        Self {
            error: SimError::StepSizeUnderflow {
                time,
                step,
                rtol,
                atol,
            },
            state: x,
            component,
            stiff,
        }
    }

    /// The state `x` at `time` failed the divergence test.
    pub(crate) fn diverged(error: SimError, x: Vec<f64>, stiff: bool) -> Self {
        Self {
            error,
            component: largest_component(&x),
            state: x,
            stiff,
        }
    }
}

/// The component of `x` with the largest magnitude (the first non-finite one if any).
fn largest_component(x: &[f64]) -> Option<usize> {
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Some(i);
    }
    (0..x.len()).max_by(|&a, &b| x[a].abs().total_cmp(&x[b].abs()))
}

/// [`dopri45`] with the failure details of [`OdeFailure`] (a large error type, but built once
/// per failed run). With `stiff_abort = Some(r)` it
/// gives up (a [`SimError::MaxSteps`] failure with `stiff` set) as soon as the stiffness test
/// has fired and the steps exceed `1000 + r` per output time reached: the caller switches to
/// a stiff integrator instead of spending the whole budget.
#[allow(clippy::result_large_err)]
pub(crate) fn dopri45_detailed<R, F>(
    rhs: &mut R,
    x0: &[f64],
    t_out: &[f64],
    opts: &Dopri45Options,
    stiff_abort: Option<usize>,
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
    let mut tmp = vec![0.0; n];
    let mut k = [(); 7].map(|_| vec![0.0; n]);
    let mut rc = [(); 5].map(|_| vec![0.0; n]);
    let mut xo = vec![0.0; n];
    let weight = |a: f64, b: f64| atol + rtol * a.abs().max(b.abs());

    let mut t = t_start;
    rhs.breakpoint(t, &x);
    rhs.rhs(t, &x, &mut k[0]);
    stats.evaluations += 1;

    // Starting step (Hairer-Norsett-Wanner I, sec. II.4).
    let mut h = match opts.h0 {
        Some(h0) if h0 > 0.0 && h0.is_finite() => h0.min(h_max),
        _ => {
            let (mut dnf, mut dny) = (0.0, 0.0);
            for i in 0..n {
                let sk = weight(x[i], x[i]);
                dnf += (k[0][i] / sk).powi(2);
                dny += (x[i] / sk).powi(2);
            }
            let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
                1e-6
            } else {
                (dny / dnf).sqrt() * 0.01
            };
            h = h.min(h_max);
            for i in 0..n {
                tmp[i] = x[i] + h * k[0][i];
            }
            rhs.rhs(t + h, &tmp, &mut k[1]);
            stats.evaluations += 1;
            let mut der2 = 0.0;
            for i in 0..n {
                let sk = weight(x[i], x[i]);
                der2 += ((k[1][i] - k[0][i]) / sk).powi(2);
            }
            let der2 = der2.sqrt() / h;
            let der12 = der2.max(dnf.sqrt());
            let h1 = if der12 <= 1e-15 {
                (h * 1e-3).max(1e-6)
            } else {
                (0.01 / der12).powf(0.2)
            };
            (100.0 * h).min(h1).min(h_max)
        }
    };

    const BETA: f64 = 0.04;
    const EXPO1: f64 = 0.2 - BETA * 0.75;
    const SAFE: f64 = 0.9;
    const FAC_MIN: f64 = 0.2; // new h >= 0.2 h
    const FAC_MAX: f64 = 10.0; // new h <= 10 h
    let mut fac_old: f64 = 1e-4;
    let mut last_rejected = false;
    let mut next_out = 1;
    // Stiffness test counters (DOPRI5's iasti / nonsti) and the worst error component.
    let (mut stiff_steps, mut nonstiff_steps, mut stiff) = (0usize, 0usize, false);
    let mut worst: Option<usize> = None;

    loop {
        let steps = stats.accepted + stats.rejected;
        let abort = stiff_abort.is_some_and(|r| stiff && steps > 1000 + r * next_out);
        if steps >= opts.max_steps || abort {
            return Err(OdeFailure::max_steps(t, opts.max_steps, x, worst, stiff));
        }
        // End the step at the next breakpoint or the final time when it is near.
        let stop = match rhs.next_breakpoint(t) {
            Some(b) if b < t_end => b,
            _ => t_end,
        };
        let mut landing = false;
        if t + 1.01 * h >= stop {
            h = stop - t;
            landing = true;
        }
        if h <= 16.0 * f64::EPSILON * t.abs().max(1e-300) {
            return Err(OdeFailure::underflow(t, h, (rtol, atol), x, worst, stiff));
        }
        let t_new = if landing { stop } else { t + h };

        // The six new stages.
        for i in 0..n {
            tmp[i] = x[i] + h * A21 * k[0][i];
        }
        rhs.rhs(t + C2 * h, &tmp, &mut k[1]);
        for i in 0..n {
            tmp[i] = x[i] + h * (A31 * k[0][i] + A32 * k[1][i]);
        }
        rhs.rhs(t + C3 * h, &tmp, &mut k[2]);
        for i in 0..n {
            tmp[i] = x[i] + h * (A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i]);
        }
        rhs.rhs(t + C4 * h, &tmp, &mut k[3]);
        for i in 0..n {
            tmp[i] = x[i] + h * (A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i]);
        }
        rhs.rhs(t + C5 * h, &tmp, &mut k[4]);
        for i in 0..n {
            tmp[i] = x[i]
                + h * (A61 * k[0][i]
                    + A62 * k[1][i]
                    + A63 * k[2][i]
                    + A64 * k[3][i]
                    + A65 * k[4][i]);
        }
        rhs.rhs(t_new, &tmp, &mut k[5]);
        for i in 0..n {
            x1[i] = x[i]
                + h * (A71 * k[0][i]
                    + A73 * k[2][i]
                    + A74 * k[3][i]
                    + A75 * k[4][i]
                    + A76 * k[5][i]);
        }
        rhs.rhs(t_new, &x1, &mut k[6]);
        stats.evaluations += 6;

        let mut err = 0.0;
        let mut worst_e = -1.0;
        for i in 0..n {
            let e = h
                * (E1 * k[0][i]
                    + E3 * k[2][i]
                    + E4 * k[3][i]
                    + E5 * k[4][i]
                    + E6 * k[5][i]
                    + E7 * k[6][i]);
            let ei = (e / weight(x[i], x1[i])).powi(2);
            let ei = if ei.is_nan() { f64::INFINITY } else { ei };
            if ei > worst_e {
                worst_e = ei;
                worst = Some(i);
            }
            err += ei;
        }
        let mut err = (err / n.max(1) as f64).sqrt();
        if err.is_nan() {
            err = f64::INFINITY;
        }

        let fac11 = err.powf(EXPO1);
        if err <= 1.0 {
            // Accepted: PI control (Hairer-Norsett-Wanner II, eq. IV.2.43c).
            let fac = (fac11 / fac_old.powf(BETA) / SAFE).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
            let mut h_new = (h / fac).min(h_max);
            if last_rejected {
                h_new = h_new.min(h);
            }
            fac_old = err.max(1e-4);
            stats.accepted += 1;
            last_rejected = false;
            if let Err(error) = check_divergence(&x1, t_new, bound) {
                return Err(OdeFailure::diverged(error, x1, stiff));
            }
            // Stiffness test: tmp is still the argument of the sixth stage, k[5] its value.
            let (mut num, mut den) = (0.0, 0.0);
            for i in 0..n {
                num += (k[6][i] - k[5][i]).powi(2);
                den += (x1[i] - tmp[i]).powi(2);
            }
            if den > 0.0 && h * (num / den).sqrt() > 3.25 {
                nonstiff_steps = 0;
                stiff_steps += 1;
                stiff |= stiff_steps >= 15;
            } else {
                nonstiff_steps += 1;
                if nonstiff_steps >= 6 {
                    stiff_steps = 0;
                    stiff = false;
                }
            }

            // Dense output coefficients, then the output times inside (t, t_new].
            if next_out < t_out.len() && t_out[next_out] < t_new {
                for i in 0..n {
                    let dy = x1[i] - x[i];
                    let bspl = h * k[0][i] - dy;
                    rc[0][i] = x[i];
                    rc[1][i] = dy;
                    rc[2][i] = bspl;
                    rc[3][i] = dy - h * k[6][i] - bspl;
                    rc[4][i] = h
                        * (D1 * k[0][i]
                            + D3 * k[2][i]
                            + D4 * k[3][i]
                            + D5 * k[4][i]
                            + D6 * k[5][i]
                            + D7 * k[6][i]);
                }
            }
            while next_out < t_out.len() && t_out[next_out] < t_new {
                let to = t_out[next_out];
                let th = (to - t) / h;
                let th1 = 1.0 - th;
                for i in 0..n {
                    xo[i] = rc[0][i]
                        + th * (rc[1][i] + th1 * (rc[2][i] + th * (rc[3][i] + th1 * rc[4][i])));
                }
                observe(rhs, next_out, to, &xo);
                next_out += 1;
            }
            // Discrete events at a breakpoint switch f for the next step (then FSAL is void).
            let mut refresh = false;
            if landing && stop < t_end {
                refresh = rhs.breakpoint(t_new, &x1);
            }
            if next_out < t_out.len() && t_out[next_out] == t_new {
                observe(rhs, next_out, t_new, &x1);
                next_out += 1;
            }

            // FSAL: the last stage is the first of the next step.
            k.swap(0, 6);
            std::mem::swap(&mut x, &mut x1);
            t = t_new;
            if refresh {
                rhs.rhs(t, &x, &mut k[0]);
                stats.evaluations += 1;
            }
            if landing && stop >= t_end {
                // Outputs at t_end already observed above (t_out is strictly increasing).
                while next_out < t_out.len() {
                    observe(rhs, next_out, t_out[next_out], &x);
                    next_out += 1;
                }
                return Ok(stats);
            }
            h = h_new;
        } else {
            h /= (fac11 / SAFE).min(1.0 / FAC_MIN);
            stats.rejected += 1;
            last_rejected = true;
        }
    }
}
