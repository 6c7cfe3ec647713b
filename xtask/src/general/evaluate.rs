//! The runs of a general building: each controller under each case in the frame loop
//! (plumb-sim `simulate_plastic_frame`: Newmark average acceleration at the record step, the
//! benchmark's integrator; elastic where no hinge yields) or, for a building without hinges
//! (user matrices, a frame without `hinges`), the same integrator linear (plumb-sim
//! `simulate_linear_building`), the digital controller in their common `FrameControl` hook,
//! devices clipped at their capacity; and the benchmark's criteria J1-J17 (Ohtori et al.
//! 2004, `EvalNLBM.m`) normalised by plumb's own uncontrolled run of each case (J7-J10 only
//! where there are hinges).

use faer::Mat;

use plumb_sim::{
    damage_criteria, simulate_linear_building_with, simulate_plastic_frame_with,
    DamageNormalisation, FrameResponses, FrameState, IntegrationFailure, LinearBuildingOptions,
    PlasticFrameOptions, SimError,
};

use plumb_structure::hinge_map::HingeMap;
use plumb_structure::plastic::PlasticFrame;
use plumb_structure::Building;

use super::config::{Case, GeneralExperiment, DT};
use super::design::Law;

/// The device quantities of a run, accumulated at every control sample t_k (EvalNLBM.m's
/// J11-J14 numerators and the uncontrolled x_max, xd_max).
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct DeviceMeasures {
    /// Largest force of one device (N).
    pub f_max: f64,
    /// Largest device stroke, the story drift (m; 0 without devices).
    pub stroke_max: f64,
    /// Largest total power `sum_j n_j |f_j d_j'|` (W).
    pub power_max: f64,
    /// Its time mean `dt / tf sum_k` (W).
    pub power_mean: f64,
    /// Its RMS `sqrt(dt / tf sum_k P^2)` (W).
    pub power_rms: f64,
    /// Largest floor displacement and velocity relative to the ground (m, m/s).
    pub x_max: f64,
    pub xd_max: f64,
    /// Samples at which some device's command was clipped at the capacity, and the largest
    /// command over the capacity.
    pub clipped_samples: usize,
    pub command_over_capacity: f64,
}

/// One run's outcome.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    pub controller: usize,
    pub case: usize,
    pub result: Result<Measured, RunFailure>,
    pub seconds: f64,
}

/// Why a run did not finish: its message, and whether it diverged (a displacement non-finite
/// or beyond [`divergence_bound_m`]) rather than failed otherwise.
#[derive(Debug, Clone)]
pub struct RunFailure {
    pub message: String,
    pub diverged: bool,
}

impl From<SimError> for RunFailure {
    fn from(e: SimError) -> Self {
        let diverged = matches!(
            e,
            SimError::Integration {
                failure: IntegrationFailure::Diverged | IntegrationFailure::NonFiniteOutput,
                ..
            }
        );
        Self {
            message: e.to_string(),
            diverged,
        }
    }
}

impl std::fmt::Display for RunFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// The divergence bound of the runs (m): the building's height. A floor displaced relative to
/// the ground by more than that is outside any linear model; a run only gets there by growing
/// without bound, which a finite record can otherwise hide under a finite, meaningless peak.
pub fn divergence_bound_m(building: &Building) -> f64 {
    building.heights().iter().sum()
}

#[derive(Debug, Clone)]
pub struct Measured {
    pub responses: FrameResponses,
    pub devices: DeviceMeasures,
    /// The peak drift ratio per story (over h_i), floor 1 first.
    pub peak_drift_ratio: Vec<f64>,
    /// Where the connections are and what each went through (the damage figure's data);
    /// None for a building without hinges (its `responses` hinge quantities are 0 and
    /// J7-J10 are not defined).
    pub hinge_map: Option<HingeMap>,
}

/// The benchmark's criteria of a run (null where the benchmark does not define one: J8 and J9
/// when the uncontrolled frame does not yield, J7-J10 on a building without hinges).
#[derive(Debug, Clone, Default, serde::Serialize)]
#[allow(non_snake_case)]
pub struct Js {
    pub J1: Option<f64>,
    pub J2: Option<f64>,
    pub J3: Option<f64>,
    pub J4: Option<f64>,
    pub J5: Option<f64>,
    pub J6: Option<f64>,
    pub J7: Option<f64>,
    pub J8: Option<f64>,
    pub J9: Option<f64>,
    pub J10: Option<f64>,
    pub J11: Option<f64>,
    pub J12: Option<f64>,
    pub J13: Option<f64>,
    pub J14: Option<f64>,
    pub J15: Option<f64>,
    pub J16: Option<f64>,
    pub J17: Option<f64>,
}

impl Js {
    /// In order J1..J17.
    pub fn values(&self) -> [Option<f64>; 17] {
        [
            self.J1, self.J2, self.J3, self.J4, self.J5, self.J6, self.J7, self.J8, self.J9,
            self.J10, self.J11, self.J12, self.J13, self.J14, self.J15, self.J16, self.J17,
        ]
    }
}

