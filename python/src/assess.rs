//! The evaluation of designs (plumb-assess): the ASCE benchmark criteria, percentiles, IDA
//! scaling and the lognormal fragility fits; and the controller fragility check of an
//! experiment file (the application's `units::prepare`, whose fragility pass
//! `xtask::perturbed::assess` runs plumb-assess's `fragility_check::check_all_on` and
//! `perturbed::on_building` on the experiment's designs).
//!
//! Results with summary.json's field names cross as JSON text (serde, the same
//! serialisation as summary.json) and the Python layer turns them into dicts.

use std::path::PathBuf;

use numpy::PyReadonlyArray2;
use plumb_assess::criteria::{self, Building, Counts, Histories, RunMeasures};
use plumb_assess::fragility::{self, Fit, Stripe};
use plumb_assess::ida::{self, IntensityMeasure};
use plumb_assess::AssessError;
use plumb_excitation::Record;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{channels, scalar};
use crate::errors::{raise, structure_class};

fn assess_err(e: AssessError, what: &str) -> PyErr {
    let class = match &e {
        AssessError::Structure(s) => structure_class(s),
        _ => "InvalidOptionError",
    };
    raise(class, format!("{what}: {e}"))
}

fn json<T: serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| raise("NumericalError", format!("as JSON: {e}")))
}

/// A list of positive finite values (masses, heights), named in the error.
fn positive(name: &str, v: &[f64]) -> PyResult<()> {
    match v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
        Some(i) => Err(raise(
            if v[i].is_finite() {
                "InvalidOptionError"
            } else {
                "NonFiniteError"
            },
            format!("{name}[{i}] = {} must be positive and finite", v[i]),
        )),
        None => Ok(()),
    }
}

/// Rows of a 2-D array with `rows` rows of `samples` samples each, named in the error.
fn signals(
    name: &str,
    a: &PyReadonlyArray2<'_, f64>,
    rows: usize,
    samples: Option<usize>,
) -> PyResult<Vec<Vec<f64>>> {
    let v = channels(name, a)?;
    if v.len() != rows {
        return Err(raise(
            "DimensionError",
            format!(
                "{name} must have {rows} rows (one per story or floor), found {}",
                v.len()
            ),
        ));
    }
    if let (Some(s), Some(r)) = (samples, v.first()) {
        if r.len() != s {
            return Err(raise(
                "DimensionError",
                format!("{name} must have {s} samples (as drift), found {}", r.len()),
            ));
        }
    }
    Ok(v)
}

/// `benchmark_measures(masses_kg, heights_m, drift, abs_acceleration, force, velocity,
/// actuator_stories)` -> the run's measures as JSON (summary.json `runs[].benchmark`).
#[pyfunction]
#[pyo3(signature = (masses_kg, heights_m, drift, abs_acceleration, force=None, velocity=None, actuator_stories=Vec::new()))]
#[allow(clippy::too_many_arguments)]
pub fn benchmark_measures<'py>(
    py: Python<'py>,
    masses_kg: Vec<f64>,
    heights_m: Vec<f64>,
    drift: PyReadonlyArray2<'py, f64>,
    abs_acceleration: PyReadonlyArray2<'py, f64>,
    force: Option<PyReadonlyArray2<'py, f64>>,
    velocity: Option<PyReadonlyArray2<'py, f64>>,
    actuator_stories: Vec<usize>,
) -> PyResult<String> {
    let n = masses_kg.len();
    if n == 0 {
        return Err(raise(
            "DimensionError",
            "masses_kg is empty (one mass per floor)",
        ));
    }
    positive("masses_kg", &masses_kg)?;
    positive("heights_m", &heights_m)?;
    if heights_m.len() != n {
        return Err(raise(
            "DimensionError",
            format!(
                "heights_m must have one entry per floor ({n} masses), found {}",
                heights_m.len()
            ),
        ));
    }
    let drift = signals("drift", &drift, n, None)?;
    let len = drift.first().map(Vec::len);
    let acc = signals("abs_acceleration", &abs_acceleration, n, len)?;
    let force = force
        .as_ref()
        .map(|f| signals("force", f, n, len))
        .transpose()?
        .unwrap_or_default();
    let velocity = velocity
        .as_ref()
        .map(|v| signals("velocity", v, n, len))
        .transpose()?
        .unwrap_or_default();
    if !actuator_stories.is_empty() && (force.is_empty() || velocity.is_empty()) {
        return Err(raise(
            "DimensionError",
            "actuator_stories needs the force and velocity histories",
        ));
    }
    let m = py
        .detach(|| {
            criteria::measures(
                &Building {
                    masses_kg: &masses_kg,
                    heights_m: &heights_m,
                },
                &Histories {
                    drift_m: &drift,
                    abs_acceleration_mps2: &acc,
                    force_n: &force,
                    // the floors' velocities relative to the ground: their differences are
                    // the drift rates (no input on the displacement rows)
                    drift_rate_mps: &criteria::velocity_differences(&velocity),
                },
                &actuator_stories,
            )
        })
        .map_err(|e| assess_err(e, "benchmark_measures"))?;
    json(&m)
}

