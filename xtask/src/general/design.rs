//! Controllers of a general building, designed on its modal truncation (the design model)
//! and discretised by zero-order hold at their sample time: the benchmark's sample LQG
//! (Ohtori et al. 2004, its `ctrlr_20.m`), plumb's (synchronised) H-infinity design and its mu
//! design for each mode's stiffness (D-K iteration, [`mu`]). An H-infinity design with
//! `synthesis = "sampled"` is designed in discrete time instead, on the design model sampled
//! by ZOH at the controller's sample time (plumb-synthesis `hinfsyn_discrete`): its gamma is
//! the sampled loop's norm, and the controller is the Tustin map of its w-plane controller.

use faer::Mat;

use plumb_lti::{DigitalController, Discretisation, StateSpace};
use plumb_structure::StructuralModel;
use plumb_sync::{Alpha, RegulatedOutputs};
use plumb_synthesis::{hinfsyn, hinfsyn_discrete, lqe, lqr, HinfOptions};

use plumb_sim::{newmark_sampled_loop, LinearBuildingOptions, NewmarkReadings};

use super::config::{Controller, GeneralExperiment, GroundFilter, Kind, Rolloff, Synthesis, DT};
use crate::Error;

/// A designed digital controller: `u_k = C xk_k + D y_k`, `xk_(k+1) = A xk_k + B y_k`, y the
/// absolute accelerations of the sensor floors (m/s^2), u the force of one device per story
/// in units of `unit_n` newtons.
#[derive(Debug, Clone)]
pub struct Law {
    pub a: Mat<f64>,
    pub b: Mat<f64>,
    pub c: Mat<f64>,
    pub d: Mat<f64>,
    pub sample_time_s: f64,
    pub unit_n: f64,
    /// The continuous controller (its states: J17), whose discretisation by `method` at
    /// `sample_time_s` is `(a, b, c, d)`: ZOH of a continuous design, Tustin of a sampled
    /// design's w-plane controller.
    pub continuous: StateSpace,
    pub method: Discretisation,
    /// When the design took the sensors without their direct feed of the forces: that feed
    /// (ny x nu, per control unit), which the loop subtracts from each reading with the force
    /// applied over the interval before it.
    pub feedthrough: Option<Mat<f64>>,
}

/// What summary.json reports of a design.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct DesignInfo {
    pub design_states: usize,
    pub controller_states: usize,
    pub gamma: Option<f64>,
    pub gamma_opt: Option<f64>,
    pub achieved_hinf_norm: Option<f64>,
    /// Stability of the continuous loop on the design model, and of the discrete controller.
    pub design_loop_stable: bool,
    pub discrete_controller_spectral_radius: f64,
    /// The sampled loop of the digital controller with the full building (linear, no
    /// clipping; plumb-lti `DigitalController::closed_loop`): its spectral radius and verdict.
    pub full_loop_spectral_radius: f64,
    pub full_loop_stable: bool,
    /// The same loop as the runs integrate it (plumb-sim `newmark_sampled_loop`: Newmark
    /// average acceleration at `building.substeps` steps per record step, the force held over
    /// the sample; exact for a building without hinges, the elastic frame's for one with
    /// hinges): its spectral radius and verdict.
    pub integrator_loop_spectral_radius: f64,
    pub integrator_loop_stable: bool,
    /// A `mu` design's robust stability on its box (the shear building's keys): the peak of
    /// the mu upper bound, 1 / that, and the analysis with the D-K history.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mu_peak: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stability_radius: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mu: Option<crate::summary::MuSummary>,
}

pub(crate) fn err(c: &Controller, what: &str, e: impl std::fmt::Display) -> Error {
    Error::Design {
        origin: Box::new(crate::config::Origin {
            file: c.source.clone(),
            line: c.line,
            table: format!("[[controllers]] name = \"{}\"", c.name),
        }),
        controller: c.name.clone(),
        detail: format!("{what}: {e}"),
        hint: "check the design model's modes, the weights and the sensor floors".into(),
    }
}

