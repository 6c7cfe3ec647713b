//! Nonlinear time integration of a frame with plastic hinges
//! ([`plumb_structure::plastic::PlasticFrame`]): Newmark's average acceleration (the ASCE
//! nonlinear benchmark's integrator, Ohtori et al. 2004) with full Newton iterations on the
//! tangent stiffness (Chopra, *Dynamics of Structures*, 4th ed., section 5.7 and table 5.7.2),
//! an optional control force law evaluated from the state at each sample and held over it
//! ([`FrameControl`]), the energy balance of every step, and the benchmark's responses and
//! damage criteria J7-J10 ([`PlasticRun::responses`], [`damage_criteria`]).
//!
//! Each step `t0 -> t1 = t0 + h` solves `M a1 + C v1 + f_s(u1) = p1` with
//! `v1 = 2/h (u1 - u0) - v0`, `a1 = 4/h^2 (u1 - u0) - 4/h v0 - a0`, by Newton on
//! `K^ = K_t(u) + 2/h C + 4/h^2 M` from `u = u0` (the average-acceleration step of plumb-sim's
//! `newmark` module, which the linear building's loop shares). The hinges are piecewise
//! linear, so the tangent is a function of which hinge units yield; its factorisation (skyline
//! LDL') is kept for the elastic pattern and the last plastic one. A step that does not yield
//! is one linear solve: the run of a frame that stays elastic is
//! [`crate::simulate_second_order`]'s Newmark run to rounding.
//!
//! # Energy balance
//! Averaging the equilibrium at both ends of a step and multiplying by `du = h (v0 + v1) / 2`
//! gives, exactly for average acceleration,
//! `d(v'Mv/2) + du' C (v0 + v1)/2 + du' (f_s0 + f_s1)/2 = du' (p0 + p1)/2`, and the restoring
//! work splits into the elastic strain energy and the hinges' plastic work (trapezoidal in the
//! moment, [`PlasticFrame::commit`]). The balance closes to the Newton tolerance; its largest
//! residual over the run, relative to the largest input energy, is [`EnergyBalance::residual`].

use faer::Mat;

use plumb_structure::plastic::{Connection, ConnectionRecord, PlasticFrame};
use plumb_structure::Building;

use crate::newmark::{
    check_bound, check_ground, check_step, diverged, dot, lumped, mass_mul, AverageAcceleration,
    StepForces, StepWork,
};
use crate::skyline::Skyline;
use crate::{IntegrationFailure, SimError};

/// The state a control law sees at a sample time.
#[derive(Debug, Clone, Copy)]
pub struct FrameState<'a> {
    /// Time (s).
    pub t: f64,
    /// Displacements relative to the ground (active dofs).
    pub u: &'a [f64],
    /// Velocities.
    pub v: &'a [f64],
    /// Relative accelerations.
    pub a: &'a [f64],
    /// Ground acceleration at `t` (m/s^2).
    pub ag: f64,
}

/// A control law in the loop: the forces (N, on the active dofs) held from this sample to the
/// next, from the state at the sample (a sampled controller with its devices, a zero-order
/// hold at the record step). Closures `FnMut(&FrameState, &mut [f64]) -> Result<(), SimError>`
/// are control laws.
pub trait FrameControl {
    /// Writes the forces into `f` (zeroed before the call).
    fn forces(&mut self, state: &FrameState<'_>, f: &mut [f64]) -> Result<(), SimError>;
}

impl<F> FrameControl for F
where
    F: FnMut(&FrameState<'_>, &mut [f64]) -> Result<(), SimError>,
{
    fn forces(&mut self, state: &FrameState<'_>, f: &mut [f64]) -> Result<(), SimError> {
        self(state, f)
    }
}

/// The forces `ctl` holds from sample `k` (`fc` zeroed first, then filled from `state`); a
/// non-finite force is an error. The sample step of both loops that take a [`FrameControl`]
/// (this module's and [`crate::simulate_linear_building`]).
pub(crate) fn held_forces(
    ctl: &mut dyn FrameControl,
    state: &FrameState<'_>,
    k: usize,
    fc: &mut [f64],
) -> Result<(), SimError> {
    fc.fill(0.0);
    ctl.forces(state, fc)?;
    match fc.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(SimError::NonFinite {
            what: "control force",
            channel: i,
            sample: k,
        }),
        None => Ok(()),
    }
}

/// Options of [`simulate_plastic_frame_with`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PlasticFrameOptions {
    /// Integration steps per record sample (default 1: h = dt, the benchmark's 0.01 s), the
    /// ground motion linear between samples. At most 1000.
    pub substeps: usize,
    /// Newton stops when `||R||_2 <= rtol * ||M r||_2 max|a_g|` (default 1e-10: the energy
    /// balance then closes to about 1e-9 of the input).
    pub rtol: f64,
    /// Newton iterations per step before the step fails (default 50).
    pub max_iterations: usize,
    /// Name of the run in errors.
    pub run: String,
    /// The run diverged when a displacement's magnitude exceeds this bound (m; default None).
    pub divergence_bound: Option<f64>,
}

