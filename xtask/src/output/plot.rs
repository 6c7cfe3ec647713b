//! SVG figures (plotters): time histories, per-story peak profiles, histograms, Pareto
//! scatter plots, frequency responses on log axes and grouped bars of criteria. Every
//! function checks its data for non-finite values before drawing.

use std::ops::Range;
use std::path::Path;

use plotters::chart::{ChartContext, MeshStyle};
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// How one series is drawn: its colour and whether its line is dashed (bars and markers use
/// the colour only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    pub color: RGBColor,
    pub dashed: bool,
}

impl Style {
    /// The style of the i-th series of a figure that gives none: the palette in order, solid.
    pub fn nth(i: usize) -> Self {
        Self {
            color: color(i),
            dashed: false,
        }
    }
}

/// One labelled curve or bar group.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    /// (x, y) points; for [`story_peaks`] x is the story number.
    pub points: Vec<(f64, f64)>,
    /// Its look; `None`: the i-th series gets [`Style::nth`].
    pub style: Option<Style>,
}

impl Series {
    fn style_or(&self, i: usize) -> Style {
        self.style.unwrap_or(Style::nth(i))
    }
}

/// Plot labels.
#[derive(Debug, Clone)]
pub struct Labels {
    pub title: String,
    pub x: String,
    pub y: String,
}

pub use crate::error::PlotError;

/// The palette of the series (colour-blind-safe order of the tab10 colours).
pub const PALETTE: [RGBColor; 6] = [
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

/// The plotting area of a figure with axes `X`, `Y` (linear or logarithmic f64 axes) on an
/// SVG canvas.
type AxesChart<'a, X, Y> = ChartContext<
    'a,
    SVGBackend<'a>,
    Cartesian2d<<X as AsRangedCoord>::CoordDescType, <Y as AsRangedCoord>::CoordDescType>,
>;
/// The mesh (grid, ticks, axis descriptions) of an [`AxesChart`], before it is drawn.
type AxesMesh<'a, 'b, X, Y> = MeshStyle<
    'a,
    'b,
    <X as AsRangedCoord>::CoordDescType,
    <Y as AsRangedCoord>::CoordDescType,
    SVGBackend<'a>,
>;

/// The plotting area of a figure with linear f64 axes.
pub(crate) type Chart<'a> =
    ChartContext<'a, SVGBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
/// The mesh of a [`Chart`], before it is drawn.
pub(crate) type Mesh<'a, 'b> = MeshStyle<'a, 'b, RangedCoordf64, RangedCoordf64, SVGBackend<'a>>;

/// A tick-label formatter.
type Fmt<'a> = &'a dyn Fn(&f64) -> String;

/// [`axes_figure`] with linear axes over the ranges `x` and `y` and plotters' own tick labels
/// (before `mesh` adds the kind's tick options).
pub(crate) fn figure(
    path: &Path,
    fig: &str,
    labels: &Labels,
    y_label_area: u32,
    (x, y): (Range<f64>, Range<f64>),
    mesh: impl FnOnce(&mut Mesh<'_, '_>),
    series: impl FnOnce(&mut Chart<'_>) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    axes_figure(
        path,
        fig,
        labels,
        y_label_area,
        (x, y),
        (None, None),
        mesh,
        series,
    )
}

/// The set-up every figure shares, in drawing order: a white `SIZE` canvas, the title, 15 px
/// margins, label areas 45 px (x) and `y_label_area` px (y) wide, axes over the ranges `x`
/// and `y`, the mesh with the axis descriptions and the tick labels `ticks` (x, y; `None`:
/// plotters' own), to which `mesh` adds the kind's options before it is drawn, then the kind's
/// own series (`series`, which labels them for the legend), and last the legend in the upper
/// right corner.
#[allow(clippy::too_many_arguments)]
fn axes_figure<X, Y>(
    path: &Path,
    fig: &str,
    labels: &Labels,
    y_label_area: u32,
    (x, y): (X, Y),
    ticks: (Option<Fmt<'_>>, Option<Fmt<'_>>),
    mesh: impl FnOnce(&mut AxesMesh<'_, '_, X, Y>),
    series: impl FnOnce(&mut AxesChart<'_, X, Y>) -> Result<(), PlotError>,
) -> Result<(), PlotError>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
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
    if let Some(f) = ticks.0 {
        m.x_label_formatter(f);
    }
    if let Some(f) = ticks.1 {
        m.y_label_formatter(f);
    }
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

/// Draws `points` as a line in `st` (dashed or solid), labelled `label` in the legend.
fn line<'a, XC, YC>(
    chart: &mut ChartContext<'a, SVGBackend<'a>, Cartesian2d<XC, YC>>,
    fig: &str,
    points: &[(f64, f64)],
    st: Style,
    width: u32,
    label: &str,
) -> Result<(), PlotError>
where
    XC: Ranged<ValueType = f64>,
    YC: Ranged<ValueType = f64>,
{
    let shape = st.color.stroke_width(width);
    let legend = move |(x, y): (i32, i32)| {
        PathElement::new(vec![(x, y), (x + 20, y)], st.color.stroke_width(2))
    };
    if st.dashed {
        chart
            .draw_series(DashedLineSeries::new(points.iter().copied(), 9, 5, shape))
            .map_err(draw_err(fig))?
            .label(label)
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (7, 0)], st.color.stroke_width(2))
                    + PathElement::new(vec![(12, 0), (19, 0)], st.color.stroke_width(2))
            });
    } else {
        chart
            .draw_series(LineSeries::new(points.iter().copied(), shape))
            .map_err(draw_err(fig))?
            .label(label)
            .legend(legend);
    }
    Ok(())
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
    lines_with(path, labels, series, None)
}

