//! Robustness to the building's own stiffness and mass: the `mu` controller kind (plumb-robust's
//! D-K iteration on plumb-structure's uncertain building) and the robust-stability analysis of
//! its closed loop and of the robust H-infinity designs' against the same box.
//!
//! The box of a `mu` controller is story stiffness `k_i (1 + r_k,i delta)` and floor mass
//! `m_i (1 + r_m,i delta)`, `|delta| <= 1`, the damping matrix C kept nominal
//! (`ShearBuilding::uncertain_model`). Per analysed controller:
//!
//! - `mu_peak`: the peak over frequency of the upper bound on the structured singular value of
//!   the loop the uncertainty sees (real scalars, D-G bound; plumb-robust's `robstab`);
//!   `stability_radius = 1 / mu_peak` is guaranteed: the loop is stable for every building in
//!   the box scaled by it, so `mu_peak < 1` guarantees the whole box;
//! - the box checked by sampling: `box_samples` buildings uniform in the box, built directly
//!   (not through the LFT), each closed loop's poles from plumb-lti.
//!
//! The `mu` controller itself is designed for robust performance (the uncertainty and a full
//! performance block w -> z, Skogestad & Postlethwaite sec. 8.12): its D-K history reports
//! that peak, which is also >= the robust stability peak.

use std::time::Instant;

use plumb_excitation::uncertainty::{
    Distribution, ParameterSampler, ParameterSpec, Perturbation, Scope,
};
use plumb_robust::{musyn_with, robstab, BlockStructure, MuOptions, StopReason};
use plumb_structure::{ParametricUncertainty, StructuralModel, UncertainModel, UncertainParameter};
use rayon::prelude::*;

use crate::config::{Controller, Design, Device, Experiment, MuDesign};
use crate::designed::{failed, Designed};
use crate::plant::F_INPUT;
pub use crate::summary::{DkIteration, DkSummary, MuSummary};
use crate::Error;

/// Seed of the buildings sampled in the box (the same buildings for every controller).
pub const BOX_SEED: u64 = 2016;

/// The robust-performance level a `mu` design is judged at: this times its nominal w -> z
/// norm (robust performance: within 25 % of the nominal performance on every building of
/// the box; the same 25 % as the conditioning step's `level_cap`).
pub const PERFORMANCE_LEVEL_FACTOR: f64 = 1.25;

/// Robust performance of controller `k` on `up` at level `PERFORMANCE_LEVEL_FACTOR` times the
/// nominal norm: (level, nominal norm, mu peak of `diag(I, I / level) F_l(P, K)` for the
/// structure `diag(Delta, Delta_p)`, Delta_p a full complex block z -> w).
pub(crate) fn performance_at_level(
    up: &plumb_structure::UncertainPlant,
    k: &plumb_lti::StateSpace,
    opts: &MuOptions,
) -> Result<(f64, f64, f64), String> {
    let nd = up.ndelta();
    let cl = up.closed_loop(k).map_err(|e| e.to_string())?;
    let (nz, nw) = (cl.noutputs() - nd, cl.ninputs() - nd);
    let rows: Vec<usize> = (nd..nd + nz).collect();
    let cols: Vec<usize> = (nd..nd + nw).collect();
    let nominal = cl
        .select_outputs(&rows)
        .and_then(|m| m.select_inputs(&cols))
        .and_then(|m| m.hinf_norm())
        .map_err(|e| e.to_string())?
        .norm;
    let level = PERFORMANCE_LEVEL_FACTOR * nominal;
    let (mut c, mut d) = (cl.c.clone(), cl.d.clone());
    for i in nd..nd + nz {
        for j in 0..c.ncols() {
            c[(i, j)] /= level;
        }
        for j in 0..d.ncols() {
            d[(i, j)] /= level;
        }
    }
    let scaled =
        plumb_lti::StateSpace::new(cl.a.clone(), cl.b.clone(), c, d).map_err(|e| e.to_string())?;
    let structure = BlockStructure::real(nd)
        .and_then(|b| b.with(plumb_robust::Block::Full { rows: nw, cols: nz }))
        .map_err(|e| e.to_string())?;
    let a =
        plumb_robust::mu_frequency_with(&scaled, &structure, opts).map_err(|e| e.to_string())?;
    Ok((level, nominal, a.peak_upper))
}

/// The experiment's building with the uncertainty channel of `box_`.
pub(crate) fn uncertain_model(
    exp: &Experiment,
    c: &Controller,
    box_: &ParametricUncertainty,
) -> Result<UncertainModel, Error> {
    exp.structure
        .building
        .uncertain_model(&exp.actuators, &exp.sensors, box_)
        .map_err(|e| {
            failed(
                c,
                "uncertain building",
                &e,
                "check `stiffness_radius` and `mass_radius`",
            )
        })
}

