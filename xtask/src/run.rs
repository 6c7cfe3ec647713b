//! One run: a closed loop simulated under one excitation, its histories (named, with the
//! units plumb-sim gives them) and its metrics.

use plumb_sim::Histories;
use plumb_structure::metrics::{drift_check_with, DriftProcedure};

use crate::closed_loop::RunLoop;
use crate::config::{Experiment, Quantity, RunKey};
use crate::evaluation::{self, DeviceRun, SummaryFields};
use crate::excite::Signals;
pub use crate::history::{NamedSignal, QuantityHistory, RunHistory};
use crate::summary::{DriftCheckRow, RunFailure, RunSummary};
use crate::Error;

/// A simulated run with its summary.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RunResult {
    pub key: RunKey,
    pub history: RunHistory,
    pub summary: RunSummary,
    /// What a device or yielding run adds (None for a linear run).
    #[serde(default)]
    pub devices: Option<DeviceRun>,
}

/// The name of a run in messages: `controller@excitation`.
pub fn run_name(exp: &Experiment, key: RunKey) -> String {
    format!(
        "{}@{}",
        exp.controllers[key.controller].name, exp.excitations[key.excitation].name
    )
}

fn missing(run: &str, name: &str) -> Error {
    Error::NotAvailable {
        what: format!("run `{run}`: the simulation has no output `{name}`"),
    }
}

/// Moves the named signal out of a simulation's histories; returns it and its unit.
fn take(h: &mut Histories, name: &str, run: &str) -> Result<(Vec<f64>, String), Error> {
    let i = h.index(name).ok_or_else(|| missing(run, name))?;
    Ok((std::mem::take(&mut h.signals[i]), h.units[i].clone()))
}

/// Moves one physical quantity out of a simulation's histories, looked up by
/// plumb-structure's names of the physical outputs (`disp_floor<i>`, `acc_abs_floor<i>`,
/// `drift_story<j>`, `force_<control>`; forces per story, zero in the stories without an
/// actuator). For the coupled error, see [`coupled_error`].
pub fn take_quantity(
    exp: &Experiment,
    h: &mut Histories,
    q: Quantity,
    run: &str,
) -> Result<QuantityHistory, Error> {
    let n = exp.structure.nfloors();
    let mut out = QuantityHistory {
        quantity: q,
        unit: String::new(),
        names: Vec::with_capacity(n),
        values: Vec::with_capacity(n),
    };
    let prefix = match q {
        Quantity::Displacement => "disp_floor",
        Quantity::Drift => "drift_story",
        Quantity::Acceleration => "acc_abs_floor",
        Quantity::Force => "force_story",
        Quantity::CoupledError => {
            let disp = take_quantity(exp, h, Quantity::Displacement, run)?;
            return coupled_error(exp, &disp, run);
        }
    };
    for i in 1..=n {
        let source = if q == Quantity::Force {
            match exp.actuator_stories.iter().position(|&a| a == i) {
                Some(j) => format!("force_{}", exp.actuators.names[j]),
                None => {
                    out.names.push(format!("{prefix}{i}"));
                    out.values.push(vec![0.0; h.len()]);
                    continue;
                }
            }
        } else {
            format!("{prefix}{i}")
        };
        let (v, unit) = take(h, &source, run)?;
        out.unit = unit;
        out.names.push(format!("{prefix}{i}"));
        out.values.push(v);
    }
    Ok(out)
}

/// The coupled error (I + alpha T) q of the displacements (plumb-sync), in their unit.
pub fn coupled_error(
    exp: &Experiment,
    disp: &QuantityHistory,
    run: &str,
) -> Result<QuantityHistory, Error> {
    let values =
        plumb_sync::coupled_error_history(&disp.values, &exp.regulated.alpha).map_err(|e| {
            Error::NonFinite {
                what: format!("run `{run}` coupled error"),
                detail: e.to_string(),
            }
        })?;
    Ok(QuantityHistory {
        quantity: Quantity::CoupledError,
        unit: disp.unit.clone(),
        names: (1..=values.len())
            .map(|j| format!("coupled_error_story{j}"))
            .collect(),
        values,
    })
}