/// [`lines`] of a drift of one story of height `height_m`: each y tick also gives the drift in
/// % of the story height.
pub fn drift_lines(
    path: &Path,
    labels: &Labels,
    series: &[Series],
    height_m: f64,
) -> Result<(), PlotError> {
    lines_with(path, labels, series, Some(height_m))
}

fn lines_with(
    path: &Path,
    labels: &Labels,
    series: &[Series],
    height_m: Option<f64>,
) -> Result<(), PlotError> {
    let fig = path.display().to_string();
    check(&fig, series)?;
    let (x0, x1, y0, y1) = bounds(series, true);
    let percent = |v: &f64| percent_tick(*v, height_m.unwrap_or(1.0));
    let y_fmt: Fmt<'_> = if height_m.is_some() { &percent } else { &tick };
    let area = if height_m.is_some() { 130 } else { 80 };
    let ticks = (None, Some(y_fmt));
    axes_figure(
        path,
        &fig,
        labels,
        area,
        (x0..x1, y0..y1),
        ticks,
        |_| {},
        |chart| {
            for (i, s) in series.iter().enumerate() {
                line(chart, &fig, &s.points, s.style_or(i), 1, &s.label)?;
            }
            Ok(())
        },
    )
}

/// The story height when every story has it (to 1e-12), so that a drift axis can carry its
/// drift ratio.
pub fn uniform_height(heights_m: &[f64]) -> Option<f64> {
    let h0 = *heights_m.first()?;
    heights_m
        .iter()
        .all(|x| (x - h0).abs() <= 1e-12 * h0)
        .then_some(h0)
}

/// A drift tick: metres and, in brackets, % of the story height (three significant digits).
fn percent_tick(v: f64, height_m: f64) -> String {
    let p = 100.0 * v / height_m;
    let p = if p.abs() < 1e-9 { 0.0 } else { p };
    let digits = if p == 0.0 {
        0
    } else {
        (2 - p.abs().log10().floor() as i32).max(0) as usize
    };
    format!("{} ({p:.digits$} %)", tick_label(v))
}

/// Room above the tallest bar for the legend of `n` series in the upper right corner.
fn legend_room(y1: f64, n: usize) -> f64 {
    y1 * (1.05 + 0.07 * n as f64)
}

/// Grouped bars: one group per story (x = story number 1..n), one bar per series.
pub fn story_peaks(path: &Path, labels: &Labels, series: &[Series]) -> Result<(), PlotError> {
    story_peaks_with(path, labels, series, None)
}

/// [`story_peaks`] of drifts, with the drift in % of each story's height (`heights_m`, story 1
/// first): in the y ticks when every story has the same height, else written above each bar.
pub fn drift_peaks(
    path: &Path,
    labels: &Labels,
    series: &[Series],
    heights_m: &[f64],
) -> Result<(), PlotError> {
    story_peaks_with(path, labels, series, Some(heights_m))
}

