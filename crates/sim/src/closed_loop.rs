//! The linear closed loop, assembled as one state-space system and simulated exactly.
//!
//! With P partitioned as `x' = A x + B1 w + B2 u`, `z = C1 x + D11 w + D12 u`,
//! `y = C2 x + D21 w + D22 u` and the controller `xk' = Ak xk + Bk y`, `u = Ck xk + Dk y`,
//! the loop equation `u = Ck xk + Dk (C2 x + D21 w + D22 u)` is solved once with
//! `E = (I - Dk D22)^-1` (invertible exactly when `I - D22 Dk` is; Zhou-Doyle-Glover,
//! *Robust and Optimal Control*, 1996, sec. 10.1, the well-posedness of the LFT):
//!
//! ```text
//!   u = E Dk C2 x + E Ck xk + E Dk D21 w            =: Ux x + Uk xk + Uw w
//!   y = (C2 + D22 Ux) x + D22 Uk xk + (D21 + D22 Uw) w
//!   [x; xk]' = [A + B2 Ux, B2 Uk; Bk Yx, Ak + Bk Yk] [x; xk] + [B1 + B2 Uw; Bk Yw] w
//! ```
//!
//! and the outputs are the physical ones `Cp x + dg w_ground + Df u`, the controls u, and
//! optionally y and z; with [`ClosedLoop::with_rates`], rates of the plant state such as the
//! story drift rates, `map x' = map ([A + B2 Ux, B2 Uk] [x; xk] + (B1 + B2 Uw) w)`.

use faer::Mat;
use plumb_dense::{inverse, mul, Parallelism};
use plumb_lti::{well_posed_loop, StateSpace};

use crate::dense::{Divergence, Hold, Kernel, Recording};
use crate::inputs::resample_linear;
use crate::interconnect::{Disturbance, Loop};
use crate::lsim::{window_samples, LsimPlan};
use crate::rates::Rates;
use crate::{Histories, SimError};

/// `E = (I - Dk D22)^-1`, with a typed error when the loop is ill-posed by plumb-lti's
/// well-posedness rule (`well_posed_loop`).
pub(crate) fn loop_inverse(dk: &Mat<f64>, d22: &Mat<f64>) -> Result<Mat<f64>, SimError> {
    let nu = dk.nrows();
    if nu == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    well_posed_loop(d22.as_ref(), dk.as_ref(), "I - D22 Dk").map_err(|e| {
        SimError::AlgebraicLoop {
            detail: format!(
                "{e}: the loop through the controller feedthrough and D22 is ill-posed"
            ),
        }
    })?;
    let par = Parallelism::Auto.par(nu);
    let mut l = mul(dk, d22, par);
    l *= faer::Scale(-1.0);
    for i in 0..nu {
        l[(i, i)] += 1.0;
    }
    Ok(inverse(&l, par))
}

/// The excitation's w samples (one `Vec` per w channel) cut to `window` (the whole record for
/// `None`), with the indices `(k0, k1)` of the first and last sample kept.
pub(crate) fn windowed_w(
    lp: &Loop,
    excitation: &Disturbance,
    window: Option<(f64, f64)>,
) -> Result<(Vec<Vec<f64>>, usize, usize), SimError> {
    let w = lp.w_samples(excitation)?;
    let (k0, k1) = window_samples(window, excitation.dt, excitation.nsamples())?;
    Ok((w.iter().map(|c| c[k0..=k1].to_vec()).collect(), k0, k1))
}

/// The loop's initial state `[x; xk]` from the plant's `x` (`nx` entries, checked), the
/// controller states zero; `None` (zero state) stays `None`.
pub(crate) fn loop_x0(lp: &Loop, x: Option<&[f64]>) -> Result<Option<Vec<f64>>, SimError> {
    let Some(x) = x else { return Ok(None) };
    if x.len() != lp.nx() {
        return Err(SimError::InitialState {
            expected: lp.nx(),
            detail: format!("{} entries given for the plant state", x.len()),
        });
    }
    let mut full = x.to_vec();
    full.resize(lp.nx() + lp.nk(), 0.0);
    Ok(Some(full))
}

