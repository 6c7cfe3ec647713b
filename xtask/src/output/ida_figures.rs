//! IDA curves (intensity against peak drift ratio, Vamvatsikos & Cornell's axes) and
//! fragility curves (probability of exceedance against intensity, the fitted lognormal with
//! the empirical fractions as points).

use std::path::Path;

use plotters::prelude::*;

use crate::config::{Experiment, Figure, FigureKind};
use crate::ida::IdaResults;
use crate::output::look;
use crate::output::plot::{self, check, draw_err, figure, tick, Labels, Mesh, Series};
use crate::Error;

/// The given title, or the generated one.
fn title(given: &str, generated: impl FnOnce() -> String) -> String {
    if given.is_empty() {
        generated()
    } else {
        given.to_owned()
    }
}

/// The IDA controllers a figure draws (its own list, or all of the IDA's): their names and
/// colours (each controller's in every figure, crate::output::look).
fn controllers<'a>(exp: &'a Experiment, given: &[usize]) -> (Vec<&'a str>, Vec<RGBColor>) {
    let all = exp.ida.as_ref().map_or(&[][..], |i| &i.controllers[..]);
    let which = if given.is_empty() { all } else { given };
    which
        .iter()
        .map(|&c| (exp.controllers[c].name.as_str(), look::style(exp, c).color))
        .unzip()
}

/// Draws an `ida` or `fragility` figure.
pub fn draw(exp: &Experiment, f: &Figure, r: &IdaResults, path: &Path) -> Result<(), Error> {
    let given = match &f.kind {
        FigureKind::Ida { controllers } | FigureKind::Fragility { controllers, .. } => controllers,
        _ => return Ok(()),
    };
    let (names, colors) = controllers(exp, given);
    draw_with(&f.kind, &f.title, r, &names, &colors, path)
}

/// Draws an `ida` or `fragility` figure (`kind`, `title` empty for the generated one) of the
/// controllers `names`, each in its colour, for an experiment of any schema.
pub fn draw_with(
    kind: &FigureKind,
    title_given: &str,
    r: &IdaResults,
    names: &[&str],
    colors: &[RGBColor],
    path: &Path,
) -> Result<(), Error> {
    let unit = &r.summary.intensity_unit;
    let im = match r.summary.period_s {
        Some(t) => format!("Sa(T1 = {t:.3} s, 5 %)"),
        None => "PGA".to_owned(),
    };
    match kind {
        FigureKind::Ida { .. } => {
            let labels = Labels {
                title: title(title_given, || {
                    format!(
                        "IDA curves of {} ({} motions)",
                        names.join(", "),
                        r.summary.motions.len()
                    )
                }),
                x: "peak story drift ratio (%)".into(),
                y: format!("{im} ({unit})"),
            };
            ida_curves(path, &labels, r, names, colors)
        }
        FigureKind::Fragility {
            limit_drift_ratio, ..
        } => {
            let labels = Labels {
                title: title(title_given, || {
                    format!(
                        "fragility: peak drift ratio above {} %",
                        100.0 * limit_drift_ratio
                    )
                }),
                x: format!("{im} ({unit})"),
                y: "probability of exceedance".into(),
            };
            fragility_curves(path, &labels, r, names, colors, *limit_drift_ratio)
        }
        _ => Ok(()),
    }
}

/// A curve through the origin: (drift ratio in %, intensity) at every intensity up to the
/// first collapse (`collapse[j]`, or no value), then flat at the last intensity without
/// collapse out to the drift ratio `flat` (the flat line of Vamvatsikos & Cornell 2002).
fn ida_points(
    intensities: &[f64],
    ratios: &[Option<f64>],
    collapse: &[bool],
    flat: f64,
) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0, 0.0)];
    for (j, x) in intensities.iter().enumerate() {
        match ratios.get(j).copied().flatten() {
            Some(d) if !collapse.get(j).copied().unwrap_or(false) => out.push((100.0 * d, *x)),
            _ => {
                let last = out.last().map_or(0.0, |p| p.1);
                out.push((100.0 * flat, last));
                break;
            }
        }
    }
    out
}

/// Where a flat line ends: a quarter beyond the largest drift ratio drawn (or the collapse
/// drift ratio, if larger).
fn flat_end(s: &crate::ida::IdaSummary) -> f64 {
    let finite = s
        .curves
        .iter()
        .flat_map(|c| c.peak_drift_ratio.iter().zip(&c.collapse))
        .filter_map(|(d, c)| d.filter(|_| !c))
        .chain(
            s.fractiles
                .iter()
                .flat_map(|f| f.p16.iter().chain(&f.p50).chain(&f.p84))
                .flatten()
                .copied(),
        )
        .fold(0.0_f64, f64::max);
    1.25 * finite.max(s.collapse_drift_ratio.unwrap_or(0.0))
}

