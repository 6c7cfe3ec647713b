//! The figures an experiment asks for, drawn from its runs and sweeps.

use crate::config::{Experiment, FigureKind, Quantity};
use crate::output::Staging;
use crate::plot::{self, Labels, Series};
use crate::runner::RunResult;
use crate::summary::TradeoffSummary;
use crate::sweeps::MonteCarloResult;
use crate::Error;

fn history(r: &RunResult, q: Quantity) -> &[Vec<f64>] {
    match q {
        Quantity::Displacement => &r.displacement,
        Quantity::Drift => &r.drift,
        Quantity::Acceleration => &r.acceleration,
        Quantity::Force => &r.force,
        Quantity::CoupledError => &r.coupled_error,
    }
}

fn peak_of(r: &RunResult, q: Quantity) -> Vec<f64> {
    match q {
        Quantity::Displacement => r.summary.peak_displacement_m.clone(),
        Quantity::Drift => r.summary.peak_drift_m.clone(),
        Quantity::Acceleration => r.summary.peak_abs_acceleration_mps2.clone(),
        Quantity::Force => r.summary.peak_force_n.clone(),
        Quantity::CoupledError => r.summary.peak_coupled_error_m.clone(),
    }
}

fn find<'a>(runs: &'a [RunResult], c: &str, e: &str) -> Option<&'a RunResult> {
    runs.iter().find(|r| r.controller == c && r.excitation == e)
}

fn place(q: Quantity) -> &'static str {
    if q.per_story() {
        "story"
    } else {
        "floor"
    }
}

/// Draws every figure of `exp`; returns the file names (relative to the output folder).
pub fn draw_all(
    exp: &Experiment,
    runs: &[RunResult],
    mc: Option<&MonteCarloResult>,
    tradeoff: Option<&TradeoffSummary>,
    stage: &Staging,
) -> Result<Vec<String>, Error> {
    let mut files = Vec::new();
    for f in &exp.figures {
        let file = format!("{}.svg", f.file);
        let path = stage.path(&file)?;
        match &f.kind {
            FigureKind::TimeHistory { quantity, floor } => {
                let q = *quantity;
                let mut series = Vec::new();
                for rr in &f.runs {
                    if let Some(r) = find(runs, &rr.controller, &rr.excitation) {
                        let h = &history(r, q)[floor - 1];
                        series.push(Series {
                            label: format!("{} ({})", rr.controller, rr.excitation),
                            points: r.t.iter().copied().zip(h.iter().copied()).collect(),
                        });
                    }
                }
                let title = if f.title.is_empty() {
                    format!("{} of {} {}", q.label(), place(q), floor)
                } else {
                    f.title.clone()
                };
                let labels = Labels {
                    title,
                    x: "time (s)".into(),
                    y: format!("{} {} {} ({})", q.label(), place(q), floor, q.unit()),
                };
                plot::lines(&path, &labels, &series)?;
            }
            FigureKind::StoryPeaks { quantity } => {
                let q = *quantity;
                let mut series = Vec::new();
                for rr in &f.runs {
                    if let Some(r) = find(runs, &rr.controller, &rr.excitation) {
                        series.push(Series {
                            label: format!("{} ({})", rr.controller, rr.excitation),
                            points: peak_of(r, q)
                                .iter()
                                .enumerate()
                                .map(|(i, v)| ((i + 1) as f64, *v))
                                .collect(),
                        });
                    }
                }
                let title = if f.title.is_empty() {
                    format!("peak {} per {}", q.label(), place(q))
                } else {
                    f.title.clone()
                };
                let labels = Labels {
                    title,
                    x: place(q).to_owned(),
                    y: format!("peak {} ({})", q.label(), q.unit()),
                };
                plot::story_peaks(&path, &labels, &series)?;
            }
            FigureKind::Histogram => {
                let Some(mc) = mc else { continue };
                let series: Vec<Series> = mc
                    .max_peak_drift
                    .iter()
                    .filter(|(c, _)| f.controllers.is_empty() || f.controllers.contains(c))
                    .map(|(c, v)| Series {
                        label: c.clone(),
                        points: v.iter().map(|x| (*x, 0.0)).collect(),
                    })
                    .collect();
                let title = if f.title.is_empty() {
                    format!(
                        "largest story drift over {} perturbed buildings",
                        mc.summary.samples
                    )
                } else {
                    f.title.clone()
                };
                let labels = Labels {
                    title,
                    x: "largest peak story drift (m)".into(),
                    y: "stable samples".into(),
                };
                plot::histogram(&path, &labels, &series, 30)?;
            }
            FigureKind::Pareto => {
                let Some(t) = tradeoff else { continue };
                let mut keys: Vec<(String, String)> = Vec::new();
                for p in &t.points {
                    let k = (p.controller.clone(), p.parameter.clone());
                    if !keys.contains(&k) {
                        keys.push(k);
                    }
                }
                let series: Vec<Series> = keys
                    .iter()
                    .map(|(c, par)| Series {
                        label: format!("{c}: {} sweep", par.replace('_', " ")),
                        points: t
                            .points
                            .iter()
                            .filter(|p| &p.controller == c && &p.parameter == par)
                            .map(|p| (p.max_peak_force_n, p.max_peak_drift_m))
                            .collect(),
                    })
                    .collect();
                let title = if f.title.is_empty() {
                    "peak drift against peak control force".to_owned()
                } else {
                    f.title.clone()
                };
                let labels = Labels {
                    title,
                    x: "largest peak actuator force (N)".into(),
                    y: "largest peak story drift (m)".into(),
                };
                plot::pareto(&path, &labels, &series)?;
            }
        }
        files.push(file);
    }
    Ok(files)
}
