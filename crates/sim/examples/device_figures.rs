//! Figure data of the device models, as SVG (plotters) and CSV in `target/figures/`:
//!
//! - `mr_damper_loops.svg` / `.csv`: the MR damper of Spencer et al. (1997) at their test
//!   conditions (2.5 Hz, 1.5 cm, 0 / 0.75 / 1.5 / 2.25 V), force against displacement and
//!   against velocity over the third (steady) cycle;
//! - `yielding_hysteresis.svg` / `.csv`: story shear against drift of the first story of the
//!   seed building (built by hand, yield drift 0.4 times the linear peak, Bouc-Wen n = 2,
//!   post-yield ratio 0.1) under the first 20 s of El Centro with a test controller.
//!
//! `cargo run -p plumb-sim --example device_figures [--release]`
#![allow(clippy::needless_range_loop)]

#[path = "../tests/common/mod.rs"]
mod common;

use std::error::Error;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use common::*;
use faer::Mat;
use plotters::prelude::*;
use plumb_sim::{
    BoucWenStory, ClosedLoop, ClosedLoopOptions, Device, Disturbance, EvaluationLoop,
    EvaluationOptions, HystereticStories, MrDamper,
};

const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
];

type Curve = (String, Vec<(f64, f64)>);

fn range(curves: &[Curve], pick: impl Fn(&(f64, f64)) -> f64) -> std::ops::Range<f64> {
    let (lo, hi) = curves
        .iter()
        .flat_map(|c| c.1.iter().map(&pick))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let pad = 0.05 * (hi - lo).max(1e-300);
    lo - pad..hi + pad
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    (xl, yl): (&str, &str),
    curves: &[Curve],
) -> Result<(), Box<dyn Error>>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(range(curves, |p| p.0), range(curves, |p| p.1))?;
    chart.configure_mesh().x_desc(xl).y_desc(yl).draw()?;
    for (i, (label, pts)) in curves.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

fn mr_loops(dir: &Path) -> Result<(), Box<dyn Error>> {
    let damper = MrDamper::spencer_1997();
    let (cycles, spc) = (3, 400);
    let mut fx = Vec::new();
    let mut fv = Vec::new();
    let mut csv = String::from("voltage_V,displacement_m,velocity_mps,force_N\n");
    for v in [0.0, 0.75, 1.5, 2.25] {
        let h = damper.sinusoid_response(2.5, 0.015, v, cycles, spc)?;
        let (x, xd, f) = (
            h.signal("displacement")?,
            h.signal("velocity")?,
            h.signal("force")?,
        );
        let last = (cycles - 1) * spc..h.len();
        for k in last.clone() {
            writeln!(csv, "{v},{},{},{}", x[k], xd[k], f[k])?;
        }
        let label = format!("{v} V");
        fx.push((
            label.clone(),
            last.clone().map(|k| (100.0 * x[k], f[k] / 1e3)).collect(),
        ));
        fv.push((label, last.map(|k| (100.0 * xd[k], f[k] / 1e3)).collect()));
    }
    std::fs::write(dir.join("mr_damper_loops.csv"), csv)?;
    let path = dir.join("mr_damper_loops.svg");
    let root = SVGBackend::new(&path, (1200, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let (a, b) = root.split_horizontally(600);
    let t = "MR damper, 2.5 Hz, 1.5 cm (Spencer et al. 1997)";
    panel(&a, t, ("displacement (cm)", "force (kN)"), &fx)?;
    panel(&b, t, ("velocity (cm/s)", "force (kN)"), &fv)?;
    root.present()?;
    println!("wrote {}", path.display());
    Ok(())
}

fn yielding(dir: &Path) -> Result<(), Box<dyn Error>> {
    let b = seed_building();
    let (p, phys, k) = (plant(&b), physical(&b), controller(2.0, 0.0));
    let (ag, dt, _) = el_centro();
    let ex = Disturbance::ground(dt, ag[..2001].to_vec());
    let lin =
        ClosedLoop::new(&p, 5, 5, &phys, Some(&k))?.simulate(&ex, &ClosedLoopOptions::default())?;
    let n = 5;
    let mib0 = &minv(&b) * &b0();
    let t = Mat::from_fn(n, n, |i, j| {
        f64::from(u8::from(i == j)) - f64::from(u8::from(j + 1 == i))
    });
    let stories = (0..n)
        .map(|j| {
            let peak = lin.peak(&format!("drift{}", j + 1)).unwrap_or(1.0);
            BoucWenStory::new(STIFFNESS[j], 0.4 * peak, 0.1)
        })
        .collect();
    let hs = HystereticStories {
        stories,
        drift: Mat::from_fn(n, 2 * n, |i, j| if j < n { t[(i, j)] } else { 0.0 }),
        state_input: Mat::from_fn(2 * n, n, |i, j| if i >= n { mib0[(i - n, j)] } else { 0.0 }),
        measurement_input: mib0.clone(),
        physical_input: Mat::from_fn(5 * n, n, |i, j| {
            if (2 * n..3 * n).contains(&i) {
                mib0[(i - 2 * n, j)]
            } else {
                0.0
            }
        }),
    };
    let mut opts = EvaluationOptions::default();
    opts.integration.refine = 4;
    let run = EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), vec![Device::ideal(); 5])?
        .with_stories(hs)?
        .simulate(&ex, &opts)?;
    let h = &run.histories;
    let (d, f) = (h.signal("drift1")?, h.signal("shear_story1")?);
    let dl = lin.signal("drift1")?;
    let mut csv = String::from("time_s,drift_m,shear_N\n");
    for kk in 0..h.len() {
        writeln!(csv, "{},{},{}", h.t[kk], d[kk], f[kk])?;
    }
    std::fs::write(dir.join("yielding_hysteresis.csv"), csv)?;
    let curves = vec![
        (
            "Bouc-Wen story".to_string(),
            d.iter().zip(f).map(|(d, f)| (100.0 * d, f / 1e6)).collect(),
        ),
        (
            "elastic story".to_string(),
            dl.iter()
                .map(|d| (100.0 * d, STIFFNESS[0] * d / 1e6))
                .collect(),
        ),
    ];
    let path = dir.join("yielding_hysteresis.svg");
    let root = SVGBackend::new(&path, (700, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    panel(
        &root,
        &format!(
            "story 1: shear against drift (dissipated {:.0} kJ)",
            run.hysteretic_energy[0] / 1e3
        ),
        ("drift (cm)", "story shear (MN)"),
        &curves,
    )?;
    root.present()?;
    println!("wrote {}", path.display());
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/figures");
    std::fs::create_dir_all(&dir)?;
    mr_loops(&dir)?;
    yielding(&dir)?;
    Ok(())
}
