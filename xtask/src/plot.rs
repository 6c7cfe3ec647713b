//! SVG figures (plotters): time histories, per-story peak profiles, histograms and Pareto
//! scatter plots. Every function checks its data for non-finite values before drawing.

use std::ops::Range;
use std::path::Path;

use plotters::chart::{ChartContext, MeshStyle};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// One labelled curve or bar group.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    /// (x, y) points; for [`story_peaks`] x is the story number.
    pub points: Vec<(f64, f64)>,
}

/// Plot labels.
#[derive(Debug, Clone)]
pub struct Labels {
    pub title: String,
    pub x: String,
    pub y: String,
}

/// Plotting errors (drawing or bad data).
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("figure `{figure}`: series `{series}` has a non-finite value at point {index}")]
    NonFinite {
        figure: String,
        series: String,
        index: usize,
    },
    #[error("figure `{figure}`: nothing to draw")]
    Empty { figure: String },
    #[error("figure `{figure}`: drawing failed: {detail}")]
    Draw { figure: String, detail: String },
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

pub(crate) fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

const SIZE: (u32, u32) = (900, 540);

pub(crate) fn check(figure: &str, series: &[Series]) -> Result<(), PlotError> {
    if series.iter().all(|s| s.points.is_empty()) {
        return Err(PlotError::Empty {
            figure: figure.into(),
        });
    }
    for s in series {
        if let Some(index) = s
            .points
            .iter()
            .position(|(x, y)| !x.is_finite() || !y.is_finite())
        {
            return Err(PlotError::NonFinite {
                figure: figure.into(),
                series: s.label.clone(),
                index,
            });
        }
    }
    Ok(())
}

pub(crate) fn draw_err<E: std::fmt::Debug>(figure: &str) -> impl Fn(E) -> PlotError + '_ {
    move |e| PlotError::Draw {
        figure: figure.into(),
        detail: format!("{e:?}"),
    }
}

pub(crate) fn bounds(series: &[Series], include_zero: bool) -> (f64, f64, f64, f64) {
    let pts = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if include_zero {
        y0 = y0.min(0.0);
        y1 = y1.max(0.0);
    }
    let pad = |a: f64, b: f64| {
        let w = (b - a).abs().max(1e-12 * a.abs().max(b.abs())).max(1e-300);
        (a - 0.05 * w, b + 0.05 * w)
    };
    let (x0, x1) = if x1 > x0 { (x0, x1) } else { pad(x0, x1) };
    let (y0, y1) = pad(y0, y1);
    (x0, x1, y0, y1)
}

/// The plotting area of every figure: f64 axes on an SVG canvas.
pub(crate) type Chart<'a> =
    ChartContext<'a, SVGBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
/// The mesh (grid, ticks, axis descriptions) of a [`Chart`], before it is drawn.
pub(crate) type Mesh<'a, 'b> = MeshStyle<'a, 'b, RangedCoordf64, RangedCoordf64, SVGBackend<'a>>;

/// The set-up every figure shares, in drawing order: a white `SIZE` canvas, the title, 15 px
/// margins, label areas 45 px (x) and `y_label_area` px (y) wide, axes over the ranges `x`
/// and `y`, the mesh with the axis descriptions (`mesh` adds the kind's tick options before
/// it is drawn), then the kind's own series (`series`, which labels them for the legend), and
/// last the legend in the upper right corner.
pub(crate) fn figure(
    path: &Path,
    fig: &str,
    labels: &Labels,
    y_label_area: u32,
    (x, y): (Range<f64>, Range<f64>),
    mesh: impl FnOnce(&mut Mesh<'_, '_>),
    series: impl FnOnce(&mut Chart<'_>) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err(fig))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(&labels.title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(y_label_area)
        .build_cartesian_2d(x, y)
        .map_err(draw_err(fig))?;
    let mut m = chart.configure_mesh();
    m.x_desc(&labels.x).y_desc(&labels.y);
    mesh(&mut m);
    m.draw().map_err(draw_err(fig))?;
    series(&mut chart)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(draw_err(fig))?;
    root.present().map_err(draw_err(fig))
}

/// [`tick_label`] in the form plotters' label formatters take.
pub(crate) fn tick(v: &f64) -> String {
    tick_label(*v)
}

/// Story numbers (1, 2, ...) at the integer ticks of a [`story_peaks`] axis, nothing between.
fn story_tick(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-9 && *v >= 1.0 {
        format!("{}", v.round() as i64)
    } else {
        String::new()
    }
}

/// Lines y(x) for each series (time histories, sweeps).
pub fn lines(path: &Path, labels: &Labels, series: &[Series]) -> Result<(), PlotError> {
    let fig = path.display().to_string();
    check(&fig, series)?;
    let (x0, x1, y0, y1) = bounds(series, true);
    let mesh = |m: &mut Mesh<'_, '_>| {
        m.y_label_formatter(&tick);
    };
    figure(path, &fig, labels, 80, (x0..x1, y0..y1), mesh, |chart| {
        for (i, s) in series.iter().enumerate() {
            let c = color(i);
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(1)))
                .map_err(draw_err(&fig))?
                .label(&s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        Ok(())
    })
}

/// Grouped bars: one group per story (x = story number 1..n), one bar per series.
pub fn story_peaks(path: &Path, labels: &Labels, series: &[Series]) -> Result<(), PlotError> {
    let fig = path.display().to_string();
    check(&fig, series)?;
    let nstories = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(1.0_f64, f64::max);
    let (_, _, _, y1) = bounds(series, true);
    let mesh = |m: &mut Mesh<'_, '_>| {
        m.x_labels(nstories as usize + 1)
            .x_label_formatter(&story_tick)
            .y_label_formatter(&tick)
            .disable_x_mesh();
    };
    let x = 0.5..nstories + 0.5;
    figure(path, &fig, labels, 80, (x, 0.0..y1), mesh, |chart| {
        let k = series.len().max(1) as f64;
        let width = 0.8 / k;
        for (i, s) in series.iter().enumerate() {
            let c = color(i);
            let off = -0.4 + width * i as f64;
            chart
                .draw_series(s.points.iter().map(|&(x, y)| {
                    Rectangle::new([(x + off, 0.0), (x + off + width * 0.95, y)], c.filled())
                }))
                .map_err(draw_err(&fig))?
                .label(&s.label)
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], c.filled()));
        }
        Ok(())
    })
}