fn story_peaks_with(
    path: &Path,
    labels: &Labels,
    series: &[Series],
    heights_m: Option<&[f64]>,
) -> Result<(), PlotError> {
    let fig = path.display().to_string();
    check(&fig, series)?;
    let nstories = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(1.0_f64, f64::max);
    let (_, _, _, y1) = bounds(series, true);
    let uniform = heights_m.and_then(uniform_height);
    let on_bars = heights_m.filter(|_| uniform.is_none());
    let percent = |v: &f64| percent_tick(*v, uniform.unwrap_or(1.0));
    let y_fmt: Fmt<'_> = if uniform.is_some() { &percent } else { &tick };
    let area = if uniform.is_some() { 130 } else { 80 };
    let mesh = |m: &mut Mesh<'_, '_>| {
        m.x_labels(nstories as usize + 1).disable_x_mesh();
    };
    let x = 0.5..nstories + 0.5;
    let y1 = legend_room(y1, series.len());
    let ticks = (Some(&story_tick as Fmt<'_>), Some(y_fmt));
    axes_figure(
        path,
        &fig,
        labels,
        area,
        (x, 0.0..y1),
        ticks,
        mesh,
        |chart| {
            for (i, s) in series.iter().enumerate() {
                let off = bars(chart, &fig, series.len(), i, s)?;
                if let Some(h) = on_bars {
                    let font = ("sans-serif", 10).into_font().color(&BLACK);
                    chart
                        .draw_series(s.points.iter().filter_map(|&(x, y)| {
                            let j = (x.round() as usize).checked_sub(1)?;
                            let p = 100.0 * y / h.get(j)?;
                            Some(Text::new(
                                format!("{p:.2}%"),
                                (x + off, y + 0.01 * y1),
                                font.clone(),
                            ))
                        }))
                        .map_err(draw_err(&fig))?;
                }
            }
            Ok(())
        },
    )
}

/// Overlaid histograms of samples (one per series, y values ignored; x are the samples).
/// Histograms of the x values of each series in `bins` bins; with `drift_height_m` (the story
/// height), x is a drift and its ticks also read in % of the story height.
pub fn histogram(
    path: &Path,
    labels: &Labels,
    series: &[Series],
    bins: usize,
    drift_height_m: Option<f64>,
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
    let percent = |v: &f64| percent_tick(*v, drift_height_m.unwrap_or(1.0));
    let x_fmt: Fmt<'_> = if drift_height_m.is_some() {
        &percent
    } else {
        &tick
    };
    axes_figure(
        path,
        &fig,
        labels,
        60,
        (lo..hi, 0.0..ymax * 1.08),
        (Some(x_fmt), None),
        |_| {},
        |chart| {
            for (i, (s, c)) in series.iter().zip(&counts).enumerate() {
                let col = s.style_or(i).color;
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
pub fn pareto(
    path: &Path,
    labels: &Labels,
    series: &[Series],
    drift_height_m: Option<f64>,
) -> Result<(), PlotError> {
    let fig = path.display().to_string();
    check(&fig, series)?;
    let (x0, x1, y0, y1) = bounds(series, false);
    let percent = |v: &f64| percent_tick(*v, drift_height_m.unwrap_or(1.0));
    let y_fmt: Fmt<'_> = if drift_height_m.is_some() {
        &percent
    } else {
        &tick
    };
    let ticks = (Some(&tick as Fmt<'_>), Some(y_fmt));
    axes_figure(
        path,
        &fig,
        labels,
        if drift_height_m.is_some() { 130 } else { 80 },
        (x0..x1, y0..y1),
        ticks,
        |_| {},
        |chart| {
            for (i, s) in series.iter().enumerate() {
                let st = s.style_or(i);
                let c = st.color;
                let mut pts = s.points.clone();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                if st.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(
                            pts.iter().copied(),
                            9,
                            5,
                            c.stroke_width(1),
                        ))
                        .map_err(draw_err(&fig))?;
                    chart
                        .draw_series(pts.iter().map(|&p| TriangleMarker::new(p, 5, c.filled())))
                        .map_err(draw_err(&fig))?
                        .label(&s.label)
                        .legend(move |(x, y)| TriangleMarker::new((x + 8, y), 5, c.filled()));
                } else {
                    chart
                        .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(1)))
                        .map_err(draw_err(&fig))?;
                    chart
                        .draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))
                        .map_err(draw_err(&fig))?
                        .label(&s.label)
                        .legend(move |(x, y)| Circle::new((x + 8, y), 4, c.filled()));
                }
            }
            Ok(())
        },
    )
}

/// A level drawn on a [`loglog`] figure: a horizontal dashed line at `value` in `style`'s
/// colour and a marker at (`at`, `value`) (no marker when `at` is `None`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Level {
    pub value: f64,
    pub at: Option<f64>,
    pub style: Style,
}

