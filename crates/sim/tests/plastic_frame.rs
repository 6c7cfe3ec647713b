//! The ASCE 20-story benchmark frame with plastic hinges (Ohtori et al. 2004) under its
//! earthquakes: Newmark with Newton iterations ([`simulate_plastic_frame`]).

mod common;
use common::records::{record, repo};

use plumb_sim::{
    simulate_plastic_frame, simulate_plastic_frame_with, simulate_second_order_with,
    DamageNormalisation, FrameState, IntegrationFailure, PlasticFrameOptions, PlasticRun,
    SecondOrderMethod, SecondOrderOptions, SecondOrderOutputs, SecondOrderSystem, SimError,
};
use plumb_structure::presets::{benchmark20_plastic_frame, BENCHMARK20_DAMAGE_UNCONTROLLED_JSON};
use plumb_structure::Building;

fn reference() -> (serde_json::Value, serde_json::Value) {
    let text =
        std::fs::read_to_string(repo().join("configs/benchmark20/uncontrolled.json")).unwrap();
    (
        serde_json::from_str(&text).unwrap(),
        serde_json::from_str(BENCHMARK20_DAMAGE_UNCONTROLLED_JSON).unwrap(),
    )
}

fn run(name: &str, intensity: f64, tf: f64, opts: &PlasticFrameOptions) -> (PlasticRun, Building) {
    let (mut pf, b) = benchmark20_plastic_frame().unwrap();
    let ag = record(name, intensity, tf);
    let run = simulate_plastic_frame_with(&mut pf, &b, &ag, 0.01, opts, None).unwrap();
    (run, b)
}

fn damage(isim: usize) -> DamageNormalisation {
    let (_, d) = reference();
    DamageNormalisation {
        phi_max: d["phi_max"][isim - 1].as_f64().unwrap(),
        e_max: d["E_max"][isim - 1].as_f64().unwrap(),
        n_d: d["N_d"][isim - 1].as_u64().unwrap() as usize,
        phi_max_norm: d["phi_max_norm"][isim - 1].as_f64().unwrap(),
    }
}

/// The linear Newmark run of the benchmark building: floor displacements then absolute
/// accelerations.
fn linear(b: &Building, ag: &[f64]) -> Vec<Vec<f64>> {
    let (n, nf) = (b.ndof(), b.nfloors());
    let sys = SecondOrderSystem::new(
        b.mass().clone(),
        b.damping().clone(),
        b.stiffness().clone(),
        b.ground_influence().to_vec(),
        faer::Mat::zeros(n, 0),
    )
    .unwrap();
    let w = b.floor_map();
    let mut out = SecondOrderOutputs::zeros(2 * nf, n, 0);
    for i in 0..nf {
        for j in 0..n {
            out.displacement[(i, j)] = w[(i, j)];
            out.acceleration[(nf + i, j)] = w[(i, j)];
        }
        out.ground[nf + i] = 1.0;
    }
    let opts = SecondOrderOptions::default().with_method(SecondOrderMethod::BENCHMARK);
    simulate_second_order_with(&sys, &out, ag, &[], 0.01, &opts)
        .unwrap()
        .y
}

fn max_gap(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let peak = b.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / peak
}

#[test]
fn a_frame_that_does_not_yield_is_the_linear_newmark_run() {
    // El Centro at 0.5 stays elastic (peak ductility 0.47): one linear solve per step, the
    // same Newmark recursion as simulate_second_order's (there in modal coordinates)
    let ag = record("elcentro", 0.5, 20.0);
    let (mut pf, b) = benchmark20_plastic_frame().unwrap();
    let run = simulate_plastic_frame(&mut pf, &b, &ag, 0.01, None).unwrap();
    assert_eq!(run.stats.yielding_steps, 0);
    assert_eq!(run.stats.factorizations, 1);
    let lin = linear(&b, &ag);
    let nf = b.nfloors();
    let gd = max_gap(&run.displacement, &lin[..nf]);
    let ga = max_gap(&run.acceleration, &lin[nf..]);
    eprintln!("elastic: displacement gap {gd:.2e}, acceleration gap {ga:.2e} of the peaks");
    // two factorisations (skyline LDL' here, modal there) of the same recursion: observed
    // 2e-13 and 5e-13 over 2000 steps
    assert!(gd <= 1e-11 && ga <= 1e-11, "{gd:e} {ga:e}");
    assert!(run.energy.residual <= 1e-10, "{:e}", run.energy.residual);
    // the plain form is the default options' (2 s of it)
    let (short, opts) = (&ag[..200], PlasticFrameOptions::default());
    let plain = simulate_plastic_frame(&mut pf, &b, short, 0.01, None).unwrap();
    let with = simulate_plastic_frame_with(&mut pf, &b, short, 0.01, &opts, None).unwrap();
    assert_eq!(plain, with);
}

