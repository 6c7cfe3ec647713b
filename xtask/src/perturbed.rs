//! Fragility of every controller (issue 13): the closed loop, designed on the nominal building,
//! on seeded perturbed buildings (story stiffness and floor mass factors drawn from
//! `[controller_fragility]`'s box, the damping as configured: an explicit matrix is kept),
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
//! - `destabilising_perturbation`: the smallest destabilising perturbation found. Candidates
//!   are directions `e` in the unit box `[-1, 1]^(2n)` (stiffness factors `1 + s k e_i`, mass
//!   factors `1 + s m e_(n+i)`): every vertex of the box (or `max_vertices` seeded ones when
//!   there are more), `random_points` seeded points, and the unstable sampled buildings. The
//!   candidates unstable at the full box (`s = 1`) are kept, then `s` is bisected: at each
//!   midpoint the candidates still unstable there are kept when there are any (the upper end
//!   moves down), else the lower end moves up. The perturbation reported is the first kept
//!   candidate at the final upper end: unstable there, and no candidate was found unstable at
//!   the final lower end.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use plumb_excitation::uncertainty::ParameterSample;
use plumb_sim::SimError;
use plumb_structure::StructuralModel;

use crate::closed_loop::RunLoop;
use crate::config::{ControllerFragility, Device, Experiment};
use crate::design::Designed;
use crate::error::first_error;
use crate::excite::Signals;
use crate::model::{perturbed_building, structural_model, Perturbation};
use crate::summary::Percentiles;
use crate::Error;

/// summary.json `controllers[].destabilising_perturbation`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DestabilisingPerturbation {
    /// The size as a fraction of the configured box (1 = the full +-stiffness / +-mass box).
    pub box_scale: f64,
    /// The size as the largest relative change of any factor, `max |factor - 1|`.
    pub max_relative_change: f64,
    /// Per story (story 1 first): the factor on its stiffness.
    pub stiffness_factors: Vec<f64>,
    /// Per floor (floor 1 first): the factor on its mass.
    pub mass_factors: Vec<f64>,
    /// Where the direction came from: `vertex`, `random_point` or `sample`.
    pub found_at: String,
}

/// summary.json `controllers[].fragility`: the set and the results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FragilitySummary {
    pub buildings: usize,
    pub stable: usize,
    pub stability_rate: f64,
    pub seed: u64,
    pub stiffness_spread: f64,
    pub mass_spread: f64,
    pub distribution: String,
    /// The excitation of the peak drifts.
    pub excitation: String,
    /// Percentiles over the stable buildings of the largest peak story drift (m).
    pub max_peak_drift_m: Option<Percentiles>,
    /// The same on the nominal building (null when its loop is unstable).
    pub nominal_max_peak_drift_m: Option<f64>,
    /// Sampled-data runs that diverged on a building whose continuous loop is stable.
    pub sampled_diverged: usize,
    /// The peak drifts are the linear loop's: the controller's commands are clipped at a
    /// capacity in its runs, not here.
    #[serde(default)]
    pub unclipped: bool,
    pub vertices_checked: usize,
    pub random_points_checked: usize,
    pub destabilising_perturbation: Option<DestabilisingPerturbation>,
}

/// The outcome of one controller on one building.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Outcome {
    Unstable,
    Diverged,
    /// The largest peak story drift (m).
    Stable(f64),
}

/// A direction of the unit box and where it came from.
#[derive(Debug, Clone)]
struct Candidate {
    e: Vec<f64>,
    found_at: &'static str,
}

/// The factors of direction `e` at box scale `s`: (stiffness, mass).
fn factors(spec: &ControllerFragility, n: usize, e: &[f64], s: f64) -> (Vec<f64>, Vec<f64>) {
    let k = (0..n).map(|i| 1.0 + s * spec.stiffness * e[i]).collect();
    let m = (0..n).map(|i| 1.0 + s * spec.mass * e[n + i]).collect();
    (k, m)
}

/// The building with these stiffness and mass factors (damping as configured).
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

/// The direction in the unit box of a sampled building.
fn direction(spec: &ControllerFragility, s: &ParameterSample) -> Vec<f64> {
    let unit = |f: f64, w: f64| {
        if w > 0.0 {
            ((f - 1.0) / w).clamp(-1.0, 1.0)
        } else {
            0.0
        }
    };
    let k = s.stiffness_factors.iter().map(|f| unit(*f, spec.stiffness));
    k.chain(s.mass_factors.iter().map(|f| unit(*f, spec.mass)))
        .collect()
}

/// The box directions tried: vertices, then random points.
fn candidates(spec: &ControllerFragility, n: usize) -> (Vec<Candidate>, usize, usize) {
    let active: Vec<usize> = (0..2 * n)
        .filter(|&j| {
            if j < n {
                spec.stiffness > 0.0
            } else {
                spec.mass > 0.0
            }
        })
        .collect();
    let mut out = Vec::new();
    let m = active.len();
    let all = m < usize::BITS as usize && (1usize << m) <= spec.max_vertices;
    let nvert = if all { 1usize << m } else { spec.max_vertices };
    for v in 0..nvert {
        let mut e = vec![0.0; 2 * n];
        if all {
            for (b, &j) in active.iter().enumerate() {
                e[j] = if v >> b & 1 == 1 { 1.0 } else { -1.0 };
            }
        } else {
            let idx = (spec.buildings + spec.random_points + v) as u64;
            let dir = direction(spec, &spec.sampler.sample_at(n, idx));
            for &j in &active {
                e[j] = if dir[j] >= 0.0 { 1.0 } else { -1.0 };
            }
        }
        out.push(Candidate {
            e,
            found_at: "vertex",
        });
    }
    for r in 0..spec.random_points {
        let s = spec.sampler.sample_at(n, (spec.buildings + r) as u64);
        out.push(Candidate {
            e: direction(spec, &s),
            found_at: "random_point",
        });
    }
    (out, nvert, spec.random_points)
}

