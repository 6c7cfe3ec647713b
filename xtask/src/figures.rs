//! The figures an experiment asks for, drawn from its runs and sweeps.

use crate::config::{Experiment, FigureKind, Quantity};
use crate::output::Staging;
use crate::plot::{self, Labels, Series};
use crate::run::RunResult;
use crate::summary::{RunSummary, TradeoffSummary};
use crate::sweeps::MonteCarloResult;
use crate::Error;

fn peak_of(r: &RunSummary, q: Quantity) -> &[f64] {
    match q {
        Quantity::Displacement => &r.peak_displacement_m,
        Quantity::Drift => &r.peak_drift_m,
        Quantity::Acceleration => &r.peak_abs_acceleration_mps2,
        Quantity::Force => &r.peak_force_n,
        Quantity::CoupledError => &r.peak_coupled_error_m,
    }
}

/// The legend label of a run: `controller (excitation)`.
fn label(exp: &Experiment, r: &RunResult) -> String {
    format!(
        "{} ({})",
        exp.controllers[r.key.controller].name, exp.excitations[r.key.excitation].name
    )
}

/// The given title, or the generated one.
fn title(given: &str, generated: impl FnOnce() -> String) -> String {
    if given.is_empty() {
        generated()
    } else {
        given.to_owned()
    }
}

/// Draws every figure of `exp`; `runs` are the results of `exp.runs`, in order. Returns the
/// file names (relative to the output folder).
pub fn draw_all(
    exp: &Experiment,
    runs: &[RunResult],
    mc: Option<&MonteCarloResult>,
    tradeoff: Option<&TradeoffSummary>,
    ida: Option<&crate::ida::IdaResults>,
    stage: &Staging,
) -> Result<Vec<String>, Error> {
    let mut files = Vec::new();
    for f in &exp.figures {
        let file = format!("{}.svg", f.file);
        let path = stage.path(&file)?;
        match &f.kind {
            FigureKind::TimeHistory {
                quantity,
                floor,
                runs: which,
            } => {
                let q = *quantity;
                let series: Vec<Series> = which
                    .iter()
                    .map(|&i| {
                        let r = &runs[i];
                        let h = &r.history.get(q).values[floor - 1];
                        Series {
                            label: label(exp, r),
                            points: r.history.t.iter().copied().zip(h.iter().copied()).collect(),
                        }
                    })
                    .collect();
                let unit = &runs[which[0]].history.get(q).unit;
                let labels = Labels {
                    title: title(&f.title, || {
                        format!("{} of {} {}", q.label(), q.place(), floor)
                    }),
                    x: "time (s)".into(),
                    y: format!("{} {} {} ({unit})", q.label(), q.place(), floor),
                };
                plot::lines(&path, &labels, &series)?;
            }
            FigureKind::StoryPeaks {
                quantity,
                runs: which,
            } => {
                let q = *quantity;
                let series: Vec<Series> = which
                    .iter()
                    .map(|&i| Series {
                        label: label(exp, &runs[i]),
                        points: peak_of(&runs[i].summary, q)
                            .iter()
                            .enumerate()
                            .map(|(i, v)| ((i + 1) as f64, *v))
                            .collect(),
                    })
                    .collect();
                let unit = &runs[which[0]].history.get(q).unit;
                let labels = Labels {
                    title: title(&f.title, || format!("peak {} per {}", q.label(), q.place())),
                    x: q.place().to_owned(),
                    y: format!("peak {} ({unit})", q.label()),
                };
                plot::story_peaks(&path, &labels, &series)?;
            }
            FigureKind::Histogram { controllers } => {
                let Some(mc) = mc else { continue };
                let series: Vec<Series> = mc
                    .max_peak_drift
                    .iter()
                    .filter(|(c, _)| controllers.is_empty() || controllers.contains(c))
                    .map(|(c, v)| Series {
                        label: exp.controllers[*c].name.clone(),
                        points: v.iter().map(|x| (*x, 0.0)).collect(),
                    })
                    .collect();
                let labels = Labels {
                    title: title(&f.title, || {
                        format!(
                            "largest story drift over {} perturbed buildings",
                            mc.summary.samples
                        )
                    }),
                    x: "largest peak story drift (m)".into(),
                    y: "stable samples".into(),
                };
                plot::histogram(&path, &labels, &series, 30)?;
            }
            FigureKind::Pareto => {
                let Some(t) = tradeoff else { continue };
                let mut keys: Vec<(&str, &str)> = Vec::new();
                for p in &t.points {
                    let k = (p.controller.as_str(), p.parameter.as_str());
                    if !keys.contains(&k) {
                        keys.push(k);
                    }
                }
                let series: Vec<Series> = keys
                    .iter()
                    .map(|&(c, par)| Series {
                        label: format!("{c}: {} sweep", par.replace('_', " ")),
                        points: t
                            .points
                            .iter()
                            .filter(|p| p.controller == c && p.parameter == par)
                            .map(|p| (p.max_peak_force_n, p.max_peak_drift_m))
                            .collect(),
                    })
                    .collect();
                let labels = Labels {
                    title: title(&f.title, || {
                        "peak drift against peak control force".to_owned()
                    }),
                    x: "largest peak actuator force (N)".into(),
                    y: "largest peak story drift (m)".into(),
                };
                plot::pareto(&path, &labels, &series)?;
            }
            FigureKind::Ida { .. } | FigureKind::Fragility { .. } => {
                let Some(r) = ida else { continue };
                crate::ida::figures::draw(exp, f, r, &path)?;
            }
            FigureKind::Hysteresis { .. } | FigureKind::MrDamper { .. } => {
                crate::device_figures::draw(exp, &f.kind, &f.title, runs, &path)?;
            }
        }
        files.push(file);
    }
    Ok(files)
}