pub(crate) fn serr(c: &Controller) -> impl Fn(plumb_structure::StructureError) -> Error + '_ {
    move |e| err(c, "design model", e)
}

/// The design model of the experiment (its modal truncation with the devices, controls in
/// `unit_n` N, and the accelerometers) and the full building's model with the same devices and
/// sensors.
pub fn design_model(
    exp: &GeneralExperiment,
    c: &Controller,
    unit_n: f64,
    noise_gain: f64,
) -> Result<(StructuralModel, StructuralModel), Error> {
    let reduced = exp
        .building
        .modal_truncation(exp.design_modes)
        .map_err(serr(c))?;
    let (act, sensors) = (exp.actuators(unit_n), exp.sensors(noise_gain));
    let full = exp.building.model(&act, &sensors).map_err(serr(c))?;
    let m = reduced_model(&reduced.building, &full, c)?;
    Ok((m, full))
}

/// The model of `reduced` (the design model, or one perturbed from it) with the devices and
/// sensors of `full`, the full building's model.
pub fn reduced_model(
    reduced: &plumb_structure::Building,
    full: &StructuralModel,
    c: &Controller,
) -> Result<StructuralModel, Error> {
    let mut m = reduced
        .model(&full.actuators, &full.sensors)
        .map_err(serr(c))?;
    // The accelerometers' direct feed of the device forces is the full building's
    // W M^-1 W' B (1/m_i on a floor's lumped mass, as the benchmark's red_mod.mat has it), not
    // the truncated modes' share of it: the residual modes respond to a force step at once.
    m.d_sensor_force = full.d_sensor_force.clone();
    m.abs_acceleration.1 = full.abs_acceleration.1.clone();
    Ok(m)
}

/// Designs controller `c` (not `none`, not `mu`: [`super::mu::design`]).
pub fn design(exp: &GeneralExperiment, c: &Controller) -> Result<(Law, DesignInfo), Error> {
    match &c.kind {
        Kind::None => Err(err(c, "design", "an uncontrolled run has no controller")),
        Kind::BenchmarkLqg { q, r, sw, sv } => benchmark_lqg(exp, c, *q, *r, *sw, *sv),
        Kind::Hinf {
            synthesis, rolloff, ..
        } => hinf(exp, c, *synthesis, *rolloff),
        Kind::Mu { .. } => Err(err(
            c,
            "design",
            "a `mu` controller is designed by general::mu",
        )),
    }
}

/// The regulated outputs of the H-infinity and mu designs.
#[derive(Debug, Clone, Copy)]
pub struct Weights {
    pub sync: bool,
    pub alpha: f64,
    pub displacement: f64,
    pub effort: f64,
    pub noise_gain: f64,
    /// On each story's drift ratio (0: no rows).
    pub drift: f64,
    /// On each floor's absolute acceleration, s^2/m (0: no rows).
    pub acceleration: f64,
    /// The ground acceleration's spectrum (None: white).
    pub ground: Option<GroundFilter>,
}

impl Weights {
    /// The regulated outputs' weights of an `hinf` or `mu` controller (a `mu` design has
    /// no drift, acceleration or ground-filter rows); `None` for the kinds without them.
    pub fn of(kind: &Kind) -> Option<Weights> {
        match kind {
            Kind::Hinf {
                sync,
                alpha,
                displacement_weight,
                effort_weight,
                noise_gain,
                drift_weight,
                absolute_acceleration_weight,
                ground_filter,
                ..
            } => Some(Weights {
                sync: *sync,
                alpha: *alpha,
                displacement: *displacement_weight,
                effort: *effort_weight,
                noise_gain: *noise_gain,
                drift: *drift_weight,
                acceleration: *absolute_acceleration_weight,
                ground: *ground_filter,
            }),
            // the config refuses these keys on `mu`: its rows would have to move with its
            // uncertain stiffness
            Kind::Mu {
                sync,
                alpha,
                displacement_weight,
                effort_weight,
                noise_gain,
                ..
            } => Some(Weights {
                sync: *sync,
                alpha: *alpha,
                displacement: *displacement_weight,
                effort: *effort_weight,
                noise_gain: *noise_gain,
                drift: 0.0,
                acceleration: 0.0,
                ground: None,
            }),
            Kind::None | Kind::BenchmarkLqg { .. } => None,
        }
    }
}

