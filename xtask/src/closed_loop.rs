//! Every closed loop of an experiment, built and simulated by plumb-sim: the building's
//! generalised plant, its physical outputs (plumb-structure's `physical_outputs`) and a
//! controller, as one exact LTI system (`ClosedLoop`), or with a device law between controller
//! and building (`NonlinearClosedLoop`: saturation, clipped-optimal semi-active control), or
//! with a digital controller at its sample time (`SampledLoop`). Every loop records the story
//! drift rates with every input acting (plumb-sim's `with_rates`), which the power criterion
//! reads.

use plumb_lti::{SampledClosedLoop, StateSpace};
use plumb_sim::{
    Channel, ClosedLoop, ClosedLoopOptions, Disturbance, Divergence, Histories, Hold, Kernel,
    LsimPlan, NonlinearClosedLoop, NonlinearOptions, Recording, SampledLoop, SampledOptions,
    SimError,
};
use plumb_structure::StructuralModel;

use crate::config::Device;
use crate::evaluation::{DeviceRun, Evaluation};
use crate::excite::Signals;
use crate::history::{NamedSignal, DRIFT_RATE_UNIT};
use crate::plant::{Plant, F_INPUT};

/// The fraction of its capacity below which a sampled command cannot have been clipped
/// between samples ([`RunLoop::unclipped`]).
pub const UNCLIPPED_MARGIN: f64 = 0.95;

/// A closed loop of the building: the linear loop (for stability, norms and linear runs)
/// and, for a nonlinear device, the nonlinear loop that runs.
#[derive(Debug, Clone)]
pub struct RunLoop {
    linear: ClosedLoop,
    nonlinear: Option<NonlinearClosedLoop>,
    /// The sampled-data loop of a digital controller: the runs simulate it (the linear loop,
    /// with the continuous controller, still gives the norms).
    sampled: Option<SampledLoop>,
    /// The digital controller's loop in discrete time (plumb-lti's exact discretisation of
    /// plant and controller, the delay as extra states): its spectral radius, not the
    /// continuous loop's poles, decides the stability of a loop with a digital controller.
    discrete: Option<SampledClosedLoop>,
    /// Names of the plant's noise inputs, one per sensor, in the order of `Signals::noise`.
    noise_names: Vec<String>,
    /// Real devices and the yielding building (plumb-sim's `EvaluationLoop`), when any run
    /// of the controller needs them.
    evaluation: Option<Evaluation>,
    measured: MeasurementMap,
    /// A loop through semi-active devices only (MR dampers): whether the building itself is
    /// asymptotically stable. Such a device only dissipates energy (its force opposes the
    /// motion across it, Spencer et al. 1997's energy balance), so the loop is stable
    /// whenever the building is: that, not the primary controller's linear loop, is its
    /// stability.
    semi_active: Option<bool>,
}

/// The plant's measurements `y = C2 x + D21 w + D22 u`, evaluated on a run's recorded state
/// (`x = [q; q']`, the physical outputs `disp_floor<i>`, `vel_floor<i>`), its inputs w and
/// the controls u as applied: the map the loop closes through, so it serves linear and
/// device runs alike.
#[derive(Debug, Clone)]
struct MeasurementMap {
    c2: faer::Mat<f64>,
    d21: faer::Mat<f64>,
    d22: faer::Mat<f64>,
    nfloors: usize,
    w_names: Vec<String>,
    u_names: Vec<String>,
    y_names: Vec<String>,
    y_units: Vec<String>,
}

impl MeasurementMap {
    fn new(model: &StructuralModel, plant: &Plant) -> Result<Self, SimError> {
        let p =
            plant
                .sys
                .partition(plant.nmeas, plant.ncon)
                .map_err(|e| SimError::InvalidOption {
                    what: "plant partition",
                    detail: e.to_string(),
                })?;
        let nw = p.nw();
        Ok(Self {
            c2: p.c2,
            d21: p.d21,
            d22: p.d22,
            nfloors: model.nfloors(),
            w_names: plant.sys.input_names[..nw].to_vec(),
            u_names: plant.control_names().to_vec(),
            y_names: plant.measurement_names().to_vec(),
            y_units: plant.measurement_units().to_vec(),
        })
    }
}

