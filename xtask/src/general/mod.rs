//! Experiments on a general building (`[building]` in the experiment file: a frame file, e.g.
//! the ASCE 20-story benchmark's, or a user's M and K): the stages, each returning its value.
//!
//! ```text
//! config.toml --config::load--> GeneralExperiment (plumb_structure::Building, the yielding
//!                                                  frame, devices, sensors, cases)
//!   --design--> Law per controller (modal truncation, LQG / H-infinity / mu, ZOH)
//!   --fragility--> the controller fragility check per controller (perturbed buildings)
//!   --evaluate--> Measured per (controller, case) (the frame loop), J1-J17 per case
//!   --ida--> the IDA curves, fractiles and fragility fits ([ida]: the same loop per
//!            motion and intensity)
//! ```
//!
//! The orchestration that writes the outputs is [`crate::runner::run_general`].

pub mod config;
pub mod design;
pub mod evaluate;
pub mod fragility;
pub mod ida;
pub mod mu;

use std::time::Instant;

use rayon::prelude::*;

pub use config::{is_general, GeneralExperiment};
use design::{DesignInfo, Law};
use evaluate::{Counts, Js, Measured, RunOutcome};

use crate::Error;

/// g as the benchmark's EvalNLBM.m takes it for the building's weight W (J11, J13, J14).
pub const G_BENCHMARK: f64 = 9.81;

/// Whether the experiment file at `path` is a general-building experiment (a `[building]`
/// table); unreadable files are left to the shear-building loader's errors.
pub fn is_general_file(path: &std::path::Path) -> bool {
    crate::config::read_text(path).is_ok_and(|t| is_general(&t))
}

/// A controller's design: the law (None: uncontrolled, or a failed design with its message).
#[derive(Debug, Clone)]
pub struct DesignOutcome {
    pub law: Option<Law>,
    pub info: Option<DesignInfo>,
    pub failure: Option<String>,
}

/// Everything the outputs are built from.
pub struct GeneralResults {
    pub designs: Vec<DesignOutcome>,
    pub runs: Vec<RunOutcome>,
    /// Per controller, per case: J1-J17 (None where the run or its uncontrolled run failed).
    pub criteria: Vec<Vec<Option<Js>>>,
    /// The uncontrolled run (controller index) that normalises each case.
    pub baseline: usize,
    pub natural_frequencies_hz: Vec<f64>,
    pub design_mass_ratio: f64,
    pub design_bounds: (f64, f64),
    pub weight_n: f64,
    /// Per controller: its fragility check (None for `none`, a failed design, or without
    /// `[controller_fragility]`).
    pub fragility: Vec<Option<fragility::ControllerFragility>>,
    /// `[ida]`: the IDA summary, the fragility fits and their warnings.
    pub ida: Option<crate::ida::IdaResults>,
    pub seconds_design: f64,
    pub seconds_fragility: f64,
    pub seconds_runs: f64,
    pub seconds_ida: f64,
}

/// Designs every controller (in parallel) and runs every (controller, case) pair.
pub fn run(exp: &GeneralExperiment) -> Result<GeneralResults, Error> {
    let model = design_model(exp)?;
    let t0 = Instant::now();
    let designs = design_all(exp);
    let seconds_design = t0.elapsed().as_secs_f64();
    finish(exp, model, designs, seconds_design, |d| ida::run(exp, d))
}

/// The building's natural frequencies (Hz) and its modal design model (mass ratio and error
/// bounds), which every design and the outputs report.
pub struct DesignModel {
    natural_frequencies_hz: Vec<f64>,
    mass_ratio: f64,
    bounds: (f64, f64),
}

/// [`DesignModel`] of the experiment's building.
pub fn design_model(exp: &GeneralExperiment) -> Result<DesignModel, Error> {
    let structure = |context: &str| {
        let context = context.to_owned();
        move |source| Error::Structure { context, source }
    };
    let natural_frequencies_hz: Vec<f64> = exp
        .building
        .natural_frequencies()
        .map_err(structure("natural frequencies"))?
        .iter()
        .map(|w| w / (2.0 * std::f64::consts::PI))
        .collect();
    let truncation = exp
        .building
        .modal_truncation(exp.design_modes)
        .map_err(structure("design model"))?;
    Ok(DesignModel {
        natural_frequencies_hz,
        mass_ratio: truncation.mass_ratio,
        bounds: (
            truncation.bound_ground_to_displacement,
            truncation.bound_force_to_displacement,
        ),
    })
}