/// Bisection on the box size over the candidates unstable at the full box.
fn bisect(
    exp: &Experiment,
    spec: &ControllerFragility,
    d: &Designed,
    mut unstable: Vec<Candidate>,
) -> Result<Option<DestabilisingPerturbation>, Error> {
    let n = exp.structure.nfloors();
    if unstable.is_empty() {
        return Ok(None);
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..spec.bisection_steps {
        let mid = 0.5 * (lo + hi);
        let mut still = Vec::new();
        for c in &unstable {
            let (k, m) = factors(spec, n, &c.e, mid);
            if !stable(exp, d, &building_model(exp, &k, &m)?)? {
                still.push(c.clone());
            }
        }
        if still.is_empty() {
            lo = mid;
        } else {
            hi = mid;
            unstable = still;
        }
    }
    let c = &unstable[0];
    let (k, m) = factors(spec, n, &c.e, hi);
    let change = k
        .iter()
        .chain(&m)
        .map(|f| (f - 1.0).abs())
        .fold(0.0, f64::max);
    Ok(Some(DestabilisingPerturbation {
        box_scale: hi,
        max_relative_change: change,
        stiffness_factors: k,
        mass_factors: m,
        found_at: c.found_at.into(),
    }))
}

/// Fills `fragility` of every design (nothing without `[controller_fragility]`).
pub fn assess(
    exp: &Experiment,
    nominal: &StructuralModel,
    designs: &mut [Designed],
    signals: &[Signals],
) -> Result<(), Error> {
    let Some(spec) = &exp.controller_fragility else {
        return Ok(());
    };
    let n = exp.structure.nfloors();
    let sig = &signals[spec.excitation];
    let ds: &[Designed] = designs;
    // The sampled buildings: row i = building i, one outcome per controller.
    let rows: Vec<Vec<Outcome>> = first_error(
        (0..spec.buildings)
            .into_par_iter()
            .map(|i| {
                let s = spec.sampler.sample_at(n, i as u64);
                let model = building_model(exp, &s.stiffness_factors, &s.mass_factors)?;
                ds.iter().map(|d| outcome(exp, d, &model, sig)).collect()
            })
            .collect(),
    )?;
    let nominal_out: Vec<Outcome> = first_error(
        ds.par_iter()
            .map(|d| outcome(exp, d, nominal, sig))
            .collect(),
    )?;
    // The box directions at the full box, checked for every controller on one model each.
    let (cands, nvert, nrand) = candidates(spec, n);
    let full: Vec<Vec<bool>> = first_error(
        cands
            .par_iter()
            .map(|c| {
                let (k, m) = factors(spec, n, &c.e, 1.0);
                let model = building_model(exp, &k, &m)?;
                ds.iter()
                    .map(|d| stable(exp, d, &model).map(|s| !s))
                    .collect()
            })
            .collect(),
    )?;
    let found: Vec<Option<DestabilisingPerturbation>> = first_error(
        (0..ds.len())
            .into_par_iter()
            .map(|j| {
                let mut u: Vec<Candidate> = cands
                    .iter()
                    .zip(&full)
                    .filter(|(_, f)| f[j])
                    .map(|(c, _)| c.clone())
                    .collect();
                for (i, r) in rows.iter().enumerate() {
                    if r[j] == Outcome::Unstable {
                        let e = direction(spec, &spec.sampler.sample_at(n, i as u64));
                        u.push(Candidate {
                            e,
                            found_at: "sample",
                        });
                    }
                }
                bisect(exp, spec, &ds[j], u)
            })
            .collect(),
    )?;
    for (j, (d, dp)) in designs.iter_mut().zip(found).enumerate() {
        let drifts: Vec<f64> = rows
            .iter()
            .filter_map(|r| match r[j] {
                Outcome::Stable(x) => Some(x),
                _ => None,
            })
            .collect();
        let stable = drifts.len();
        d.fragility = Some(FragilitySummary {
            buildings: spec.buildings,
            stable,
            stability_rate: stable as f64 / spec.buildings as f64,
            seed: spec.seed,
            stiffness_spread: spec.stiffness,
            mass_spread: spec.mass,
            distribution: spec.distribution.as_str().into(),
            excitation: exp.excitations[spec.excitation].name.clone(),
            max_peak_drift_m: crate::sweeps::percentiles(drifts),
            nominal_max_peak_drift_m: match nominal_out[j] {
                Outcome::Stable(x) => Some(x),
                _ => None,
            },
            sampled_diverged: rows.iter().filter(|r| r[j] == Outcome::Diverged).count(),
            unclipped: !std::ptr::eq(spread_device(exp, d), &exp.controllers[d.index].device),
            vertices_checked: nvert,
            random_points_checked: nrand,
            destabilising_perturbation: dp,
        });
    }
    Ok(())
}