impl RunLoop {
    /// Closes `plant` (built on `model`) with `controller` (u = K y; None: uncontrolled).
    pub fn new(
        model: &StructuralModel,
        plant: &Plant,
        controller: Option<&StateSpace>,
        device: &Device,
        control_unit: &str,
    ) -> Result<Self, SimError> {
        let physical = model
            .physical_outputs()
            .map_err(|e| SimError::InvalidOption {
                what: "physical outputs",
                detail: e.to_string(),
            })?;
        let (rates, rate_names) = model.drift_rates();
        let linear = ClosedLoop::new(&plant.sys, plant.nmeas, plant.ncon, &physical, controller)?
            .with_rates(rates.clone(), rate_names.clone(), DRIFT_RATE_UNIT)?
            .with_control_unit(control_unit);
        let nonlinear = match device {
            Device::Linear | Device::Evaluation(_) => None,
            Device::Law(law) => Some(
                NonlinearClosedLoop::new(
                    &plant.sys,
                    plant.nmeas,
                    plant.ncon,
                    &physical,
                    controller,
                    law.clone(),
                )?
                .with_rates(rates, rate_names, DRIFT_RATE_UNIT)?
                .with_control_unit(control_unit),
            ),
        };
        let semi_active = match device {
            Device::Evaluation(d)
                if !d.devices.is_empty()
                    && d.devices
                        .iter()
                        .all(|x| matches!(x, plumb_sim::Device::MrDamper(_))) =>
            {
                let building = StateSpace::new(
                    plant.sys.a.clone(),
                    faer::Mat::zeros(plant.sys.a.nrows(), 1),
                    faer::Mat::zeros(1, plant.sys.a.nrows()),
                    faer::Mat::zeros(1, 1),
                )
                .and_then(|b| b.is_stable())
                .map_err(|e| SimError::InvalidOption {
                    what: "building poles",
                    detail: e.to_string(),
                })?;
                Some(building)
            }
            _ => None,
        };
        Ok(Self {
            linear,
            nonlinear,
            sampled: None,
            discrete: None,
            noise_names: model.names.noise.clone(),
            evaluation: None,
            measured: MeasurementMap::new(model, plant)?,
            semi_active,
        })
    }

    /// Runs the digital controller `k` (discretised from the continuous one) in the
    /// sampled-data loop with `plant` (built on `model`) instead of the continuous loop.
    pub fn with_digital(
        mut self,
        model: &StructuralModel,
        plant: &Plant,
        k: &plumb_lti::DigitalController,
        control_unit: &str,
    ) -> Result<Self, SimError> {
        if self.nonlinear.is_some() {
            return Err(SimError::InvalidOption {
                what: "sample_time_s",
                detail: "a digital controller runs through linear actuators only".into(),
            });
        }
        let physical = model
            .physical_outputs()
            .map_err(|e| SimError::InvalidOption {
                what: "physical outputs",
                detail: e.to_string(),
            })?;
        let (rates, rate_names) = model.drift_rates();
        self.sampled = Some(
            SampledLoop::new(&plant.sys, plant.nmeas, plant.ncon, &physical, k)?
                .with_rates(rates, rate_names, DRIFT_RATE_UNIT)?
                .with_control_unit(control_unit),
        );
        self.discrete = Some(
            k.closed_loop(&plant.sys, plant.nmeas, plant.ncon)
                .map_err(|e| SimError::InvalidOption {
                    what: "sampled closed loop",
                    detail: e.to_string(),
                })?,
        );
        Ok(self)
    }

    /// With the evaluation loops of the devices and the yielding building.
    pub fn with_evaluation(mut self, evaluation: Option<Evaluation>) -> Self {
        self.evaluation = evaluation;
        self
    }

    /// The excitation of plumb-sim from the signals: ground, noise per sensor, f.
    fn excitation(&self, sig: &Signals) -> Disturbance {
        let mut ex = Disturbance::ground(sig.dt, sig.ground.clone());
        if let Some(noise) = &sig.noise {
            for (name, v) in self.noise_names.iter().zip(noise) {
                ex = ex.with_channel(Channel::Name(name.clone()), v.clone());
            }
        }
        if let Some(f) = &sig.f {
            ex = ex.with_channel(Channel::Name(F_INPUT.to_owned()), f.clone());
        }
        ex
    }

    /// Simulates a run under `sig`, on the yielding building when `yielding`: through the
    /// evaluation loop where one applies (with what it adds), else as [`RunLoop::simulate`].
    pub fn simulate_run(
        &self,
        sig: &Signals,
        yielding: bool,
        label: &str,
    ) -> Result<(Histories, Option<DeviceRun>), SimError> {
        if !yielding {
            if let Some(run) = self.unclipped(&self.excitation(sig))? {
                return Ok(run);
            }
        }
        if let Some(ev) = &self.evaluation {
            if let Some((h, d)) = ev.simulate(self.excitation(sig), yielding, label)? {
                return Ok((h, Some(d)));
            }
        }
        Ok((self.simulate(sig)?, None))
    }

