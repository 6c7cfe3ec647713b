//! Linear time integration of a general building ([`plumb_structure::Building`], e.g. a user's
//! M, C and K, or a frame without hinges) with a control law in the loop: Newmark's average
//! acceleration at the record step (the ASCE benchmark's integrator, Ohtori et al. 2004), the
//! control forces from the state at each sample and held over it ([`FrameControl`], the hook
//! of [`crate::simulate_plastic_frame`]).
//!
//! Each step `t0 -> t1 = t0 + h` solves `M a1 + C v1 + K u1 = p1` with
//! `v1 = 2/h (u1 - u0) - v0`, `a1 = 4/h^2 (u1 - u0) - 4/h v0 - a0` (Chopra, *Dynamics of
//! Structures*, 4th ed., table 15.3.3 with beta = 1/4, gamma = 1/2; the step plumb-sim's
//! `newmark` module shares with the yielding frame's loop) in the incremental form
//!
//! ```text
//!   K^ (u1 - u0) = p1 + M (4/h v0 + a0) + C v0 - K u0,   K^ = K + 2/h C + 4/h^2 M,
//! ```
//!
//! the first Newton iteration of [`crate::simulate_plastic_frame`], which is its whole step on
//! a frame that stays elastic: on such a frame the two give the same run to rounding. Without a
//! control law it is [`crate::simulate_second_order`]'s Newmark run. K^ is factorised once
//! (skyline LDL' on the profile of M, C and K: a frame's narrow band costs its band, a dense
//! user matrix `n^3 / 3`), and each step is one solve and three products.
//!
//! The energy balance `input = kinetic + damping + strain` closes to rounding for average
//! acceleration (the derivation of plumb-sim's plastic-frame integrator; here the restoring
//! work is the strain energy `u'Ku / 2` alone): [`EnergyBalance::residual`].

use plumb_structure::Building;

use crate::newmark::{
    check_bound, check_ground, check_step, diverged, dot, lumped, mass_mul, AverageAcceleration,
    StepForces, StepWork,
};
use crate::plastic_frame::{
    held_forces, history_responses, matrix_profile, to_skyline, EnergyBalance, FloorRecorder,
    FrameControl, FrameResponses, FrameState,
};
use crate::{IntegrationFailure, SimError};

/// Options of [`simulate_linear_building_with`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct LinearBuildingOptions {
    /// Integration steps per record sample (default 1: h = dt), the ground motion linear
    /// between samples and the control forces held over the sample. At most 1000.
    pub substeps: usize,
    /// Name of the run in errors.
    pub run: String,
    /// The run diverged when a displacement's magnitude exceeds this bound (m; default None:
    /// only a non-finite displacement stops it).
    pub divergence_bound: Option<f64>,
}

impl Default for LinearBuildingOptions {
    fn default() -> Self {
        Self {
            substeps: 1,
            run: "linear building".into(),
            divergence_bound: None,
        }
    }
}

impl LinearBuildingOptions {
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

/// A run of [`simulate_linear_building`]: histories at the record samples.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearBuildingRun {
    /// Times (s), `k dt`.
    pub t: Vec<f64>,
    /// Floor displacements relative to the ground, one history per floor.
    pub displacement: Vec<Vec<f64>>,
    /// Floor absolute accelerations.
    pub acceleration: Vec<Vec<f64>>,
    /// Base shear `sum_i m_i xdd_abs_i` with the building's base-shear masses.
    pub base_shear: Vec<f64>,
    /// The energy balance (`plastic` 0).
    pub energy: EnergyBalance,
    /// Integration steps.
    pub steps: usize,
}

impl LinearBuildingRun {
    /// The benchmark's responses over the recorded samples (`heights`: story heights of the
    /// floors). A linear building has no connections: the hinge quantities (`phi_max`,
    /// `e_max`, `n_plastic`, `phi_max_norm`) are 0, and J7-J10 are not defined for it.
    pub fn responses(&self, heights: &[f64]) -> FrameResponses {
        history_responses(
            &self.t,
            &self.displacement,
            &self.acceleration,
            &self.base_shear,
            heights,
        )
    }
}

/// [`simulate_linear_building_with`] with the default [`LinearBuildingOptions`]: one Newmark
/// step per record sample.
pub fn simulate_linear_building(
    building: &Building,
    ag: &[f64],
    dt: f64,
    control: Option<&mut dyn FrameControl>,
) -> Result<LinearBuildingRun, SimError> {
    simulate_linear_building_with(building, ag, dt, &LinearBuildingOptions::default(), control)
}