/// The design model with compensated readings (the accelerometers less their direct feed of
/// the forces, D22 = 0), that feed, the full building's model and z = C1 x + D12 u on it:
/// `[w_d (I + alpha T) q (or w_d q); w_r drift ratios; w_a absolute accelerations; w_e u]`
/// (the drift and acceleration rows only with their weights non-zero).
pub(crate) struct Regulated {
    pub model: StructuralModel,
    pub feedthrough: Mat<f64>,
    pub full: StructuralModel,
    pub c1: Mat<f64>,
    pub d12: Mat<f64>,
    pub names: Vec<String>,
}

pub(crate) fn regulated(
    exp: &GeneralExperiment,
    c: &Controller,
    w: Weights,
) -> Result<Regulated, Error> {
    let (mut m, full) = design_model(exp, c, exp.unit_n, w.noise_gain)?;
    // The accelerometers' direct feed of the forces is known (the forces are the controller's
    // own): the controller reads y - D22 u, so that it is designed, and runs, with D22 = 0. A
    // controller with a feedthrough would otherwise close the sampled loop u_k = Dk D22
    // u_(k-1) + ... through the hold, unstable when the spectral radius of Dk D22 exceeds 1
    // (the continuous design sees (I - D22 Dk)^-1 instead).
    let zero = Mat::zeros(m.nsensors(), m.ncontrols());
    let feedthrough = std::mem::replace(&mut m.d_sensor_force, zero);
    let reg = RegulatedOutputs::new(m.nfloors(), m.ncontrols());
    let reg = if w.sync {
        reg.coupled_error(Alpha::Scalar(w.alpha), w.displacement)
    } else {
        reg.displacement(w.displacement)
    }
    .effort(w.effort)
    .build()
    .map_err(|e| err(c, "regulated outputs", e))?;
    let mut rows = RowBlocks::split(
        m.lift_floor_rows(&reg.c1).map_err(serr(c))?,
        reg.d12,
        reg.names,
        m.ncontrols(),
    );
    if w.drift > 0.0 {
        // drift / h per story: the drift ratio the codes and J1 bound
        let h = exp.building.heights();
        let (cd, dd) = &m.drift;
        let scale = |i: usize| w.drift / h[i];
        rows.push(
            Mat::from_fn(cd.nrows(), cd.ncols(), |i, j| scale(i) * cd[(i, j)]),
            Mat::from_fn(dd.nrows(), dd.ncols(), |i, j| scale(i) * dd[(i, j)]),
            (1..=cd.nrows()).map(|i| format!("z_drift_ratio_story{i}")),
        );
    }
    if w.acceleration > 0.0 {
        let (ca, da) = &m.abs_acceleration;
        rows.push(
            ca * faer::Scale(w.acceleration),
            da * faer::Scale(w.acceleration),
            (1..=ca.nrows()).map(|i| format!("z_abs_acc_floor{i}")),
        );
    }
    let (c1, d12, names) = rows.join();
    Ok(Regulated {
        model: m,
        feedthrough,
        full,
        c1,
        d12,
        names,
    })
}

/// Regulated rows on the model's state, the effort rows kept last (the effort roll-off
/// weights the last `nu` rows).
struct RowBlocks {
    c: Vec<Mat<f64>>,
    d: Vec<Mat<f64>>,
    names: Vec<String>,
    effort: (Mat<f64>, Mat<f64>, Vec<String>),
}

impl RowBlocks {
    fn split(c1: Mat<f64>, d12: Mat<f64>, mut names: Vec<String>, nu: usize) -> Self {
        let k = c1.nrows() - nu;
        let effort_names = names.split_off(k);
        Self {
            c: vec![c1.subrows(0, k).to_owned()],
            d: vec![d12.subrows(0, k).to_owned()],
            names,
            effort: (
                c1.subrows(k, nu).to_owned(),
                d12.subrows(k, nu).to_owned(),
                effort_names,
            ),
        }
    }