fn measures_from(name: &str, s: &str) -> PyResult<RunMeasures> {
    serde_json::from_str(s).map_err(|e| {
        raise(
            "InvalidOptionError",
            format!("{name} is not a run's benchmark measures: {e}"),
        )
    })
}

/// `benchmark_ratios(measures, uncontrolled, baseline)` -> the measures (JSON) with
/// `vs_uncontrolled` attached.
#[pyfunction]
pub fn benchmark_ratios(measures: &str, uncontrolled: &str, baseline: &str) -> PyResult<String> {
    let mut m = measures_from("measures", measures)?;
    let base = measures_from("uncontrolled", uncontrolled)?;
    m.vs_uncontrolled = Some(criteria::ratios(&m, &base, baseline));
    json(&m)
}

/// `controller_criteria(controller, runs, devices, sensors, controller_order)` -> the
/// controller's criteria (JSON, summary.json `criteria[]`).
#[pyfunction]
pub fn controller_criteria(
    py: Python<'_>,
    controller: &str,
    runs: Vec<String>,
    devices: usize,
    sensors: usize,
    controller_order: usize,
) -> PyResult<String> {
    let runs: Vec<RunMeasures> = runs
        .iter()
        .enumerate()
        .map(|(i, r)| measures_from(&format!("runs[{i}]"), r))
        .collect::<PyResult<_>>()?;
    let c = py.detach(|| {
        criteria::controller_criteria(
            controller,
            &runs,
            Counts {
                devices,
                sensors,
                controller_order,
            },
        )
    });
    json(&c)
}

/// `percentiles(values)` -> (p5, p50, p95, max), None for no values.
#[pyfunction]
pub fn percentiles(py: Python<'_>, values: Vec<f64>) -> PyResult<Option<(f64, f64, f64, f64)>> {
    if let Some(i) = values.iter().position(|x| !x.is_finite()) {
        return Err(raise(
            "NonFiniteError",
            format!("values[{i}] = {} is not finite", values[i]),
        ));
    }
    Ok(py
        .detach(|| plumb_assess::percentiles(values))
        .map(|p| (p.p5, p.p50, p.p95, p.max)))
}

/// `fractile_with_collapse(values, p)`: None entries are collapses.
#[pyfunction]
pub fn fractile_with_collapse(
    py: Python<'_>,
    values: Vec<Option<f64>>,
    p: f64,
) -> PyResult<Option<f64>> {
    let p = scalar("p", p, false)?;
    if !(0.0..=100.0).contains(&p) {
        return Err(raise(
            "InvalidOptionError",
            format!("p = {p} must be within 0 and 100"),
        ));
    }
    if let Some(i) = values
        .iter()
        .position(|x| x.is_some_and(|x| !x.is_finite()))
    {
        return Err(raise(
            "NonFiniteError",
            format!("values[{i}] is not finite (a collapse is None)"),
        ));
    }
    Ok(py.detach(|| plumb_assess::stats::fractile_with_collapse(&values, p)))
}

fn fit_dict<'py>(py: Python<'py>, f: Fit) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match f {
        Fit::Lognormal {
            median,
            beta,
            log_likelihood,
        } => {
            d.set_item("median", median)?;
            d.set_item("beta", beta)?;
            d.set_item("log_likelihood", log_likelihood)?;
        }
        Fit::None(why) => d.set_item("none", why)?,
    }
    Ok(d)
}

/// `fragility_fit(intensities, analyses, exceedances, unit)` -> dict(median, beta,
/// log_likelihood) or dict(none = why) (Baker 2015's maximum likelihood on counts).
#[pyfunction]
#[pyo3(signature = (intensities, analyses, exceedances, unit="g"))]
pub fn fragility_fit<'py>(
    py: Python<'py>,
    intensities: Vec<f64>,
    analyses: Vec<usize>,
    exceedances: Vec<usize>,
    unit: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let n = intensities.len();
    if analyses.len() != n || exceedances.len() != n {
        return Err(raise(
            "DimensionError",
            format!(
                "intensities, analyses and exceedances must have the same length, found {n}, {} and {}",
                analyses.len(),
                exceedances.len()
            ),
        ));
    }
    positive("intensities", &intensities)?;
    if let Some(j) = (0..n).find(|&j| exceedances[j] > analyses[j]) {
        return Err(raise(
            "InvalidOptionError",
            format!(
                "exceedances[{j}] = {} is more than analyses[{j}] = {}",
                exceedances[j], analyses[j]
            ),
        ));
    }
    let stripes: Vec<Stripe> = (0..n)
        .map(|j| Stripe {
            intensity: intensities[j],
            analyses: analyses[j],
            exceedances: exceedances[j],
        })
        .collect();
    let f = py.detach(|| fragility::fit(&stripes, unit));
    fit_dict(py, f)
}