    /// The linear closed loop: states [plant x; controller xk], inputs w, outputs
    /// [physical; u; y; z] (plumb-sim's `ClosedLoop::system`).
    pub fn system(&self) -> &StateSpace {
        self.linear.system()
    }

    /// The measurements y of a run of this loop (`h` from [`RunLoop::simulate_run`] under
    /// `sig`), named `y_<measurement>` with the plant's units, at every step of the run: as
    /// recorded by a run on the yielding building (with the stories' restoring forces), else
    /// from the recorded state, the inputs (at the run's times by [`at_times`]) and the
    /// controls as applied (a device's actual force).
    pub fn measurements(&self, h: &Histories, sig: &Signals) -> Result<Vec<NamedSignal>, SimError> {
        let m = &self.measured;
        let recorded: Option<Vec<NamedSignal>> = m
            .y_names
            .iter()
            .zip(&m.y_units)
            .map(|(name, unit)| {
                let name = crate::evaluation::measured_name(name);
                h.get(&name).map(|v| NamedSignal {
                    values: v.to_vec(),
                    name,
                    unit: unit.clone(),
                })
            })
            .collect();
        if let Some(y) = recorded {
            return Ok(y);
        }
        let n = m.nfloors;
        let len = h.len();
        let signal = |name: String| h.signal(&name);
        let x: Vec<&[f64]> = (0..2 * n)
            .map(|i| {
                signal(if i < n {
                    format!("disp_floor{}", i + 1)
                } else {
                    format!("vel_floor{}", i - n + 1)
                })
            })
            .collect::<Result<_, _>>()?;
        let zeros = vec![0.0; sig.len()];
        let w: Vec<Vec<f64>> = m
            .w_names
            .iter()
            .map(|name| {
                let k = self.noise_names.iter().position(|v| v == name);
                let v: &[f64] = if name == plumb_structure::GROUND_INPUT {
                    &sig.ground
                } else if name == F_INPUT {
                    sig.f.as_deref().unwrap_or(&zeros)
                } else if let (Some(k), Some(noise)) = (k, &sig.noise) {
                    &noise[k]
                } else {
                    &zeros
                };
                at_times(v, sig.dt, &h.t)
            })
            .collect();
        let u: Vec<&[f64]> = m
            .u_names
            .iter()
            .map(|name| signal(name.clone()))
            .collect::<Result<_, _>>()?;
        if let Some(bad) = w.iter().position(|v| v.len() != len) {
            return Err(SimError::InvalidOption {
                what: "measurement inputs",
                detail: format!(
                    "input `{}` has {} samples, the run {len}",
                    m.w_names[bad],
                    w[bad].len()
                ),
            });
        }
        let mut out = Vec::with_capacity(m.y_names.len());
        for (r, (name, unit)) in m.y_names.iter().zip(&m.y_units).enumerate() {
            let mut y = vec![0.0; len];
            for (j, xj) in x.iter().enumerate() {
                let c = m.c2[(r, j)];
                if c != 0.0 {
                    y.iter_mut().zip(*xj).for_each(|(a, b)| *a += c * b);
                }
            }
            for (j, wj) in w.iter().enumerate() {
                let c = m.d21[(r, j)];
                if c != 0.0 {
                    y.iter_mut().zip(wj.iter()).for_each(|(a, b)| *a += c * b);
                }
            }
            for (j, uj) in u.iter().enumerate() {
                let c = m.d22[(r, j)];
                if c != 0.0 {
                    y.iter_mut().zip(*uj).for_each(|(a, b)| *a += c * b);
                }
            }
            out.push(NamedSignal {
                name: crate::evaluation::measured_name(name),
                unit: unit.clone(),
                values: y,
            });
        }
        Ok(out)
    }

    /// Asymptotic stability of the loop: of the linear loop (plumb-lti's test on its poles),
    /// of the sampled loop of a digital controller (its spectral radius, plumb-lti's
    /// `stable_radius`), or for a loop through semi-active devices only, of the building
    /// (see `semi_active`).
    pub fn is_stable(&self) -> Result<bool, plumb_lti::LtiError> {
        match (self.semi_active, &self.discrete) {
            (Some(building), _) => Ok(building),
            (None, Some(d)) => d.is_stable(),
            (None, None) => self.linear.system().is_stable(),
        }
    }