impl Default for PlasticFrameOptions {
    fn default() -> Self {
        Self {
            substeps: 1,
            rtol: 1e-10,
            max_iterations: 50,
            run: "plastic frame".into(),
            divergence_bound: None,
        }
    }
}

impl PlasticFrameOptions {
    /// Sets the substeps.
    pub fn with_substeps(mut self, substeps: usize) -> Self {
        self.substeps = substeps;
        self
    }
    /// Sets the run's name.
    pub fn with_run(mut self, run: impl Into<String>) -> Self {
        self.run = run.into();
        self
    }
    /// Sets the divergence bound.
    pub fn with_divergence_bound(mut self, bound: f64) -> Self {
        self.divergence_bound = Some(bound);
        self
    }
}

/// The energy terms at the end of a run (J) and the balance's worst residual.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyBalance {
    /// Work of the ground-motion load `-M r a_g` and of the control forces.
    pub input: f64,
    /// Of which the control forces'.
    pub control: f64,
    /// Kinetic energy `v'Mv/2` (relative).
    pub kinetic: f64,
    /// Dissipated by damping.
    pub damping: f64,
    /// Elastic strain energy stored.
    pub strain: f64,
    /// Plastic work of the hinges.
    pub plastic: f64,
    /// `max_t |input - kinetic - damping - strain - plastic| / max_t |input|`.
    pub residual: f64,
}

/// Work of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PlasticStats {
    /// Integration steps.
    pub steps: usize,
    /// Newton iterations (linear solves).
    pub iterations: usize,
    /// Factorisations of the tangent.
    pub factorizations: usize,
    /// Steps in which some hinge yielded.
    pub yielding_steps: usize,
}

/// A run of [`simulate_plastic_frame`]: histories at the record samples.
#[derive(Debug, Clone, PartialEq)]
pub struct PlasticRun {
    /// Times (s), `k dt`.
    pub t: Vec<f64>,
    /// Floor displacements relative to the ground, one history per floor.
    pub displacement: Vec<Vec<f64>>,
    /// Floor absolute accelerations.
    pub acceleration: Vec<Vec<f64>>,
    /// Base shear `sum_i m_i xdd_abs_i` with the building's base-shear masses.
    pub base_shear: Vec<f64>,
    /// The energy balance.
    pub energy: EnergyBalance,
    /// Every connection and what it went through (the hinge map).
    pub connections: Vec<(Connection, ConnectionRecord)>,
    /// Work done.
    pub stats: PlasticStats,
}

