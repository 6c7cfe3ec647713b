//! Exact simulation of LTI systems with sampled inputs.
//!
//! With first-order hold (inputs linear between samples, the reading of a ground-motion
//! record) the discretisation `x[k+1] = Phi x[k] + Gamma0 u[k] + Gamma1 u[k+1]` of plumb-lti's
//! `c2d_foh` is exact (Franklin, Powell, Workman, *Digital Control of Dynamic Systems*, 3rd ed.,
//! 1998, sec. 6.3.2, "triangle hold equivalent"); with zero-order hold `x[k+1] = Phi x[k] +
//! Gamma u[k]` (`c2d_zoh`) is exact for piecewise-constant inputs.
//!
//! The step loop runs on the change of variable `xi[k] = x[k] - Gamma1 u[k]`
//! (the usual realisation of the triangle-hold equivalent), which turns the FOH recursion into one
//! matrix-vector product per step,
//!
//! ```text
//!   [ xi[k+1] ]   [ Phi   Phi Gamma1 + Gamma0 ] [ xi[k] ]
//!   [ r[k]    ] = [ Cr    Cr Gamma1 + Dr      ] [ u[k]  ]
//! ```
//!
//! with `r = Cr x + Dr u` the recorded signals (all states: `Cr = I, Dr = 0`; outputs: rows of
//! C and D). The matrix is stored once, column-major and contiguous. The run goes in blocks of
//! samples through one small buffer: the state recursion (the only sequential part) is a
//! matrix-vector product per step, and each block's recorded signals are one matrix-matrix
//! product; nothing is allocated in the loop besides the output histories.
//!
//! The same recursion can run in block-diagonal (modal) coordinates, O(n) per step, with an a
//! posteriori error bound and the dense loop as the fallback ([`LsimMethod`], module `modal`);
//! many runs through one plan go through [`LsimPlan::run_batch`].

use faer::Mat;
use plumb_dense::Parallelism;
use plumb_lti::StateSpace;

use crate::dense::{DensePlan, Divergence, Hold, Kernel, Recording, RunSetup};
use crate::histories::Histories;
use crate::inputs::{check_channels, check_dt, resample_linear};
use crate::modal::{ModalChoice, ModalOptions};
use crate::report::{LsimMethod, LsimReport};
use crate::SimError;

/// Options of [`lsim_with`].
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct LsimOptions {
    /// Initial state at the first simulated sample (default zero).
    pub x0: Option<Vec<f64>>,
    /// Input hold (default FOH).
    pub hold: Hold,
    /// Signals to record (default all outputs).
    pub record: Recording,
    /// Simulate only the samples with `t0 <= t <= t1` (times on the input's axis, sample k at
    /// `k dt`; `x0` applies at the first of them). Default: all samples.
    pub window: Option<(f64, f64)>,
    /// Resample the inputs linearly by this integer factor (step `dt / refine`); 0 (default)
    /// or 1 = none.
    pub refine: usize,
    /// Divergence rule (default `Growth(1e6)`).
    pub divergence: Divergence,
    /// Dense kernel (default the faster one).
    pub kernel: Kernel,
    /// Dense or modal recursion (default `Auto`: modal where it is cheaper and its
    /// transformation well conditioned, dense otherwise); see [`LsimMethod`].
    pub method: LsimMethod,
    /// Bounds of the modal path (condition number, error bound relative to the peaks; default
    /// [`ModalOptions::default`]).
    pub modal: ModalOptions,
    /// Parallelism of the plan's block products (default [`Parallelism::Auto`]; the per-step
    /// recursion is a matrix-vector product and always sequential).
    pub parallelism: Parallelism,
}

/// Builder methods: `Self::default().with_...` sets options in one expression.
impl LsimOptions {
    /// Sets [`x0`](Self::x0) to `Some(x0)`.
    #[must_use]
    pub fn with_x0(mut self, x0: Vec<f64>) -> Self {
        self.x0 = Some(x0);
        self
    }

    /// Sets [`record`](Self::record).
    #[must_use]
    pub fn with_record(mut self, record: Recording) -> Self {
        self.record = record;
        self
    }

    /// Sets [`method`](Self::method).
    #[must_use]
    pub fn with_method(mut self, method: LsimMethod) -> Self {
        self.method = method;
        self
    }

    /// Sets [`parallelism`](Self::parallelism).
    #[must_use]
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }
}

