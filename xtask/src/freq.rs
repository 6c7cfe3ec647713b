//! Frequency responses of the closed loops (plumb-lti's `singular_values_at` and
//! `hinf_norm`): from the ground acceleration to a response quantity of the building (its
//! largest singular value, the 2-norm of the column G(jw), one curve per controller), and the
//! design loop w -> z of each designed controller (sigma_max, with its H-infinity norm).

use faer::Mat;
use serde::{Deserialize, Serialize};

use plumb_lti::StateSpace;
use plumb_structure::StructuralModel;

use crate::closed_loop::RunLoop;
use crate::config::{Device, Experiment, FigureKind, Quantity, Response};
use crate::design::Designed;
use crate::plant::control_unit;
use crate::Error;

/// Grid points per decade of frequency.
const PER_DECADE: usize = 80;

/// One curve of a frequency-response figure, as summary.json gives it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CurveSummary {
    pub controller: String,
    /// The H-infinity norm of the loop drawn (Bruinsma-Steinbuch): the peak of the curve;
    /// null when the loop is unstable.
    pub hinf_norm: Option<f64>,
    /// Where the peak is (rad/s); null when unstable or approached only as w -> infinity.
    pub peak_frequency_rad_s: Option<f64>,
}

/// A `frequency_response` figure's numbers (summary.json `frequency_responses`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FrequencyResponseSummary {
    /// The figure's file (as in `figures`).
    pub file: String,
    /// `drift`, `coupled_error`, `displacement`, `acceleration` (from the ground
    /// acceleration) or `design` (the design loop w -> z).
    pub response: String,
    /// The unit of the curves' values.
    pub unit: String,
    pub curves: Vec<CurveSummary>,
}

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

/// Log-spaced frequencies from a decade below the first natural frequency to a decade above
/// the last, widened to include `extra` (peak frequencies), with the natural frequencies and
/// `extra` themselves on the grid.
pub fn grid(natural: &[f64], extra: &[f64]) -> Vec<f64> {
    let lo0 = natural.first().copied().unwrap_or(1.0) / 10.0;
    let hi0 = natural.last().copied().unwrap_or(1.0) * 10.0;
    let lo = extra.iter().fold(lo0, |a, &x| a.min(x / 2.0));
    let hi = extra.iter().fold(hi0, |a, &x| a.max(x * 2.0));
    let (l0, l1) = (lo.log10(), hi.log10());
    let m = ((l1 - l0) * PER_DECADE as f64).ceil().max(1.0) as usize;
    let mut w: Vec<f64> = (0..=m)
        .map(|k| 10f64.powf(l0 + (l1 - l0) * k as f64 / m as f64))
        .chain(natural.iter().copied())
        .chain(extra.iter().copied())
        .collect();
    w.sort_by(f64::total_cmp);
    w.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    w
}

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
        let stable = sys.is_stable().map_err(lti("poles"))?;
        let norm = if stable {
            Some(sys.hinf_norm().map_err(lti("H-infinity norm"))?)
        } else {
            None
        };
        systems.push((c, sys, norm));
    }
    let peaks: Vec<f64> = systems
        .iter()
        .filter_map(|(_, _, h)| h.as_ref().map(|h| h.peak_frequency))
        .filter(|w| w.is_finite() && *w > 0.0)
        .collect();
    let w = grid(&exp.structure.modal.frequencies_rad_s, &peaks);
    let mut curves = Vec::new();
    let mut summaries = Vec::new();
    for (c, sys, norm) in &systems {
        let fr = sys
            .frequency_response()
            .map_err(lti("frequency response"))?;
        let sigma: Vec<f64> = w
            .iter()
            .map(|&x| {
                fr.singular_values_at(x)
                    .map(|s| s.first().copied().unwrap_or(0.0))
            })
            .collect::<Result<_, _>>()
            .map_err(lti("singular values"))?;
        if let Some(bad) = sigma.iter().position(|s| !s.is_finite()) {
            return Err(Error::NonFinite {
                what: format!(
                    "figure `{file}`: frequency response of `{}`",
                    exp.controllers[*c].name
                ),
                detail: format!("at {} rad/s", w[bad]),
            });
        }
        summaries.push(CurveSummary {
            controller: exp.controllers[*c].name.clone(),
            hinf_norm: norm.as_ref().map(|h| h.norm),
            peak_frequency_rad_s: norm
                .as_ref()
                .map(|h| h.peak_frequency)
                .filter(|w| w.is_finite()),
        });
        curves.push((*c, sigma));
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