/// The benchmark's responses of a run (Ohtori et al. 2004, `EvalNLBM.m`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameResponses {
    /// Peak drift ratio `max_t max_i |d_i| / h_i`.
    pub d_max: f64,
    /// Peak absolute floor acceleration.
    pub xdd_max: f64,
    /// Peak base shear.
    pub f_max: f64,
    /// `max_i sqrt(dt/tf sum_t d_i^2) / h_i`.
    pub d_max_norm: f64,
    /// `max_i sqrt(dt/tf sum_t xdd_i^2)`.
    pub xdd_max_norm: f64,
    /// `sqrt(dt/tf sum_t F^2)`.
    pub f_max_norm: f64,
    /// Residual drift ratio: `max_i |d_i(tf)| / h_i`.
    pub residual_drift: f64,
    /// Peak ductility of the connections (J7's numerator).
    pub phi_max: f64,
    /// Largest energy `|int M dtheta|` of a connection in kN m, the unit of the benchmark's
    /// published `E_max` (J8's numerator; see `plumb_structure::plastic`).
    pub e_max: f64,
    /// Plastic connections (J9's).
    pub n_plastic: usize,
    /// Largest normed ductility (J10's): `max_i sqrt(sum_t mu_i^2 / (N + 1))` over the N + 1
    /// recorded samples, the mean the benchmark's published values use (not `dt/tf`).
    pub phi_max_norm: f64,
}

/// The uncontrolled damage values of a case that normalise J7-J10.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DamageNormalisation {
    /// Peak ductility.
    pub phi_max: f64,
    /// Largest connection energy (kN m).
    pub e_max: f64,
    /// Plastic connections.
    pub n_d: usize,
    /// Largest normed ductility.
    pub phi_max_norm: f64,
}

/// J7 (peak ductility), J8 (dissipated energy), J9 (plastic connections), J10 (normed
/// ductility) of a run against its case's uncontrolled values. J8 and J9 are `None` when the
/// uncontrolled frame has no plastic connection (the benchmark writes 999999 there).
pub fn damage_criteria(
    r: &FrameResponses,
    unc: &DamageNormalisation,
) -> (f64, Option<f64>, Option<f64>, f64) {
    let (j8, j9) = if unc.n_d > 0 {
        (
            Some(r.e_max / unc.e_max),
            Some(r.n_plastic as f64 / unc.n_d as f64),
        )
    } else {
        (None, None)
    };
    (
        r.phi_max / unc.phi_max,
        j8,
        j9,
        r.phi_max_norm / unc.phi_max_norm,
    )
}

impl PlasticRun {
    /// The benchmark's responses over the recorded samples (`heights`: story heights of the
    /// floors).
    pub fn responses(&self, heights: &[f64]) -> FrameResponses {
        let mut out = history_responses(
            &self.t,
            &self.displacement,
            &self.acceleration,
            &self.base_shear,
            heights,
        );
        for (_, r) in &self.connections {
            out.phi_max = out.phi_max.max(r.max_ductility);
            out.e_max = out.e_max.max(r.energy.abs() / 1e3);
            if r.plastic() {
                out.n_plastic += 1;
            }
            if r.samples > 0 {
                // the mean over the samples t = 0, dt, ..., tf, sqrt(sum mu^2 / (N + 1)): the
                // benchmark's unctrl20.mat values, where the drift RMS above is sqrt(dt/tf sum)
                let mean = r.sum_sq_ductility / r.samples as f64;
                out.phi_max_norm = out.phi_max_norm.max(mean.sqrt());
            }
        }
        out
    }
}

/// The benchmark's responses of the floor histories (drifts, accelerations, base shear; the
/// hinge quantities left 0).
pub(crate) fn history_responses(
    t: &[f64],
    displacement: &[Vec<f64>],
    acceleration: &[Vec<f64>],
    base_shear: &[f64],
    heights: &[f64],
) -> FrameResponses {
    let nf = displacement.len();
    let steps = t.len();
    let tf = t[steps - 1] - t[0];
    let dt = if steps > 1 { t[1] - t[0] } else { 0.0 };
    let rms = |s: f64| if tf > 0.0 { (dt / tf * s).sqrt() } else { 0.0 };
    let mut out = FrameResponses::default();
    let mut f2 = 0.0;
    for i in 0..nf {
        let (mut d2, mut a2) = (0.0, 0.0);
        for k in 0..steps {
            let below = if i > 0 { displacement[i - 1][k] } else { 0.0 };
            let d = displacement[i][k] - below;
            out.d_max = out.d_max.max(d.abs() / heights[i]);
            d2 += d * d;
            let a = acceleration[i][k];
            out.xdd_max = out.xdd_max.max(a.abs());
            a2 += a * a;
            if k == steps - 1 {
                out.residual_drift = out.residual_drift.max(d.abs() / heights[i]);
            }
        }
        out.d_max_norm = out.d_max_norm.max(rms(d2) / heights[i]);
        out.xdd_max_norm = out.xdd_max_norm.max(rms(a2));
    }
    for &f in base_shear {
        out.f_max = out.f_max.max(f.abs());
        f2 += f * f;
    }
    out.f_max_norm = rms(f2);
    out
}

