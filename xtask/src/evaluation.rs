//! Runs through real devices and on the yielding building: plumb-sim's `EvaluationLoop`
//! (adaptive error control, DP45 or the Rosenbrock method) with the controller designed on
//! the linear model, its devices (capacity, first-order or hydraulic actuators, MR dampers)
//! and, for the excitations on the `[yielding]` building, Bouc-Wen stories (plumb-structure's
//! story-force maps). A yielding run is followed by `free_vibration_s` of rest; its residual
//! drift is the mean drift over the last `residual_window_s` (plumb-sim's `residual_drift`).

use faer::Mat;
use plumb_lti::{DigitalController, StateSpace};
use plumb_sim::{
    inter_story_drift, inter_story_velocity, Device as SimDevice, Disturbance, EvaluationLoop,
    EvaluationOptions, Histories, HystereticStories, SimError,
};
use plumb_structure::{ShearBuilding, StructuralModel};
use serde::{Deserialize, Serialize};

use crate::config::{Device, EvaluationSettings, Experiment, RunKey, Yielding};
use crate::plant::Plant;

/// What a device or yielding run adds to its histories, for summary.json and the figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DeviceRun {
    /// The device model (`ideal`, `first_order`, `hydraulic`,
    /// `hydraulic_linear`, `mr_damper`).
    pub model: String,
    /// The integrator that produced the run (`dopri45`, `rosenbrock`).
    pub integrator: String,
    /// Accepted steps of the integrator.
    pub steps: usize,
    /// Force capacity per actuator (N), None where unlimited.
    pub capacity_n: Vec<Option<f64>>,
    /// Per story (yielding runs): residual drift (m), dissipated hysteretic energy (J) and
    /// the restoring-force history (N, at the run's samples).
    pub yielding: Option<YieldingRun>,
}

/// The yielding stories' results of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct YieldingRun {
    pub residual_drift_m: Vec<f64>,
    pub hysteretic_energy_j: Vec<f64>,
    pub story_force_n: Vec<Vec<f64>>,
}

/// The evaluation loops of one controller: through its devices on the linear building, and
/// on the yielding building (with its devices, or ideal actuators for a linear device).
#[derive(Debug, Clone)]
pub struct Evaluation {
    linear: Option<EvaluationLoop>,
    yielding: Option<(EvaluationLoop, Yielding)>,
    settings: EvaluationSettings,
    unit_newtons: f64,
    /// The plant's measurement names, for the measurements a run records.
    measurement_names: Vec<String>,
}

/// The device channels of `device` (ideal actuators for the linear loop).
fn channels(device: &Device, nu: usize) -> Vec<SimDevice> {
    match device {
        Device::Evaluation(d) => d.devices.clone(),
        _ => vec![SimDevice::ideal(); nu],
    }
}

/// plumb-sim's evaluation loop of `plant` (built on `model`) with `controller` through
/// `devices` in `stories`, and the Bouc-Wen `stories` of `building` when given; with the
/// digital controller `digital` instead, sampled by the loop at its sample instants.
#[allow(clippy::too_many_arguments)]
fn build(
    model: &StructuralModel,
    plant: &Plant,
    controller: Option<&StateSpace>,
    digital: Option<&DigitalController>,
    devices: Vec<SimDevice>,
    stories: &[usize],
    unit_newtons: f64,
    control_unit: &str,
    yielding: Option<(&ShearBuilding, &Yielding)>,
) -> Result<EvaluationLoop, SimError> {
    let physical = model
        .physical_outputs()
        .map_err(|e| SimError::InvalidOption {
            what: "physical outputs",
            detail: e.to_string(),
        })?;
    let n = model.nfloors();
    let lp = match digital {
        Some(k) => {
            EvaluationLoop::digital(&plant.sys, plant.nmeas, plant.ncon, &physical, k, devices)?
        }
        None => EvaluationLoop::new(
            &plant.sys,
            plant.nmeas,
            plant.ncon,
            &physical,
            controller,
            devices,
        )?,
    };
    let mut lp = lp
        .with_unit_newtons(unit_newtons)?
        .with_kinematics(
            inter_story_drift(n, stories)?,
            inter_story_velocity(n, stories)?,
        )?
        .with_control_unit(control_unit)
        .with_state_names(model.names.states.clone())?;
    let (rates, rate_names) = model.drift_rates();
    lp = lp.with_rates(rates, rate_names, crate::history::DRIFT_RATE_UNIT)?;
    if let Some((building, y)) = yielding {
        let maps = building
            .story_force_maps(model)
            .map_err(|e| SimError::InvalidOption {
                what: "yielding stories",
                detail: e.to_string(),
            })?;
        // A state-feedback design measures x itself: the story forces do not enter y directly.
        let measurement_input = if plant.nmeas == model.nsensors() {
            maps.sensors
        } else {
            Mat::zeros(plant.nmeas, n)
        };
        lp = lp.with_stories(HystereticStories {
            stories: y.stories.clone(),
            drift: maps.drift,
            state_input: maps.state,
            measurement_input,
            physical_input: maps.physical,
        })?;
    }
    Ok(lp)
}

