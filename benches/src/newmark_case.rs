//! The ASCE 20-story benchmark frame's elastic 100-s run (291 DOFs, 10,001 steps of 0.01 s,
//! El Centro at intensity 1.0 on the benchmark's record interpolated linearly), shared by the
//! criterion bench `newmark` and the `newmark-case` binary that times plumb right after the
//! numpy peer (`peers/newmark_peer.py`).

use std::path::PathBuf;

use faer::Mat;
use plumb_excitation::Record;
use plumb_sim::{
    simulate_second_order_with, ModalSecondOrderPlan, SecondOrderMethod, SecondOrderOptions,
    SecondOrderOutputs, SecondOrderRun, SecondOrderSystem,
};
use plumb_structure::presets::benchmark20_building;

/// The model and the run's inputs and outputs.
pub struct Case {
    /// `M u'' + C u' + K u = -M r a_g`.
    pub system: SecondOrderSystem,
    /// Floor displacements (20 rows), then absolute floor accelerations (20 rows).
    pub outputs: SecondOrderOutputs,
    /// The floor map (20 x 291).
    pub floor_map: Mat<f64>,
    /// M, C, K and r as built (for the export).
    pub m: Mat<f64>,
    pub c: Mat<f64>,
    pub k: Mat<f64>,
    pub r: Vec<f64>,
    /// Ground acceleration at t = 0, 0.01, ..., 100 s (m/s^2).
    pub ground: Vec<f64>,
}

/// Time step (s).
pub const DT: f64 = 0.01;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Builds the case.
pub fn case() -> Result<Case, String> {
    let b = benchmark20_building().map_err(|e| e.to_string())?;
    let path = repo().join("records/benchmark20/elcentro.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (mut t, mut a) = (Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let mut it = line.split(',');
        let (ts, vs) = (it.next().unwrap_or(""), it.next().unwrap_or(""));
        t.push(
            ts.parse::<f64>()
                .map_err(|e| format!("{}: {e}", path.display()))?,
        );
        a.push(
            vs.parse::<f64>()
                .map_err(|e| format!("{}: {e}", path.display()))?,
        );
    }
    let rec = Record::from_points("elcentro", &t, &a, DT, 100.0).map_err(|e| e.to_string())?;
    let n = b.ndof();
    let nf = b.nfloors();
    let w = b.floor_map();
    let mut out = SecondOrderOutputs::zeros(2 * nf, n, 0);
    for i in 0..nf {
        for j in 0..n {
            out.displacement[(i, j)] = w[(i, j)];
            out.acceleration[(nf + i, j)] = w[(i, j)];
        }
        out.ground[nf + i] = 1.0;
    }
    let system = SecondOrderSystem::new(
        b.mass().clone(),
        b.damping().clone(),
        b.stiffness().clone(),
        b.ground_influence().to_vec(),
        Mat::zeros(n, 0),
    )
    .map_err(|e| e.to_string())?;
    Ok(Case {
        system,
        outputs: out,
        floor_map: w,
        m: b.mass().clone(),
        c: b.damping().clone(),
        k: b.stiffness().clone(),
        r: b.ground_influence().to_vec(),
        ground: rec.accel_mps2,
    })
}

/// One run by `method` (modal coordinates: the damping is Rayleigh).
pub fn run(case: &Case, method: SecondOrderMethod) -> Result<SecondOrderRun, String> {
    let opts = SecondOrderOptions::default().with_method(method);
    simulate_second_order_with(&case.system, &case.outputs, &case.ground, &[], DT, &opts)
        .map_err(|e| e.to_string())
}

/// The modal plan of `method` (the modal analysis and per-mode coefficients, done once).
pub fn plan(case: &Case, method: SecondOrderMethod) -> Result<ModalSecondOrderPlan, String> {
    let opts = SecondOrderOptions::default().with_method(method);
    ModalSecondOrderPlan::new(&case.system, &case.outputs, DT, &opts).map_err(|e| e.to_string())
}

/// One run of a plan (the stepping and the outputs only).
pub fn run_plan(case: &Case, plan: &ModalSecondOrderPlan) -> Result<SecondOrderRun, String> {
    plan.run(&case.ground, &[]).map_err(|e| e.to_string())
}