/// Every quantity of a simulation, in the order of [`Quantity::ALL`], with the floor
/// velocities, the story drift rates and the controls u.
pub fn history(exp: &Experiment, mut h: Histories, run: &str) -> Result<RunHistory, Error> {
    let disp = take_quantity(exp, &mut h, Quantity::Displacement, run)?;
    let drift = take_quantity(exp, &mut h, Quantity::Drift, run)?;
    let acc = take_quantity(exp, &mut h, Quantity::Acceleration, run)?;
    let force = take_quantity(exp, &mut h, Quantity::Force, run)?;
    let coupled = coupled_error(exp, &disp, run)?;
    let velocity = (1..=exp.structure.nfloors())
        .map(|i| take(&mut h, &format!("vel_floor{i}"), run).map(|(v, _)| v))
        .collect::<Result<_, _>>()?;
    let drift_rate = (1..=exp.structure.nfloors())
        .map(|j| take(&mut h, &format!("drift_rate_story{j}"), run).map(|(v, _)| v))
        .collect::<Result<_, _>>()?;
    let mut controls = Vec::with_capacity(exp.actuator_stories.len());
    for (name, story) in exp.actuators.names.iter().zip(&exp.actuator_stories) {
        let (values, unit) = take(&mut h, name, run)?;
        controls.push(NamedSignal {
            name: format!("u_story{story}"),
            unit,
            values,
        });
    }
    Ok(RunHistory {
        t: std::mem::take(&mut h.t),
        quantities: vec![disp, drift, acc, force, coupled],
        velocity,
        drift_rate,
        ground: Vec::new(),
        controls,
        measurements: Vec::new(),
    })
}

fn metric_err(run: &str) -> impl Fn(plumb_structure::StructureError) -> Error + '_ {
    move |e| Error::NonFinite {
        what: format!("run `{run}` histories"),
        detail: e.to_string(),
    }
}

/// Peak absolute value of each signal (plumb-structure's `metrics::peaks`).
pub fn peaks(q: &QuantityHistory, run: &str) -> Result<Vec<f64>, Error> {
    plumb_structure::metrics::peaks(&q.values, "closed-loop history").map_err(metric_err(run))
}

/// The largest peak of any floor (story).
pub fn max_peak(q: &QuantityHistory, run: &str) -> Result<f64, Error> {
    Ok(peaks(q, run)?.into_iter().fold(0.0_f64, f64::max))
}

/// Simulates run `key` with its closed loop `lp` under `sig`. A simulation that diverges or
/// fails to integrate is a run of that status ([`RunResult::failed`]), not an error: the
/// study goes on without it.
pub fn run(exp: &Experiment, lp: &RunLoop, key: RunKey, sig: &Signals) -> Result<RunResult, Error> {
    let name = run_name(exp, key);
    let yielding = evaluation::on_yielding(exp, key);
    let (h, devices) = match lp.simulate_run(sig, yielding, &name) {
        Ok(x) => x,
        Err(e) => return Ok(RunResult::failed(exp, key, &RunFailure::from_sim(&e))),
    };
    let measurements = match lp.measurements(&h, sig) {
        Ok(m) => m,
        Err(e) => {
            let mut f = RunFailure::from_sim(&e);
            f.message = format!("run `{name}`: measurements: {}", f.message);
            return Ok(RunResult::failed(exp, key, &f));
        }
    };
    let mut history = history(exp, h, &name)?;
    history.ground = crate::closed_loop::at_times(&sig.ground, sig.dt, &history.t);
    history.measurements = measurements;
    let summary = summarise(exp, key, &history, &name, devices.as_ref())?;
    Ok(RunResult {
        key,
        history,
        summary,
        devices,
    })
}

impl RunResult {
    /// A run that did not finish: its status and where and why in the summary, no histories.
    pub fn failed(exp: &Experiment, key: RunKey, f: &RunFailure) -> Self {
        Self {
            key,
            history: RunHistory {
                t: Vec::new(),
                quantities: Quantity::ALL
                    .iter()
                    .map(|&quantity| QuantityHistory {
                        quantity,
                        unit: String::new(),
                        names: Vec::new(),
                        values: Vec::new(),
                    })
                    .collect(),
                velocity: Vec::new(),
                drift_rate: Vec::new(),
                ground: Vec::new(),
                controls: Vec::new(),
                measurements: Vec::new(),
            },
            summary: RunSummary::failed(
                &exp.controllers[key.controller].name,
                &exp.excitations[key.excitation].name,
                f,
            ),
            devices: None,
        }
    }