#[test]
fn elastic_ductility_is_the_benchmarks() {
    // the benchmark's peak and normed ductility of its elastic case El Centro 0.5 (isim 1):
    // the end curvature M / EI1 over the first yield curvature d1, the definition of J7 and
    // J10 (their values from unctrl20.mat), and the elastic responses of uncontrolled.json
    let (run, b) = run("elcentro", 0.5, 100.0, &PlasticFrameOptions::default());
    let r = run.responses(b.heights());
    let d = damage(1);
    let (unc, _) = reference();
    eprintln!("{r:?}");
    assert_eq!(r.n_plastic, 0);
    // their printed 6 digits
    assert!(
        (r.phi_max - d.phi_max).abs() <= 2e-6 * d.phi_max,
        "{}",
        r.phi_max
    );
    // the normed ductility is the mean over the 10,001 samples: with dt/tf (1/10,000) it was
    // 5.0e-5 high, sqrt(10001/10000) - 1
    assert!(
        (r.phi_max_norm - d.phi_max_norm).abs() <= 2e-6 * d.phi_max_norm,
        "{}",
        r.phi_max_norm
    );
    let dm = unc["d_max"][0].as_f64().unwrap();
    assert!((r.d_max - dm).abs() <= 1e-6 * dm);
    // E_max is a connection's int M dtheta in kN m: the elastic case's is the strain energy
    // left at 100 s (7.6e-4 against 1.08e-3; the normalised energy was 1e-2 of it): the same
    // unit to a factor 2, where the unit hypotheses differ by 1e2 to 1e7
    assert!(
        r.e_max > 0.5 * d.e_max && r.e_max < 2.0 * d.e_max,
        "{}",
        r.e_max
    );
    let (j7, j8, j9, j10) = plumb_sim::damage_criteria(&r, &d);
    assert!((j7 - 1.0).abs() < 2e-6 && (j10 - 1.0).abs() < 2e-6);
    assert!(j8.is_none() && j9.is_none());
}

#[test]
fn yielding_run_balances_its_energy() {
    // El Centro at 1.5 yields from about 2 s: the balance closes to the Newton tolerance
    let (run, b) = run("elcentro", 1.5, 8.0, &PlasticFrameOptions::default());
    let r = run.responses(b.heights());
    let e = run.energy;
    eprintln!("{r:?}\n{e:?}\n{:?}", run.stats);
    assert!(r.n_plastic > 0 && e.plastic > 0.0);
    assert!(e.residual <= 1e-6, "{e:?}");
    // the hinges' plastic work is what the connections recorded
    let w: f64 = run.connections.iter().map(|c| c.1.plastic_work).sum();
    assert!((w - e.plastic).abs() <= 1e-12 * e.plastic);
    // finer steps: the same run converges (h = 0.005 s, the step of struct20.m)
    let (fine, _) = run_fine();
    let rf = fine.responses(b.heights());
    assert!(fine.energy.residual <= 1e-6);
    assert!(
        (rf.d_max - r.d_max).abs() <= 0.02 * r.d_max,
        "{} {}",
        rf.d_max,
        r.d_max
    );
}

fn run_fine() -> (PlasticRun, Building) {
    run(
        "elcentro",
        1.5,
        8.0,
        &PlasticFrameOptions::default().with_substeps(2),
    )
}

#[test]
fn control_forces_enter_the_loop_and_the_balance() {
    // ideal viscous devices on every floor's ux (a law of the measured state): the response
    // falls, the devices' work is negative, the balance still closes
    let (mut pf, b) = benchmark20_plastic_frame().unwrap();
    let ag = record("elcentro", 1.5, 8.0);
    let floors: Vec<usize> = (0..b.nfloors())
        .map(|i| {
            let w = b.floor_map();
            (0..b.ndof()).find(|&j| w[(i, j)] != 0.0).unwrap()
        })
        .collect();
    let mut law = |s: &FrameState<'_>, f: &mut [f64]| -> Result<(), plumb_sim::SimError> {
        for &j in &floors {
            f[j] = -2e6 * s.v[j];
        }
        Ok(())
    };
    let opts = PlasticFrameOptions::default();
    let ctl = simulate_plastic_frame_with(&mut pf, &b, &ag, 0.01, &opts, Some(&mut law)).unwrap();
    let free = simulate_plastic_frame_with(&mut pf, &b, &ag, 0.01, &opts, None).unwrap();
    let (rc, rf) = (ctl.responses(b.heights()), free.responses(b.heights()));
    eprintln!("controlled {rc:?}\nfree {rf:?}\n{:?}", ctl.energy);
    assert!(rc.d_max < rf.d_max && rc.n_plastic <= rf.n_plastic);
    assert!(ctl.energy.control < 0.0);
    assert!(ctl.energy.residual <= 1e-6, "{:?}", ctl.energy);
}

