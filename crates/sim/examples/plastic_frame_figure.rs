//! The hinge map of the ASCE 20-story benchmark frame (Ohtori et al. 2004) after its
//! uncontrolled yielding earthquakes, as SVG (plotters) and CSV in `target/figures/`:
//! `benchmark20_hinges.svg` (one panel per case: the members in grey, each plastic connection a
//! dot near its member end (plumb-structure's `hinge_map`, the data `plumb experiment
//! configs/benchmark20.toml` draws its hinge map figures from), its size and colour the peak ductility) and
//! `benchmark20_hinges.csv` (case, element, end, x, y, peak ductility, energy int M dtheta (J),
//! plastic work in J).
//!
//! `cargo run -p plumb-sim --release --example plastic_frame_figure`

use std::error::Error;
use std::fmt::Write as _;
use std::path::PathBuf;

use plotters::prelude::*;
use plumb_excitation::Record;
use plumb_sim::simulate_plastic_frame;
use plumb_structure::hinge_map::HingeMap;
use plumb_structure::presets::benchmark20_plastic_frame;

fn record(name: &str, intensity: f64, tf: f64) -> Result<Vec<f64>, Box<dyn Error>> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../records/benchmark20")
        .join(format!("{name}.csv"));
    let text = std::fs::read_to_string(&path)?;
    let (mut t, mut a) = (Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let mut it = line.split(',');
        t.push(it.next().ok_or("time")?.parse::<f64>()?);
        a.push(it.next().ok_or("accel")?.parse::<f64>()?);
    }
    let r = Record::from_points(name, &t, &a, 0.01, tf)?;
    Ok(r.accel_mps2.iter().map(|v| v * intensity).collect())
}

fn main() -> Result<(), Box<dyn Error>> {
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/figures");
    std::fs::create_dir_all(&out)?;
    let cases = [
        ("El Centro 1.5", "elcentro", 1.5, 100.0),
        ("Hachinohe 1.5", "hachinohe", 1.5, 100.0),
        ("Northridge 0.5", "northridge", 0.5, 100.0),
        ("Northridge 1.0", "northridge", 1.0, 100.0),
        ("Kobe 0.5", "kobe", 0.5, 180.0),
        ("Kobe 1.0", "kobe", 1.0, 180.0),
    ];
    let svg = out.join("benchmark20_hinges.svg");
    let root = SVGBackend::new(&svg, (1500, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, cases.len()));
    let mut csv = String::from("case,element,end,x_m,y_m,peak_ductility,energy_J,plastic_work_J\n");
    for ((title, name, intensity, tf), area) in cases.iter().zip(&panels) {
        let (mut pf, b) = benchmark20_plastic_frame()?;
        let ag = record(name, *intensity, *tf)?;
        let run = simulate_plastic_frame(&mut pf, &b, &ag, 0.01, None)?;
        // the frame's records hold the run's hinge map (plumb-structure's `hinge_map`)
        let map = HingeMap::of(&pf);
        let np = map.plastic_connections();
        assert_eq!(np, run.connections.iter().filter(|c| c.1.plastic()).count());
        println!("{title}: {np} plastic connections");
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{title}: {np} plastic"), ("sans-serif", 16))
            .margin(8)
            .build_cartesian_2d(-2.0..32.5f64, -1.0..85.0f64)?;
        chart.draw_series(map.members.iter().map(|&[a, c]| {
            PathElement::new(vec![a, c], RGBColor(170, 170, 170).stroke_width(1))
        }))?;
        for k in &map.marks {
            let rec = &k.record;
            writeln!(
                csv,
                "{title},{},{},{:.4},{:.4},{:.6},{:.3},{:.3}",
                k.connection.element,
                k.connection.end,
                k.at.0,
                k.at.1,
                rec.max_ductility,
                rec.energy,
                rec.plastic_work
            )?;
            if rec.plastic() {
                let mu = rec.max_ductility;
                let t = ((mu - 1.0) / 3.0).clamp(0.0, 1.0);
                let color = RGBColor((200.0 + 55.0 * t) as u8, (160.0 * (1.0 - t)) as u8, 0);
                let radius = (2.0 + 2.5 * mu).min(10.0) as i32;
                chart.draw_series(std::iter::once(Circle::new(k.at, radius, color.filled())))?;
            }
        }
    }
    root.present()?;
    std::fs::write(out.join("benchmark20_hinges.csv"), csv)?;
    println!("wrote {}", svg.display());
    Ok(())
}