/// Curves on log-log axes (frequency responses), with vertical grey lines at `marks` (x,
/// label) and the `levels` of the curves.
pub fn loglog(
    path: &Path,
    labels: &Labels,
    series: &[Series],
    marks: &[(f64, String)],
    levels: &[Level],
) -> Result<(), PlotError> {
    let fig = path.display().to_string();
    check(&fig, series)?;
    let positive = |v: f64| v > 0.0 && v.is_finite();
    let pts = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts.filter(|(x, y)| positive(*x) && positive(*y)) {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    for l in levels.iter().filter(|l| positive(l.value)) {
        y0 = y0.min(l.value);
        y1 = y1.max(l.value);
    }
    if !(x1 > x0 && y1 >= y0) {
        return Err(PlotError::Empty { figure: fig });
    }
    let (y0, y1) = (y0 / 2.0, y1 * 2.0);
    let ticks = (Some(&tick as Fmt<'_>), Some(&tick as Fmt<'_>));
    let ranges = ((x0..x1).log_scale(), (y0..y1).log_scale());
    axes_figure(
        path,
        &fig,
        labels,
        80,
        ranges,
        ticks,
        |_| {},
        |chart| {
            let grey = RGBColor(150, 150, 150);
            let font = ("sans-serif", 12).into_font().color(&grey);
            let mut last = 0.0_f64;
            for (x, label) in marks.iter().filter(|(x, _)| (x0..=x1).contains(x)) {
                // A label only where it does not run into the previous one.
                let label = if last == 0.0 || (x / last).log10() > 0.05 {
                    last = *x;
                    label.clone()
                } else {
                    String::new()
                };
                chart
                    .draw_series(DashedLineSeries::new(
                        [(*x, y0), (*x, y1)],
                        4,
                        4,
                        grey.stroke_width(1),
                    ))
                    .map_err(draw_err(&fig))?;
                chart
                    .draw_series([Text::new(label, (*x * 1.02, y1 / 1.25), font.clone())])
                    .map_err(draw_err(&fig))?;
            }
            for (i, s) in series.iter().enumerate() {
                let p: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .copied()
                    .filter(|(x, y)| positive(*x) && positive(*y))
                    .collect();
                line(chart, &fig, &p, s.style_or(i), 2, &s.label)?;
            }
            for l in levels.iter().filter(|l| positive(l.value)) {
                let c = l.style.color;
                chart
                    .draw_series(DashedLineSeries::new(
                        [(x0, l.value), (x1, l.value)],
                        6,
                        6,
                        c.mix(0.7).stroke_width(1),
                    ))
                    .map_err(draw_err(&fig))?;
                if let Some(at) = l.at.filter(|w| (x0..=x1).contains(w)) {
                    chart
                        .draw_series([Circle::new((at, l.value), 5, c.stroke_width(2))])
                        .map_err(draw_err(&fig))?;
                }
            }
            Ok(())
        },
    )
}

/// The bars of series `i` of `k` in a group of bars per x (each 0.8 / k wide, side by side
/// over [x - 0.4, x + 0.4]), labelled for the legend; returns the series' offset from x.
fn bars(
    chart: &mut Chart<'_>,
    fig: &str,
    k: usize,
    i: usize,
    s: &Series,
) -> Result<f64, PlotError> {
    let width = 0.8 / k.max(1) as f64;
    let c = s.style_or(i).color;
    let off = -0.4 + width * i as f64;
    chart
        .draw_series(s.points.iter().map(|&(x, y)| {
            Rectangle::new([(x + off, 0.0), (x + off + width * 0.95, y)], c.filled())
        }))
        .map_err(draw_err(fig))?
        .label(&s.label)
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], c.filled()));
    Ok(off)
}

/// Grouped bars over named categories: one group per category, one bar per series (x of
/// each point = the category's index, from 0), with a horizontal black line at `reference`.
pub fn category_bars(
    path: &Path,
    labels: &Labels,
    categories: &[String],
    series: &[Series],
    reference: Option<f64>,
) -> Result<(), PlotError> {
    let fig = path.display().to_string();
    check(&fig, series)?;
    let (_, _, _, y1) = bounds(series, true);
    let y1 = legend_room(reference.map_or(y1, |r| y1.max(r)), series.len());
    let n = categories.len();
    let name = |v: &f64| {
        let i = v.round();
        if (v - i).abs() < 1e-9 && i >= 0.0 {
            categories.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    let mesh = |m: &mut Mesh<'_, '_>| {
        m.x_labels(n + 1).disable_x_mesh();
    };
    let ticks = (Some(&name as Fmt<'_>), Some(&tick as Fmt<'_>));
    let x = -0.5..n as f64 - 0.5;
    axes_figure(path, &fig, labels, 80, (x, 0.0..y1), ticks, mesh, |chart| {
        for (i, s) in series.iter().enumerate() {
            bars(chart, &fig, series.len(), i, s)?;
        }
        if let Some(r) = reference {
            chart
                .draw_series(LineSeries::new(
                    [(-0.5, r), (n as f64 - 0.5, r)],
                    BLACK.stroke_width(2),
                ))
                .map_err(draw_err(&fig))?;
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
