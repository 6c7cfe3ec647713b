//! Second-order structural systems `M u'' + C u' + K u = -M r a_g + B f`: Newmark's method
//! (average acceleration by default, the ASCE benchmark's integrator) and the exact
//! first-order-hold solution, in physical or in modal coordinates.
//!
//! # Newmark's method
//! N. M. Newmark, "A method of computation for structural dynamics", J. Eng. Mech. Div. ASCE
//! 85(EM3), 1959; the incremental-free form of Chopra, *Dynamics of Structures*, 4th ed., table
//! 15.3.3: with `K^ = K + gamma / (beta h) C + 1 / (beta h^2) M`, each step solves
//!
//! ```text
//!   K^ u1 = p1 + M (u0 / (beta h^2) + v0 / (beta h) + (1/(2 beta) - 1) a0)
//!              + C (gamma/(beta h) u0 + (gamma/beta - 1) v0 + h (gamma/(2 beta) - 1) a0)
//!   v1 = gamma/(beta h) (u1 - u0) + (1 - gamma/beta) v0 + h (1 - gamma/(2 beta)) a0
//!   a1 = (u1 - u0)/(beta h^2) - v0/(beta h) - (1/(2 beta) - 1) a0
//! ```
//!
//! from `a0 = M^-1 (p0 - C v0 - K u0)`. Average acceleration (beta = 1/4, gamma = 1/2) is
//! unconditionally stable, has no amplitude decay and lengthens the period of a mode of
//! frequency w by `T_bar / T = (w h / 2) / atan(w h / 2)` (Chopra, section 5.5.2, eq. 5.5.4).
//! The ASCE 20-story benchmark (Ohtori et al. 2004) integrates this way at h = 0.01 s on its
//! record interpolated linearly: [`SecondOrderMethod::BENCHMARK`].
//!
//! # Exact integration
//! For a load linear between samples, each mode `eta'' + 2 zeta w eta' + w^2 eta = p` is
//! integrated exactly by plumb-lti's first-order-hold discretisation of its 2-state system
//! ([`SecondOrderMethod::ExactFoh`]); only rounding remains, as in [`crate::lsim`].
//!
//! # Coordinates
//! When the damping is classical (`C M^-1 K` symmetric to [`SecondOrderOptions::classical_tol`],
//! as for Rayleigh and modal damping), the modes decouple, and Newmark
//! in modal coordinates is Newmark in physical coordinates (the method is linear and commutes
//! with the change of coordinates), with O(n) work per step plus one matrix product per block of
//! steps for the outputs. [`Coordinates::Auto`] takes it then, physical coordinates otherwise
//! (a Cholesky factor of K^ once, two dense products and two triangular solves per step).
//! The modes are plumb-dense's [`plumb_dense::generalized_eigen`]: accurate at both ends of a
//! frame's wide spectrum and M-orthonormal, so the modal expansion is complete.
//!
//! A modal run is a [`crate::ModalSecondOrderPlan`] (the modal analysis and the per-mode
//! coefficients) and one run of it; build the plan yourself to run the same model on many
//! records, paying the modal analysis once. Everything runs sequentially (the default `Auto`
//! is sequential at present) unless
//! [`SecondOrderOptions::parallelism`] asks for threads (the dense kernels of the plan and the
//! output products take it; the step loop is sequential, vectorised across modes).

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat};

use crate::SimError;
use plumb_dense::{generalized_eigen, mul_sparse, Llt, Parallelism};

/// How a [`SecondOrderSystem`] is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SecondOrderMethod {
    /// Newmark's method with parameters beta and gamma (average acceleration: 1/4, 1/2).
    Newmark {
        /// beta (1/4: average acceleration, 1/6: linear acceleration).
        beta: f64,
        /// gamma (1/2: no numerical damping).
        gamma: f64,
    },
    /// The exact solution for a load linear between samples (modal coordinates only).
    ExactFoh,
}

