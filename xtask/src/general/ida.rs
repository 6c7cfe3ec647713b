//! Incremental dynamic analysis of a general building (`[ida]` beside `[building]`; Vamvatsikos
//! & Cornell 2002): every IDA controller under every motion of the suite, scaled to every
//! intensity, in the general path's own run loop ([`super::evaluate::run`]: the digital
//! controller, the devices clipped at their capacity, the frame's plastic hinges where it has
//! them); the demand is the peak inter-story drift ratio over the floors. The fractiles and the
//! lognormal fragility fits are the shear path's ([`crate::ida::summarise_with`], plumb-assess's
//! `fragility::fit`).
//!
//! On a building without hinges a run from rest is linear until a device command reaches the
//! capacity: one run per motion at the lowest intensity x_0 gives every intensity x whose
//! commands stay below the capacity, `r(x) = r(x_0) x / x_0` exactly (plumb-assess
//! `scaled_drift_ratios`); an intensity at which they would not (or at which the floors would
//! near the divergence bound) is simulated. A frame with hinges is simulated at every intensity.

use rayon::prelude::*;

use plumb_excitation::Record;

use super::config::{GeneralExperiment, DT};
use super::evaluate::{self, Measured, RunFailure};
use super::DesignOutcome;
use crate::config::Ida;
use crate::ida::{IdaOutcome, IdaPoint, IdaResults, IdaUnit};
use crate::Error;

/// A scaled run is taken as exact while the scaled commands stay this far below the capacity
/// (the commands scale to rounding, 1e-15 relative).
const CLIP_MARGIN: f64 = 1e-9;

/// A scaled run is taken as exact while its floors stay within this fraction of the
/// divergence bound (the bound stops a run on any degree of freedom, the floors are what the
/// run's measures hold).
const BOUND_MARGIN: f64 = 0.5;

/// The motions of the suite at the run step, with their intensities (g).
pub fn motions(ida: &Ida) -> Result<Vec<(Record, f64)>, Error> {
    (0..ida.suite.len())
        .map(|m| {
            let r = crate::ida::motion(ida, m)?;
            if (r.dt - DT).abs() > 1e-9 * DT {
                return Err(Error::NotAvailable {
                    what: format!(
                        "IDA motion `{}` at step {} s, not the run step {DT} s",
                        r.name, r.dt
                    ),
                });
            }
            let im = crate::ida::intensity_g(&ida.measure, &r)?;
            Ok((r, im))
        })
        .collect()
}

/// The peak drift ratio of a run: the largest of its stories'.
fn demand(m: &Measured) -> f64 {
    m.peak_drift_ratio.iter().copied().fold(0.0, f64::max)
}

/// One analysis from a run.
fn point(run: &Result<Measured, RunFailure>, limit: Option<f64>, name: &str) -> IdaPoint {
    match run {
        Ok(m) => IdaPoint::converged(demand(m), limit),
        Err(f) => IdaPoint::failed(format!("{name}: {f}")),
    }
}

/// The analyses of controller `c` under motion `rec` (intensity `im`) at `levels` (indices into
/// `ida.intensities_g`): simulated at each on a frame with hinges; else one run at the first
/// level scaled to those where the scaled run provably equals a fresh one.
fn analyses(
    exp: &GeneralExperiment,
    ida: &Ida,
    designs: &[DesignOutcome],
    c: usize,
    rec: &Record,
    im: f64,
    levels: &[usize],
) -> Vec<IdaPoint> {
    let law = designs[c].law.as_ref();
    let limit = ida.collapse_drift_ratio;
    let x = &ida.intensities_g;
    let name = |j: usize| {
        format!(
            "{} under `{}` at {} g",
            exp.controllers[c].name, rec.name, x[j]
        )
    };
    let simulate = |j: usize| {
        let s = x[j] / im;
        let case = super::config::Case {
            name: rec.name.clone(),
            file: rec.source.clone().unwrap_or_default(),
            scale: s,
            duration_s: rec.duration(),
            ag: rec.accel_mps2.iter().map(|a| a * s).collect(),
        };
        evaluate::run(exp, law, &case, &name(j))
    };
    if exp.plastic.is_some() {
        return levels
            .iter()
            .map(|&j| point(&simulate(j), limit, &name(j)))
            .collect();
    }
    let Some((&j0, rest)) = levels.split_first() else {
        return Vec::new();
    };
    let first = simulate(j0);
    let bound = evaluate::divergence_bound_m(&exp.building);
    let mut out = vec![point(&first, limit, &name(j0))];
    for &j in rest {
        let ratio = x[j] / x[j0];
        let scaled = match &first {
            Ok(m)
                if m.devices.command_over_capacity * ratio <= 1.0 - CLIP_MARGIN
                    && m.devices.x_max * ratio <= BOUND_MARGIN * bound =>
            {
                plumb_assess::ida::scaled_drift_ratios(demand(m), x[j0], &[x[j]])
                    .first()
                    .map(|&r| IdaPoint::converged(r, limit))
            }
            _ => None,
        };
        out.push(scaled.unwrap_or_else(|| point(&simulate(j), limit, &name(j))));
    }
    out
}

