//! The ASCE 20-story benchmark frame with plastic hinges (Ohtori et al. 2004) under its
//! earthquakes: Newmark with Newton iterations ([`simulate_plastic_frame`]).

use std::path::PathBuf;

use plumb_excitation::Record;
use plumb_sim::{
    simulate_plastic_frame, simulate_second_order, DamageNormalisation, FrameResponses,
    PlasticFrameOptions, PlasticRun, SecondOrderMethod, SecondOrderOptions, SecondOrderOutputs,
    SecondOrderSystem,
};
use plumb_structure::presets::{benchmark20_plastic_frame, BENCHMARK20_DAMAGE_UNCONTROLLED_JSON};
use plumb_structure::Building;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A benchmark record sampled at 0.01 s to `tf`, times `intensity`.
fn record(name: &str, intensity: f64, tf: f64) -> Vec<f64> {
    let path = repo()
        .join("records/benchmark20")
        .join(format!("{name}.csv"));
    let text = std::fs::read_to_string(&path).unwrap();
    let (mut t, mut a) = (Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let mut it = line.split(',');
        t.push(it.next().unwrap().parse::<f64>().unwrap());
        a.push(it.next().unwrap().parse::<f64>().unwrap());
    }
    let r = Record::from_points(name, &t, &a, 0.01, tf).unwrap();
    r.accel_mps2.iter().map(|v| v * intensity).collect()
}

fn reference() -> (serde_json::Value, serde_json::Value) {
    let text =
        std::fs::read_to_string(repo().join("configs/benchmark20/uncontrolled.json")).unwrap();
    (
        serde_json::from_str(&text).unwrap(),
        serde_json::from_str(BENCHMARK20_DAMAGE_UNCONTROLLED_JSON).unwrap(),
    )
}

fn run_case(name: &str, intensity: f64, tf: f64) -> (PlasticRun, FrameResponses, Building) {
    let (mut pf, b) = benchmark20_plastic_frame().unwrap();
    let ag = record(name, intensity, tf);
    let t0 = std::time::Instant::now();
    let run = simulate_plastic_frame(
        &mut pf,
        &b,
        &ag,
        0.01,
        &PlasticFrameOptions::default(),
        None,
    )
    .unwrap();
    let resp = run.responses(b.heights());
    let wmax = run
        .connections
        .iter()
        .map(|c| c.1.plastic_work)
        .fold(0.0, f64::max);
    eprintln!("max plastic work of a hinge {wmax:.4e} J");
    eprintln!(
        "{name} x{intensity}: {:?} stats {:?} energy {:?} in {:.2?}",
        resp,
        run.stats,
        run.energy,
        t0.elapsed()
    );
    (run, resp, b)
}

#[test]
fn explore() {
    let (_, resp, _) = run_case("elcentro", 1.5, 100.0);
    let _ = resp;
}
