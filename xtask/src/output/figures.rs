//! The figures an experiment asks for, drawn from its runs, sweeps, frequency responses and
//! criteria; every series in its controller's look (crate::output::look), forces in kN or MN.

use crate::config::{Experiment, FigureKind, Quantity, Response};
use crate::criteria::ControllerCriteria;
use crate::freq::FrequencyResponse;
use crate::output::look;
use crate::output::plot::{self, Labels, Level, Series};
use crate::output::Staging;
use crate::run::RunResult;
use crate::summary::TradeoffSummary;
use crate::sweeps::MonteCarloResult;
use crate::Error;

/// One criterion of a controller (null without an uncontrolled run to compare with).
pub type Criterion = fn(&ControllerCriteria) -> Option<f64>;

/// The criteria a criteria figure draws: (label, value of a controller's criteria).
pub const CRITERIA_BARS: [(&str, Criterion); 6] = [
    ("peak drift ratio", |c| c.ratios.peak_drift_ratio),
    ("peak acceleration", |c| c.ratios.peak_acceleration),
    ("peak base shear", |c| c.ratios.peak_base_shear),
    ("normed drift ratio", |c| c.ratios.normed_drift_ratio),
    ("normed acceleration", |c| c.ratios.normed_acceleration),
    ("normed base shear", |c| c.ratios.normed_base_shear),
];

/// Values in newtons scaled to kN or MN: the scaled series and the unit.
fn scale_forces(series: &mut [Series]) -> &'static str {
    let max = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1.abs()))
        .fold(0.0, f64::max);
    let (per, unit) = look::force_unit(max);
    for s in series.iter_mut() {
        for p in &mut s.points {
            p.1 /= per;
        }
    }
    unit
}

/// The legend label of a run: `controller (excitation)`.
fn label(exp: &Experiment, r: &RunResult) -> String {
    format!(
        "{} ({})",
        exp.controllers[r.key.controller].name, exp.excitations[r.key.excitation].name
    )
}

/// A drift axis' description: in m, and in % of the story height with a uniform height `h`.
fn drift_axis(what: &str, h: Option<f64>) -> String {
    match h {
        Some(_) => format!("{what} (m; % of the story height)"),
        None => format!("{what} (m)"),
    }
}

/// The given title, or the generated one.
fn title(given: &str, generated: impl FnOnce() -> String) -> String {
    if given.is_empty() {
        generated()
    } else {
        given.to_owned()
    }
}

/// What the figures draw from: `runs` the results of `exp.runs`, in order, the sweeps' and
/// the IDA's results where the experiment has them, `freq` the frequency responses of the
/// `frequency_response` figures, in order, and the criteria of every controller.
pub struct Drawn<'a> {
    pub runs: &'a [RunResult],
    pub mc: Option<&'a MonteCarloResult>,
    pub tradeoff: Option<&'a TradeoffSummary>,
    pub ida: Option<&'a crate::ida::IdaResults>,
    pub freq: &'a [FrequencyResponse],
    pub criteria: &'a [ControllerCriteria],
}