/// Options of [`ClosedLoop::simulate`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ClosedLoopOptions {
    /// Input hold (default FOH, exact for records).
    pub hold: Hold,
    /// Resample the excitation linearly by this integer factor (outputs at `dt / refine`;
    /// default 1).
    pub refine: usize,
    /// Simulate only `t0 <= t <= t1` of the excitation (default: all of it).
    pub window: Option<(f64, f64)>,
    /// Initial plant state [q; q'] (controller states start at zero), default zero.
    pub x0: Option<Vec<f64>>,
    /// Also record the measurements y (default false).
    pub record_measurements: bool,
    /// Also record the regulated outputs z (default false).
    pub record_regulated: bool,
    /// Divergence rule (default `Growth(1e6)`).
    pub divergence: Divergence,
    /// Parallelism of the simulation's block products (default [`Parallelism::Auto`]).
    pub parallelism: Parallelism,
}

impl Default for ClosedLoopOptions {
    fn default() -> Self {
        Self {
            hold: Hold::Foh,
            refine: 1,
            window: None,
            x0: None,
            record_measurements: false,
            record_regulated: false,
            divergence: Divergence::default(),
            parallelism: Parallelism::Auto,
        }
    }
}

/// Builder methods: `Self::default().with_...` sets options in one expression.
impl ClosedLoopOptions {
    /// Sets [`parallelism`](Self::parallelism).
    #[must_use]
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }
}

/// A plant, its physical outputs and a controller, closed into one LTI system.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    lp: Loop,
    /// States [x; xk], inputs w (the plant's), outputs [physical; u; y; z; rates].
    system: StateSpace,
    rates: Option<Rates>,
    units: Vec<String>,
    control_unit: String,
}

impl ClosedLoop {
    /// Closes `plant` (generalised plant: last `nmeas` outputs y, last `ncon` inputs u) with
    /// `controller` (u = K y; `None` = uncontrolled) and attaches `physical` (inputs
    /// [ground acceleration; u], the plant's state, outputs [q; q'; abs acc; drift; story force]).
    /// The ground acceleration is w channel 0 (see [`ClosedLoop::with_ground_channel`]).
    pub fn new(
        plant: &StateSpace,
        nmeas: usize,
        ncon: usize,
        physical: &StateSpace,
        controller: Option<&StateSpace>,
    ) -> Result<Self, SimError> {
        Self::build(
            Loop::new(plant, nmeas, ncon, physical, controller, 0)?,
            None,
        )
    }

    /// Records the rates `map x'` (`map`: one row per rate over the plant state, e.g.
    /// plumb-structure's story drifts, whose rates are the drift rates) named `names`, in
    /// `unit`, beside the outputs of [`ClosedLoop::simulate`] (and as the last outputs of
    /// [`ClosedLoop::system`]); `x'` is the plant's state derivative with every input acting
    /// (the exogenous inputs on the displacement rows, as the seed's f, included).
    pub fn with_rates(
        self,
        map: Mat<f64>,
        names: Vec<String>,
        unit: &str,
    ) -> Result<Self, SimError> {
        let rates = Rates::new(map, names, unit, self.lp.nx())?;
        let mut s = Self::build(self.lp, Some(rates))?;
        s.control_unit = self.control_unit;
        s.apply_units();
        Ok(s)
    }

    /// Uses w channel `index` as the ground acceleration.
    pub fn with_ground_channel(self, index: usize) -> Result<Self, SimError> {
        let mut lp = self.lp;
        if index >= lp.p.nw() {
            return Err(SimError::Index {
                what: "ground w channel",
                index,
                available: lp.p.nw(),
            });
        }
        lp.ground_channel = index;
        let mut s = Self::build(lp, self.rates)?;
        s.control_unit = self.control_unit;
        s.apply_units();
        Ok(s)
    }

    /// Sets the units of the physical outputs (one per output).
    pub fn with_physical_units(mut self, units: Vec<String>) -> Result<Self, SimError> {
        if units.len() != self.lp.phys_names.len() {
            return Err(SimError::InvalidOption {
                what: "physical units",
                detail: format!(
                    "{} units for {} physical outputs",
                    units.len(),
                    self.lp.phys_names.len()
                ),
            });
        }
        self.lp.phys_units = units;
        self.apply_units();
        Ok(self)
    }

