//! Frequency responses of the closed loops (plumb-lti's `singular_values_at` and
//! `hinf_norm`): from the ground acceleration to a response quantity of the building (its
//! largest singular value, the 2-norm of the column G(jw), one curve per controller), and the
//! design loop w -> z of each designed controller (sigma_max, with its H-infinity norm).

use faer::Mat;
use serde::{Deserialize, Serialize};

use plumb_assess::freq::{sigma_max_curves, FreqError};
use plumb_lti::StateSpace;
use plumb_structure::StructuralModel;

use crate::closed_loop::RunLoop;
use crate::config::{Device, Experiment, FigureKind, Quantity, Response};
use crate::design::Designed;
use crate::plant::control_unit;
pub use crate::summary::{CurveSummary, FrequencyResponseSummary};
use crate::Error;

/// A computed frequency-response figure: its summary, the grid and each curve's values.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FrequencyResponse {
    pub summary: FrequencyResponseSummary,
    /// Frequencies (rad/s), increasing.
    pub w: Vec<f64>,
    /// (controller index, sigma_max at each frequency).
    pub curves: Vec<(usize, Vec<f64>)>,
}

fn lti(what: &str) -> impl Fn(plumb_lti::LtiError) -> Error + '_ {
    move |e| Error::NotAvailable {
        what: format!("frequency response {what}: {e}"),
    }
}

/// The response keyword of summary.json and its unit.
fn describe(response: Response) -> (&'static str, &'static str) {
    match response {
        Response::Ground(Quantity::Displacement) => ("displacement", "s^2"),
        Response::Ground(Quantity::Drift) => ("drift", "s^2"),
        Response::Ground(Quantity::CoupledError) => ("coupled_error", "s^2"),
        Response::Ground(Quantity::Acceleration) => ("acceleration", "1"),
        Response::Ground(Quantity::Force) => ("force", "kg"),
        Response::Design => ("design", "1 (weighted)"),
    }
}

/// The loop of controller `c` from the ground acceleration to the physical rows `prefix<i>`
/// of its run loop, premultiplied by `left` (the coupling matrix) when given.
fn ground_loop(
    exp: &Experiment,
    lp: &RunLoop,
    prefix: &str,
    left: Option<&Mat<f64>>,
) -> Result<StateSpace, Error> {
    let sys = lp.system();
    let n = exp.structure.nfloors();
    let rows: Vec<usize> = (1..=n)
        .map(|i| {
            let name = format!("{prefix}{i}");
            sys.output_names
                .iter()
                .position(|o| *o == name)
                .ok_or_else(|| Error::NotAvailable {
                    what: format!("closed loop output `{name}`"),
                })
        })
        .collect::<Result<_, _>>()?;
    let g = sys
        .select_outputs(&rows)
        .and_then(|s| s.select_inputs(&[0]))
        .map_err(lti("subsystem"))?;
    match left {
        None => Ok(g),
        Some(l) => StateSpace::new(g.a.clone(), g.b.clone(), l * &g.c, l * &g.d)
            .map_err(lti("coupled error")),
    }
}

/// The design loop w -> z of a designed controller: its design plant closed with it.
pub fn design_loop(
    exp: &Experiment,
    model: &StructuralModel,
    d: &Designed,
) -> Result<Option<StateSpace>, Error> {
    let (Some(p), Some(k)) = (&d.plant, &d.controller) else {
        return Ok(None);
    };
    let lp = RunLoop::new(model, p, Some(k), &Device::Linear, &control_unit(exp)).map_err(|e| {
        Error::NotAvailable {
            what: format!("design loop of `{}`: {e}", exp.controllers[d.index].name),
        }
    })?;
    lp.regulated().map(Some).map_err(lti("design loop"))
}

pub use plumb_assess::freq::grid;

/// The curves of one `frequency_response` figure over `controllers`.
#[allow(clippy::too_many_arguments)]
pub fn frequency_response(
    exp: &Experiment,
    model: &StructuralModel,
    designs: &[Designed],
    design_failures: &[Option<String>],
    loops: &[RunLoop],
    file: &str,
    response: Response,
    controllers: &[usize],
) -> Result<FrequencyResponse, Error> {
    let n = exp.structure.nfloors();
    let coupling = match response {
        Response::Ground(Quantity::CoupledError) => Some(
            plumb_sync::coupling_matrix(n, &exp.regulated.alpha).map_err(|e| {
                Error::NotAvailable {
                    what: format!("coupling matrix: {e}"),
                }
            })?,
        ),
        _ => None,
    };
    let mut systems = Vec::new();
    for &c in controllers {
        // a failed design has no loop; a clipped-optimal loop through its MR dampers is not
        // linear (its primary's linear loop is the primary's curve)
        if design_failures[c].is_some()
            || matches!(
                exp.controllers[c].design,
                crate::config::Design::ClippedOptimal { .. }
            )
        {
            continue;
        }
        let sys = match response {
            Response::Design => match design_loop(exp, model, &designs[c])? {
                Some(s) => s,
                None => continue,
            },
            Response::Ground(q) => {
                let prefix = match q {
                    Quantity::Displacement | Quantity::CoupledError => "disp_floor",
                    Quantity::Drift => "drift_story",
                    Quantity::Acceleration => "acc_abs_floor",
                    Quantity::Force => {
                        return Err(Error::NotAvailable {
                            what: format!("figure `{file}`: a frequency response of the force"),
                        })
                    }
                };
                ground_loop(exp, &loops[c], prefix, coupling.as_ref())?
            }
        };
        systems.push((c, sys));
    }
    let loops: Vec<StateSpace> = systems.iter().map(|(_, s)| s.clone()).collect();
    let (w, computed) =
        sigma_max_curves(&loops, &exp.structure.modal.frequencies_rad_s).map_err(|e| match e {
            FreqError::Lti { what, source } => lti(what)(source),
            FreqError::NonFinite { system, frequency } => Error::NonFinite {
                what: format!(
                    "figure `{file}`: frequency response of `{}`",
                    exp.controllers[systems[system].0].name
                ),
                detail: format!("at {frequency} rad/s"),
            },
        })?;
    let mut curves = Vec::new();
    let mut summaries = Vec::new();
    for ((c, _), curve) in systems.iter().zip(computed) {
        let norm = curve.hinf;
        summaries.push(CurveSummary {
            controller: exp.controllers[*c].name.clone(),
            hinf_norm: norm.as_ref().map(|h| h.norm),
            peak_frequency_rad_s: norm
                .as_ref()
                .map(|h| h.peak_frequency)
                .filter(|w| w.is_finite()),
        });
        curves.push((*c, curve.sigma_max));
    }
    let (keyword, unit) = describe(response);
    Ok(FrequencyResponse {
        summary: FrequencyResponseSummary {
            file: file.to_owned(),
            response: keyword.to_owned(),
            unit: unit.to_owned(),
            curves: summaries,
        },
        w,
        curves,
    })
}

/// The curves of every `frequency_response` figure of `exp`, in figure order.
pub fn all(
    exp: &Experiment,
    model: &StructuralModel,
    designs: &[Designed],
    design_failures: &[Option<String>],
    loops: &[RunLoop],
) -> Result<Vec<FrequencyResponse>, Error> {
    exp.figures
        .iter()
        .filter_map(|f| match &f.kind {
            FigureKind::FrequencyResponse {
                response,
                controllers,
            } => Some(frequency_response(
                exp,
                model,
                designs,
                design_failures,
                loops,
                &format!("{}.svg", f.file),
                *response,
                controllers,
            )),
            _ => None,
        })
        .collect()
}