/// `lsim(sys, u, dt, x0, hold, record)`: simulates `sys` under inputs `u` (one slice per input,
/// all of the same length, sample k at time `k dt`) from state `x0` (default zero).
///
/// Errors: input count/length mismatch, non-finite inputs, bad `dt` or `x0`, unknown output
/// names or indices, divergence, discretisation failures.
///
/// The first-order lag `x' = -x + u`, `y = x` under the ramp `u = t` from rest has the
/// response `y(t) = t - 1 + e^-t`; a ramp is linear between samples, so the first-order hold
/// reproduces it to rounding, even at a coarse step:
///
/// ```
/// use faer::mat;
/// use plumb_lti::StateSpace;
/// use plumb_sim::{lsim, Hold, Recording};
///
/// let sys = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[1.0]], mat![[0.0]])?;
/// let dt = 0.25;
/// let u: Vec<f64> = (0..41).map(|k| k as f64 * dt).collect();
/// let h = lsim(&sys, &[&u], dt, None, Hold::Foh, &Recording::Outputs)?;
/// for (k, &t) in h.t.iter().enumerate() {
///     let exact = t - 1.0 + (-t).exp();
///     assert!((h.signals[0][k] - exact).abs() < 1e-13);
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn lsim<U: AsRef<[f64]>>(
    sys: &StateSpace,
    u: &[U],
    dt: f64,
    x0: Option<&[f64]>,
    hold: Hold,
    record: &Recording,
) -> Result<Histories, SimError> {
    lsim_with(
        sys,
        u,
        dt,
        &LsimOptions {
            x0: x0.map(<[f64]>::to_vec),
            hold,
            record: record.clone(),
            ..Default::default()
        },
    )
}

/// [`lsim`] with all options (window, refinement, divergence rule, kernel, dense or modal
/// recursion). The result's `report` says which recursion ran.
pub fn lsim_with<U: AsRef<[f64]>>(
    sys: &StateSpace,
    u: &[U],
    dt: f64,
    opts: &LsimOptions,
) -> Result<Histories, SimError> {
    let (windowed, dt_run, t0) = windowed_inputs(sys, u, dt, opts)?;
    let steps = windowed.first().map_or(0, Vec::len);
    let plan = LsimPlan::from_options(sys, dt_run, opts, steps)?.with_parallelism(opts.parallelism);
    let mut h = plan.run(&windowed, opts.x0.as_deref(), opts.divergence, opts.kernel)?;
    for (k, t) in h.t.iter_mut().enumerate() {
        *t = t0 + k as f64 * dt_run;
    }
    Ok(h)
}

/// The inputs of `lsim_with` after its window and refinement, with the run's step and the
/// time of its first sample.
pub(crate) fn windowed_inputs<U: AsRef<[f64]>>(
    sys: &StateSpace,
    u: &[U],
    dt: f64,
    opts: &LsimOptions,
) -> Result<(Vec<Vec<f64>>, f64, f64), SimError> {
    check_dt(dt, "dt")?;
    if u.len() != sys.ninputs() {
        return Err(SimError::ChannelCount {
            what: "lsim inputs",
            expected: sys.ninputs(),
            found: u.len(),
        });
    }
    let nsamp = if u.is_empty() {
        return Err(SimError::ChannelCount {
            what: "lsim inputs (a system without inputs needs lsim_autonomous)",
            expected: 1,
            found: 0,
        });
    } else {
        check_channels(u, "lsim inputs", None)?
    };
    let (k0, k1) = window_samples(opts.window, dt, nsamp)?;
    let factor = opts.refine.max(1);
    let windowed: Vec<Vec<f64>> = u
        .iter()
        .map(|c| resample_linear(&c.as_ref()[k0..=k1], factor))
        .collect();
    Ok((windowed, dt / factor as f64, k0 as f64 * dt))
}

/// Sample range `[k0, k1]` of a window on a grid of `n` samples at `dt`.
pub(crate) fn window_samples(
    window: Option<(f64, f64)>,
    dt: f64,
    n: usize,
) -> Result<(usize, usize), SimError> {
    if n == 0 {
        return Err(SimError::InputLength {
            what: "inputs",
            channel: 0,
            expected: 1,
            found: 0,
        });
    }
    let Some((a, b)) = window else {
        return Ok((0, n - 1));
    };
    let bad = |detail: String| SimError::Window {
        start: a,
        end: b,
        detail,
    };
    if !(a.is_finite() && b.is_finite() && a <= b && a >= 0.0) {
        return Err(bad("need finite 0 <= start <= end".into()));
    }
    let k0 = (a / dt - 1e-9).ceil().max(0.0) as usize;
    let k1 = ((b / dt + 1e-9).floor() as usize).min(n - 1);
    if k0 > k1 {
        return Err(bad(format!(
            "no input sample inside (record: {n} samples at dt = {dt} s)"
        )));
    }
    Ok((k0, k1))
}

/// A discretised system with its recorded rows, reusable across input sets (Monte Carlo,
/// several records at the same step): the dense recursion, and the modal one when chosen.
#[derive(Debug, Clone)]
pub struct LsimPlan {
    dense: DensePlan,
    /// The modal form, when asked for and built, or why not.
    modal: ModalChoice,
}

