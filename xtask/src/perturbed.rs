//! Fragility of every controller (issue 13): the closed loop, designed on the nominal building,
//! on seeded perturbed buildings (story stiffness and floor mass factors drawn from
//! `[controller_fragility]`'s box, the nominal damping matrix kept: `ShearBuilding::scaled`),
//! through the Monte Carlo's machinery (plumb-excitation's `ParameterSampler`,
//! [`crate::model::perturbed_building`], [`Designed::run_loop`] and plumb-assess's
//! [`on_building`]: the stability test, then the run).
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

use plumb_assess::fragility_check::{check_all_on, FragilityCheck, Outcome};
use plumb_assess::perturbed::{on_building, BuildingLoop, Drive, LoopOutcome};
use plumb_assess::Parallelism;
use plumb_sim::SimError;
use plumb_structure::StructuralModel;

use crate::closed_loop::RunLoop;
use crate::config::{ControllerFragility, Device, Experiment, Quantity};
use crate::designed::Designed;
use crate::error::first_error;
use crate::excite::Signals;
use crate::model::{perturbed_building, structural_model, Perturbation};
use crate::run;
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
    let lp = d.run_loop(exp, model, &exp.controllers[d.index].device)?;
    lp.stable_named(&on_perturbed(exp, d))
}

fn on_perturbed(exp: &Experiment, d: &Designed) -> String {
    format!(
        "controller `{}` on a perturbed building",
        exp.controllers[d.index].name
    )
}

/// A design's loop on a perturbed building under an excitation's signals, for plumb-assess's
/// [`on_building`]: [`Drive::AllInputs`] runs the signals as the experiment's runs do
/// ([`RunLoop::simulate`]), [`Drive::GroundOnly`] their ground motion alone
/// ([`RunLoop::peak_drifts`]). `name` names the loop in errors.
pub struct OnSignals<'a> {
    pub exp: &'a Experiment,
    pub lp: RunLoop,
    pub sig: &'a Signals,
    pub name: String,
}

impl BuildingLoop for OnSignals<'_> {
    type Error = Error;
    type RunError = SimError;

    fn is_stable(&self) -> Result<bool, Error> {
        self.lp.stable_named(&self.name)
    }

    fn peak_drifts(&self, drive: Drive) -> Result<Result<Vec<f64>, SimError>, Error> {
        match drive {
            Drive::GroundOnly => Ok(self.lp.peak_drifts(self.sig.dt, &self.sig.ground)),
            Drive::AllInputs => {
                let mut h = match self.lp.simulate(self.sig) {
                    Ok(h) => h,
                    Err(e) => return Ok(Err(e)),
                };
                let drift = run::take_quantity(self.exp, &mut h, Quantity::Drift, &self.name)?;
                Ok(Ok(run::peaks(&drift, &self.name)?))
            }
        }
    }
}

fn outcome(
    exp: &Experiment,
    d: &Designed,
    model: &StructuralModel,
    sig: &Signals,
) -> Result<Outcome, Error> {
    // one loop for the stability test and the run
    let close = |model: &StructuralModel| {
        Ok(OnSignals {
            exp,
            lp: d.run_loop(exp, model, spread_device(exp, d))?,
            sig,
            name: on_perturbed(exp, d),
        })
    };
    match on_building(model, close, Drive::GroundOnly)? {
        LoopOutcome::Unstable => Ok(Outcome::Unstable),
        p @ LoopOutcome::Peaks(_) => Ok(Outcome::Stable(p.max_peak_drift().unwrap_or(0.0))),
        LoopOutcome::RunFailed(SimError::Diverged { .. }) if d.digital.is_some() => {
            Ok(Outcome::Diverged)
        }
        LoopOutcome::RunFailed(e) => Err(Error::Simulation {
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

/// The models of the buildings `[controller_fragility]`'s check closes its loops on before
/// its bisection (plumb-assess's `FragilityCheck::points`: the sampled buildings, then the
/// box's vertices and random points), built once: the robustness step confirms its designs on
/// them ([`crate::robustness`]) and [`assess`] runs the check on them. None without
/// `[controller_fragility]`.
pub struct BoxBuildings {
    pub models: Vec<StructuralModel>,
}

impl BoxBuildings {
    pub fn new(exp: &Experiment) -> Result<Self, Error> {
        let Some(spec) = &exp.controller_fragility else {
            return Ok(Self { models: Vec::new() });
        };
        let models = first_error(
            check_of(exp, spec)
                .points()
                .par_iter()
                .map(|(k, m)| building_model(exp, k, m))
                .collect(),
        )?;
        Ok(Self { models })
    }
}

/// The fragility of every design in `ds`, in order (None without `[controller_fragility]`),
/// on the `buildings` of `[controller_fragility]` ([`BoxBuildings::new`]).
pub fn assess(
    exp: &Experiment,
    nominal: &StructuralModel,
    ds: &[Designed],
    signals: &[Signals],
    buildings: &BoxBuildings,
) -> Result<Vec<Option<FragilitySummary>>, Error> {
    let Some(spec) = &exp.controller_fragility else {
        return Ok(vec![None; ds.len()]);
    };
    let sig = &signals[spec.excitation];
    let check = check_of(exp, spec);
    let results = check_all_on(
        &check,
        ds.len(),
        &buildings.models,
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