    fn push(&mut self, c: Mat<f64>, d: Mat<f64>, names: impl Iterator<Item = String>) {
        self.c.push(c);
        self.d.push(d);
        self.names.extend(names);
    }

    fn join(mut self) -> (Mat<f64>, Mat<f64>, Vec<String>) {
        let (ce, de, ne) = self.effort;
        self.c.push(ce);
        self.d.push(de);
        self.names.extend(ne);
        (stack(&self.c), stack(&self.d), self.names)
    }
}

fn stack(blocks: &[Mat<f64>]) -> Mat<f64> {
    let rows: usize = blocks.iter().map(|b| b.nrows()).sum();
    let cols = blocks[0].ncols();
    let mut out = Mat::zeros(rows, cols);
    let mut r = 0;
    for b in blocks {
        out.subrows_mut(r, b.nrows()).copy_from(b);
        r += b.nrows();
    }
    out
}

/// ctrlr_20.m: `lqry` on the absolute floor accelerations (Q = q I, R = r I per device force in
/// N), the Kalman filter from the sensors with the ground acceleration as process noise of
/// intensity `sw` and measurement noise `sv I`, `u = -K x_hat`.
fn benchmark_lqg(
    exp: &GeneralExperiment,
    c: &Controller,
    q: f64,
    r: f64,
    sw: f64,
    sv: f64,
) -> Result<(Law, DesignInfo), Error> {
    let (m, full) = design_model(exp, c, 1.0, 1.0)?;
    let (ca, da) = (&m.abs_acceleration.0, &m.abs_acceleration.1);
    let nu = m.ncontrols();
    // lqry: z = Ca x + Da u weighted by q: Qx = q Ca'Ca, R + q Da'Da, S = q Ca'Da
    let qx = (ca.transpose() * ca) * faer::Scale(q);
    let rr = Mat::<f64>::identity(nu, nu) * faer::Scale(r) + (da.transpose() * da) * faer::Scale(q);
    let s = (ca.transpose() * da) * faer::Scale(q);
    let k = lqr(
        m.a.as_ref(),
        m.b_force.as_ref(),
        qx.as_ref(),
        rr.as_ref(),
        Some(s.as_ref()),
    )
    .map_err(|e| err(c, "LQR", e))?;
    let ny = m.nsensors();
    let qn = Mat::from_fn(1, 1, |_, _| sw);
    let rn = Mat::<f64>::identity(ny, ny) * faer::Scale(sv);
    let l = lqe(
        m.a.as_ref(),
        m.b_ground.as_ref(),
        m.c_sensor.as_ref(),
        qn.as_ref(),
        rn.as_ref(),
        None,
    )
    .map_err(|e| err(c, "Kalman filter", e))?;
    // x_hat' = A x_hat + B u + L (y - Cs x_hat - Ds u), u = -K x_hat
    let bk = &m.b_force * &k.k;
    let lc = &l.l * &m.c_sensor;
    let ldk = &l.l * (&m.d_sensor_force * &k.k);
    let ac = &m.a - &bk - &lc + &ldk;
    let cc = &k.k * faer::Scale(-1.0);
    let k_ss = StateSpace::new(ac, l.l.clone(), cc, Mat::zeros(nu, ny))
        .map_err(|e| err(c, "controller", e))?;
    let k = Discretised::zoh(k_ss);
    finish(exp, c, &m, &full, k, 1.0, None, None)
}

/// The generalised plant an `hinf` controller `c` is designed on (inputs `[a_g; noise; u]`,
/// outputs `[z; y]`, `nmeas` the sensors, `ncon` the stories): the design model's regulated
/// outputs, its ground input shaped by the ground filter and its effort rows by the roll-off.
pub fn hinf_plant(exp: &GeneralExperiment, c: &Controller) -> Result<StateSpace, Error> {
    match &c.kind {
        Kind::Hinf { rolloff, .. } => Ok(plant(exp, c, hinf_weights(c)?, *rolloff)?.1),
        _ => Err(err(c, "design plant", "not an `hinf` controller")),
    }
}