/// Draws every figure of `exp` from `data`. Returns the file names (relative to the output
/// folder).
pub fn draw_all(exp: &Experiment, data: &Drawn<'_>, stage: &Staging) -> Result<Vec<String>, Error> {
    let Drawn {
        runs,
        mc,
        tradeoff,
        ida,
        freq,
        criteria,
    } = *data;
    let mut files = Vec::new();
    let mut freq = freq.iter();
    // a drift axis reads in % of the story height too where every story has the same height
    let h = plot::uniform_height(&exp.structure.heights_m);
    for f in &exp.figures {
        let file = format!("{}.svg", f.file);
        let path = stage.path(&file)?;
        match &f.kind {
            FigureKind::TimeHistory {
                quantity,
                floor,
                runs: which,
            } => {
                // a run that did not finish has nothing to draw (it stands at the top of the
                // report); a figure of such runs only is not drawn
                let which = &finished(runs, which);
                if which.is_empty() {
                    continue;
                }
                let q = *quantity;
                let styles = run_styles(exp, runs, which);
                let mut series: Vec<Series> = which
                    .iter()
                    .zip(styles)
                    .map(|(&i, st)| {
                        let r = &runs[i];
                        let h = &r.history.get(q).values[floor - 1];
                        Series {
                            label: label(exp, r),
                            points: r.history.t.iter().copied().zip(h.iter().copied()).collect(),
                            style: Some(st),
                        }
                    })
                    .collect();
                let mut unit = runs[which[0]].history.get(q).unit.clone();
                if q == Quantity::Force {
                    unit = scale_forces(&mut series).to_owned();
                }
                let labels = Labels {
                    title: title(&f.title, || {
                        format!("{} of {} {}", q.label(), q.place(), floor)
                    }),
                    x: "time (s)".into(),
                    y: if q == Quantity::Drift {
                        format!("drift story {floor} ({unit} and % of the story height)")
                    } else {
                        format!("{} {} {} ({unit})", q.label(), q.place(), floor)
                    },
                };
                if q == Quantity::Drift {
                    let h = exp.structure.heights_m[floor - 1];
                    plot::drift_lines(&path, &labels, &series, h)?;
                } else {
                    plot::lines(&path, &labels, &series)?;
                }
            }
            FigureKind::StoryPeaks {
                quantity,
                runs: which,
            } => {
                let which = &finished(runs, which);
                if which.is_empty() {
                    continue;
                }
                let q = *quantity;
                let styles = run_styles(exp, runs, which);
                let mut series: Vec<Series> = which
                    .iter()
                    .zip(styles)
                    .map(|(&i, st)| Series {
                        label: label(exp, &runs[i]),
                        points: runs[i]
                            .summary
                            .peaks_of(q)
                            .iter()
                            .enumerate()
                            .map(|(i, v)| ((i + 1) as f64, *v))
                            .collect(),
                        style: Some(st),
                    })
                    .collect();
                let mut unit = runs[which[0]].history.get(q).unit.clone();
                if q == Quantity::Force {
                    unit = scale_forces(&mut series).to_owned();
                }
                let labels = Labels {
                    title: title(&f.title, || format!("peak {} per {}", q.label(), q.place())),
                    x: q.place().to_owned(),
                    y: if q == Quantity::Drift {
                        format!("peak drift ({unit}; % of the story height)")
                    } else {
                        format!("peak {} ({unit})", q.label())
                    },
                };
                if q == Quantity::Drift {
                    plot::drift_peaks(&path, &labels, &series, &exp.structure.heights_m)?;
                } else {
                    plot::story_peaks(&path, &labels, &series)?;
                }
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
                        style: Some(look::style(exp, *c)),
                    })
                    .collect();
                let labels = Labels {
                    title: title(&f.title, || {
                        format!(
                            "largest story drift over {} perturbed buildings",
                            mc.summary.samples
                        )
                    }),
                    x: drift_axis("largest peak story drift", h),
                    y: "stable samples".into(),
                };
                plot::histogram(&path, &labels, &series, 30, h)?;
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
                let max = t
                    .points
                    .iter()
                    .map(|p| p.max_peak_force_n)
                    .fold(0.0, f64::max);
                let (per, unit) = look::force_unit(max);
                let series: Vec<Series> = keys
                    .iter()
                    .map(|&(c, par)| Series {
                        label: format!("{c}: {} sweep", par.replace('_', " ")),
                        points: t
                            .points
                            .iter()
                            .filter(|p| p.controller == c && p.parameter == par)
                            .map(|p| (p.max_peak_force_n / per, p.max_peak_drift_m))
                            .collect(),
                        style: exp.controllers.iter().position(|x| x.name == c).map(|i| {
                            let mut st = look::style(exp, i);
                            st.dashed = par == "alpha";
                            st
                        }),
                    })
                    .collect();
                let labels = Labels {
                    title: title(&f.title, || {
                        "peak drift against peak control force".to_owned()
                    }),
                    x: format!("largest peak actuator force ({unit})"),
                    y: drift_axis("largest peak story drift", h),
                };
                plot::pareto(&path, &labels, &series, h)?;
            }
            FigureKind::Ida { .. } | FigureKind::Fragility { .. } => {
                let Some(r) = ida else { continue };
                crate::output::ida_figures::draw(exp, f, r, &path)?;
            }
            FigureKind::Hysteresis {
                story,
                runs: which,
                restoring,
            } => {
                let which = finished(runs, which);
                if which.is_empty() {
                    continue;
                }
                let kind = FigureKind::Hysteresis {
                    story: *story,
                    runs: which,
                    restoring: *restoring,
                };
                crate::output::device_figures::draw(exp, &kind, &f.title, runs, &path)?;
            }
            FigureKind::MrDamper { .. } => {
                crate::output::device_figures::draw(exp, &f.kind, &f.title, runs, &path)?;
            }
            FigureKind::FrequencyResponse { response, .. } => {
                let Some(fr) = freq.next() else { continue };
                frequency_figure(exp, &path, &f.title, *response, fr)?;
            }
            FigureKind::Criteria { controllers } => {
                let series: Vec<Series> = controllers
                    .iter()
                    .map(|&c| Series {
                        label: exp.controllers[c].name.clone(),
                        points: CRITERIA_BARS
                            .iter()
                            .enumerate()
                            .filter_map(|(k, (_, get))| get(&criteria[c]).map(|v| (k as f64, v)))
                            .collect(),
                        style: Some(look::style(exp, c)),
                    })
                    .collect();
                if series.iter().all(|s| s.points.is_empty()) {
                    continue;
                }
                let categories: Vec<String> =
                    CRITERIA_BARS.iter().map(|(n, _)| (*n).to_owned()).collect();
                let labels = Labels {
                    title: title(&f.title, || {
                        "evaluation criteria: ratio to the uncontrolled building (largest over the excitations)".to_owned()
                    }),
                    x: "criterion (peak: J1-J3, normed: J7-J9)".into(),
                    y: "controlled / uncontrolled".into(),
                };
                plot::category_bars(&path, &labels, &categories, &series, Some(1.0))?;
            }
        }
        files.push(file);
    }
    Ok(files)
}

