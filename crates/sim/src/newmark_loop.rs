//! The discrete-time map of one controller sample of [`crate::simulate_linear_building`]'s
//! loop: the building integrated by Newmark's average acceleration (Newmark 1959; Chopra,
//! *Dynamics of Structures*, 4th ed., sec. 5.4, beta = 1/4, gamma = 1/2) at the record step
//! over `substeps` substeps, the control held over the sample, a digital controller reading
//! the state at each sample. Its spectral radius decides whether the runs grow, which the
//! exact zero-order-hold loop of plumb-lti's `DigitalController::closed_loop` does not: the
//! trapezoidal average of the load in the first substep after a sample, `(p_(k-1) + p_k) / 2`,
//! applies each new force about half a substep late, enough to destabilise a loop near its
//! margin when `substeps` is 1.
//!
//! With `h = dt / substeps`, `K^ = K + 2/h C + 4/h^2 M` and the held load `p = B c_k`, each
//! substep is the run's
//!
//! ```text
//!   K^ du = p + M (4/h v0 + a0) + C v0 - K u0,
//!   u1 = u0 + du,   v1 = 2/h du - v0,   a1 = 4/h^2 du - 4/h v0 - a0,
//! ```
//!
//! which leaves `M a1 + C v1 + K u1 = p` whatever `a0` was, so at every sample
//! `a_k = M^-1 (B c_(k-1) - C v_k - K u_k)`: the acceleration the controller reads is a
//! function of the state `[u_k; v_k]` and of the control held over the last sample. The map
//! acts on `s_k = [u_k; v_k; xk_k; c_(k-1)]`:
//!
//! ```text
//!   y_k      = Cu u_k + Cv v_k + Ca a_k + Dh c_(k-1)      (NewmarkReadings)
//!   c_k      = Cd xk_k + Dd y_k,   xk_(k+1) = Ad xk_k + Bd y_k
//!   [u; v; a]_(k+1) = E^N [u_k; v_k; a_k; c_k],   N = substeps * T / dt
//! ```
//!
//! `E` the augmented substep matrix (the load held), its power by repeated squaring. The
//! order of operations is the run's: the reading from the state at the sample (with the
//! acceleration of the last equilibrium), then the force, then the substeps. On a frame with
//! hinges ([`crate::simulate_plastic_frame`]) the map is that of the elastic frame, exact while
//! no hinge yields.

use faer::{Mat, MatRef};
use plumb_dense::{check_finite, eye, mul, Llt, Par};
use plumb_lti::{DigitalController, SampledClosedLoop};
use plumb_structure::Building;

use crate::newmark::check_step;
use crate::{LinearBuildingOptions, SimError};

/// What a digital controller reads at a sample of the Newmark loop:
/// `y_k = Cu u_k + Cv v_k + Ca a_k + Dh c_(k-1)`, the state relative to the ground (the
/// ground's own term, which does not enter the loop, left out) and the control held over the
/// last sample (e.g. a reading compensated for the direct feed of the force it knows).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct NewmarkReadings {
    /// `Cu` (measurements x degrees of freedom).
    pub displacement: Mat<f64>,
    /// `Cv` (measurements x degrees of freedom).
    pub velocity: Mat<f64>,
    /// `Ca` (measurements x degrees of freedom), on the relative acceleration.
    pub acceleration: Mat<f64>,
    /// `Dh` (measurements x controls).
    pub held_control: Mat<f64>,
}

impl NewmarkReadings {
    /// No reading: every matrix zero, `nmeas` measurements of `ndof` degrees of freedom and
    /// `ncon` controls.
    pub fn zeros(nmeas: usize, ndof: usize, ncon: usize) -> Self {
        Self {
            displacement: Mat::zeros(nmeas, ndof),
            velocity: Mat::zeros(nmeas, ndof),
            acceleration: Mat::zeros(nmeas, ndof),
            held_control: Mat::zeros(nmeas, ncon),
        }
    }
    /// Sets `Cu`.
    pub fn with_displacement(mut self, cu: Mat<f64>) -> Self {
        self.displacement = cu;
        self
    }
    /// Sets `Cv`.
    pub fn with_velocity(mut self, cv: Mat<f64>) -> Self {
        self.velocity = cv;
        self
    }
    /// Sets `Ca`.
    pub fn with_acceleration(mut self, ca: Mat<f64>) -> Self {
        self.acceleration = ca;
        self
    }
    /// Sets `Dh`.
    pub fn with_held_control(mut self, dh: Mat<f64>) -> Self {
        self.held_control = dh;
        self
    }
}

