//! The controller fragility check of a general building: every digital controller, designed
//! on the nominal building, closed with seeded buildings whose stiffness and mass matrices are
//! scaled by one factor each (plumb-structure `Building::scaled`, the damping matrix kept;
//! a frame or a user's K has no story partition to perturb story by story). plumb-assess's
//! `check_all` gives the stability rate, the percentiles of the largest peak drift ratio and
//! the smallest destabilising perturbation found (the four vertices of the box, random points
//! and the unstable samples, bisected on the box size).
//!
//! Stability is the sampled loop's on the full building (spectral radius below 1, plumb-lti
//! `SampledClosedLoop`), the test the nominal design reports. The peak drift ratio of a stable
//! building is its linear run of the spread's case with the digital controller, forces held
//! and clipped at the capacity, as the cases run, in the linear loop ([`run_on`] without the
//! frame's hinges).

use plumb_assess::fragility_check::{check_all, FragilityCheck, FragilityResult, Outcome};
use plumb_assess::Parallelism;
use plumb_lti::SampledClosedLoop;
use plumb_structure::{Building, StructuralModel};

use super::config::GeneralExperiment;
use super::design::{sampled_loop, Law};
use super::evaluate::run_on;
use super::DesignOutcome;
use crate::Error;

/// One controller's check, and its peak drift ratio on the nominal building.
#[derive(Debug, Clone)]
pub struct ControllerFragility {
    pub result: FragilityResult,
    /// The largest peak drift ratio of the spread's case on the nominal building (None when
    /// its loop is unstable).
    pub nominal_max_peak_drift_ratio: Option<f64>,
}

/// A perturbed building and its model with the devices in `unit_n` (one per law unit).
struct Perturbed {
    building: Building,
    /// The models per distinct control unit (most experiments have one or two).
    models: Vec<(f64, StructuralModel)>,
}

/// A sampled loop that could not be built or judged (as the shear building's check reports
/// its eigenvalue failures).
fn failed(what: String) -> impl Fn(&dyn std::fmt::Display) -> Error {
    move |e| Error::NotAvailable {
        what: format!("{what}: {e}"),
    }
}

/// The check of every designed controller (None for `none` and failed designs, and all None
/// without `[controller_fragility]`).
pub fn assess(
    exp: &GeneralExperiment,
    designs: &[DesignOutcome],
) -> Result<Vec<Option<ControllerFragility>>, Error> {
    let Some(spec) = &exp.fragility else {
        return Ok(vec![None; designs.len()]);
    };
    let laws: Vec<(usize, &Law)> = designs
        .iter()
        .enumerate()
        .filter_map(|(i, d)| d.law.as_ref().map(|l| (i, l)))
        .collect();
    if laws.is_empty() {
        return Ok(vec![None; designs.len()]);
    }
    let mut units: Vec<f64> = laws.iter().map(|(_, l)| l.unit_n).collect();
    units.sort_by(f64::total_cmp);
    units.dedup();
    let case = &exp.cases[spec.excitation];
    let model = |k: &[f64], m: &[f64]| -> Result<Perturbed, Error> {
        let what = format!("a building with stiffness x {} and mass x {}", k[0], m[0]);
        let building = exp
            .building
            .scaled(m[0], k[0], 1.0)
            .map_err(|source| Error::Structure {
                context: what.clone(),
                source,
            })?;
        let models = units
            .iter()
            .map(|&u| {
                building
                    .model(&exp.actuators(u), &exp.sensors(1.0))
                    .map(|m| (u, m))
                    .map_err(|source| Error::Structure {
                        context: what.clone(),
                        source,
                    })
            })
            .collect::<Result<_, _>>()?;
        Ok(Perturbed { building, models })
    };
    let sampled = |j: usize, p: &Perturbed| -> Result<SampledClosedLoop, Error> {
        let law = laws[j].1;
        let full = &p
            .models
            .iter()
            .find(|(u, _)| *u == law.unit_n)
            .expect("a model per unit")
            .1;
        sampled_loop(full, law).map_err(|e| {
            failed(format!(
                "controller `{}` on a perturbed building",
                exp.controllers[laws[j].0].name
            ))(&e)
        })
    };
    let stable = |j: usize, p: &Perturbed| -> Result<bool, Error> {
        sampled(j, p)?.is_stable().map_err(|e| {
            failed(format!(
                "controller `{}` on a perturbed building",
                exp.controllers[laws[j].0].name
            ))(&e)
        })
    };
    let outcome = |j: usize, p: &Perturbed| -> Result<Outcome, Error> {
        if !stable(j, p)? {
            return Ok(Outcome::Unstable);
        }
        let name = format!("{}__fragility", exp.controllers[laws[j].0].name);
        Ok(
            match run_on(exp, &p.building, None, Some(laws[j].1), case, &name) {
                Ok(d) => Outcome::Stable(d.peak_drift_ratio.iter().copied().fold(0.0, f64::max)),
                // the run failed on a building whose sampled loop is stable (diverged)
                Err(_) => Outcome::Diverged,
            },
        )
    };
    let check = FragilityCheck {
        stories: 1,
        stiffness: spec.stiffness,
        mass: spec.mass,
        sampler: &spec.sampler,
        buildings: spec.buildings,
        random_points: spec.random_points,
        max_vertices: spec.max_vertices,
        bisection_steps: spec.bisection_steps,
        parallelism: Parallelism::Auto,
    };
    let results = check_all(&check, laws.len(), model, outcome, stable)?;
    let nominal = model(&[1.0], &[1.0])?;
    let mut out = vec![None; designs.len()];
    for (j, r) in results.into_iter().enumerate() {
        let nominal_max_peak_drift_ratio = match outcome(j, &nominal)? {
            Outcome::Stable(x) => Some(x),
            _ => None,
        };
        out[laws[j].0] = Some(ControllerFragility {
            result: r,
            nominal_max_peak_drift_ratio,
        });
    }
    Ok(out)
}