impl SecondOrderMethod {
    /// Newmark's average-acceleration method (beta = 1/4, gamma = 1/2).
    pub const AVERAGE_ACCELERATION: SecondOrderMethod = SecondOrderMethod::Newmark {
        beta: 0.25,
        gamma: 0.5,
    };
    /// The ASCE 20-story benchmark's own integration (Ohtori et al. 2004): average
    /// acceleration at the record's sampled step (h = 0.01 s, the record interpolated linearly,
    /// zero initial state), one step per sample.
    pub const BENCHMARK: SecondOrderMethod = SecondOrderMethod::AVERAGE_ACCELERATION;
}

/// Which coordinates a run integrates in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Coordinates {
    /// Modal when the damping is classical, physical otherwise.
    #[default]
    Auto,
    /// The physical degrees of freedom (Newmark only).
    Physical,
    /// Modal coordinates (an error if the damping is not classical).
    Modal,
}

/// Options of [`crate::simulate_second_order_with`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SecondOrderOptions {
    /// The integrator (default [`SecondOrderMethod::AVERAGE_ACCELERATION`]).
    pub method: SecondOrderMethod,
    /// The coordinates (default [`Coordinates::Auto`]).
    pub coordinates: Coordinates,
    /// Integration steps per input sample (default 1): the step is `dt / substeps`, the
    /// inputs linear between samples, the outputs at the samples (the benchmark's
    /// `struct20.m` documents 2 at dt = 0.01 s). At most 1000.
    pub substeps: usize,
    /// Largest asymmetry `||Y - Y'||_F / (sqrt 2 ||Y||_F)` of `Y = C M^-1 K` for which the
    /// damping counts as classical (Caughey & O'Kelly, "Classical normal modes in damped linear
    /// dynamic systems", J. Appl. Mech. 32, 1965: C is diagonalised by the undamped modes exactly
    /// when `C M^-1 K = K M^-1 C`). Default 1e-9 (Rayleigh damping: about 1e-16).
    pub classical_tol: f64,
    /// Parallelism of the dense kernels (default `Auto`).
    pub parallelism: Parallelism,
}

impl Default for SecondOrderOptions {
    fn default() -> Self {
        Self {
            method: SecondOrderMethod::AVERAGE_ACCELERATION,
            coordinates: Coordinates::Auto,
            substeps: 1,
            classical_tol: 1e-9,
            parallelism: Parallelism::Auto,
        }
    }
}

impl SecondOrderOptions {
    /// Sets the method.
    pub fn with_method(mut self, method: SecondOrderMethod) -> Self {
        self.method = method;
        self
    }
    /// Sets the coordinates.
    pub fn with_coordinates(mut self, coordinates: Coordinates) -> Self {
        self.coordinates = coordinates;
        self
    }
    /// Sets the substeps per sample.
    pub fn with_substeps(mut self, substeps: usize) -> Self {
        self.substeps = substeps;
        self
    }
    /// Sets the parallelism.
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }
}

/// `M u'' + C u' + K u = -M r a_g + B f` over n degrees of freedom u (relative to the
/// ground), with nf force inputs f.
#[derive(Debug, Clone, PartialEq)]
pub struct SecondOrderSystem {
    pub(crate) m: Mat<f64>,
    pub(crate) c: Mat<f64>,
    pub(crate) k: Mat<f64>,
    pub(crate) r: Vec<f64>,
    pub(crate) b: Mat<f64>,
}

/// Outputs `y = Cd u + Cv u' + Ca u'' + dg a_g + Df f` (p rows; u'' the relative acceleration,
/// so an absolute acceleration row has `dg` = its row of r).
#[derive(Debug, Clone, PartialEq)]
pub struct SecondOrderOutputs {
    /// p x n, on the displacements.
    pub displacement: Mat<f64>,
    /// p x n, on the velocities.
    pub velocity: Mat<f64>,
    /// p x n, on the relative accelerations.
    pub acceleration: Mat<f64>,
    /// p, the direct feed of the ground acceleration.
    pub ground: Vec<f64>,
    /// p x nf, the direct feed of the forces.
    pub force: Mat<f64>,
}