/// The fixed counts of a controller: devices, sensors, discrete controller states (J15-J17).
#[derive(Debug, Clone, Copy)]
pub struct Counts {
    pub devices: usize,
    pub sensors: usize,
    pub states: usize,
}

/// A ratio to the uncontrolled value, None when that is zero (nothing to normalise by).
fn ratio(x: f64, base: f64) -> Option<f64> {
    (base > 0.0).then(|| x / base)
}

/// J1-J17 of a run against its case's uncontrolled run (`weight_n`: the building's weight W,
/// `sum m_i g` over its base-shear masses, as EvalNLBM.m).
pub fn criteria(run: &Measured, unc: &Measured, counts: Counts, weight_n: f64) -> Js {
    let (r, u) = (&run.responses, &unc.responses);
    let finite = |x: f64| x.is_finite().then_some(x);
    // the damage criteria of the connections, where there are any
    let (j7, j8, j9, j10) = match (&run.hinge_map, &unc.hinge_map) {
        (Some(_), Some(_)) => {
            let (j7, j8, j9, j10) = damage_criteria(
                r,
                &DamageNormalisation {
                    phi_max: u.phi_max,
                    e_max: u.e_max,
                    n_d: u.n_plastic,
                    phi_max_norm: u.phi_max_norm,
                },
            );
            (
                finite(j7),
                j8.and_then(finite),
                j9.and_then(finite),
                finite(j10),
            )
        }
        _ => (None, None, None, None),
    };
    let d = &run.devices;
    let xd_w = unc.devices.xd_max * weight_n;
    Js {
        J1: ratio(r.d_max, u.d_max),
        J2: ratio(r.xdd_max, u.xdd_max),
        J3: ratio(r.f_max, u.f_max),
        J4: ratio(r.d_max_norm, u.d_max_norm),
        J5: ratio(r.xdd_max_norm, u.xdd_max_norm),
        J6: ratio(r.f_max_norm, u.f_max_norm),
        J7: j7,
        J8: j8,
        J9: j9,
        J10: j10,
        J11: Some(d.f_max / weight_n),
        J12: ratio(d.stroke_max, unc.devices.x_max),
        J13: ratio(d.power_max, xd_w),
        J14: ratio(d.power_mean, xd_w),
        J15: Some(counts.devices as f64),
        J16: Some(counts.sensors as f64),
        J17: Some(counts.states as f64),
    }
}

/// The frame loop's control law: the digital controller on the floor accelerations, held
/// between its samples, devices clipped at `capacity_n`; accumulates [`DeviceMeasures`].
struct Loop<'a> {
    law: Option<&'a Law>,
    /// Floor map W (floors x dofs) and the device forces on the dofs (dofs x stories, N per
    /// device force in N).
    w: &'a Mat<f64>,
    b_dof: &'a Mat<f64>,
    sensor_floors: &'a [usize],
    devices: &'a [usize],
    capacity_n: f64,
    every: usize,
    k: usize,
    xk: Vec<f64>,
    force: Vec<f64>,
    m: DeviceMeasures,
    tf: f64,
}

impl Loop<'_> {
    fn floors(&self, x: &[f64]) -> Vec<f64> {
        (0..self.w.nrows())
            .map(|i| (0..self.w.ncols()).map(|j| self.w[(i, j)] * x[j]).sum())
            .collect()
    }

    fn step(&mut self, st: &FrameState<'_>, f: &mut [f64]) {
        if let Some(law) = self.law {
            if self.k.is_multiple_of(self.every) {
                // y: absolute accelerations of the sensor floors, W (q'' + r a_g) = W q'' + a_g
                let acc = self.floors(st.a);
                let mut y: Vec<f64> = self
                    .sensor_floors
                    .iter()
                    .map(|&fl| acc[fl - 1] + st.ag)
                    .collect();
                // the readings without the direct feed of the force held until now
                if let Some(f) = &law.feedthrough {
                    for (i, yi) in y.iter_mut().enumerate() {
                        for (j, fj) in self.force.iter().enumerate() {
                            *yi -= f[(i, j)] * fj / law.unit_n;
                        }
                    }
                }
                let nk = law.a.nrows();
                let mut clipped = false;
                for j in 0..self.force.len() {
                    let mut u = 0.0;
                    for i in 0..nk {
                        u += law.c[(j, i)] * self.xk[i];
                    }
                    for (i, yi) in y.iter().enumerate() {
                        u += law.d[(j, i)] * yi;
                    }
                    let cmd = u * law.unit_n;
                    let over = cmd.abs() / self.capacity_n;
                    self.m.command_over_capacity = self.m.command_over_capacity.max(over);
                    if over > 1.0 {
                        clipped = true;
                    }
                    self.force[j] = cmd.clamp(-self.capacity_n, self.capacity_n);
                }
                if clipped {
                    self.m.clipped_samples += 1;
                }
                let mut next = vec![0.0; nk];
                for (i, nx) in next.iter_mut().enumerate() {
                    let mut s = 0.0;
                    for j in 0..nk {
                        s += law.a[(i, j)] * self.xk[j];
                    }
                    for (j, yj) in y.iter().enumerate() {
                        s += law.b[(i, j)] * yj;
                    }
                    *nx = s;
                }
                self.xk = next;
            }
            for (i, fi) in f.iter_mut().enumerate() {
                *fi = (0..self.force.len())
                    .map(|j| self.b_dof[(i, j)] * self.force[j])
                    .sum();
            }
        }
        self.k += 1;
        // EvalNLBM.m's device quantities at this sample (stroke = drift, P = |f d'|)
        let (x, v) = (self.floors(st.u), self.floors(st.v));
        let mut power = 0.0;
        for j in 0..x.len() {
            let (d, dd) = if j == 0 {
                (x[0], v[0])
            } else {
                (x[j] - x[j - 1], v[j] - v[j - 1])
            };
            self.m.x_max = self.m.x_max.max(x[j].abs());
            self.m.xd_max = self.m.xd_max.max(v[j].abs());
            if self.law.is_some() {
                self.m.stroke_max = self.m.stroke_max.max(d.abs());
            }
            let fj = self.force.get(j).copied().unwrap_or(0.0);
            self.m.f_max = self.m.f_max.max(fj.abs());
            power += self.devices.get(j).copied().unwrap_or(0) as f64 * (fj * dd).abs();
        }
        self.m.power_max = self.m.power_max.max(power);
        self.m.power_mean += power * DT / self.tf;
        // the mean square until the run ends (its square root taken there)
        self.m.power_rms += power * power * DT / self.tf;
    }
}