/// Integrates `M u'' + C u' + K u = -M r a_g + f_c` for `building` (its M, C, K, ground
/// influence r and floors) under the ground acceleration `ag` sampled at `dt` from t = 0
/// (linear between samples), from rest, with the optional control law `control`: at every
/// sample t_k (k = 0, ..., N - 1) it writes the forces on the degrees of freedom from the state
/// there ([`FrameState`]; at t = 0 the relative acceleration passed is zero, as in
/// [`crate::simulate_plastic_frame`]), held until t_(k+1).
///
/// Errors: a bad `dt`, `substeps` or record ([`SimError::TimeStep`], [`SimError::InvalidOption`],
/// [`SimError::InputLength`], [`SimError::NonFinite`]), M or K^ not positive definite, a
/// divergence bound that is not positive ([`SimError::InvalidOption`]), a non-finite control
/// force ([`SimError::NonFinite`]) and a displacement that turns non-finite or exceeds
/// `divergence_bound` ([`SimError::Integration`] with [`IntegrationFailure::NonFiniteOutput`]
/// or [`IntegrationFailure::Diverged`], named with the run, the time and the degree of
/// freedom).
///
/// A single-degree-of-freedom oscillator shows average acceleration's period elongation
/// `(w h / 2) / atan(w h / 2)` (Chopra, eq. 5.5.4); a control law that pushes for one sample
/// sets it swinging:
///
/// ```
/// use faer::Mat;
/// use plumb_sim::{simulate_linear_building, FrameState, SimError};
/// use plumb_structure::{Building, Floor};
///
/// let (w, h) = (2.0 * std::f64::consts::PI, 0.1); // T = 1 s, h = T / 10
/// let one = |v: f64| Mat::from_fn(1, 1, |_, _| v);
/// let b = Building::new(one(1.0), one(w * w), vec![1.0], vec![Floor::dof("floor 1", 0)], &[3.0])?;
/// let mut push = |s: &FrameState<'_>, f: &mut [f64]| -> Result<(), SimError> {
///     f[0] = if s.t == 0.0 { 100.0 } else { 0.0 };
///     Ok(())
/// };
/// let ag = vec![0.0; 400];
/// let run = simulate_linear_building(&b, &ag, h, Some(&mut push))?;
/// // after the push, the zero crossings of the free vibration are T_bar / 2 apart
/// let x = &run.displacement[0];
/// let crossings: Vec<f64> = (3..x.len())
///     .filter(|&k| x[k - 1] * x[k] < 0.0)
///     .map(|k| (k - 1) as f64 * h + h * x[k - 1] / (x[k - 1] - x[k]))
///     .collect();
/// let t_bar = 2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
/// let elongation = (w * h / 2.0) / (w * h / 2.0).atan();
/// assert!((t_bar - elongation).abs() < 1e-3, "{t_bar} {elongation}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn simulate_linear_building_with(
    building: &Building,
    ag: &[f64],
    dt: f64,
    opts: &LinearBuildingOptions,
    mut control: Option<&mut dyn FrameControl>,
) -> Result<LinearBuildingRun, SimError> {
    let n = building.ndof();
    let bad = |what: &'static str, detail: String| SimError::InvalidOption { what, detail };
    check_step(dt, opts.substeps)?;
    check_bound(opts.divergence_bound)?;
    check_ground(ag)?;
    let (m, c, kmat) = (building.mass(), building.damping(), building.stiffness());
    let first = matrix_profile(&[m, c, kmat], n);
    let inside = |what: &'static str| {
        move |(i, j): (usize, usize)| {
            bad(
                what,
                format!("entry ({i}, {j}) lies outside the profile of M, C and K"),
            )
        }
    };
    let ms = to_skyline(m, &first).map_err(inside("M"))?;
    let cs = to_skyline(c, &first).map_err(inside("C"))?;
    let ks = to_skyline(kmat, &first).map_err(inside("K"))?;
    let mdiag = lumped(m);
    let mmul = |x: &[f64], y: &mut [f64]| mass_mul(mdiag.as_deref(), &ms, x, y);
    let r = building.ground_influence();
    let mut mr = vec![0.0; n];
    mmul(r, &mut mr);
    let step = AverageAcceleration::new(dt / opts.substeps as f64);
    // K^ = 4/h^2 M + 2/h C + K, factorised once
    let mut khat = step.effective_stiffness(&ms, &cs, Some(&ks));
    khat.factor().map_err(|j| {
        bad(
            "K^",
            format!("K + 2/h C + 4/h^2 M is not positive definite (pivot {j})"),
        )
    })?;
    let mut mfac = ms.clone();
    mfac.factor()
        .map_err(|j| bad("M", format!("is not positive definite (pivot {j})")))?;
    let dof_name = |i: usize| {
        building
            .dof_names()
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("dof {i}"))
    };
    let nsamp = ag.len();
    let mut rec = FloorRecorder::new(building, nsamp);
    let load = |g: f64, fc: &[f64], p: &mut [f64]| {
        for i in 0..n {
            p[i] = -mr[i] * g + fc[i];
        }
    };

    // initial state: at rest, a0 = M^-1 p0
    let (mut u0, mut v0) = (vec![0.0; n], vec![0.0; n]);
    let mut fc = vec![0.0; n];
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
        if let Some(i) = fc.iter().position(|x| !x.is_finite()) {
            return Err(SimError::NonFinite {
                what: "control force",
                channel: i,
                sample: 0,
            });
        }
    }
    let mut p0 = vec![0.0; n];
    load(ag[0], &fc, &mut p0);
    // the control forces in the last equilibrium (p0's)
    let mut fc_eq = fc.clone();
    let mut a0 = p0.clone();
    mfac.solve(&mut a0);
    rec.record(&u0, &a0, ag[0]);

    let (mut ku0, mut ku1) = (vec![0.0; n], vec![0.0; n]);
    let (mut cv0, mut cv1, mut konst) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut u, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut p1, mut tmp, mut du) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut e = EnergyBalance::default();
    let (mut max_in, mut max_res) = (0.0f64, 0.0f64);
    let mut steps = 0;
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
            load(g1, &fc, &mut p1);
            // K^ du = p1 + M (4/h v0 + a0) + C v0 - K u0 (C v0 and K u0 kept from the last step)
            step.known_force(&mmul, &v0, &a0, &cv0, &mut tmp, &mut konst);
            for i in 0..n {
                du[i] = p1[i] + konst[i] - ku0[i];
            }
            khat.solve(&mut du);
            for i in 0..n {
                u[i] = u0[i] + du[i];
            }
            if let Some(i) = u.iter().position(|x| !x.is_finite()) {
                return Err(SimError::Integration {
                    run: opts.run.clone(),
                    failure: IntegrationFailure::NonFiniteOutput,
                    time: (k as f64 + frac) * dt,
                    state: dof_name(i),
                    value: u[i],
                    detail: "the displacement became non-finite".into(),
                });
            }
            if let Some(e) = diverged(&u, opts.divergence_bound) {
                return Err(e.at(&opts.run, (k as f64 + frac) * dt, &dof_name));
            }
            step.velocity_acceleration((&u0, &v0, &a0), &u, &mut v, &mut a);
            steps += 1;
            // energy: the step's work, u'Ku/2, v'Mv/2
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
            ks.mul(&u, &mut ku1);
            e.strain = 0.5 * dot(&u, &ku1);
            mmul(&v, &mut tmp);
            e.kinetic = 0.5 * dot(&v, &tmp);
            max_in = max_in.max(e.input.abs());
            max_res = max_res.max((e.input - e.kinetic - e.damping - e.strain).abs());
            u0.copy_from_slice(&u);
            v0.copy_from_slice(&v);
            a0.copy_from_slice(&a);
            fc_eq.copy_from_slice(&fc);
            std::mem::swap(&mut cv0, &mut cv1);
            std::mem::swap(&mut ku0, &mut ku1);
            p0.copy_from_slice(&p1);
        }
        rec.record(&u0, &a0, ag[k + 1]);
    }
    e.residual = if max_in > 0.0 { max_res / max_in } else { 0.0 };
    Ok(LinearBuildingRun {
        t: (0..nsamp).map(|k| k as f64 * dt).collect(),
        displacement: rec.displacement,
        acceleration: rec.acceleration,
        base_shear: rec.base_shear,
        energy: e,
        steps,
    })
}
