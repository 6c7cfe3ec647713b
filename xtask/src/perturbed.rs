//! Fragility of every controller (issue 13): the closed loop, designed on the nominal building,
//! on seeded perturbed buildings (story stiffness and floor mass factors drawn from
//! `[controller_fragility]`'s box, the nominal damping matrix kept: `ShearBuilding::scaled`),
//! through the Monte Carlo's machinery (plumb-excitation's `ParameterSampler`,
//! [`crate::model::perturbed_building`], [`Designed::run_loop`] and its stability test).
//!
//! - `stability_rate`: the fraction of the sampled buildings whose closed loop is stable;
//! - the spread of the largest peak story drift over the stable buildings under one
//!   excitation's ground motion (no noise, no f; a digital controller's sampled loop that
//!   diverges on a building counts as unstable there);
//!   Commands clipped at a capacity (`saturate`, ideal actuators) are not clipped here: the
//!   spread is the linear loop's (`unclipped`), 200 integrated runs per controller would take
//!   minutes; actuator dynamics and MR dampers are simulated;
//! - `destabilising_perturbation`: the smallest destabilising perturbation found by
//!   [`plumb_assess::fragility_check`] (box vertices, random points and the unstable samples,
//!   then bisection on the box scale); this module supplies the building, the loop, its
//!   stability test and its run.

use rayon::prelude::*;

use plumb_assess::fragility_check::{check_all, FragilityCheck, Outcome};
use plumb_assess::Parallelism;
use plumb_sim::SimError;
use plumb_structure::StructuralModel;

use crate::closed_loop::RunLoop;
use crate::config::{ControllerFragility, Device, Experiment};
use crate::designed::Designed;
use crate::error::first_error;
use crate::excite::Signals;
use crate::model::{perturbed_building, structural_model, Perturbation};
pub use crate::summary::{DestabilisingPerturbation, FragilitySummary};
use crate::Error;

/// The building with these stiffness and mass factors (the nominal damping matrix, see
/// [`perturbed_building`]).
pub fn building_model(
    exp: &Experiment,
    stiffness: &[f64],
    mass: &[f64],
) -> Result<StructuralModel, Error> {
    let p = Perturbation {
        mass: mass.to_vec(),
        stiffness: stiffness.to_vec(),
        damping: 1.0,
    };
    structural_model(exp, &perturbed_building(exp, &p)?)
}

fn stable(exp: &Experiment, d: &Designed, model: &StructuralModel) -> Result<bool, Error> {
    loop_stable(
        exp,
        d,
        &d.run_loop(exp, model, &exp.controllers[d.index].device)?,
    )
}

fn loop_stable(exp: &Experiment, d: &Designed, lp: &RunLoop) -> Result<bool, Error> {
    lp.is_stable().map_err(|e| Error::NotAvailable {
        what: format!(
            "controller `{}` on a perturbed building: eigenvalues of the closed loop: {e}",
            exp.controllers[d.index].name
        ),
    })
}

fn outcome(
    exp: &Experiment,
    d: &Designed,
    model: &StructuralModel,
    sig: &Signals,
) -> Result<Outcome, Error> {
    // one loop for the stability test and the run
    let lp = d.run_loop(exp, model, spread_device(exp, d))?;
    if !loop_stable(exp, d, &lp)? {
        return Ok(Outcome::Unstable);
    }
    match lp.peak_drifts(sig.dt, &sig.ground) {
        Ok(p) => Ok(Outcome::Stable(p.iter().copied().fold(0.0, f64::max))),
        Err(SimError::Diverged { .. }) if d.digital.is_some() => Ok(Outcome::Diverged),
        Err(e) => Err(Error::Simulation {
            origin: Box::new(exp.controllers[d.index].origin.clone()),
            run: format!("{} on a perturbed building", exp.controllers[d.index].name),
            detail: e.to_string(),
        }),
    }
}

/// The device of the peak-drift spread: the controller's, or none for commands that are only
/// clipped at a capacity (see the module documentation).
fn spread_device<'a>(exp: &'a Experiment, d: &Designed) -> &'a Device {
    match &exp.controllers[d.index].device {
        Device::Evaluation(x) if x.saturation_only() => &Device::Linear,
        other => other,
    }
}

/// The fragility of every design in `ds`, in order (None without `[controller_fragility]`).
pub fn assess(
    exp: &Experiment,
    nominal: &StructuralModel,
    ds: &[Designed],
    signals: &[Signals],
) -> Result<Vec<Option<FragilitySummary>>, Error> {
    let Some(spec) = &exp.controller_fragility else {
        return Ok(vec![None; ds.len()]);
    };
    let sig = &signals[spec.excitation];
    let check = check_of(exp, spec);
    let results = check_all(
        &check,
        ds.len(),
        |k, m| building_model(exp, k, m),
        |j, model| outcome(exp, &ds[j], model, sig),
        |j, model| stable(exp, &ds[j], model),
    )?;
    let nominal_out: Vec<Outcome> = first_error(
        ds.par_iter()
            .map(|d| outcome(exp, d, nominal, sig))
            .collect(),
    )?;
    Ok(ds
        .iter()
        .zip(results)
        .zip(nominal_out)
        .map(|((d, r), nom)| FragilitySummary {
            buildings: r.buildings,
            stable: r.stable,
            stability_rate: r.stability_rate,
            seed: spec.seed,
            stiffness_spread: spec.stiffness,
            mass_spread: spec.mass,
            distribution: spec.distribution.as_str().into(),
            excitation: exp.excitations[spec.excitation].name.clone(),
            max_peak_drift_m: r.max_peak_drift,
            nominal_max_peak_drift_m: match nom {
                Outcome::Stable(x) => Some(x),
                _ => None,
            },
            sampled_diverged: r.sampled_diverged,
            unclipped: !std::ptr::eq(spread_device(exp, d), &exp.controllers[d.index].device),
            vertices_checked: r.vertices_checked,
            random_points_checked: r.random_points_checked,
            destabilising_perturbation: r.destabilising.map(|p| DestabilisingPerturbation {
                box_scale: p.box_scale,
                max_relative_change: p.max_relative_change,
                stiffness_factors: p.stiffness_factors,
                mass_factors: p.mass_factors,
                found_at: p.found_at.as_str().into(),
            }),
        })
        .map(Some)
        .collect())
}

/// plumb-assess's check with `[controller_fragility]`'s settings on this building.
pub fn check_of<'a>(exp: &Experiment, spec: &'a ControllerFragility) -> FragilityCheck<'a> {
    FragilityCheck {
        stories: exp.structure.nfloors(),
        stiffness: spec.stiffness,
        mass: spec.mass,
        sampler: &spec.sampler,
        buildings: spec.buildings,
        random_points: spec.random_points,
        max_vertices: spec.max_vertices,
        bisection_steps: spec.bisection_steps,
        parallelism: Parallelism::Auto,
    }
}