impl LsimPlan {
    /// Discretises `sys` at step `dt` with `hold` (plumb-lti `c2d_foh` / `c2d_zoh`) and fixes the
    /// recorded signals; the recursion is chosen as by [`LsimMethod::Auto`].
    pub fn new(
        sys: &StateSpace,
        dt: f64,
        hold: Hold,
        record: &Recording,
    ) -> Result<Self, SimError> {
        Self::with_method(
            sys,
            dt,
            hold,
            record,
            LsimMethod::Auto,
            &ModalOptions::default(),
        )
    }

    /// Builds the plan from given discrete matrices `x[k+1] = phi x[k] + gamma0 u[k] + gamma1
    /// u[k+1]` (ZOH: `gamma1 = 0`), recording from `sys`'s C and D; dense recursion (see
    /// [`LsimPlan::modal`] for the modal one).
    pub fn from_matrices(
        sys: &StateSpace,
        phi: Mat<f64>,
        gamma0: Mat<f64>,
        gamma1: Mat<f64>,
        dt: f64,
        record: &Recording,
    ) -> Result<Self, SimError> {
        Ok(Self {
            dense: DensePlan::from_matrices(sys, phi, gamma0, gamma1, dt, record)?,
            modal: ModalChoice::dense(),
        })
    }

    /// [`LsimPlan::new`] with the recursion chosen by `method` (`new` is `Auto` with default
    /// modal options). `Auto` builds the modal form when it is cheaper per step than the
    /// dense one and keeps it when its transformation's condition number is within
    /// `modal.max_cond`; `Modal` builds it whatever its conditioning; `Dense` never does.
    pub fn with_method(
        sys: &StateSpace,
        dt: f64,
        hold: Hold,
        record: &Recording,
        method: LsimMethod,
        modal: &ModalOptions,
    ) -> Result<Self, SimError> {
        let dense = DensePlan::new(sys, dt, hold, record)?;
        let modal = ModalChoice::build(&dense, method, modal, None)?;
        Ok(Self { dense, modal })
    }

    /// The plan of a single `lsim_with` or `lsim_batch` call of `steps` samples in all at
    /// step `dt`: hold, recorded signals and recursion from `opts` (`Auto` counts the modal
    /// set-up against the steps it saves).
    pub(crate) fn from_options(
        sys: &StateSpace,
        dt: f64,
        opts: &LsimOptions,
        steps: usize,
    ) -> Result<Self, SimError> {
        let dense = DensePlan::new(sys, dt, opts.hold, &opts.record)?;
        let modal = ModalChoice::build(&dense, opts.method, &opts.modal, Some(steps))?;
        Ok(Self { dense, modal })
    }

    /// The dense recursion (also the modal one's fallback).
    pub(crate) fn dense(&self) -> &DensePlan {
        &self.dense
    }

    /// Which recursion the plan's runs use, with the modal diagnostics (the per-run error
    /// bound is in each run's report).
    pub fn report(&self) -> LsimReport {
        self.modal.report()
    }

    pub(crate) fn modal_choice(&self) -> &ModalChoice {
        &self.modal
    }

    /// This plan with the recursion chosen by `method` (see [`LsimPlan::with_method`]).
    pub fn modal(mut self, method: LsimMethod, modal: &ModalOptions) -> Result<Self, SimError> {
        self.modal = ModalChoice::build(&self.dense, method, modal, None)?;
        Ok(self)
    }

    /// Chooses the parallelism of the run's block products (default [`Parallelism::Auto`]).
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.dense = self.dense.with_parallelism(parallelism);
        self
    }

    /// Number of recorded signals.
    pub fn nrecorded(&self) -> usize {
        self.dense.nrecorded()
    }

    /// Names of the recorded signals.
    pub fn names(&self) -> &[String] {
        self.dense.names()
    }

    /// The step of the plan.
    pub fn dt(&self) -> f64 {
        self.dense.dt()
    }

    /// Runs the plan on inputs `u` (one slice per input, sample k at `k dt`), from `x0`.
    /// Times start at 0. The loop allocates nothing after the output buffers. The dense
    /// kernel applies to the dense recursion only.
    pub fn run<U: AsRef<[f64]>>(
        &self,
        u: &[U],
        x0: Option<&[f64]>,
        divergence: Divergence,
        kernel: Kernel,
    ) -> Result<Histories, SimError> {
        let setup = self.setup(u, x0, divergence)?;
        self.modal.run(&self.dense, u, &setup, kernel)
    }

    /// Checks the inputs and the initial state and fixes the divergence bound.
    pub(crate) fn setup<U: AsRef<[f64]>>(
        &self,
        u: &[U],
        x0: Option<&[f64]>,
        divergence: Divergence,
    ) -> Result<RunSetup, SimError> {
        self.dense.setup(u, x0, divergence)
    }
}