    /// [`RunLoop::is_stable`], a failure to compute it an error naming the loop `name`.
    pub fn stable_named(&self, name: &str) -> Result<bool, crate::Error> {
        self.is_stable().map_err(|e| crate::Error::NotAvailable {
            what: format!("{name}: eigenvalues of the closed loop: {e}"),
        })
    }

    /// The spectral radius of the sampled loop of a digital controller (stable below 1),
    /// None for a continuous controller.
    pub fn spectral_radius(&self) -> Option<Result<f64, plumb_lti::LtiError>> {
        self.discrete
            .as_ref()
            .map(SampledClosedLoop::spectral_radius)
    }

    /// Whether the loop runs through semi-active devices only (MR dampers).
    pub fn is_semi_active(&self) -> bool {
        self.semi_active.is_some()
    }

    /// The linear loop from w to the plant's regulated outputs z.
    pub fn regulated(&self) -> Result<StateSpace, plumb_lti::LtiError> {
        let (np, nu, ny, nz) = self.linear.output_counts();
        let rows: Vec<usize> = (np + nu + ny..np + nu + ny + nz).collect();
        self.linear.system().select_outputs(&rows)
    }

    /// Simulates the loop under `sig`: the physical outputs and the controls, named, with
    /// their units (plumb-sim's `Histories`).
    pub fn simulate(&self, sig: &Signals) -> Result<Histories, SimError> {
        let ex = self.excitation(sig);
        if let Some(h) = self.device_run(ex.clone())? {
            return Ok(h);
        }
        if let Some(s) = &self.sampled {
            return s.simulate(&ex, &SampledOptions::default());
        }
        match &self.nonlinear {
            None => self.linear.simulate(&ex, &ClosedLoopOptions::default()),
            Some(nl) => Ok(nl.simulate(&ex, &NonlinearOptions::default())?.histories),
        }
    }

    /// The peak force (N) of every actuator (plumb-structure's names) in the linear loop under `sig`
    /// (ground, sensor noise and f as a run has them): the forces the design asks for,
    /// before any device limits them.
    pub fn peak_forces(&self, sig: &Signals, actuators: &[String]) -> Result<Vec<f64>, SimError> {
        let h = self
            .linear
            .simulate(&self.excitation(sig), &ClosedLoopOptions::default())?;
        actuators
            .iter()
            .map(|a| {
                let name = format!("force_{a}");
                h.peak(&name).ok_or_else(|| SimError::InvalidOption {
                    what: "peak forces",
                    detail: format!("the loop has no output `{name}`"),
                })
            })
            .collect()
    }

    /// Whether the loop runs through a nonlinear device (its response does not scale with
    /// the excitation).
    pub fn is_nonlinear(&self) -> bool {
        self.nonlinear.is_some()
            || self
                .evaluation
                .as_ref()
                .is_some_and(Evaluation::has_devices)
    }

    /// The run of a loop whose only devices clip their commands (ideal actuators with a
    /// capacity), when no command comes near its capacity: then clipping never acts and the run
    /// is the linear loop's, simulated exactly. "Near" leaves [`UNCLIPPED_MARGIN`] for the
    /// peaks between samples: a component of frequency w sampled every dt peaks at most
    /// `1 / cos(w dt / 2)` times its sampled peak, 1 / 0.95 up to w = 63 rad/s at dt = 0.01 s.
    fn unclipped(
        &self,
        ex: &Disturbance,
    ) -> Result<Option<(Histories, Option<DeviceRun>)>, SimError> {
        let Some(ev) = &self.evaluation else {
            return Ok(None);
        };
        let Some(caps) = ev.saturation_capacities() else {
            return Ok(None);
        };
        if self.sampled.is_some() {
            return Ok(None);
        }
        let h = self.linear.simulate(ex, &ClosedLoopOptions::default())?;
        let within = self
            .measured
            .u_names
            .iter()
            .zip(&caps)
            .all(|(u, c)| h.peak(u).is_some_and(|p| p <= UNCLIPPED_MARGIN * c));
        if !within {
            return Ok(None);
        }
        let unit = ev.unit_newtons();
        let run = DeviceRun {
            model: "ideal".into(),
            integrator: "exact_foh".into(),
            steps: h.len(),
            capacity_n: caps.iter().map(|c| Some(c * unit)).collect(),
            yielding: None,
        };
        Ok(Some((h, Some(run))))
    }