impl SecondOrderOutputs {
    /// p outputs, all zero, for a system of n degrees of freedom and nf forces.
    pub fn zeros(p: usize, n: usize, nf: usize) -> Self {
        Self {
            displacement: Mat::zeros(p, n),
            velocity: Mat::zeros(p, n),
            acceleration: Mat::zeros(p, n),
            ground: vec![0.0; p],
            force: Mat::zeros(p, nf),
        }
    }
    /// Number of outputs.
    pub fn len(&self) -> usize {
        self.ground.len()
    }
    /// Whether there are no outputs.
    pub fn is_empty(&self) -> bool {
        self.ground.is_empty()
    }
}

/// A run of [`crate::simulate_second_order`]: outputs at the input samples.
#[derive(Debug, Clone, PartialEq)]
pub struct SecondOrderRun {
    /// Times (s), `k dt`.
    pub t: Vec<f64>,
    /// One history per output.
    pub y: Vec<Vec<f64>>,
    /// The coordinates the run used.
    pub coordinates: Coordinates,
    /// The asymmetry of `C M^-1 K` (see [`SecondOrderOptions::classical_tol`]), when the modes
    /// were computed.
    pub modal_coupling: Option<f64>,
}

pub(crate) fn model_err(what: &'static str, detail: impl Into<String>) -> SimError {
    SimError::InvalidOption {
        what,
        detail: detail.into(),
    }
}

fn check_mat(m: &Mat<f64>, what: &'static str, rows: usize, cols: usize) -> Result<(), SimError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(model_err(
            what,
            format!("is {}x{}, expected {rows}x{cols}", m.nrows(), m.ncols()),
        ));
    }
    for j in 0..cols {
        for i in 0..rows {
            if !m[(i, j)].is_finite() {
                return Err(model_err(what, format!("entry ({i}, {j}) is not finite")));
            }
        }
    }
    Ok(())
}

impl SecondOrderSystem {
    /// A system from M (symmetric positive definite), C, K (n x n), the ground influence
    /// vector r (n) and the force distribution B (n x nf, nf may be 0).
    pub fn new(
        m: Mat<f64>,
        c: Mat<f64>,
        k: Mat<f64>,
        r: Vec<f64>,
        b: Mat<f64>,
    ) -> Result<Self, SimError> {
        let n = m.nrows();
        if n == 0 {
            return Err(model_err("M", "is empty"));
        }
        check_mat(&m, "M", n, n)?;
        check_mat(&c, "C", n, n)?;
        check_mat(&k, "K", n, n)?;
        check_mat(&b, "B", n, b.ncols())?;
        if r.len() != n || r.iter().any(|v| !v.is_finite()) {
            return Err(model_err("r", format!("must have {n} finite entries")));
        }
        Ok(Self { m, c, k, r, b })
    }
    /// Number of degrees of freedom.
    pub fn ndof(&self) -> usize {
        self.m.nrows()
    }
    /// Number of force inputs.
    pub fn nforces(&self) -> usize {
        self.b.ncols()
    }
}

/// The modes of (K, M) with C in modal coordinates: frequencies, M-orthonormal shapes and the
/// diagonal of `Phi' C Phi` (and its largest relative off-diagonal).
pub(crate) struct Modes {
    pub(crate) w: Vec<f64>,
    pub(crate) phi: Mat<f64>,
    pub(crate) cdiag: Vec<f64>,
    pub(crate) coupling: f64,
}