impl Evaluation {
    /// The loops of a controller on `model` through `device` (the digital controller
    /// `digital` sampled by them when given): `None` when its runs are all linear (a linear
    /// device and no yielding building).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        exp: &Experiment,
        model: &StructuralModel,
        plant: &Plant,
        controller: Option<&StateSpace>,
        digital: Option<&DigitalController>,
        device: &Device,
        control_unit: &str,
        yielding_building: Option<&ShearBuilding>,
    ) -> Result<Option<Self>, SimError> {
        let stories = &exp.actuator_stories;
        let unit = exp.actuators.unit_newtons;
        let linear = match device {
            Device::Evaluation(d) => Some(build(
                model,
                plant,
                controller,
                digital,
                d.devices.clone(),
                &d.stories,
                d.unit_newtons,
                control_unit,
                None,
            )?),
            _ => None,
        };
        let yielding = match (&exp.yielding, yielding_building) {
            (Some(y), Some(b)) => Some((
                build(
                    model,
                    plant,
                    controller,
                    digital,
                    channels(device, plant.ncon),
                    stories,
                    unit,
                    control_unit,
                    Some((b, y)),
                )?,
                y.clone(),
            )),
            _ => None,
        };
        if linear.is_none() && yielding.is_none() {
            return Ok(None);
        }
        Ok(Some(Self {
            linear,
            yielding,
            settings: exp.evaluation.clone(),
            measurement_names: plant.measurement_names().to_vec(),
            unit_newtons: match device {
                Device::Evaluation(d) => d.unit_newtons,
                _ => unit,
            },
        }))
    }

    /// Whether the runs on the linear building go through the devices.
    pub fn has_devices(&self) -> bool {
        self.linear.is_some()
    }

    /// The capacities (control units, one per channel) when every device on the linear
    /// building is an ideal actuator that only clips its command (saturation), else None: a
    /// run whose commands stay within them is the linear loop's run.
    pub fn saturation_capacities(&self) -> Option<Vec<f64>> {
        self.linear
            .as_ref()?
            .devices()
            .iter()
            .map(|d| match d {
                SimDevice::Actuator {
                    model: plumb_sim::ActuatorModel::Ideal,
                    capacity: Some(c),
                } => Some(*c),
                _ => None,
            })
            .collect()
    }

    /// The newtons per control unit of the devices.
    pub fn unit_newtons(&self) -> f64 {
        self.unit_newtons
    }

    fn options(&self, label: &str) -> EvaluationOptions {
        let mut opts = EvaluationOptions::default()
            .with_label(label)
            .with_rtol(self.settings.rtol)
            .with_atol(self.settings.atol)
            .with_integrator(self.settings.integrator);
        opts.integration.max_steps = self.settings.max_steps;
        opts
    }

    /// Simulates under `ex` on the yielding building (`yielding`) or through the devices on
    /// the linear one; `None` when this loop does not apply (a linear run).
    pub fn simulate(
        &self,
        ex: Disturbance,
        yielding: bool,
        label: &str,
    ) -> Result<Option<(Histories, DeviceRun)>, SimError> {
        self.simulate_with(ex, yielding, label, true)
    }

    /// Whether the loop runs on the yielding building.
    pub fn has_yielding(&self) -> bool {
        self.yielding.is_some()
    }

    /// The peak of every story drift (m, story 1 first) under `ex` on the yielding building
    /// (`yielding`) or through the devices on the linear one, without the rest after the
    /// motion (the peaks of an incremental dynamic analysis); `None` when this loop does not
    /// apply.
    pub fn peak_drifts(
        &self,
        ex: Disturbance,
        yielding: bool,
        label: &str,
    ) -> Result<Option<Vec<f64>>, SimError> {
        let Some((mut h, _)) = self.simulate_with(ex, yielding, label, false)? else {
            return Ok(None);
        };
        let keep: Vec<usize> = (0..h.names.len())
            .filter(|&i| h.names[i].starts_with("drift_story"))
            .collect();
        h.signals = keep
            .iter()
            .map(|&i| std::mem::take(&mut h.signals[i]))
            .collect();
        h.names = keep.iter().map(|&i| h.names[i].clone()).collect();
        h.units = keep.iter().map(|&i| h.units[i].clone()).collect();
        Ok(Some(h.peaks()))
    }

    fn simulate_with(
        &self,
        ex: Disturbance,
        yielding: bool,
        label: &str,
        rest: bool,
    ) -> Result<Option<(Histories, DeviceRun)>, SimError> {
        let (lp, y) = match (yielding, &self.yielding, &self.linear) {
            (true, Some((lp, y)), _) => (lp, Some(y)),
            (false, _, Some(lp)) => (lp, None),
            _ => return Ok(None),
        };
        let ex = match y {
            Some(y) if rest => ex.with_free_vibration(y.free_vibration_s)?,
            _ => ex,
        };
        // A run on the yielding building records y with the stories' force deficit (and the
        // devices' actual forces; plumb-sim's `record_measurements`): the last signals, named
        // `y_<measurement>`. On the linear building y follows from the recorded state and the
        // applied forces ([`crate::closed_loop::RunLoop::measurements`]).
        let record = rest && y.is_some();
        let mut run = lp.simulate(&ex, &self.options(label).with_record_measurements(record))?;
        if record {
            let h = &mut run.histories;
            let first = h.names.len() - self.measurement_names.len();
            for (name, m) in h.names[first..].iter_mut().zip(&self.measurement_names) {
                *name = measured_name(m);
            }
        }
        let yielding = match y {
            None => None,
            Some(y) => {
                let ns = run.hysteretic_energy.len();
                let drifts: Vec<String> = (1..=ns).map(|j| format!("drift_story{j}")).collect();
                let story_force_n = (1..=ns)
                    .map(|j| {
                        run.histories
                            .signal(&format!("shear_story{j}"))
                            .map(<[f64]>::to_vec)
                    })
                    .collect::<Result<_, _>>()?;
                Some(YieldingRun {
                    residual_drift_m: run.residual_drift(&drifts, y.residual_window_s)?,
                    hysteretic_energy_j: run.hysteretic_energy.clone(),
                    story_force_n,
                })
            }
        };
        let model = lp.devices().first().map_or("ideal", SimDevice::name);
        let dev = DeviceRun {
            model: model.to_owned(),
            integrator: run.integrator.name().to_owned(),
            steps: run.stats.accepted,
            capacity_n: run.capacities_n.clone(),
            yielding,
        };
        Ok(Some((run.histories, dev)))
    }
}