/// Every controller's design, in parallel (a failed design is an outcome with its message).
pub fn design_all(exp: &GeneralExperiment) -> Vec<DesignOutcome> {
    exp.controllers
        .par_iter()
        .map(|c| match c.kind {
            config::Kind::None => DesignOutcome {
                law: None,
                info: None,
                failure: None,
            },
            _ => match match &c.kind {
                config::Kind::Mu { .. } => mu::design(exp, c),
                _ => design::design(exp, c),
            } {
                Ok((law, info)) => DesignOutcome {
                    law: Some(law),
                    info: Some(info),
                    failure: None,
                },
                Err(e) => DesignOutcome {
                    law: None,
                    info: None,
                    failure: Some(e.to_string()),
                },
            },
        })
        .collect()
}

/// The stages after the designs: the fragility check, every (controller, case) run, the IDA
/// (`ida`: [`ida::run`], or a merge's units), J1-J17.
pub fn finish(
    exp: &GeneralExperiment,
    model: DesignModel,
    designs: Vec<DesignOutcome>,
    seconds_design: f64,
    ida: impl FnOnce(&[DesignOutcome]) -> Result<Option<crate::ida::IdaResults>, Error>,
) -> Result<GeneralResults, Error> {
    let DesignModel {
        natural_frequencies_hz,
        mass_ratio,
        bounds,
    } = model;
    let tf = Instant::now();
    let fragility = fragility::assess(exp, &designs)?;
    let seconds_fragility = tf.elapsed().as_secs_f64();
    let baseline = exp
        .controllers
        .iter()
        .position(|c| c.kind == config::Kind::None)
        .expect("validated: an uncontrolled controller");
    let t1 = Instant::now();
    let pairs: Vec<(usize, usize)> = (0..exp.controllers.len())
        .filter(|&i| designs[i].failure.is_none())
        .flat_map(|i| (0..exp.cases.len()).map(move |j| (i, j)))
        .collect();
    let runs: Vec<RunOutcome> = pairs
        .par_iter()
        .map(|&(i, j)| {
            let t = Instant::now();
            let name = format!("{}__{}", exp.controllers[i].name, exp.cases[j].name);
            let result = evaluate::run(exp, designs[i].law.as_ref(), &exp.cases[j], &name);
            RunOutcome {
                controller: i,
                case: j,
                result,
                seconds: t.elapsed().as_secs_f64(),
            }
        })
        .collect();
    let seconds_runs = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let ida = ida(&designs)?;
    let seconds_ida = t2.elapsed().as_secs_f64();
    let weight_n = G_BENCHMARK * exp.building.base_shear_masses().iter().sum::<f64>();
    let find = |i: usize, j: usize| -> Option<&Measured> {
        runs.iter()
            .find(|r| r.controller == i && r.case == j)
            .and_then(|r| r.result.as_ref().ok())
    };
    let criteria = (0..exp.controllers.len())
        .map(|i| {
            (0..exp.cases.len())
                .map(|j| {
                    let (run, unc) = (find(i, j)?, find(baseline, j)?);
                    Some(evaluate::criteria(
                        run,
                        unc,
                        counts(exp, i, &designs[i]),
                        weight_n,
                    ))
                })
                .collect()
        })
        .collect();
    Ok(GeneralResults {
        designs,
        runs,
        criteria,
        baseline,
        natural_frequencies_hz,
        design_mass_ratio: mass_ratio,
        design_bounds: bounds,
        weight_n,
        fragility,
        ida,
        seconds_design,
        seconds_fragility,
        seconds_runs,
        seconds_ida,
    })
}

/// J15-J17 of controller `i`: devices, sensors read, discrete controller states (all 0 for the
/// uncontrolled building).
pub fn counts(exp: &GeneralExperiment, i: usize, d: &DesignOutcome) -> Counts {
    match (&exp.controllers[i].kind, &d.law) {
        (config::Kind::None, _) | (_, None) => Counts {
            devices: 0,
            sensors: 0,
            states: 0,
        },
        (_, Some(l)) => Counts {
            devices: exp.devices_per_story.iter().sum(),
            sensors: exp.sensor_floors.len(),
            states: l.a.nrows(),
        },
    }
}