pub(crate) fn modes(sys: &SecondOrderSystem, par: faer::Par) -> Result<Modes, SimError> {
    let n = sys.ndof();
    let (lam, phi) = generalized_eigen(&sys.m, &sys.k, par).map_err(|e| {
        model_err(
            "modal analysis",
            format!("{e} (M and K must be symmetric positive definite)"),
        )
    })?;
    let w: Vec<f64> = lam.iter().map(|v| v.sqrt()).collect();
    // the diagonal of Phi' C Phi, phi_i' (C phi_i) (a Rayleigh C is as sparse as K)
    let cphi = mul_sparse(&sys.c, &phi, par);
    let cdiag: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|r| phi[(r, i)] * cphi[(r, i)]).sum())
        .collect();
    // Caughey & O'Kelly (1965): C is classical (diagonalised by the modes of (K, M)) exactly
    // when C M^-1 K is symmetric. Judged on the matrices, not on Phi' C Phi, whose rounding on
    // a frame with a wide spectrum (about eps ||C|| on every entry) swamps the low modes.
    let y = mul_sparse(&sys.c, m_inv_k(sys, par)?, par);
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for j in 0..n {
        for i in 0..n {
            num += (y[(i, j)] - y[(j, i)]).powi(2);
            den += y[(i, j)].powi(2);
        }
    }
    let coupling = if den > 0.0 {
        (num / den).sqrt() / 2f64.sqrt()
    } else {
        0.0
    };
    Ok(Modes {
        w,
        phi,
        cdiag,
        coupling,
    })
}

/// `M^-1 K`: a row scaling when M is lumped (diagonal), by M's Cholesky factor otherwise.
fn m_inv_k(sys: &SecondOrderSystem, par: faer::Par) -> Result<Mat<f64>, SimError> {
    let n = sys.ndof();
    let m = &sys.m;
    if (0..n).all(|j| (0..n).all(|i| i == j || m[(i, j)] == 0.0)) {
        return Ok(Mat::from_fn(n, n, |i, j| sys.k[(i, j)] / m[(i, i)]));
    }
    let llt = Llt::new(m.as_ref(), "M", par)
        .map_err(|_| model_err("M", "is not symmetric positive definite"))?;
    Ok(llt.solve(&sys.k))
}

/// Checks the model, outputs, step and options of a run.
pub(crate) fn check_model(
    sys: &SecondOrderSystem,
    outputs: &SecondOrderOutputs,
    dt: f64,
    opts: &SecondOrderOptions,
) -> Result<(), SimError> {
    let (n, nf, p) = (sys.ndof(), sys.nforces(), outputs.len());
    check_mat(&outputs.displacement, "outputs.displacement", p, n)?;
    check_mat(&outputs.velocity, "outputs.velocity", p, n)?;
    check_mat(&outputs.acceleration, "outputs.acceleration", p, n)?;
    check_mat(&outputs.force, "outputs.force", p, nf)?;
    if outputs.ground.iter().any(|v| !v.is_finite()) {
        return Err(model_err("outputs.ground", "has a non-finite entry"));
    }
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(SimError::TimeStep {
            what: "dt",
            value: dt,
        });
    }
    if opts.substeps == 0 || opts.substeps > 1000 {
        return Err(model_err(
            "substeps",
            format!("{} is not in 1..=1000", opts.substeps),
        ));
    }
    if let SecondOrderMethod::Newmark { beta, gamma } = opts.method {
        if !(beta > 0.0 && beta.is_finite() && gamma >= 0.0 && gamma.is_finite()) {
            return Err(model_err("method", format!("Newmark beta = {beta}, gamma = {gamma}: beta must be positive, gamma non-negative")));
        }
    }
    if !(opts.classical_tol >= 0.0) {
        return Err(model_err("classical_tol", "must be non-negative"));
    }
    Ok(())
}