/// One controller: every motion's curve (thin) and the 16/50/84 % fractiles (thick, dashed);
/// several: each controller's fractiles in its colour.
fn ida_curves(
    path: &Path,
    labels: &Labels,
    r: &IdaResults,
    names: &[&str],
    colors: &[RGBColor],
) -> Result<(), Error> {
    let s = &r.summary;
    let fig = path.display().to_string();
    let one = names.len() == 1;
    let mut thin: Vec<Series> = Vec::new();
    let flat = flat_end(s);
    if one {
        for c in s.curves.iter().filter(|c| c.controller == names[0]) {
            thin.push(Series {
                label: c.motion.clone(),
                points: ida_points(&s.intensities, &c.peak_drift_ratio, &c.collapse, flat),
                style: None,
            });
        }
    }
    let fractiles: Vec<(usize, [Series; 3])> = names
        .iter()
        .enumerate()
        .filter_map(|(i, n)| {
            s.fractiles
                .iter()
                .find(|f| f.controller == *n)
                .map(|f| (i, f))
        })
        .map(|(i, f)| {
            let mk = |label: String, v: &[Option<f64>]| Series {
                label,
                points: ida_points(
                    &s.intensities,
                    v,
                    &v.iter().map(Option::is_none).collect::<Vec<_>>(),
                    flat,
                ),
                style: None,
            };
            (
                i,
                [
                    mk(format!("{} median", f.controller), &f.p50),
                    mk(format!("{} 16 %", f.controller), &f.p16),
                    mk(format!("{} 84 %", f.controller), &f.p84),
                ],
            )
        })
        .collect();
    let all: Vec<Series> = thin
        .iter()
        .cloned()
        .chain(fractiles.iter().flat_map(|(_, f)| f.iter().cloned()))
        .collect();
    check(&fig, &all)?;
    let (_, x1, _, y1) = plot::bounds(&all, true);
    let mesh = |m: &mut Mesh<'_, '_>| {
        m.x_label_formatter(&tick).y_label_formatter(&tick);
    };
    figure(path, &fig, labels, 70, (0.0..x1, 0.0..y1), mesh, |chart| {
        for t in &thin {
            chart
                .draw_series(LineSeries::new(
                    t.points.iter().copied(),
                    RGBColor(150, 150, 150).mix(0.5).stroke_width(1),
                ))
                .map_err(draw_err(&fig))?;
        }
        for (i, [p50, p16, p84]) in &fractiles {
            let c = colors[*i];
            let label = if one {
                "median".to_owned()
            } else {
                names[*i].to_owned()
            };
            chart
                .draw_series(LineSeries::new(
                    p50.points.iter().copied(),
                    c.stroke_width(3),
                ))
                .map_err(draw_err(&fig))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                });
            for (k, q) in [p16, p84].into_iter().enumerate() {
                let series = chart
                    .draw_series(DashedLineSeries::new(
                        q.points.iter().copied(),
                        6,
                        4,
                        c.stroke_width(2),
                    ))
                    .map_err(draw_err(&fig))?;
                if one && k == 0 {
                    series.label("16 % and 84 %").legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(1))
                    });
                }
            }
        }
        Ok(())
    })
    .map_err(Error::from)
}

/// The lognormal CDF of each fitted controller and its empirical fractions z_j / n_j.
fn fragility_curves(
    path: &Path,
    labels: &Labels,
    r: &IdaResults,
    names: &[&str],
    colors: &[RGBColor],
    limit: f64,
) -> Result<(), Error> {
    let fig = path.display().to_string();
    let xs = &r.summary.intensities;
    let top = xs.last().copied().unwrap_or(1.0) * 1.05;
    let mut fitted = Vec::new();
    let mut points = Vec::new();
    for (i, n) in names.iter().enumerate() {
        let Some(row) = crate::ida::fragility_of(r.fragility.as_deref(), n, limit) else {
            continue;
        };
        let pts: Vec<(f64, f64)> = xs
            .iter()
            .zip(row.analyses.iter().zip(&row.exceedances))
            .filter(|(_, (a, _))| **a > 0)
            .map(|(x, (a, z))| (*x, *z as f64 / *a as f64))
            .collect();
        let label = match (row.median, row.beta) {
            (Some(m), Some(b)) => {
                let curve: Vec<(f64, f64)> = (1..=200)
                    .map(|k| {
                        let x = top * k as f64 / 200.0;
                        (x, crate::ida::fragility::norm_cdf((x / m).ln() / b))
                    })
                    .collect();
                fitted.push((i, curve));
                let u = if row.unstable_fraction > 0.0 {
                    format!(", {:.0} % unstable", 100.0 * row.unstable_fraction)
                } else {
                    String::new()
                };
                format!(
                    "{n}: median {m:.3} {}, beta {b:.2}{u}",
                    r.summary.intensity_unit
                )
            }
            _ => format!("{n}: no fit"),
        };
        points.push((i, label, pts));
    }
    let all: Vec<Series> = points
        .iter()
        .map(|(_, l, p)| Series {
            label: l.clone(),
            points: p.clone(),
            style: None,
        })
        .chain(fitted.iter().map(|(_, c)| Series {
            label: String::new(),
            points: c.clone(),
            style: None,
        }))
        .collect();
    check(&fig, &all)?;
    let mesh = |m: &mut Mesh<'_, '_>| {
        m.x_label_formatter(&tick).y_label_formatter(&tick);
    };
    figure(
        path,
        &fig,
        labels,
        60,
        (0.0..top, 0.0..1.02),
        mesh,
        |chart| {
            for (i, c) in &fitted {
                let col = colors[*i];
                chart
                    .draw_series(LineSeries::new(c.iter().copied(), col.stroke_width(2)))
                    .map_err(draw_err(&fig))?;
            }
            for (i, label, pts) in &points {
                let col = colors[*i];
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, col.filled())))
                    .map_err(draw_err(&fig))?
                    .label(label)
                    .legend(move |(x, y)| Circle::new((x + 8, y), 4, col.filled()));
            }
            Ok(())
        },
    )
    .map_err(Error::from)
}