fn hinf_weights(c: &Controller) -> Result<Weights, Error> {
    Weights::of(&c.kind).ok_or_else(|| err(c, "design", "no H-infinity weights"))
}

fn plant(
    exp: &GeneralExperiment,
    c: &Controller,
    w: Weights,
    rolloff: Option<Rolloff>,
) -> Result<(Regulated, StateSpace), Error> {
    let r = regulated(exp, c, w)?;
    let p = r
        .model
        .generalised_plant(&[], &r.c1, &r.d12, &r.names)
        .map_err(serr(c))?;
    let p = match w.ground {
        None => p,
        Some(g) => p
            .weight_inputs(0, &kanai_tajimi(g).map_err(|e| err(c, "ground filter", e))?)
            .map_err(|e| err(c, "ground filter", e))?,
    };
    let p = match rolloff {
        None => p,
        Some(f) => rolled_off(&p, r.c1.nrows(), r.model.ncontrols(), f)
            .map_err(|e| err(c, "effort roll-off", e))?,
    };
    Ok((r, p))
}

fn hinf(
    exp: &GeneralExperiment,
    c: &Controller,
    synthesis: Synthesis,
    rolloff: Option<Rolloff>,
) -> Result<(Law, DesignInfo), Error> {
    let (r, p) = plant(exp, c, hinf_weights(c)?, rolloff)?;
    let Regulated {
        model: m,
        feedthrough,
        full,
        ..
    } = r;
    let (ny, nu) = (m.nsensors(), m.ncontrols());
    let (k, levels) = match synthesis {
        Synthesis::Continuous => {
            let sol =
                hinfsyn(&p, ny, nu, &HinfOptions::default()).map_err(|e| err(c, "hinfsyn", e))?;
            let levels = (sol.gamma, sol.gamma_opt, sol.achieved_norm);
            (Discretised::zoh(sol.controller), levels)
        }
        Synthesis::Sampled => {
            let pd = p
                .c2d_zoh(c.sample_time_s)
                .map_err(|e| err(c, "the sampled design model", e))?;
            let sol = hinfsyn_discrete(&pd, ny, nu, &HinfOptions::default())
                .map_err(|e| err(c, "hinfsyn (sampled)", e))?;
            let levels = (sol.gamma, sol.gamma_opt, sol.w_plane.achieved_norm);
            let k = Discretised {
                continuous: sol.w_plane.controller,
                method: Discretisation::Tustin,
            };
            (k, levels)
        }
    };
    finish(
        exp,
        c,
        &m,
        &full,
        k,
        exp.unit_n,
        Some(levels),
        Some(feedthrough),
    )
}

/// The generalised plant `p` (outputs `[z; y]`, z's last `nu` rows the weighted efforts
/// `w_e u`) with those rows filtered by `(s / w1 + 1) / (s / (r w1) + 1)` per channel: in
/// state space `r (s + w1) / (s + r w1) = r + r w1 (1 - r) / (s + r w1)`, unit gain at
/// s = 0 and `r` at high frequency (the KS weight of mixed-sensitivity design).
fn rolled_off(
    p: &StateSpace,
    nz: usize,
    nu: usize,
    r: Rolloff,
) -> Result<StateSpace, plumb_lti::LtiError> {
    let w1 = 2.0 * std::f64::consts::PI * r.corner_hz;
    let eye = Mat::<f64>::identity(nu, nu);
    let lead = StateSpace::new(
        &eye * faer::Scale(-r.ratio * w1),
        eye.clone(),
        &eye * faer::Scale(r.ratio * w1 * (1.0 - r.ratio)),
        &eye * faer::Scale(r.ratio),
    )?;
    p.weight_outputs(nz - nu, &lead)
}

/// The Kanai-Tajimi filter from white noise to ground acceleration,
/// `(2 z wg s + wg^2) / (s^2 + 2 z wg s + wg^2)`, strictly proper so that D11 stays 0.
fn kanai_tajimi(g: GroundFilter) -> Result<StateSpace, plumb_lti::LtiError> {
    let (wg, z) = (2.0 * std::f64::consts::PI * g.hz, g.damping);
    StateSpace::new(
        faer::mat![[0.0, 1.0], [-wg * wg, -2.0 * z * wg]],
        faer::mat![[0.0], [1.0]],
        faer::mat![[wg * wg, 2.0 * z * wg]],
        Mat::zeros(1, 1),
    )
}