/// Checks the ground acceleration and the `nf` force histories of a run.
pub(crate) fn check_signals(
    nf: usize,
    ground: &[f64],
    forces: &[Vec<f64>],
) -> Result<(), SimError> {
    if ground.is_empty() {
        return Err(SimError::InputLength {
            what: "ground acceleration",
            channel: 0,
            expected: 1,
            found: 0,
        });
    }
    if let Some(k) = ground.iter().position(|v| !v.is_finite()) {
        return Err(SimError::NonFinite {
            what: "ground acceleration",
            channel: 0,
            sample: k,
        });
    }
    if forces.len() != nf {
        return Err(SimError::ChannelCount {
            what: "forces",
            expected: nf,
            found: forces.len(),
        });
    }
    for (c, f) in forces.iter().enumerate() {
        if f.len() != ground.len() {
            return Err(SimError::InputLength {
                what: "forces",
                channel: c,
                expected: ground.len(),
                found: f.len(),
            });
        }
        if let Some(k) = f.iter().position(|v| !v.is_finite()) {
            return Err(SimError::NonFinite {
                what: "forces",
                channel: c,
                sample: k,
            });
        }
    }
    Ok(())
}

/// The run from its output histories: an error on a non-finite output.
pub(crate) fn finish(
    y: Vec<Vec<f64>>,
    steps: usize,
    dt: f64,
    coordinates: Coordinates,
    modal_coupling: Option<f64>,
) -> Result<SecondOrderRun, SimError> {
    for (i, yi) in y.iter().enumerate() {
        if let Some(k) = yi.iter().position(|v| !v.is_finite()) {
            return Err(SimError::Integration {
                run: "second-order".into(),
                failure: crate::IntegrationFailure::NonFiniteOutput,
                time: k as f64 * dt,
                state: format!("output {i}"),
                value: yi[k],
                detail: "a non-finite output".into(),
            });
        }
    }
    Ok(SecondOrderRun {
        t: (0..steps).map(|k| k as f64 * dt).collect(),
        y,
        coordinates,
        modal_coupling,
    })
}

/// The input at sub-step `j` of `s` after sample `k` (linear between samples).
pub(crate) fn sample(x: &[f64], k: usize, j: usize, s: usize) -> f64 {
    if j == 0 || k + 1 >= x.len() {
        x[k]
    } else {
        let f = j as f64 / s as f64;
        x[k] + f * (x[k + 1] - x[k])
    }
}