    /// The peak story drifts (m, story 1 first) under the ground acceleration `ground` alone
    /// (step `dt`) on the `[yielding]` building, through the loop's devices (ideal actuators
    /// for a linear device), without the rest after the motion. `label` names the run in
    /// errors.
    pub fn yielding_peak_drifts(
        &self,
        dt: f64,
        ground: &[f64],
        label: &str,
    ) -> Result<Vec<f64>, SimError> {
        let ex = Disturbance::ground(dt, ground.to_vec());
        let peaks = match &self.evaluation {
            Some(ev) => ev.peak_drifts(ex, true, label)?,
            None => None,
        };
        peaks.ok_or_else(|| SimError::InvalidOption {
            what: "yielding building",
            detail: "this closed loop has no yielding building".into(),
        })
    }

    /// The run through the devices on the linear building, if the loop has devices.
    fn device_run(&self, ex: Disturbance) -> Result<Option<Histories>, SimError> {
        if let Some((h, _)) = self.unclipped(&ex)? {
            return Ok(Some(h));
        }
        match &self.evaluation {
            Some(ev) if ev.has_devices() => Ok(ev.simulate(ex, false, "run")?.map(|(h, _)| h)),
            _ => Ok(None),
        }
    }

    /// The peak story drifts (m, story 1 first) under the ground acceleration `ground` alone
    /// (step `dt`, no noise, no f): a linear loop records the drifts only (the outputs named
    /// `drift_story<j>`) through the same exact recursion as [`RunLoop::simulate`].
    pub fn peak_drifts(&self, dt: f64, ground: &[f64]) -> Result<Vec<f64>, SimError> {
        let sys = self.linear.system();
        let drift = |name: &String| name.starts_with("drift_story");
        let stepped = |ex: &Disturbance| -> Option<Result<Histories, SimError>> {
            if let Some(s) = &self.sampled {
                return Some(s.simulate(ex, &SampledOptions::default()));
            }
            let nl = self.nonlinear.as_ref()?;
            Some(
                nl.simulate(ex, &NonlinearOptions::default())
                    .map(|r| r.histories),
            )
        };
        let ex = Disturbance::ground(dt, ground.to_vec());
        let device = self.device_run(ex.clone())?.map(Ok);
        let h = match device.or_else(|| stepped(&ex)) {
            Some(h) => {
                let mut h = h?;
                let keep: Vec<usize> = (0..h.names.len()).filter(|&i| drift(&h.names[i])).collect();
                h.signals = keep
                    .iter()
                    .map(|&i| std::mem::take(&mut h.signals[i]))
                    .collect();
                h
            }
            None => {
                let rows: Vec<usize> = (0..sys.output_names.len())
                    .filter(|&i| drift(&sys.output_names[i]))
                    .collect();
                let plan = LsimPlan::new(sys, dt, Hold::Foh, &Recording::OutputIndices(rows))?;
                // The ground acceleration is w channel 0 (ClosedLoop::new); the others are zero.
                let zeros = vec![0.0; ground.len()];
                let w: Vec<&[f64]> = (0..sys.b.ncols())
                    .map(|j| if j == 0 { ground } else { zeros.as_slice() })
                    .collect();
                plan.run(&w, None, Divergence::default(), Kernel::default())?
            }
        };
        Ok(h.peaks())
    }
}

/// A record `x` (step `dt`, from t = 0) at the times `t` of a run: linearly interpolated, as
/// the loops take their inputs between samples (a sampled loop's finer steps), and 0 after
/// the record's end (the free vibration an evaluation run adds after it).
pub fn at_times(x: &[f64], dt: f64, t: &[f64]) -> Vec<f64> {
    if x.len() == t.len() {
        return x.to_vec();
    }
    t.iter()
        .map(|&tk| {
            let s = tk / dt;
            let i = s.floor();
            if i.is_nan() || i < 0.0 || x.is_empty() {
                return 0.0;
            }
            let i = i as usize;
            let th = s - i as f64;
            match (x.get(i), x.get(i + 1)) {
                (Some(a), Some(b)) => a + th * (b - a),
                // the last sample itself (to round-off), then nothing
                (Some(a), None) if th <= 1e-9 => *a,
                _ => 0.0,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::at_times;

    #[test]
    fn a_record_at_finer_and_later_times() {
        let x = [0.0, 1.0, -1.0];
        let t: Vec<f64> = (0..=8).map(|k| 0.25 * k as f64).collect();
        let got = at_times(&x, 0.5, &t);
        let want = [0.0, 0.5, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() <= 1e-15, "{got:?}");
        }
        assert_eq!(at_times(&x, 0.5, &[0.0, 0.5, 1.0]), x.to_vec());
    }
}