    pub fn is_ok(&self) -> bool {
        self.summary.is_ok()
    }
}

/// The drift-check procedure of run `key`: `[drift_check].procedure`, or by its building (a
/// nonlinear response history on the yielding building, a linear one otherwise).
pub fn drift_procedure(exp: &Experiment, key: RunKey) -> DriftProcedure {
    exp.drift_procedure
        .unwrap_or(if evaluation::on_yielding(exp, key) {
            DriftProcedure::NonlinearResponseHistory
        } else {
            DriftProcedure::LinearResponseHistory
        })
}

fn summarise(
    exp: &Experiment,
    key: RunKey,
    h: &RunHistory,
    run: &str,
    devices: Option<&DeviceRun>,
) -> Result<RunSummary, Error> {
    let dev = SummaryFields::of(exp, devices);
    let controller = &exp.controllers[key.controller].name;
    let excitation = &exp.excitations[key.excitation].name;
    let peak_drift = peaks(h.get(Quantity::Drift), run)?;
    let procedure = drift_procedure(exp, key);
    let checks = drift_check_with(
        &peak_drift,
        &exp.structure.heights_m,
        &exp.drift_check.with_procedure(procedure),
    )
    .map_err(|e| Error::NonFinite {
        what: format!("run `{run}` drift check"),
        detail: e.to_string(),
    })?;
    let peak_force = peaks(h.get(Quantity::Force), run)?;
    // Peak force over capacity per story (null without an actuator): the actuators are
    // linear, so a ratio above 1 is a force the device could not deliver.
    let over_capacity = exp.actuators.capacity.as_ref().map(|cap| {
        (1..=exp.structure.nfloors())
            .map(|s| {
                exp.actuator_stories
                    .iter()
                    .position(|&a| a == s)
                    .map(|j| peak_force[s - 1] / cap[j])
            })
            .collect()
    });
    let disp = h.get(Quantity::Displacement);
    let heights = &exp.structure.heights_m;
    let peak_drift_percent = peak_drift
        .iter()
        .zip(heights)
        .map(|(d, h)| 100.0 * d / h)
        .collect();
    let limit_percent = 100.0 * exp.drift_check.limit_ratio;
    Ok(RunSummary {
        controller: controller.clone(),
        excitation: excitation.clone(),
        status: crate::summary::RunStatus::Ok,
        time: None,
        state: None,
        state_value: None,
        message: None,
        peak_displacement_m: peaks(disp, run)?,
        peak_drift_m: peak_drift,
        peak_abs_acceleration_mps2: peaks(h.get(Quantity::Acceleration), run)?,
        peak_force_n: peak_force,
        rms_displacement_m: plumb_structure::metrics::rms(&disp.values, "closed-loop history")
            .map_err(metric_err(run))?,
        peak_coupled_error_m: peaks(h.get(Quantity::CoupledError), run)?,
        peak_force_over_capacity: over_capacity,
        drift_check_procedure: Some(procedure.keyword().into()),
        drift_amplification: Some(exp.drift_check.with_procedure(procedure).amplification()),
        drift_check: checks
            .iter()
            .map(|c| DriftCheckRow {
                story: c.story,
                height_m: exp.structure.heights_m[c.story - 1],
                elastic_drift_m: c.elastic_drift,
                inelastic_drift_m: c.inelastic_drift,
                allowed_m: c.allowed,
                ratio: c.ratio,
                passes: c.passes,
                elastic_drift_percent: 100.0 * c.elastic_drift / heights[c.story - 1],
                inelastic_drift_percent: 100.0 * c.inelastic_drift / heights[c.story - 1],
                allowed_percent: limit_percent,
            })
            .collect(),
        history_file: exp
            .write_csv
            .then(|| format!("histories/{controller}__{excitation}.csv")),
        actuator_capacity_n: dev.actuator_capacity_n,
        actuator_model: dev.actuator_model,
        building: dev.building,
        integrator: dev.integrator,
        residual_drift_m: dev.residual_drift_m,
        hysteretic_energy_j: dev.hysteretic_energy_j,
        peak_drift_percent,
        reduction_percent: None,
        benchmark: Some(crate::criteria::measures(exp, key.controller, h, run)?),
    })
}