/// The styles of the runs `which`: each its controller's.
/// The runs of `which` that finished.
pub fn finished(runs: &[RunResult], which: &[usize]) -> Vec<usize> {
    which.iter().copied().filter(|&i| runs[i].is_ok()).collect()
}

fn run_styles(exp: &Experiment, runs: &[RunResult], which: &[usize]) -> Vec<plot::Style> {
    let cs: Vec<usize> = which.iter().map(|&i| runs[i].key.controller).collect();
    look::styles(exp, &cs)
}

/// A frequency-response figure: one curve per controller, the natural frequencies marked,
/// and for the design loops each H-infinity norm.
fn frequency_figure(
    exp: &Experiment,
    path: &std::path::Path,
    given: &str,
    response: Response,
    fr: &FrequencyResponse,
) -> Result<(), Error> {
    let cs: Vec<usize> = fr.curves.iter().map(|(c, _)| *c).collect();
    let styles = look::styles(exp, &cs);
    let series: Vec<Series> = fr
        .curves
        .iter()
        .zip(&styles)
        .map(|((c, sigma), st)| Series {
            label: exp.controllers[*c].name.clone(),
            points: fr.w.iter().copied().zip(sigma.iter().copied()).collect(),
            style: Some(*st),
        })
        .collect();
    let marks: Vec<(f64, String)> = exp
        .structure
        .modal
        .frequencies_rad_s
        .iter()
        .enumerate()
        .map(|(i, w)| (*w, format!("w{}", i + 1)))
        .collect();
    let design = response == Response::Design;
    let levels: Vec<Level> = if design {
        fr.summary
            .curves
            .iter()
            .zip(&styles)
            .filter_map(|(c, st)| {
                c.hinf_norm.map(|v| Level {
                    value: v,
                    at: c.peak_frequency_rad_s,
                    style: *st,
                })
            })
            .collect()
    } else {
        Vec::new()
    };
    let unit = &fr.summary.unit;
    let (what, to) = match response {
        Response::Design => (
            "sigma_max of the design loop w -> z".to_owned(),
            "sigma_max (weighted; dashed: its H-infinity norm)".to_owned(),
        ),
        Response::Ground(q) => (
            format!("ground acceleration to {}", q.label()),
            format!("sigma_max, |{}| / |a_g| ({unit})", q.label()),
        ),
    };
    let labels = Labels {
        title: title(given, || format!("frequency response: {what}")),
        x: "frequency (rad/s; w1, w2, ...: natural frequencies)".into(),
        y: to,
    };
    plot::loglog(path, &labels, &series, &marks, &levels)?;
    Ok(())
}
