//! The hinge map figure of a yielding frame (the benchmark's damage picture, Ohtori et al.
//! 2004): the frame's elevation, its members in grey, each connection past first yield a dot
//! near its member end (plumb-structure's `hinge_map`), its size and colour the connection's
//! peak ductility; one panel per controller, side by side, and the colour scale below them.

use std::path::Path;

use plotters::prelude::*;
use plumb_structure::hinge_map::HingeMap;

use crate::output::plot::{draw_err, PlotError};

/// One panel: its title and the run's hinge map (None: the run did not finish, the members
/// alone are drawn).
pub struct Panel<'a> {
    pub title: String,
    pub map: Option<&'a HingeMap>,
}

/// Panel size in pixels (a 20-story frame is about 2.6 times as tall as it is wide), and the
/// height of the colour scale's strip.
const PANEL: (u32, u32) = (360, 820);
const SCALE_STRIP: u32 = 70;

/// The members' grey.
const MEMBER: RGBColor = RGBColor(170, 170, 170);

/// Ductilities at and above this share the darkest colour and the largest dot.
pub const DUCTILITY_CAP: f64 = 4.0;

/// The colour of a plastic connection of peak ductility `mu` (>= 1): from orange at first
/// yield to dark red at [`DUCTILITY_CAP`] and beyond.
pub fn ductility_color(mu: f64) -> RGBColor {
    let t = ((mu - 1.0) / (DUCTILITY_CAP - 1.0)).clamp(0.0, 1.0);
    let mix = |a: u8, b: u8| (f64::from(a) + t * (f64::from(b) - f64::from(a))).round() as u8;
    RGBColor(mix(253, 165), mix(174, 0), mix(97, 38))
}

/// The dot radius (px) of a plastic connection of peak ductility `mu`: 4 px at first yield,
/// 10 px at [`DUCTILITY_CAP`] and beyond.
pub fn ductility_radius(mu: f64) -> i32 {
    (2.0 + 2.0 * mu.clamp(1.0, DUCTILITY_CAP)).round() as i32
}

/// Draws the panels side by side into the SVG file `path` (`frame`: the members, drawn in
/// every panel), the colour scale of the ductility below them. Every plastic connection is
/// one filled circle and nothing else in the figure is (the scale is drawn with rectangles).
pub fn draw(
    path: &Path,
    figure: &str,
    frame: &HingeMap,
    panels: &[Panel<'_>],
) -> Result<(), PlotError> {
    let Some(((x0, x1), (y0, y1))) = frame.extent() else {
        return Err(PlotError::Empty {
            figure: figure.into(),
        });
    };
    if panels.is_empty() {
        return Err(PlotError::Empty {
            figure: figure.into(),
        });
    }
    for p in panels {
        if let Some(m) = p.map {
            if let Some(index) = m.marks.iter().position(|k| {
                !(k.at.0.is_finite() && k.at.1.is_finite() && k.record.max_ductility.is_finite())
            }) {
                return Err(PlotError::NonFinite {
                    figure: figure.into(),
                    series: p.title.clone(),
                    index,
                });
            }
        }
    }
    let n = u32::try_from(panels.len()).unwrap_or(u32::MAX);
    let size = (PANEL.0.saturating_mul(n), PANEL.1 + SCALE_STRIP);
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err(figure))?;
    let (top, strip) = root.split_vertically(PANEL.1);
    let pad = 0.04 * (x1 - x0).max(y1 - y0);
    for (p, area) in panels.iter().zip(top.split_evenly((1, panels.len()))) {
        let mut chart = ChartBuilder::on(&area)
            .caption(&p.title, ("sans-serif", 15))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(40)
            .build_cartesian_2d((x0 - pad)..(x1 + pad), (y0 - pad)..(y1 + pad))
            .map_err(draw_err(figure))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("height (m)")
            .x_labels(4)
            .draw()
            .map_err(draw_err(figure))?;
        chart
            .draw_series(
                frame
                    .members
                    .iter()
                    .map(|&[a, b]| PathElement::new(vec![a, b], MEMBER.stroke_width(1))),
            )
            .map_err(draw_err(figure))?;
        let Some(map) = p.map else { continue };
        // the largest ductilities drawn last, on top
        let mut plastic: Vec<_> = map.plastic().collect();
        plastic.sort_by(|a, b| a.record.max_ductility.total_cmp(&b.record.max_ductility));
        chart
            .draw_series(plastic.iter().map(|k| {
                let mu = k.record.max_ductility;
                Circle::new(k.at, ductility_radius(mu), ductility_color(mu).filled())
            }))
            .map_err(draw_err(figure))?;
    }
    scale(&strip, figure)
}

/// The colour scale: a row of swatches from first yield to the cap, labelled.
fn scale(
    strip: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    figure: &str,
) -> Result<(), PlotError> {
    let font = ("sans-serif", 14).into_font();
    strip
        .draw(&Text::new(
            "peak ductility |phi| / d1 of a plastic connection (dot colour; dot size grows with it):",
            (15, 8),
            font.clone(),
        ))
        .map_err(draw_err(figure))?;
    let steps = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, DUCTILITY_CAP];
    for (i, &mu) in steps.iter().enumerate() {
        let x = 15 + 70 * i as i32;
        strip
            .draw(&Rectangle::new(
                [(x, 32), (x + 30, 50)],
                ductility_color(mu).filled(),
            ))
            .map_err(draw_err(figure))?;
        let label = if mu >= DUCTILITY_CAP {
            format!(">= {mu}")
        } else {
            format!("{mu}")
        };
        strip
            .draw(&Text::new(label, (x + 34, 35), font.clone()))
            .map_err(draw_err(figure))?;
    }
    Ok(())
}