/// The uncertain generalised plant for regulated outputs `z` (the unmodelled input f in w
/// for robust designs): inputs `[w_delta; w; u]`, outputs `[z_delta; z; y]`.
pub(crate) fn uncertain_plant(
    exp: &Experiment,
    c: &Controller,
    um: &UncertainModel,
    z: &plumb_sync::Regulated,
) -> Result<plumb_structure::UncertainPlant, Error> {
    let extra = if c.robust {
        vec![(F_INPUT.to_owned(), exp.unmodelled.bf.clone())]
    } else {
        vec![]
    };
    um.generalised_plant(&extra, &z.c1, &z.d12, &z.names)
        .map_err(|e| failed(c, "uncertain generalised plant", &e, "report this as a bug"))
}

/// The D-K iteration of `mu` controller `c` with regulated outputs `z`: the controller
/// (u = K y, positive feedback) and its history.
pub fn synthesise(
    exp: &Experiment,
    c: &Controller,
    mu: &MuDesign,
    z: &plumb_sync::Regulated,
) -> Result<(plumb_lti::StateSpace, DkSummary), Error> {
    let um = uncertain_model(exp, c, &mu.uncertainty)?;
    let up = uncertain_plant(exp, c, &um, z)?;
    let structure = BlockStructure::real(up.ndelta())
        .map_err(|e| failed(c, "uncertainty structure", &e, "report this as a bug"))?;
    let t = Instant::now();
    let sol = musyn_with(&up.plant, &structure, up.nmeas, up.ncon, &mu.musyn).map_err(|e| {
        failed(
            c,
            "D-K iteration",
            &e,
            "a smaller box, a larger `backoff` or `dk_filter_order = 0` may help",
        )
    })?;
    let mut mu_opts = mu.musyn.mu.clone();
    mu_opts.parallelism = mu.musyn.parallelism;
    let (performance_level, nominal_norm, performance_mu) =
        performance_at_level(&up, &sol.controller, &mu_opts)
            .map_err(|e| failed(c, "robust-performance analysis", &e, "report this as a bug"))?;
    let seconds = t.elapsed().as_secs_f64();
    let dk = dk_summary(
        &sol,
        (performance_level, nominal_norm, performance_mu),
        seconds,
    );
    Ok((sol.controller, dk))
}

/// The D-K history of `sol`, with its robust performance at the stated level
/// (`performance_at_level`'s (level, nominal norm, mu peak)) and the iteration's seconds.
pub(crate) fn dk_summary(
    sol: &plumb_robust::MusynSolution,
    (performance_level, nominal_norm, performance_mu): (f64, f64, f64),
    seconds: f64,
) -> DkSummary {
    let stop = match sol.stop {
        StopReason::MaxIterations => "max_iterations",
        StopReason::NoProgress => "no_progress",
        StopReason::KStepFailed { .. } => "k_step_failed",
    };
    DkSummary {
        iterations: sol
            .history
            .iter()
            .map(|h| DkIteration {
                gamma: h.gamma,
                gamma_opt: h.gamma_opt,
                mu_peak: h.mu_peak,
                complex_mu_peak: h.complex_mu_peak,
                controller_states: h.order,
                filter_orders: h.filter_orders.clone(),
                synthesis_seconds: h.synthesis_seconds,
                analysis_seconds: h.analysis_seconds,
            })
            .collect(),
        best: sol.best,
        stop: stop.to_owned(),
        performance_mu_peak: sol.mu_peak,
        performance_level,
        nominal_norm,
        performance_level_factor: PERFORMANCE_LEVEL_FACTOR,
        performance_mu,
        robust_performance: performance_mu < 1.0,
        frequencies: sol.analysis.grid_size(),
        seconds,
    }
}

/// The box robustness is judged against for controller `index`: its own for a `mu`
/// controller, the first `mu` controller's for a robust H-infinity design, none otherwise.
fn box_for(exp: &Experiment, index: usize) -> Option<(&str, &MuDesign)> {
    let c = &exp.controllers[index];
    fn own(c: &Controller) -> Option<&MuDesign> {
        match &c.design {
            Design::Mu(m) => Some(m.as_ref()),
            _ => None,
        }
    }
    if let Some(m) = own(c) {
        return Some((c.name.as_str(), m));
    }
    if !(c.robust && matches!(c.design, Design::Hinf(_))) {
        return None;
    }
    exp.controllers
        .iter()
        .find_map(|o| own(o).map(|m| (o.name.as_str(), m)))
}