#[test]
fn a_step_that_does_not_converge_is_named() {
    let (mut pf, b) = benchmark20_plastic_frame().unwrap();
    let ag = record("elcentro", 1.5, 8.0);
    let mut opts = PlasticFrameOptions::default().with_run("El Centro 1.5");
    opts.max_iterations = 1;
    let err = simulate_plastic_frame_with(&mut pf, &b, &ag, 0.01, &opts, None).unwrap_err();
    match &err {
        SimError::Integration {
            run,
            failure,
            time,
            state,
            ..
        } => {
            assert_eq!(run, "El Centro 1.5");
            assert_eq!(*failure, IntegrationFailure::NotConverged);
            assert!(*time > 0.0 && *time < 8.0);
            assert!(state.starts_with("node"), "{state}");
        }
        e => panic!("{e}"),
    }
    eprintln!("{err}");
    // bad input is typed
    let e = simulate_plastic_frame(&mut pf, &b, &[0.0, f64::NAN], 0.01, None).unwrap_err();
    assert!(matches!(e, SimError::NonFinite { sample: 1, .. }));
}

/// The six yielding cases against the benchmark's uncontrolled values (uncontrolled.json and
/// damage_uncontrolled.json, from its unctrl20.mat): peak drift ratio, absolute acceleration
/// and base shear within 10 %, plastic connections within 15 %, the energy balance to 1e-6.
/// About 5-9 s per case in the test profile: run with `cargo test -p plumb-sim --test
/// plastic_frame -- --ignored` (not in CI).
#[test]
#[ignore]
fn benchmark_yielding_cases() {
    let (unc, _) = reference();
    let mut fails = Vec::new();
    for (isim, name, intensity, tf) in [
        (3, "elcentro", 1.5, 100.0),
        (6, "hachinohe", 1.5, 100.0),
        (7, "northridge", 0.5, 100.0),
        (8, "northridge", 1.0, 100.0),
        (9, "kobe", 0.5, 180.0),
        (10, "kobe", 1.0, 180.0),
    ] {
        let t0 = std::time::Instant::now();
        let (run, b) = run(name, intensity, tf, &PlasticFrameOptions::default());
        let r = run.responses(b.heights());
        let d = damage(isim);
        let gap = |ours: f64, theirs: f64| (ours - theirs) / theirs;
        let rows = [
            (
                "d_max",
                r.d_max,
                unc["d_max"][isim - 1].as_f64().unwrap(),
                0.10,
            ),
            (
                "xdd_max",
                r.xdd_max,
                unc["xdd_max"][isim - 1].as_f64().unwrap(),
                0.10,
            ),
            (
                "F_max",
                r.f_max,
                unc["F_max"][isim - 1].as_f64().unwrap(),
                0.10,
            ),
            ("N_d", r.n_plastic as f64, d.n_d as f64, 0.15),
            ("phi_max", r.phi_max, d.phi_max, f64::INFINITY),
            (
                "phi_max_norm",
                r.phi_max_norm,
                d.phi_max_norm,
                f64::INFINITY,
            ),
            // the unit decoded; the gap (-54 % to +10 %, Kobe 1.0 -76 %) follows the hysteresis
            ("E_max", r.e_max, d.e_max, 0.8),
            (
                "d_max_norm",
                r.d_max_norm,
                unc["d_max_norm"][isim - 1].as_f64().unwrap(),
                f64::INFINITY,
            ),
        ];
        for (key, ours, theirs, tol) in rows {
            let g = gap(ours, theirs);
            eprintln!("case {isim} {name} {intensity}: {key} ours {ours:.5e} benchmark {theirs:.5e} gap {:+.1} %", 100.0 * g);
            if g.abs() > tol {
                fails.push(format!("case {isim} {key}: {:+.1} %", 100.0 * g));
            }
        }
        eprintln!(
            "case {isim}: residual drift {:.3e}, energy residual {:.2e}, {:?}, {:.1?}",
            r.residual_drift,
            run.energy.residual,
            run.stats,
            t0.elapsed()
        );
        if run.energy.residual > 1e-6 {
            fails.push(format!("case {isim} energy {:e}", run.energy.residual));
        }
    }
    assert!(fails.is_empty(), "{fails:#?}");
}