/// The floor histories of a run at the record samples: floor displacements `W u`, absolute
/// accelerations `W a + (W r) a_g` and the base shear `sum_i m_i xdd_abs_i`.
pub(crate) struct FloorRecorder {
    /// Sparse rows of the floor map W.
    rows: Vec<Vec<(usize, f64)>>,
    /// Each floor's ground feed, `W r`.
    feed: Vec<f64>,
    /// The base-shear masses.
    mi: Vec<f64>,
    pub(crate) displacement: Vec<Vec<f64>>,
    pub(crate) acceleration: Vec<Vec<f64>>,
    pub(crate) base_shear: Vec<f64>,
}

impl FloorRecorder {
    /// For `building`, room for `nsamp` samples.
    pub(crate) fn new(building: &Building, nsamp: usize) -> Self {
        let n = building.ndof();
        let r = building.ground_influence();
        let w = building.floor_map();
        let nf = w.nrows();
        let rows: Vec<Vec<(usize, f64)>> = (0..nf)
            .map(|i| {
                (0..n)
                    .filter(|&j| w[(i, j)] != 0.0)
                    .map(|j| (j, w[(i, j)]))
                    .collect()
            })
            .collect();
        let feed = rows
            .iter()
            .map(|row| row.iter().map(|&(j, x)| x * r[j]).sum())
            .collect();
        Self {
            rows,
            feed,
            mi: building.base_shear_masses().to_vec(),
            displacement: vec![Vec::with_capacity(nsamp); nf],
            acceleration: vec![Vec::with_capacity(nsamp); nf],
            base_shear: Vec::with_capacity(nsamp),
        }
    }

    /// Records the sample of state `u`, relative acceleration `a` and ground acceleration `g`.
    pub(crate) fn record(&mut self, u: &[f64], a: &[f64], g: f64) {
        let mut f = 0.0;
        for i in 0..self.rows.len() {
            let row = &self.rows[i];
            let x: f64 = row.iter().map(|&(j, wv)| wv * u[j]).sum();
            let xa: f64 = row.iter().map(|&(j, wv)| wv * a[j]).sum::<f64>() + self.feed[i] * g;
            self.displacement[i].push(x);
            self.acceleration[i].push(xa);
            f += self.mi[i] * xa;
        }
        self.base_shear.push(f);
    }
}

fn skyline_of(frame: &PlasticFrame, mats: &[&Mat<f64>], n: usize) -> Vec<usize> {
    let mut first = matrix_profile(mats, n);
    for map in frame.element_dofs() {
        for p in map.iter().flatten() {
            for q in map.iter().flatten() {
                let (i, j) = if p <= q { (*p, *q) } else { (*q, *p) };
                first[j] = first[j].min(i);
            }
        }
    }
    first
}

/// The skyline profile (first row of each column) that holds every nonzero of `mats`.
pub(crate) fn matrix_profile(mats: &[&Mat<f64>], n: usize) -> Vec<usize> {
    let mut first: Vec<usize> = (0..n).collect();
    for m in mats {
        for j in 0..n {
            for i in 0..j {
                if m[(i, j)] != 0.0 || m[(j, i)] != 0.0 {
                    first[j] = first[j].min(i);
                    break;
                }
            }
        }
    }
    first
}