/// Newmark in physical coordinates.
pub(crate) fn physical_run(
    sys: &SecondOrderSystem,
    out: &SecondOrderOutputs,
    ground: &[f64],
    forces: &[Vec<f64>],
    dt: f64,
    opts: &SecondOrderOptions,
    par: faer::Par,
) -> Result<Vec<Vec<f64>>, SimError> {
    let SecondOrderMethod::Newmark { beta: b, gamma: g } = opts.method else {
        return Err(model_err(
            "method",
            "the exact solution runs in modal coordinates",
        ));
    };
    let n = sys.ndof();
    let nf = sys.nforces();
    let s = opts.substeps;
    let h = dt / s as f64;
    let khat = Mat::from_fn(n, n, |i, j| {
        sys.k[(i, j)] + g / (b * h) * sys.c[(i, j)] + sys.m[(i, j)] / (b * h * h)
    });
    let khat_llt = Llt::new(khat.as_ref(), "K^", par).map_err(|_| {
        model_err(
            "K + gamma/(beta h) C + M/(beta h^2)",
            "is not positive definite",
        )
    })?;
    let m_llt = Llt::new(sys.m.as_ref(), "M", par)
        .map_err(|_| model_err("M", "is not symmetric positive definite"))?;
    let mr: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| sys.m[(i, j)] * sys.r[j]).sum())
        .collect();
    let load = |k: usize, j: usize, dst: &mut Mat<f64>| {
        let ag = sample(ground, k, j, s);
        for i in 0..n {
            let mut v = -mr[i] * ag;
            for c in 0..nf {
                v += sys.b[(i, c)] * sample(&forces[c], k, j, s);
            }
            dst[(i, 0)] = v;
        }
    };
    let mut u = Mat::<f64>::zeros(n, 1);
    let mut v = Mat::<f64>::zeros(n, 1);
    let mut pv = Mat::<f64>::zeros(n, 1);
    load(0, 0, &mut pv);
    let mut a = m_llt.solve(&pv); // from rest: a0 = M^-1 p0
    let mut wm = Mat::<f64>::zeros(n, 1);
    let mut wc = Mat::<f64>::zeros(n, 1);
    let mut rhs = Mat::<f64>::zeros(n, 1);
    let p = out.len();
    let mut y: Vec<Vec<f64>> = vec![Vec::with_capacity(ground.len()); p];
    let mut yk = Mat::<f64>::zeros(p, 1);
    let record = |k: usize,
                  u: &Mat<f64>,
                  v: &Mat<f64>,
                  a: &Mat<f64>,
                  yk: &mut Mat<f64>,
                  y: &mut Vec<Vec<f64>>| {
        matmul(
            yk.as_mut(),
            Accum::Replace,
            out.displacement.as_ref(),
            u.as_ref(),
            1.0,
            par,
        );
        matmul(
            yk.as_mut(),
            Accum::Add,
            out.velocity.as_ref(),
            v.as_ref(),
            1.0,
            par,
        );
        matmul(
            yk.as_mut(),
            Accum::Add,
            out.acceleration.as_ref(),
            a.as_ref(),
            1.0,
            par,
        );
        for o in 0..p {
            let mut val = yk[(o, 0)] + out.ground[o] * ground[k];
            for c in 0..nf {
                val += out.force[(o, c)] * forces[c][k];
            }
            y[o].push(val);
        }
    };
    record(0, &u, &v, &a, &mut yk, &mut y);
    for k in 1..ground.len() {
        for j in 1..=s {
            let (kk, jj) = if j == s { (k, 0) } else { (k - 1, j) };
            load(kk, jj, &mut pv);
            for i in 0..n {
                wm[(i, 0)] =
                    u[(i, 0)] / (b * h * h) + v[(i, 0)] / (b * h) + (0.5 / b - 1.0) * a[(i, 0)];
                wc[(i, 0)] = g / (b * h) * u[(i, 0)]
                    + (g / b - 1.0) * v[(i, 0)]
                    + h * (g / (2.0 * b) - 1.0) * a[(i, 0)];
            }
            rhs.copy_from(&pv);
            matmul(
                rhs.as_mut(),
                Accum::Add,
                sys.m.as_ref(),
                wm.as_ref(),
                1.0,
                par,
            );
            matmul(
                rhs.as_mut(),
                Accum::Add,
                sys.c.as_ref(),
                wc.as_ref(),
                1.0,
                par,
            );
            let u1 = khat_llt.solve(&rhs);
            for i in 0..n {
                let (u0, v0, a0) = (u[(i, 0)], v[(i, 0)], a[(i, 0)]);
                let u1i = u1[(i, 0)];
                let v1 =
                    g / (b * h) * (u1i - u0) + (1.0 - g / b) * v0 + h * (1.0 - g / (2.0 * b)) * a0;
                let a1 = (u1i - u0) / (b * h * h) - v0 / (b * h) - (0.5 / b - 1.0) * a0;
                u[(i, 0)] = u1i;
                v[(i, 0)] = v1;
                a[(i, 0)] = a1;
            }
        }
        record(k, &u, &v, &a, &mut yk, &mut y);
    }
    Ok(y)
}

/// Output rows of the absolute accelerations `u''_d + r_d a_g` of the given degrees of freedom
/// (0-based) of a system with ground influence vector `r`.
pub fn absolute_acceleration_rows(
    r: &[f64],
    dofs: &[usize],
) -> Result<SecondOrderOutputs, SimError> {
    let n = r.len();
    let mut o = SecondOrderOutputs::zeros(dofs.len(), n, 0);
    for (row, &d) in dofs.iter().enumerate() {
        if d >= n {
            return Err(SimError::Index {
                what: "degree of freedom",
                index: d,
                available: n,
            });
        }
        o.acceleration[(row, d)] = 1.0;
        o.ground[row] = r[d];
    }
    Ok(o)
}