/// `fit_capacities(capacities)` -> dict(median, beta, log_likelihood) or dict(none = why).
#[pyfunction]
pub fn fit_capacities<'py>(py: Python<'py>, capacities: Vec<f64>) -> PyResult<Bound<'py, PyDict>> {
    let f = py.detach(|| fragility::fit_capacities(&capacities));
    fit_dict(py, f)
}

/// `intensity_g(dt, accel_mps2, period_s=None, damping_ratio=0.05)`: the PGA (no period) or
/// Sa(T, zeta) of a record, in g.
#[pyfunction]
#[pyo3(signature = (dt, accel_mps2, period_s=None, damping_ratio=0.05))]
pub fn intensity_g(
    py: Python<'_>,
    dt: f64,
    accel_mps2: Vec<f64>,
    period_s: Option<f64>,
    damping_ratio: f64,
) -> PyResult<f64> {
    let r =
        Record::new("record", dt, accel_mps2).map_err(|e| raise("RecordError", e.to_string()))?;
    let measure = match period_s {
        None => IntensityMeasure::Pga,
        Some(t) => IntensityMeasure::Sa {
            period_s: scalar("period_s", t, true)?,
            damping_ratio: scalar("damping_ratio", damping_ratio, false)?,
        },
    };
    py.detach(|| ida::intensity_g(&measure, &r))
        .map_err(|e| assess_err(e, "intensity_g"))
}

/// `scaled_drift_ratios(r0, im, intensities)`: r0 x / im at each intensity x.
#[pyfunction]
pub fn scaled_drift_ratios(
    py: Python<'_>,
    r0: f64,
    im: f64,
    intensities: Vec<f64>,
) -> PyResult<Vec<f64>> {
    let (r0, im) = (scalar("r0", r0, false)?, scalar("im", im, true)?);
    if let Some(i) = intensities.iter().position(|x| !x.is_finite()) {
        return Err(raise(
            "NonFiniteError",
            format!("intensities[{i}] = {} is not finite", intensities[i]),
        ));
    }
    Ok(py.detach(|| ida::scaled_drift_ratios(r0, im, &intensities)))
}

/// `controller_fragility(path)` -> dict(controller name -> fragility as JSON, or None when the
/// controller has no design) for the experiment file at `path`: its designs and their
/// fragility check (`[controller_fragility]`), without the runs.
#[pyfunction]
pub fn controller_fragility<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let out = py
        .detach(|| -> Result<_, xtask::Error> {
            let exp = xtask::config::load(&path)?;
            if exp.controller_fragility.is_none() {
                return Ok(Err(format!(
                    "{}: the controller fragility check is off ([controller_fragility] buildings = 0; configs/README.md)",
                    path.display()
                )));
            }
            let prep = xtask::units::prepare(&exp, false)?;
            let mut v = Vec::new();
            for (d, a) in prep.designs.iter().zip(&prep.assessed) {
                let name = exp.controllers[d.index].name.clone();
                let text = match (&prep.design_failures[d.index], &a.fragility) {
                    (None, Some(f)) => Some(serde_json::to_string(f).map_err(|e| {
                        xtask::Error::NotAvailable {
                            what: format!("fragility as JSON: {e}"),
                        }
                    })?),
                    _ => None,
                };
                v.push((name, text, prep.design_failures[d.index].clone()));
            }
            Ok(Ok(v))
        })
        .map_err(|e| {
            let class = match &e {
                xtask::Error::Config(_) => "ConfigError",
                xtask::Error::InfeasibleGamma { .. } => "InfeasibleError",
                _ => "ExperimentError",
            };
            raise(class, e.to_string())
        })?
        .map_err(|why| raise("ConfigError", why))?;
    let d = PyDict::new(py);
    for (name, text, failure) in out {
        let entry = PyDict::new(py);
        entry.set_item("fragility_json", text)?;
        entry.set_item("design_failure", failure)?;
        d.set_item(name, entry)?;
    }
    Ok(d)
}