/// The parameter values of building `index` sampled in the box: plumb-excitation's seeded
/// sampler draws factors uniform on [0.5, 1.5] per story, `delta = 2 (factor - 1)`.
pub fn box_delta(um: &UncertainModel, sampler: &ParameterSampler, index: usize) -> Vec<f64> {
    let n = um.nominal.nfloors();
    let s = sampler.sample_at(n, index as u64);
    um.parameters
        .iter()
        .map(|p| match *p {
            UncertainParameter::Stiffness { story, .. } => {
                2.0 * (s.stiffness_factors[story - 1] - 1.0)
            }
            UncertainParameter::Mass { floor, .. } => 2.0 * (s.mass_factors[floor - 1] - 1.0),
            // a shear building's channels are stories and floors (ParametricUncertainty)
            UncertainParameter::ModeStiffness { .. } => 0.0,
        })
        .collect()
}

/// The sampler of [`box_delta`].
pub fn box_sampler() -> ParameterSampler {
    let half = Perturbation::new(Distribution::uniform(0.5), Scope::PerStory);
    let spec = ParameterSpec {
        mass: half,
        stiffness: half,
        damping: Perturbation::default(),
    };
    ParameterSampler::new(spec, BOX_SEED).expect("uniform 0.5 is a valid distribution")
}

/// Robust-stability analysis of design `d` against its box ([`box_for`]), with the D-K
/// history of a `mu` design. None for a design without a box, or whose nominal loop is
/// unstable (mu says nothing then).
pub fn analyse(exp: &Experiment, d: &Designed) -> Result<Option<MuSummary>, Error> {
    let Some((box_of, mu)) = box_for(exp, d.index) else {
        return Ok(None);
    };
    let (Some(k), Some(z)) = (&d.controller, &d.z) else {
        return Ok(None);
    };
    if !d.closed_loop_stable {
        return Ok(None);
    }
    let c = &exp.controllers[d.index];
    let um = uncertain_model(exp, c, &mu.uncertainty)?;
    let up = uncertain_plant(exp, c, &um, z)?;
    let structure = BlockStructure::real(up.ndelta())
        .map_err(|e| failed(c, "uncertainty structure", &e, "report this as a bug"))?;
    let t = Instant::now();
    let rs = up
        .uncertainty_loop(k)
        .map_err(|e| {
            failed(
                c,
                "loop seen by the uncertainty",
                &e,
                "report this as a bug",
            )
        })
        .and_then(|m| {
            robstab(&m, &structure)
                .map_err(|e| failed(c, "robust stability analysis", &e, "report this as a bug"))
        })?;
    let analysis_seconds = t.elapsed().as_secs_f64();
    let sampler = box_sampler();
    let stable: Vec<bool> = (0..mu.box_samples)
        .into_par_iter()
        .map(|i| -> Result<bool, Error> {
            let delta = box_delta(&um, &sampler, i);
            let model: StructuralModel = um.perturbed_model(&delta).map_err(|e| {
                failed(c, "building sampled in the box", &e, "report this as a bug")
            })?;
            let lp = d.run_loop(exp, &model, &Device::Linear)?;
            Ok(lp.is_stable().unwrap_or(false))
        })
        .collect::<Result<_, _>>()?;
    Ok(Some(MuSummary::from_analysis(
        box_of.to_owned(),
        mu.uncertainty.stiffness.clone(),
        mu.uncertainty.mass.clone(),
        &rs,
        analysis_seconds,
        &stable,
        d.dk.clone(),
    )))
}

/// The design outputs without wall-clock times (what shards of one experiment must agree on).
pub fn without_timings(mut s: MuSummary) -> MuSummary {
    s.analysis_seconds = 0.0;
    if let Some(dk) = &mut s.dk {
        dk.seconds = 0.0;
        for it in &mut dk.iterations {
            it.synthesis_seconds = 0.0;
            it.analysis_seconds = 0.0;
        }
    }
    s
}

/// The wall-clock times of a controller's mu analysis and D-K iteration (timings.json
/// `controllers[]`; `dk` only for `mu` controllers).
pub fn timings(controller: &str, s: &MuSummary) -> serde_json::Value {
    let dk = s.dk.as_ref().map(|dk| {
        serde_json::json!({
            "seconds": dk.seconds,
            "iterations": dk
                .iterations
                .iter()
                .map(|it| serde_json::json!({
                    "synthesis_seconds": it.synthesis_seconds,
                    "analysis_seconds": it.analysis_seconds,
                }))
                .collect::<Vec<_>>(),
        })
    });
    let mut t = serde_json::json!({
        "controller": controller,
        "mu_analysis_seconds": s.analysis_seconds,
    });
    if let Some(dk) = dk {
        t["dk"] = dk;
    }
    t
}