/// A designed controller and how it becomes the digital one: a continuous design by ZOH, a
/// sampled design's w-plane controller by Tustin (its design loop is the sampled one).
pub(crate) struct Discretised {
    pub continuous: StateSpace,
    pub method: Discretisation,
}

impl Discretised {
    pub fn zoh(k: StateSpace) -> Self {
        Self {
            continuous: k,
            method: Discretisation::Zoh,
        }
    }
}

/// The loop on the design model (u = K y positive feedback, no noise), the ZOH controller
/// and the design's numbers.
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish(
    exp: &GeneralExperiment,
    c: &Controller,
    m: &StructuralModel,
    full: &StructuralModel,
    k: Discretised,
    unit_n: f64,
    levels: Option<(f64, f64, f64)>,
    feedthrough: Option<Mat<f64>>,
) -> Result<(Law, DesignInfo), Error> {
    let nx = m.nstates();
    let nk = k.continuous.nstates();
    let d = DigitalController::new(&k.continuous, c.sample_time_s, k.method, 0)
        .map_err(|e| err(c, k.method.name(), e))?;
    let radius = plumb_riccati::schur::eigvals(d.a.as_ref())
        .map_err(|e| err(c, "discrete controller poles", e))?
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    let law = Law {
        a: d.a,
        b: d.b,
        c: d.c,
        d: d.d,
        sample_time_s: c.sample_time_s,
        unit_n,
        continuous: k.continuous,
        method: k.method,
        feedthrough,
    };
    let design_loop_stable = match law.method {
        Discretisation::Zoh => loop_stable(c, m, &law.continuous)?,
        // a sampled design's loop is the sampled one on the design model
        _ => sampled_loop(m, &law)
            .and_then(|l| Ok(l.is_stable()?))
            .map_err(|e| err(c, "sampled loop on the design model", e))?,
    };
    let sampled =
        sampled_loop(full, &law).map_err(|e| err(c, "sampled loop on the full building", e))?;
    let full_loop_spectral_radius = sampled
        .spectral_radius()
        .map_err(|e| err(c, "sampled loop on the full building", e))?;
    let full_loop_stable = sampled
        .is_stable()
        .map_err(|e| err(c, "sampled loop on the full building", e))?;
    let integrator = integrator_loop(exp, &law).map_err(|e| err(c, "the runs' Newmark loop", e))?;
    let integrator_loop_spectral_radius = integrator
        .spectral_radius()
        .map_err(|e| err(c, "the runs' Newmark loop", e))?;
    let integrator_loop_stable = integrator
        .is_stable()
        .map_err(|e| err(c, "the runs' Newmark loop", e))?;
    let info = DesignInfo {
        full_loop_spectral_radius,
        full_loop_stable,
        integrator_loop_spectral_radius,
        integrator_loop_stable,
        design_states: nx,
        controller_states: nk,
        gamma: levels.map(|l| l.0),
        gamma_opt: levels.map(|l| l.1),
        achieved_hinf_norm: levels.map(|l| l.2),
        design_loop_stable,
        discrete_controller_spectral_radius: radius,
        mu_peak: None,
        stability_radius: None,
        mu: None,
    };
    Ok((law, info))
}

/// Stability of the continuous loop of controller `k` (u = K y, positive feedback) on model
/// `m` (no regulated outputs, no noise): y = Cs x + Ds u.
pub(crate) fn loop_stable(
    c: &Controller,
    m: &StructuralModel,
    k: &StateSpace,
) -> Result<bool, Error> {
    let nx = m.nstates();
    let p = m
        .generalised_plant(&[], &Mat::zeros(0, nx), &Mat::zeros(0, m.ncontrols()), &[])
        .map_err(serr(c))?;
    let cl = p
        .lft_lower(k, m.nsensors(), m.ncontrols())
        .map_err(|e| err(c, "design loop", e))?;
    cl.is_stable().map_err(|e| err(c, "design loop", e))
}