/// Overlaid histograms of samples (one per series, y values ignored; x are the samples).
pub fn histogram(
    path: &Path,
    labels: &Labels,
    series: &[Series],
    bins: usize,
) -> Result<(), PlotError> {
    let fig = path.display().to_string();
    check(&fig, series)?;
    let (lo, hi, _, _) = bounds(series, false);
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    let bins = bins.max(1);
    let w = (hi - lo) / bins as f64;
    let counts: Vec<Vec<usize>> = series
        .iter()
        .map(|s| {
            let mut c = vec![0usize; bins];
            for &(x, _) in &s.points {
                let b = (((x - lo) / w) as usize).min(bins - 1);
                c[b] += 1;
            }
            c
        })
        .collect();
    let ymax = counts.iter().flatten().copied().max().unwrap_or(1).max(1) as f64;
    let mesh = |m: &mut Mesh<'_, '_>| {
        m.x_label_formatter(&tick);
    };
    figure(
        path,
        &fig,
        labels,
        60,
        (lo..hi, 0.0..ymax * 1.08),
        mesh,
        |chart| {
            for (i, (s, c)) in series.iter().zip(&counts).enumerate() {
                let col = color(i);
                chart
                    .draw_series(c.iter().enumerate().filter(|(_, n)| **n > 0).map(|(b, n)| {
                        let x = lo + w * b as f64;
                        Rectangle::new([(x, 0.0), (x + w, *n as f64)], col.mix(0.45).filled())
                    }))
                    .map_err(draw_err(&fig))?
                    .label(&s.label)
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 15, y + 5)], col.mix(0.6).filled())
                    });
            }
            Ok(())
        },
    )
}

/// Scatter points joined by lines, one series per design family (Pareto fronts).
pub fn pareto(path: &Path, labels: &Labels, series: &[Series]) -> Result<(), PlotError> {
    let fig = path.display().to_string();
    check(&fig, series)?;
    let (x0, x1, y0, y1) = bounds(series, false);
    let mesh = |m: &mut Mesh<'_, '_>| {
        m.x_label_formatter(&tick).y_label_formatter(&tick);
    };
    figure(path, &fig, labels, 80, (x0..x1, y0..y1), mesh, |chart| {
        for (i, s) in series.iter().enumerate() {
            let c = color(i);
            let mut pts = s.points.clone();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(1)))
                .map_err(draw_err(&fig))?;
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))
                .map_err(draw_err(&fig))?
                .label(&s.label)
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, c.filled()));
        }
        Ok(())
    })
}

/// An axis tick label a reader can take in at a glance: plain decimals for moderate magnitudes
/// (0.05, 1.5, 250), scientific notation only for very small or large ones, and exact zero for
/// the round-off that plotters' tick positions carry (-2.8e-17 at the origin).
fn tick_label(v: f64) -> String {
    let a = v.abs();
    if a < 1e-12 {
        "0".to_string()
    } else if (1e-3..1e5).contains(&a) {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{v:.2e}")
    }
}

#[cfg(test)]
mod tick_tests {
    use super::tick_label;

    #[test]
    fn tick_labels_are_plain_where_they_can_be() {
        assert_eq!(tick_label(-2.776e-17), "0");
        assert_eq!(tick_label(0.15), "0.15");
        assert_eq!(tick_label(-0.05), "-0.05");
        assert_eq!(tick_label(2.5), "2.5");
        assert_eq!(tick_label(3.0e6), "3.00e6");
        assert_eq!(tick_label(2.0e-4), "2.00e-4");
    }
}