    /// Sets the unit of the controls (e.g. "MN").
    pub fn with_control_unit(mut self, unit: &str) -> Self {
        self.control_unit = unit.to_string();
        self.apply_units();
        self
    }

    fn apply_units(&mut self) {
        let (np, nu, ny, nz) = (
            self.lp.phys_names.len(),
            self.lp.p.nu(),
            self.lp.p.ny(),
            self.lp.p.nz(),
        );
        let mut u = self.lp.phys_units.clone();
        u.extend(std::iter::repeat_n(self.control_unit.clone(), nu));
        u.extend(std::iter::repeat_n(String::new(), ny + nz));
        if let Some(r) = &self.rates {
            u.extend(r.units.iter().cloned());
        }
        let nr = self.rates.as_ref().map_or(0, |r| r.units.len());
        debug_assert_eq!(u.len(), np + nu + ny + nz + nr);
        self.units = u;
    }

    fn build(lp: Loop, rates: Option<Rates>) -> Result<Self, SimError> {
        let p = &lp.p;
        let k = &lp.k;
        let (nx, nk, nw, nu, ny, nz) = (lp.nx(), lp.nk(), p.nw(), p.nu(), p.ny(), p.nz());
        let np = lp.phys_names.len();
        let e = loop_inverse(&k.d, &p.d22)?;
        let par = Parallelism::Auto.par(p.a.nrows() + k.a.nrows());
        let edk = mul(&e, &k.d, par);
        let ux = mul(&edk, &p.c2, par);
        let uk = mul(&e, &k.c, par);
        let uw = mul(&edk, &p.d21, par);
        let yx = &p.c2 + mul(&p.d22, &ux, par);
        let yk = mul(&p.d22, &uk, par);
        let yw = &p.d21 + mul(&p.d22, &uw, par);

        let ns = nx + nk;
        let a11 = &p.a + mul(&p.b2, &ux, par);
        let a12 = mul(&p.b2, &uk, par);
        let a21 = mul(&k.b, &yx, par);
        let a22 = &k.a + mul(&k.b, &yk, par);
        let a = Mat::from_fn(ns, ns, |i, j| match (i < nx, j < nx) {
            (true, true) => a11[(i, j)],
            (true, false) => a12[(i, j - nx)],
            (false, true) => a21[(i - nx, j)],
            (false, false) => a22[(i - nx, j - nx)],
        });
        let b1 = &p.b1 + mul(&p.b2, &uw, par);
        let b2 = mul(&k.b, &yw, par);
        let b = Mat::from_fn(
            ns,
            nw,
            |i, j| if i < nx { b1[(i, j)] } else { b2[(i - nx, j)] },
        );

        // Output blocks: (Cx, Ck, D) per group.
        let cp_x = &lp.c_phys + mul(&lp.d_force, &ux, par);
        let cp_k = mul(&lp.d_force, &uk, par);
        let mut dp = mul(&lp.d_force, &uw, par);
        for i in 0..np {
            dp[(i, lp.ground_channel)] += lp.d_ground[i];
        }
        let cz_x = &p.c1 + mul(&p.d12, &ux, par);
        let cz_k = mul(&p.d12, &uk, par);
        let dz = &p.d11 + mul(&p.d12, &uw, par);
        // Rates: map x' = map (a11 x + a12 xk + b1 w).
        let (rx, rk, rw) = match &rates {
            Some(r) => (
                mul(&r.map, &a11, par),
                mul(&r.map, &a12, par),
                mul(&r.map, &b1, par),
            ),
            None => (Mat::zeros(0, nx), Mat::zeros(0, nk), Mat::zeros(0, nw)),
        };
        let nr = rx.nrows();
        let groups: [(&Mat<f64>, &Mat<f64>, &Mat<f64>); 5] = [
            (&cp_x, &cp_k, &dp),
            (&ux, &uk, &uw),
            (&yx, &yk, &yw),
            (&cz_x, &cz_k, &dz),
            (&rx, &rk, &rw),
        ];
        let nout = np + nu + ny + nz + nr;
        let mut c = Mat::zeros(nout, ns);
        let mut d = Mat::zeros(nout, nw);
        let mut r0 = 0;
        for (gx, gk, gd) in groups {
            for i in 0..gx.nrows() {
                for j in 0..nx {
                    c[(r0 + i, j)] = gx[(i, j)];
                }
                for j in 0..nk {
                    c[(r0 + i, nx + j)] = gk[(i, j)];
                }
                for j in 0..nw {
                    d[(r0 + i, j)] = gd[(i, j)];
                }
            }
            r0 += gx.nrows();
        }
        let mut names = lp.phys_names.clone();
        names.extend(lp.u_names.iter().cloned());
        names.extend(lp.y_names.iter().cloned());
        names.extend(lp.z_names.iter().cloned());
        if let Some(r) = &rates {
            names.extend(r.names.iter().cloned());
        }
        let system = StateSpace::new(a, b, c, d)?
            .with_input_names(lp.w_names.clone())?
            .with_output_names(names)?;
        let mut s = Self {
            lp,
            system,
            rates,
            units: Vec::new(),
            control_unit: String::new(),
        };
        s.apply_units();
        Ok(s)
    }