/// The sampled loop of a digital controller `law` (ZOH, no delay) with `full`, a model of the
/// building with the law's devices (in its `unit_n`) and sensors (linear, no clipping;
/// plumb-lti `DigitalController::closed_loop`). With compensated readings
/// (`law.feedthrough`), the sensors have no direct feed of the forces left.
pub fn sampled_loop(
    full: &StructuralModel,
    law: &Law,
) -> Result<plumb_lti::SampledClosedLoop, Box<dyn std::error::Error + Send + Sync>> {
    let digital = DigitalController::new(&law.continuous, law.sample_time_s, law.method, 0)?;
    let mut full = full.clone();
    if law.feedthrough.is_some() {
        full.d_sensor_force = Mat::zeros(full.nsensors(), full.ncontrols());
    }
    let pf = full.generalised_plant(
        &[],
        &Mat::zeros(0, full.nstates()),
        &Mat::zeros(0, full.ncontrols()),
        &[],
    )?;
    Ok(digital.closed_loop(&pf, full.nsensors(), full.ncontrols())?)
}

/// The loop of the digital controller `law` as the runs integrate it on the experiment's
/// building (plumb-sim `newmark_sampled_loop` with the runs' record step and
/// `building.substeps`): the devices' forces on the degrees of freedom per control unit, the
/// readings the absolute accelerations of the sensor floors (their ground term outside the
/// loop) less the compensated direct feed of the held force (`law.feedthrough`), as
/// [`super::evaluate`]'s loop reads them. On a frame with hinges, the elastic frame's loop.
pub fn integrator_loop(
    exp: &GeneralExperiment,
    law: &Law,
) -> Result<plumb_lti::SampledClosedLoop, Box<dyn std::error::Error + Send + Sync>> {
    let b = &exp.building;
    let w = b.floor_map();
    let act = exp.actuators(1.0);
    let forces = (w.transpose() * act.force_matrix()) * faer::Scale(law.unit_n);
    let ny = exp.sensor_floors.len();
    let ca = Mat::from_fn(ny, b.ndof(), |i, j| w[(exp.sensor_floors[i] - 1, j)]);
    let mut readings = NewmarkReadings::zeros(ny, b.ndof(), forces.ncols()).with_acceleration(ca);
    if let Some(f) = &law.feedthrough {
        readings = readings.with_held_control(f * faer::Scale(-1.0));
    }
    let digital = DigitalController::new(&law.continuous, law.sample_time_s, law.method, 0)?;
    let opts = LinearBuildingOptions::default().with_substeps(exp.substeps);
    Ok(newmark_sampled_loop(
        b,
        forces.as_ref(),
        &readings,
        &digital,
        DT,
        &opts,
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_of_an_hinf_controller_are_its_fields_and_other_kinds_have_none() {
        let kind = Kind::Hinf {
            sync: true,
            alpha: 0.3,
            displacement_weight: 2.0,
            effort_weight: 5.0,
            noise_gain: 7.0,
            synthesis: Synthesis::Sampled,
            rolloff: None,
            drift_weight: 11.0,
            absolute_acceleration_weight: 13.0,
            ground_filter: Some(GroundFilter {
                hz: 1.5,
                damping: 0.4,
            }),
        };
        let w = Weights::of(&kind).unwrap();
        assert!(w.sync);
        assert_eq!(
            (w.alpha, w.displacement, w.effort, w.noise_gain),
            (0.3, 2.0, 5.0, 7.0)
        );
        assert_eq!((w.drift, w.acceleration), (11.0, 13.0));
        assert_eq!(
            w.ground,
            Some(GroundFilter {
                hz: 1.5,
                damping: 0.4
            })
        );
        assert!(Weights::of(&Kind::None).is_none());
        let lqg = Kind::BenchmarkLqg {
            q: 1.0,
            r: 1.0,
            sw: 1.0,
            sv: 1.0,
        };
        assert!(Weights::of(&lqg).is_none());
    }
}