/// Runs one controller (None: uncontrolled) under one case: in the frame loop where the
/// building has hinges, else in the linear loop, both at `building.substeps` Newmark steps per
/// record step and stopped as diverged beyond [`divergence_bound_m`].
pub fn run(
    exp: &GeneralExperiment,
    law: Option<&Law>,
    case: &Case,
    run_name: &str,
) -> Result<Measured, RunFailure> {
    run_on(
        exp,
        &exp.building,
        exp.plastic.as_ref(),
        law,
        case,
        run_name,
    )
}

/// [`run`] on `building` (the experiment's devices and sensors), in the frame loop of
/// `plastic` (a frame with hinges, built on `building`) or, without it, in the linear loop.
pub fn run_on(
    exp: &GeneralExperiment,
    building: &Building,
    plastic: Option<&PlasticFrame>,
    law: Option<&Law>,
    case: &Case,
    run_name: &str,
) -> Result<Measured, RunFailure> {
    let w = building.floor_map();
    let act = exp.actuators(1.0);
    let b_dof = w.transpose() * act.force_matrix();
    let every = law.map_or(1, |l| (l.sample_time_s / DT).round() as usize);
    let mut lp = Loop {
        law,
        w: &w,
        b_dof: &b_dof,
        sensor_floors: &exp.sensor_floors,
        devices: &exp.devices_per_story,
        capacity_n: exp.capacity_n,
        every,
        k: 0,
        xk: vec![0.0; law.map_or(0, |l| l.a.nrows())],
        force: vec![0.0; act.nactuators()],
        m: DeviceMeasures::default(),
        tf: case.duration_s,
    };
    let mut hook = |st: &FrameState<'_>, f: &mut [f64]| -> Result<(), SimError> {
        lp.step(st, f);
        Ok(())
    };
    let heights = building.heights();
    let bound = divergence_bound_m(building);
    let (displacement, responses, hinge_map) = match plastic {
        Some(plastic) => {
            let mut frame = plastic.clone();
            let opts = PlasticFrameOptions::default()
                .with_run(run_name)
                .with_substeps(exp.substeps)
                .with_divergence_bound(bound);
            let out = simulate_plastic_frame_with(
                &mut frame,
                building,
                &case.ag,
                DT,
                &opts,
                Some(&mut hook),
            )?;
            let responses = out.responses(heights);
            (out.displacement, responses, Some(HingeMap::of(&frame)))
        }
        None => {
            let opts = LinearBuildingOptions::default()
                .with_run(run_name)
                .with_substeps(exp.substeps)
                .with_divergence_bound(bound);
            let out =
                simulate_linear_building_with(building, &case.ag, DT, &opts, Some(&mut hook))?;
            let responses = out.responses(heights);
            (out.displacement, responses, None)
        }
    };
    let nf = displacement.len();
    let peak_drift_ratio = (0..nf)
        .map(|i| {
            (0..displacement[i].len())
                .map(|k| {
                    let below = if i > 0 { displacement[i - 1][k] } else { 0.0 };
                    (displacement[i][k] - below).abs() / heights[i]
                })
                .fold(0.0, f64::max)
        })
        .collect();
    let mut devices = lp.m;
    devices.power_rms = devices.power_rms.sqrt();
    Ok(Measured {
        responses,
        devices,
        peak_drift_ratio,
        hinge_map,
    })
}