/// The sampled loop `s_(k+1) = a s_k` of `controller` (delay 0) on `building` as
/// [`crate::simulate_linear_building`] runs it at the record step `dt` with `opts.substeps`
/// (the module documentation): state `[u; v; xk; c_(k-1)]` (`nplant` = 2 ndof, one remembered
/// control block), at the controller's sample time, a whole multiple of `dt`. `forces` maps the
/// controls to the forces on the degrees of freedom (ndof x ncon). Its stability is plumb-lti's
/// rule, [`SampledClosedLoop::is_stable`].
///
/// Errors ([`SimError::InvalidOption`] naming the argument): a bad `dt` or `substeps`, a
/// sample time that is not a multiple of `dt`, a delay, shapes that do not fit, non-finite
/// entries, M or K^ not positive definite.
pub fn newmark_sampled_loop(
    building: &Building,
    forces: MatRef<'_, f64>,
    readings: &NewmarkReadings,
    controller: &DigitalController,
    dt: f64,
    opts: &LinearBuildingOptions,
) -> Result<SampledClosedLoop, SimError> {
    let bad = |what: &'static str, detail: String| SimError::InvalidOption { what, detail };
    check_step(dt, opts.substeps)?;
    let t = controller.sample_time_s;
    let ratio = t / dt;
    let every = ratio.round();
    if !((1.0..=1e6).contains(&every) && (ratio - every).abs() <= 1e-9 * ratio) {
        return Err(bad(
            "sample_time_s",
            format!("{t} s is not a whole multiple (1 to 1e6) of the record step {dt} s"),
        ));
    }
    if controller.delay_samples != 0 {
        return Err(bad(
            "delay_samples",
            format!(
                "{}: the Newmark loop applies the control at its sample",
                controller.delay_samples
            ),
        ));
    }
    let n = building.ndof();
    let (nk, nmeas, ncon) = (
        controller.a.nrows(),
        controller.b.ncols(),
        controller.c.nrows(),
    );
    let shapes = [
        ("controller a", controller.a.as_ref(), nk, nk),
        ("controller b", controller.b.as_ref(), nk, nmeas),
        ("controller c", controller.c.as_ref(), ncon, nk),
        ("controller d", controller.d.as_ref(), ncon, nmeas),
        ("forces", forces, n, ncon),
        (
            "readings.displacement",
            readings.displacement.as_ref(),
            nmeas,
            n,
        ),
        ("readings.velocity", readings.velocity.as_ref(), nmeas, n),
        (
            "readings.acceleration",
            readings.acceleration.as_ref(),
            nmeas,
            n,
        ),
        (
            "readings.held_control",
            readings.held_control.as_ref(),
            nmeas,
            ncon,
        ),
    ];
    for (what, m, r, c) in shapes {
        if m.nrows() != r || m.ncols() != c {
            return Err(bad(
                what,
                format!("is {} x {}, expected {r} x {c}", m.nrows(), m.ncols()),
            ));
        }
        check_finite(m, what).map_err(|e| bad(what, e.to_string()))?;
    }
    let par = Par::Seq;
    let (mm, cm, km) = (building.mass(), building.damping(), building.stiffness());
    let h = dt / opts.substeps as f64;
    let (c1, c2, c3) = (2.0 / h, 4.0 / (h * h), 4.0 / h);
    let khat = Mat::from_fn(n, n, |i, j| c2 * mm[(i, j)] + c1 * cm[(i, j)] + km[(i, j)]);
    let khat = Llt::new(&khat, "K^", par).map_err(|e| {
        bad(
            "K^",
            format!("K + 2/h C + 4/h^2 M is not positive definite: {e}"),
        )
    })?;
    let mfac =
        Llt::new(mm, "M", par).map_err(|e| bad("M", format!("is not positive definite: {e}")))?;
    // one substep: du = G (-K u + (4/h M + C) v + M a + B c), G = K^-1
    let md = Mat::from_fn(n, n, |i, j| c3 * mm[(i, j)] + cm[(i, j)]);
    let gk = khat.solve(km);
    let gd = khat.solve(&md);
    let gm = khat.solve(mm);
    let gb = khat.solve(forces);
    let w = 3 * n + ncon;
    let mut e = Mat::<f64>::zeros(w, w);
    for i in 0..n {
        for j in 0..n {
            let (dk, dd, dm) = (-gk[(i, j)], gd[(i, j)], gm[(i, j)]);
            let id = if i == j { 1.0 } else { 0.0 };
            // u1 = u0 + du
            e[(i, j)] = id + dk;
            e[(i, n + j)] = dd;
            e[(i, 2 * n + j)] = dm;
            // v1 = 2/h du - v0
            e[(n + i, j)] = c1 * dk;
            e[(n + i, n + j)] = c1 * dd - id;
            e[(n + i, 2 * n + j)] = c1 * dm;
            // a1 = 4/h^2 du - 4/h v0 - a0
            e[(2 * n + i, j)] = c2 * dk;
            e[(2 * n + i, n + j)] = c2 * dd - c3 * id;
            e[(2 * n + i, 2 * n + j)] = c2 * dm - id;
        }
        for j in 0..ncon {
            e[(i, 3 * n + j)] = gb[(i, j)];
            e[(n + i, 3 * n + j)] = c1 * gb[(i, j)];
            e[(2 * n + i, 3 * n + j)] = c2 * gb[(i, j)];
        }
    }
    for j in 0..ncon {
        e[(3 * n + j, 3 * n + j)] = 1.0;
    }
    let steps = opts.substeps * every as usize;
    let en = power(e, steps, par);

    // the sample's quantities as maps of s = [u; v; xk; c_prev] (m columns)
    let m = 2 * n + nk + ncon;
    let (ou, ov, ox, oc) = (0, n, 2 * n, 2 * n + nk);
    // a_k = M^-1 (B c_prev - C v - K u)
    let mk = mfac.solve(km);
    let mc = mfac.solve(cm);
    let mb = mfac.solve(forces);
    let mut a0 = Mat::<f64>::zeros(n, m);
    for i in 0..n {
        for j in 0..n {
            a0[(i, ou + j)] = -mk[(i, j)];
            a0[(i, ov + j)] = -mc[(i, j)];
        }
        for j in 0..ncon {
            a0[(i, oc + j)] = mb[(i, j)];
        }
    }
    let mut y = mul(&readings.acceleration, &a0, par);
    for i in 0..nmeas {
        for j in 0..n {
            y[(i, ou + j)] += readings.displacement[(i, j)];
            y[(i, ov + j)] += readings.velocity[(i, j)];
        }
        for j in 0..ncon {
            y[(i, oc + j)] += readings.held_control[(i, j)];
        }
    }
    let mut c = mul(&controller.d, &y, par);
    let mut xn = mul(&controller.b, &y, par);
    for j in 0..nk {
        for i in 0..ncon {
            c[(i, ox + j)] += controller.c[(i, j)];
        }
        for i in 0..nk {
            xn[(i, ox + j)] += controller.a[(i, j)];
        }
    }
    // [u; v; a; c] at the sample, then the substeps
    let mut w0 = Mat::<f64>::zeros(w, m);
    for i in 0..n {
        w0[(i, ou + i)] = 1.0;
        w0[(n + i, ov + i)] = 1.0;
    }
    for j in 0..m {
        for i in 0..n {
            w0[(2 * n + i, j)] = a0[(i, j)];
        }
        for i in 0..ncon {
            w0[(3 * n + i, j)] = c[(i, j)];
        }
    }
    let wn = mul(&en, &w0, par);
    let a = Mat::from_fn(m, m, |i, j| {
        if i < 2 * n {
            wn[(i, j)]
        } else if i < oc {
            xn[(i - ox, j)]
        } else {
            c[(i - oc, j)]
        }
    });
    Ok(SampledClosedLoop {
        a,
        dt: t,
        nplant: 2 * n,
        ncontroller: nk,
        nmemory: 1,
    })
}

/// `e^k` (k >= 1) by repeated squaring.
fn power(e: Mat<f64>, mut k: usize, par: Par) -> Mat<f64> {
    let mut base = e;
    let mut out: Option<Mat<f64>> = None;
    loop {
        if k & 1 == 1 {
            out = Some(match out {
                None => base.clone(),
                Some(o) => mul(&o, &base, par),
            });
        }
        k >>= 1;
        if k == 0 {
            break;
        }
        base = mul(&base, &base, par);
    }
    out.unwrap_or_else(|| eye(base.nrows()))
}