/// The name of measurement `m` in a run's histories and history file.
pub fn measured_name(m: &str) -> String {
    format!("y_{m}")
}

/// Whether run `key` is on the yielding building.
pub fn on_yielding(exp: &Experiment, key: RunKey) -> bool {
    exp.yielding
        .as_ref()
        .is_some_and(|y| y.excitations[key.excitation])
}

/// summary.json's device fields of a run: `actuator_capacity_N` (per story, null without an
/// actuator; the whole field null when no capacity limits the run), `actuator_model`,
/// `building`, `integrator`, `residual_drift_m` and `hysteretic_energy_J` (per story; null
/// for runs on the linear building).
pub struct SummaryFields {
    pub actuator_capacity_n: Option<Vec<Option<f64>>>,
    pub actuator_model: String,
    pub building: String,
    pub integrator: String,
    pub residual_drift_m: Option<Vec<f64>>,
    pub hysteretic_energy_j: Option<Vec<f64>>,
}

impl SummaryFields {
    pub fn of(exp: &Experiment, dev: Option<&DeviceRun>) -> Self {
        let Some(d) = dev else {
            return Self {
                actuator_capacity_n: None,
                actuator_model: "ideal".into(),
                building: "linear".into(),
                integrator: "exact_foh".into(),
                residual_drift_m: None,
                hysteretic_energy_j: None,
            };
        };
        let per_story = (1..=exp.structure.nfloors())
            .map(|s| {
                exp.actuator_stories
                    .iter()
                    .position(|&a| a == s)
                    .and_then(|j| d.capacity_n.get(j).copied().flatten())
            })
            .collect();
        Self {
            actuator_capacity_n: d
                .capacity_n
                .iter()
                .any(Option::is_some)
                .then_some(per_story),
            actuator_model: d.model.clone(),
            building: if d.yielding.is_some() {
                "yielding"
            } else {
                "linear"
            }
            .into(),
            integrator: d.integrator.clone(),
            residual_drift_m: d.yielding.as_ref().map(|y| y.residual_drift_m.clone()),
            hysteretic_energy_j: d.yielding.as_ref().map(|y| y.hysteretic_energy_j.clone()),
        }
    }
}
