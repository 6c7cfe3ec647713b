//! The `mu` controller of a general building: mu-synthesis by D-K iteration (plumb-robust
//! `musyn`, each K-step hinfsyn with its conditioning step) on the design model with each
//! retained mode's stiffness uncertain, `w_i^2 (1 + r delta_i)`, `|delta_i| <= 1`
//! (plumb-structure `ModalStiffnessUncertainty`), for robust performance of the H-infinity
//! design's regulated outputs; then the digital-loop checks of every design
//! ([`super::design::finish`]).
//!
//! A whole-building stiffness change `K (1 + r delta)` is every `delta_i = delta`: one real
//! scalar repeated once per mode. plumb-robust's D-K iteration takes independent real
//! scalars, so the box designed for and analysed (`|delta_i| <= 1` each) contains the
//! whole-building one: its guarantee is conservative for it. The mass is certain in the design
//! (the controller fragility check, [`super::fragility`], closes it with the whole building's
//! stiffness and mass changed on the full model).
//!
//! Reported as the shear building's `mu` controller reports itself (summary.json `mu_peak`,
//! `stability_radius`, `mu` with `dk`): robust stability of the design loop by `robstab`, and
//! `box_samples` design models sampled in the box (per-mode deltas from the shear building's
//! seeded sampler, built directly by `perturbed_building`, not through the LFT), each
//! continuous loop's poles.

use std::time::Instant;

use plumb_robust::{musyn_with, robstab, BlockStructure};
use rayon::prelude::*;

use super::config::{Controller, GeneralExperiment, Kind};
use super::design::{err, finish, loop_stable, reduced_model, regulated, serr, DesignInfo, Law};
use super::design::{Discretised, Regulated, Weights};
use crate::summary::MuSummary;
use crate::Error;

/// Designs `mu` controller `c`.
pub fn design(exp: &GeneralExperiment, c: &Controller) -> Result<(Law, DesignInfo), Error> {
    let (Kind::Mu { mu: spec, .. }, Some(w)) = (&c.kind, Weights::of(&c.kind)) else {
        return Err(err(c, "design", "not a `mu` controller"));
    };
    let Regulated {
        model,
        feedthrough,
        full,
        c1,
        d12,
        names,
    } = regulated(exp, c, w)?;
    let reduced = exp
        .building
        .modal_truncation(exp.design_modes)
        .map_err(serr(c))?
        .building;
    let unc = reduced
        .modal_stiffness_uncertainty(spec.stiffness_radius)
        .map_err(serr(c))?;
    let up = unc
        .generalised_plant(&model, &[], &c1, &d12, &names)
        .map_err(serr(c))?;
    let structure =
        BlockStructure::real(up.ndelta()).map_err(|e| err(c, "uncertainty structure", e))?;
    let t = Instant::now();
    let sol = musyn_with(&up.plant, &structure, up.nmeas, up.ncon, &spec.musyn)
        .map_err(|e| err(c, "D-K iteration", e))?;
    let mut mu_opts = spec.musyn.mu.clone();
    mu_opts.parallelism = spec.musyn.parallelism;
    let performance = crate::mu::performance_at_level(&up, &sol.controller, &mu_opts)
        .map_err(|e| err(c, "robust-performance analysis", e))?;
    let dk = crate::mu::dk_summary(&sol, performance, t.elapsed().as_secs_f64());
    let k = sol.controller;
    let ta = Instant::now();
    let rs = up
        .uncertainty_loop(&k)
        .map_err(|e| err(c, "loop seen by the uncertainty", e))
        .and_then(|m| {
            robstab(&m, &structure).map_err(|e| err(c, "robust stability analysis", e))
        })?;
    let analysis_seconds = ta.elapsed().as_secs_f64();
    // the box sampled: the shear building's sampler, one "story" per mode
    let sampler = crate::mu::box_sampler();
    let stable: Vec<bool> = (0..spec.box_samples)
        .into_par_iter()
        .map(|i| -> Result<bool, Error> {
            let s = sampler.sample_at(up.ndelta(), i as u64);
            let delta: Vec<f64> = s
                .stiffness_factors
                .iter()
                .map(|f| 2.0 * (f - 1.0))
                .collect();
            let b = unc.perturbed_building(&delta).map_err(serr(c))?;
            let mut m = reduced_model(&b, &full, c)?;
            // the compensated readings of the design
            m.d_sensor_force = model.d_sensor_force.clone();
            loop_stable(c, &m, &k)
        })
        .collect::<Result<_, _>>()?;
    let nominal_norm = performance.1;
    let (law, mut info) = finish(
        exp,
        c,
        &model,
        &full,
        Discretised::zoh(k),
        exp.unit_n,
        None,
        Some(feedthrough),
    )?;
    info.achieved_hinf_norm = Some(nominal_norm);
    info.mu_peak = Some(rs.mu_peak());
    info.stability_radius = Some(rs.margin_lower);
    info.mu = Some(MuSummary::from_analysis(
        c.name.clone(),
        vec![spec.stiffness_radius; up.ndelta()],
        Vec::new(),
        &rs,
        analysis_seconds,
        &stable,
        Some(dk),
    ));
    Ok((law, info))
}