/// Where an analysis that does not converge can be looked into.
const CONVERGENCE_HINT: &str = "a run that diverges (a floor beyond the building's height) or fails to integrate at an intensity is a collapse there (Vamvatsikos & Cornell 2002); `building.substeps` refines the runs' Newmark step";

/// Whether design `d`'s loop is stable as the runs integrate it (the sampled loop with the full
/// building, and its Newmark form); the uncontrolled building is.
fn stable(d: &DesignOutcome) -> bool {
    d.info
        .as_ref()
        .is_none_or(|i| i.full_loop_stable && i.integrator_loop_stable)
}

/// The units of the experiment's IDA, in order (the shear path's [`IdaUnit`]s on the nominal
/// building): per motion one unit of every intensity on a building without hinges (one run
/// scaled), one unit per intensity on a frame with hinges (each simulated). Every IDA
/// controller is analysed in each unit.
pub fn units(exp: &GeneralExperiment) -> Vec<IdaUnit> {
    let Some(ida) = &exp.ida else {
        return Vec::new();
    };
    let ni = ida.intensities_g.len();
    (0..ida.suite.len())
        .flat_map(|motion| {
            let intensities: Vec<Option<usize>> = if exp.plastic.is_some() {
                (0..ni).map(Some).collect()
            } else {
                vec![None]
            };
            intensities.into_iter().map(move |intensity| IdaUnit {
                building: None,
                motion,
                intensity,
            })
        })
        .collect()
}

/// The outcomes of `units` (of [`units`]), in parallel over every (unit, controller): each
/// analysed controller (its design finished) under the unit's motion at its intensities;
/// `None` for a controller whose loop is unstable (not run). `motions` are [`motions`].
pub fn compute(
    exp: &GeneralExperiment,
    designs: &[DesignOutcome],
    motions: &[(Record, f64)],
    units: &[IdaUnit],
) -> Result<Vec<IdaOutcome>, Error> {
    let Some(ida) = &exp.ida else {
        return Ok(Vec::new());
    };
    let ni = ida.intensities_g.len();
    let levels: Vec<Vec<usize>> = units
        .iter()
        .map(|u| u.intensity.map_or_else(|| (0..ni).collect(), |j| vec![j]))
        .collect();
    if let Some(u) = units.iter().find(|u| u.motion >= motions.len()) {
        return Err(Error::NotAvailable {
            what: format!("IDA motion {} of a suite of {}", u.motion, motions.len()),
        });
    }
    let analysed: Vec<usize> = ida
        .controllers
        .iter()
        .copied()
        .filter(|&c| designs[c].failure.is_none())
        .collect();
    let tasks: Vec<(usize, usize)> = (0..units.len())
        .flat_map(|k| {
            analysed
                .iter()
                .filter(|&&c| stable(&designs[c]))
                .map(move |&c| (k, c))
        })
        .collect();
    let points: Vec<Vec<IdaPoint>> = tasks
        .par_iter()
        .map(|&(k, c)| {
            let (rec, im) = &motions[units[k].motion];
            analyses(exp, ida, designs, c, rec, *im, &levels[k])
        })
        .collect();
    let mut points: std::collections::BTreeMap<(usize, usize), Vec<IdaPoint>> =
        tasks.into_iter().zip(points).collect();
    Ok(units
        .iter()
        .enumerate()
        .map(|(k, u)| {
            let (rec, im) = &motions[u.motion];
            let drift_ratios = analysed
                .iter()
                .map(|&c| (c, points.remove(&(k, c))))
                .collect();
            IdaOutcome {
                intensity_g: *im,
                pga_g: rec.pga_g(),
                drift_ratios,
            }
        })
        .collect())
}

/// The IDA summary, fractiles and fragility fits of the units' outcomes (the shear path's
/// [`crate::ida::summarise_with`]); None without `[ida]`.
pub fn summarise(
    exp: &GeneralExperiment,
    entries: &[(IdaUnit, &IdaOutcome)],
) -> Option<IdaResults> {
    let ida = exp.ida.as_ref()?;
    let names: Vec<&str> = exp.controllers.iter().map(|c| c.name.as_str()).collect();
    Some(crate::ida::summarise_with(
        ida,
        &names,
        entries,
        CONVERGENCE_HINT,
    ))
}

/// The IDA of the experiment (None without `[ida]`): every analysed controller (its design
/// finished) under every motion at every intensity ([`units`], [`compute`]), then the shear
/// path's summary, fractiles and fragility fits. A controller whose loop is unstable is not
/// run (it has no curves and exceeds every limit, as on the shear path).
pub fn run(
    exp: &GeneralExperiment,
    designs: &[DesignOutcome],
) -> Result<Option<IdaResults>, Error> {
    let Some(ida) = &exp.ida else {
        return Ok(None);
    };
    let motions = motions(ida)?;
    let units = units(exp);
    let outcomes = compute(exp, designs, &motions, &units)?;
    let entries: Vec<(IdaUnit, &IdaOutcome)> = units.iter().copied().zip(&outcomes).collect();
    Ok(summarise(exp, &entries))
}