pub(crate) fn to_skyline(m: &Mat<f64>, first: &[usize]) -> Result<Skyline, (usize, usize)> {
    let n = m.nrows();
    let mut s = Skyline::new(first.to_vec());
    for j in 0..n {
        for i in 0..n {
            let v = m[(i, j)];
            if v == 0.0 {
                continue;
            }
            match s.index(i, j) {
                Some(ix) => {
                    if i <= j {
                        s.val[ix] = v;
                    }
                }
                None => return Err((i, j)),
            }
        }
    }
    Ok(s)
}

pub(crate) fn norm2(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// [`simulate_plastic_frame_with`] with the default [`PlasticFrameOptions`]: one Newmark step
/// per record sample, Newton to 1e-10 of the ground load in at most 50 iterations.
pub fn simulate_plastic_frame(
    frame: &mut PlasticFrame,
    building: &Building,
    ag: &[f64],
    dt: f64,
    control: Option<&mut dyn FrameControl>,
) -> Result<PlasticRun, SimError> {
    simulate_plastic_frame_with(
        frame,
        building,
        ag,
        dt,
        &PlasticFrameOptions::default(),
        control,
    )
}

/// Integrates `M u'' + C u' + f_s(u) = -M r a_g + f_c` for the frame `frame` (its state is
/// reset first; its records hold the run's hinge map afterwards) with the mass, damping,
/// ground influence and floors of `building` (the same degrees of freedom), the ground
/// acceleration `ag` sampled at `dt` from t = 0 (linear between samples), from rest, and the
/// optional control law. Errors: inconsistent sizes or non-finite input
/// ([`SimError::InvalidOption`], [`SimError::NonFinite`]), a displacement beyond
/// `divergence_bound` ([`SimError::Integration`] with [`IntegrationFailure::Diverged`]), and a
/// step whose Newton iterations do not converge, named with its time and the degree of freedom of the largest residual
/// ([`SimError::Integration`] with [`IntegrationFailure::NotConverged`]).
pub fn simulate_plastic_frame_with(
    frame: &mut PlasticFrame,
    building: &Building,
    ag: &[f64],
    dt: f64,
    opts: &PlasticFrameOptions,
    mut control: Option<&mut dyn FrameControl>,
) -> Result<PlasticRun, SimError> {
    let n = frame.ndof();
    let bad = |what: &'static str, detail: String| SimError::InvalidOption { what, detail };
    if building.ndof() != n {
        return Err(bad(
            "building",
            format!("has {} degrees of freedom, the frame {n}", building.ndof()),
        ));
    }
    check_step(dt, opts.substeps)?;
    if !(opts.rtol.is_finite() && opts.rtol > 0.0) || opts.max_iterations == 0 {
        return Err(bad(
            "rtol/max_iterations",
            format!("{} / {} must be positive", opts.rtol, opts.max_iterations),
        ));
    }
    check_bound(opts.divergence_bound)?;
    check_ground(ag)?;
    frame.reset();
    let (m, c) = (building.mass(), building.damping());
    let first = skyline_of(frame, &[m, c], n);
    let outside = |what: &'static str| {
        move |(i, j): (usize, usize)| {
            bad(
                what,
                format!("entry ({i}, {j}) lies outside the frame's element coupling"),
            )
        }
    };
    let ms = to_skyline(m, &first).map_err(outside("M"))?;
    let mdiag = lumped(m);
    let mmul = |x: &[f64], y: &mut [f64]| mass_mul(mdiag.as_deref(), &ms, x, y);
    let cs = to_skyline(c, &first).map_err(outside("C"))?;
    let r = building.ground_influence().to_vec();
    let mut mr = vec![0.0; n];
    mmul(&r, &mut mr);
    let step = AverageAcceleration::new(dt / opts.substeps as f64);
    // 4/h^2 M + 2/h C, the constant part of K^
    let base = step.effective_stiffness(&ms, &cs, None);
    let assemble = |frame: &PlasticFrame| -> Result<Skyline, usize> {
        let mut k = base.clone();
        frame.add_tangent(|i, j, v| {
            if i <= j {
                if let Some(ix) = k.index(i, j) {
                    k.val[ix] += v;
                }
            }
        });
        k.factor()?;
        Ok(k)
    };
    let dof_name = |i: usize| {
        building
            .dof_names()
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("dof {i}"))
    };
    let fail = |time: f64, state: usize, value: f64, detail: String| SimError::Integration {
        run: opts.run.clone(),
        failure: IntegrationFailure::NotConverged,
        time,
        state: dof_name(state),
        value,
        detail,
    };
    let peak_ag = ag.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let fscale = (norm2(&mr) * peak_ag).max(f64::MIN_POSITIVE);
    let nsamp = ag.len();
    let mut rec = FloorRecorder::new(building, nsamp);
    let mut stats = PlasticStats::default();

    // initial state: at rest, a0 = M^-1 (p0 - C v0 - f_s(0))
    let mut u0 = vec![0.0; n];
    let mut v0 = vec![0.0; n];
    let mut fc = vec![0.0; n];
    let mut mfac = ms.clone();
    mfac.factor()
        .map_err(|j| bad("M", format!("is not positive definite (pivot {j})")))?;
    let load = |g: f64, fc: &[f64], p: &mut [f64]| {
        for i in 0..n {
            p[i] = -mr[i] * g + fc[i];
        }
    };
    let mut p0 = vec![0.0; n];
    if let Some(ctl) = control.as_deref_mut() {
        let a_zero = vec![0.0; n];
        ctl.forces(
            &FrameState {
                t: 0.0,
                u: &u0,
                v: &v0,
                a: &a_zero,
                ag: ag[0],
            },
            &mut fc,
        )?;
    }
    load(ag[0], &fc, &mut p0);
    // the control forces in the last equilibrium (p0's)
    let mut fc_eq = fc.clone();
    let mut a0 = p0.clone();
    mfac.solve(&mut a0);
    frame.record_sample();
    rec.record(&u0, &a0, ag[0]);

    let elastic = assemble(frame).map_err(|j| {
        bad(
            "K^",
            format!("elastic tangent not positive definite (pivot {j})"),
        )
    })?;
    stats.factorizations += 1;
    let mut plastic: Option<(u64, Skyline)> = None;
    let mut last_print = 0u64;
    let mut fs0 = vec![0.0; n];
    let (mut cv0, mut cv1, mut konst) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut u, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut fs, mut p1, mut res, mut tmp) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut du = vec![0.0; n];
    let mut e = EnergyBalance::default();
    let mut max_in = 0.0f64;
    let mut max_res = 0.0f64;
    for k in 0..nsamp - 1 {
        // control forces from the state at the sample, held to the next
        if k > 0 {
            if let Some(ctl) = control.as_deref_mut() {
                let state = FrameState {
                    t: k as f64 * dt,
                    u: &u0,
                    v: &v0,
                    a: &a0,
                    ag: ag[k],
                };
                held_forces(ctl, &state, k, &mut fc)?;
            }
        }
        for s in 0..opts.substeps {
            let frac = (s + 1) as f64 / opts.substeps as f64;
            let g1 = ag[k] + frac * (ag[k + 1] - ag[k]);
            let t1 = (k as f64 + frac) * dt;
            load(g1, &fc, &mut p1);
            // M a + C v = K^_0 (u - u0) - M (4/h v0 + a0) - C v0, K^_0 = 4/h^2 M + 2/h C:
            // the constant part once per step (C v0 kept from the last step)
            step.known_force(&mmul, &v0, &a0, &cv0, &mut tmp, &mut konst);
            u.copy_from_slice(&u0);
            fs.copy_from_slice(&fs0);
            // the step starts on the last step's pattern (its tangent); from an elastic one
            // the force is affine between u0 and any u of the elastic pattern
            let mut print = last_print;
            let mut converged = false;
            let mut yielded = false;
            for it in 0..opts.max_iterations {
                // residual R = p1 - M a - C v - f_s(u)
                for i in 0..n {
                    du[i] = u[i] - u0[i];
                }
                base.mul(&du, &mut res);
                for i in 0..n {
                    res[i] = p1[i] - res[i] + konst[i] - fs[i];
                }
                let rn = norm2(&res);
                if it > 0 && rn <= opts.rtol * fscale {
                    converged = true;
                    break;
                }
                let used = print;
                let kfac = if print == 0 {
                    &elastic
                } else {
                    yielded = true;
                    let reuse = matches!(&plastic, Some((p, _)) if *p == print);
                    if !reuse {
                        let kf = assemble(frame).map_err(|j| {
                            fail(t1, j, 0.0, "tangent K^ not positive definite".into())
                        })?;
                        stats.factorizations += 1;
                        plastic = Some((print, kf));
                    }
                    &plastic.as_ref().expect("set above").1
                };
                du.copy_from_slice(&res);
                kfac.solve(&mut du);
                stats.iterations += 1;
                for i in 0..n {
                    u[i] += du[i];
                }
                print = frame.trial(&u, &mut fs).map_err(|x| {
                    fail(
                        t1,
                        0,
                        x.residual,
                        format!("element {} did not converge", x.element),
                    )
                })?;
                if !u.iter().all(|x| x.is_finite()) {
                    break;
                }
                // an elastic step from an elastic state that lands elastic: the force is
                // affine along it and the step solved it exactly (rounding)
                if it == 0 && used == 0 && print == 0 && last_print == 0 {
                    converged = true;
                    break;
                }
            }
            if !converged {
                let (imax, vmax) = res.iter().enumerate().fold((0, 0.0f64), |acc, (i, &x)| {
                    if x.abs() > acc.1 {
                        (i, x.abs())
                    } else {
                        acc
                    }
                });
                return Err(fail(
                    t1,
                    imax,
                    vmax,
                    format!(
                        "Newton did not converge in {} iterations (residual {:.3e} of the load scale)",
                        opts.max_iterations,
                        norm2(&res) / fscale
                    ),
                ));
            }
            if let Some(e) = diverged(&u, opts.divergence_bound) {
                return Err(e.at(&opts.run, t1, &dof_name));
            }
            last_print = print;
            step.velocity_acceleration((&u0, &v0, &a0), &u, &mut v, &mut a);
            stats.steps += 1;
            if yielded {
                stats.yielding_steps += 1;
            }
            // energy: the step's work, then the hinges' and the stored energies
            for i in 0..n {
                du[i] = u[i] - u0[i];
            }
            cs.mul(&v, &mut cv1);
            let forces = StepForces {
                load: (&p0, &p1),
                control: (&fc_eq, &fc),
                damping: (&cv0, &cv1),
            };
            let work = StepWork::of(&du, &forces);
            e.input += work.input;
            e.control += work.control;
            e.damping += work.damping;
            let last = s + 1 == opts.substeps;
            e.plastic += frame.commit(last);
            e.strain = frame.trial_elastic_energy();
            mmul(&v, &mut res);
            e.kinetic = 0.5 * dot(&v, &res);
            max_in = max_in.max(e.input.abs());
            max_res = max_res.max((e.input - e.kinetic - e.damping - e.strain - e.plastic).abs());
            u0.copy_from_slice(&u);
            v0.copy_from_slice(&v);
            a0.copy_from_slice(&a);
            fc_eq.copy_from_slice(&fc);
            fs0.copy_from_slice(&fs);
            std::mem::swap(&mut cv0, &mut cv1);
            p0.copy_from_slice(&p1);
        }
        rec.record(&u0, &a0, ag[k + 1]);
    }
    e.residual = if max_in > 0.0 { max_res / max_in } else { 0.0 };
    Ok(PlasticRun {
        t: (0..nsamp).map(|k| k as f64 * dt).collect(),
        displacement: rec.displacement,
        acceleration: rec.acceleration,
        base_shear: rec.base_shear,
        energy: e,
        connections: frame
            .connections()
            .iter()
            .copied()
            .zip(frame.records().iter().copied())
            .collect(),
        stats,
    })
}
