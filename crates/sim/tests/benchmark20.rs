//! The ASCE 20-story benchmark's uncontrolled elastic responses (Ohtori et al. 2004): Newmark's
//! average acceleration at h = 0.01 s on the records interpolated linearly reproduces the
//! benchmark's own values (`configs/benchmark20/uncontrolled.json`, from its `unctrl20.mat`),
//! and plumb's exact integration lies within the Newmark step's own error of them.

mod common;
use common::records::{record, repo};

use plumb_sim::{
    simulate_second_order_with, SecondOrderMethod, SecondOrderOptions, SecondOrderOutputs,
    SecondOrderSystem,
};
use plumb_structure::presets::benchmark20_building;
use plumb_structure::Building;

/// The criteria's responses (EvalNLBM.m): peak drift ratio, peak absolute acceleration, peak
/// base shear, and their RMS over t = 0, 0.01, ..., tf.
#[derive(Debug, Clone, Copy)]
struct Responses {
    d_max: f64,
    xdd_max: f64,
    f_max: f64,
    d_max_norm: f64,
    xdd_max_norm: f64,
    f_max_norm: f64,
}

impl Responses {
    fn get(&self, i: usize) -> f64 {
        [
            self.d_max,
            self.xdd_max,
            self.f_max,
            self.d_max_norm,
            self.xdd_max_norm,
            self.f_max_norm,
        ][i]
    }
}

const KEYS: [&str; 6] = [
    "d_max",
    "xdd_max",
    "F_max",
    "d_max_norm",
    "xdd_max_norm",
    "F_max_norm",
];

fn responses(b: &Building, ag: &[f64], method: SecondOrderMethod) -> Responses {
    let n = b.ndof();
    let nf = b.nfloors();
    let sys = SecondOrderSystem::new(
        b.mass().clone(),
        b.damping().clone(),
        b.stiffness().clone(),
        b.ground_influence().to_vec(),
        faer::Mat::zeros(n, 0),
    )
    .unwrap();
    // rows: floor displacements (nf), absolute accelerations (nf)
    let w = b.floor_map();
    let mut out = SecondOrderOutputs::zeros(2 * nf, n, 0);
    for i in 0..nf {
        for j in 0..n {
            out.displacement[(i, j)] = w[(i, j)];
            out.acceleration[(nf + i, j)] = w[(i, j)];
        }
        out.ground[nf + i] = 1.0;
    }
    let opts = SecondOrderOptions::default().with_method(method);
    let run = simulate_second_order_with(&sys, &out, ag, &[], 0.01, &opts).unwrap();
    // Rayleigh damping: classical, so the run is modal (C M^-1 K symmetric to rounding)
    assert_eq!(run.coordinates, plumb_sim::Coordinates::Modal);
    let steps = ag.len();
    let tf = (steps - 1) as f64 * 0.01;
    let h = b.heights();
    let mi = b.base_shear_masses();
    let (mut d_max, mut xdd_max, mut f_max) = (0.0f64, 0.0f64, 0.0f64);
    let mut d2 = vec![0.0; nf];
    let mut a2 = vec![0.0; nf];
    let mut f2 = 0.0;
    for k in 0..steps {
        let mut f = 0.0;
        for i in 0..nf {
            let x = run.y[i][k];
            let below = if i > 0 { run.y[i - 1][k] } else { 0.0 };
            let d = x - below;
            d_max = d_max.max(d.abs() / h[i]);
            d2[i] += d * d;
            let a = run.y[nf + i][k];
            xdd_max = xdd_max.max(a.abs());
            a2[i] += a * a;
            f += mi[i] * a;
        }
        f_max = f_max.max(f.abs());
        f2 += f * f;
    }
    let rms = |s: f64| (0.01 / tf * s).sqrt();
    Responses {
        d_max,
        xdd_max,
        f_max,
        d_max_norm: (0..nf).map(|i| rms(d2[i]) / h[i]).fold(0.0, f64::max),
        xdd_max_norm: a2.iter().map(|&s| rms(s)).fold(0.0, f64::max),
        f_max_norm: rms(f2),
    }
}

#[test]
fn benchmark_uncontrolled_elastic_responses() {
    let b = benchmark20_building().unwrap();
    let text =
        std::fs::read_to_string(repo().join("configs/benchmark20/uncontrolled.json")).unwrap();
    let reference: serde_json::Value = serde_json::from_str(&text).unwrap();
    // the elastic cases: El Centro and Hachinohe at 0.5 and 1.0 (isim 1, 2, 4, 5)
    for (isim, name, intensity) in [
        (1, "elcentro", 0.5),
        (2, "elcentro", 1.0),
        (4, "hachinohe", 0.5),
        (5, "hachinohe", 1.0),
    ] {
        let ag = record(name, intensity, 100.0);
        assert_eq!(ag.len(), 10_001);
        let newmark = responses(&b, &ag, SecondOrderMethod::BENCHMARK);
        let exact = responses(&b, &ag, SecondOrderMethod::ExactFoh);
        for (i, key) in KEYS.iter().enumerate() {
            let r = reference[key][isim - 1].as_f64().unwrap();
            let (nm, ex) = (newmark.get(i), exact.get(i));
            eprintln!(
                "case {isim} {name} {intensity} {key}: benchmark {r:.9e} newmark {nm:.9e} ({:+.2e}) exact {ex:.9e} ({:+.3e} of newmark)",
                (nm - r) / r,
                (ex - nm) / nm
            );
            // the benchmark's own integration: observed within 2.9e-7 (rounding of its
            // modes and of the values printed into its files)
            assert!((nm - r).abs() <= 1e-6 * r, "case {isim} {key}: {nm} vs {r}");
            // exact against Newmark: the step's own error (observed up to 0.52 %, on
            // Hachinohe's peak acceleration), within the 0.6 %
            assert!(
                (ex - nm).abs() <= 6e-3 * nm,
                "case {isim} {key}: exact {ex} vs newmark {nm}"
            );
        }
    }
}