    /// The closed-loop system: states [plant x; controller xk], inputs w, outputs
    /// [physical; u; y; z] (then the rates of [`ClosedLoop::with_rates`]).
    pub fn system(&self) -> &StateSpace {
        &self.system
    }

    /// Number of physical outputs, controls, measurements and regulated outputs.
    pub fn output_counts(&self) -> (usize, usize, usize, usize) {
        (
            self.lp.phys_names.len(),
            self.lp.p.nu(),
            self.lp.p.ny(),
            self.lp.p.nz(),
        )
    }

    /// Simulates the closed loop under `excitation` (exact with FOH): histories of the
    /// physical outputs and the controls u (and y, z on request; the rates of
    /// [`ClosedLoop::with_rates`]), named, with units, at the excitation's step (or
    /// `dt / refine`). `final_state` is [x; xk].
    pub fn simulate(
        &self,
        excitation: &Disturbance,
        opts: &ClosedLoopOptions,
    ) -> Result<Histories, SimError> {
        let (w, k0, _) = windowed_w(&self.lp, excitation, opts.window)?;
        let dt = excitation.dt;
        let factor = opts.refine.max(1);
        let w: Vec<Vec<f64>> = w.iter().map(|c| resample_linear(c, factor)).collect();
        let dt_run = dt / factor as f64;
        let (np, nu, ny, nz) = self.output_counts();
        let mut rows: Vec<usize> = (0..np + nu).collect();
        if opts.record_measurements {
            rows.extend(np + nu..np + nu + ny);
        }
        if opts.record_regulated {
            rows.extend(np + nu + ny..np + nu + ny + nz);
        }
        let x0 = loop_x0(&self.lp, opts.x0.as_deref())?;
        let run = |rows: &[usize]| -> Result<Histories, SimError> {
            let plan = LsimPlan::new(
                &self.system,
                dt_run,
                opts.hold,
                &Recording::OutputIndices(rows.to_vec()),
            )?
            .with_parallelism(opts.parallelism);
            plan.run(&w, x0.as_deref(), opts.divergence, Kernel::default())
        };
        let mut h = run(&rows)?;
        // The rates run as a plan of their own: the recorded rows choose the recursion (dense
        // or modal, by its cost per step) and the blocks of its output products, so that
        // recording the rates leaves every other signal as it is without them.
        let rate_rows: Vec<usize> = (np + nu + ny + nz..self.system.noutputs()).collect();
        if !rate_rows.is_empty() {
            let r = run(&rate_rows)?;
            h.names.extend(r.names);
            h.signals.extend(r.signals);
            rows.extend(rate_rows);
        }
        let t0 = k0 as f64 * dt;
        for (k, t) in h.t.iter_mut().enumerate() {
            *t = t0 + k as f64 * dt_run;
        }
        h.units = rows.iter().map(|&i| self.units[i].clone()).collect();
        Ok(h)
    }
}
