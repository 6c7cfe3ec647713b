//! [`simulate_linear_building`], the linear Newmark loop of a general building, against three
//! independent things: the closed form of average acceleration on an oscillator under a step
//! force (a rotation by `2 atan(w h / 2)` per step), [`simulate_second_order_with`] (Newmark in
//! modal coordinates, or physical coordinates with dense Cholesky, for non-classical damping)
//! and [`simulate_plastic_frame`] on the benchmark frame where it stays elastic, with the same
//! control law in both loops.

mod common;
use common::records::record;

use faer::Mat;
use plumb_sim::{
    simulate_linear_building, simulate_linear_building_with, simulate_plastic_frame,
    simulate_second_order_with, Coordinates, FrameState, LinearBuildingOptions, SecondOrderOptions,
    SecondOrderOutputs, SecondOrderSystem, SimError,
};
use plumb_structure::presets::{benchmark20_plastic_frame, seed_building};
use plumb_structure::{Building, Damping, Floor};

/// max |a - b| over the largest |b|.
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
fn a_step_force_on_an_oscillator_is_the_closed_form() {
    // undamped x'' + w^2 x = F/m from rest: average acceleration (the trapezoidal rule on
    // (x, x')) rotates (x - F/k, x'/w) by theta = 2 atan(w h / 2) per step exactly, so
    // x_n = F/k (1 - cos(n theta)) (Chopra, section 5.5.2: no amplitude decay, the period
    // lengthened by (w h / 2) / atan(w h / 2))
    let (m, k, force, h): (f64, f64, f64, f64) = (2.0e5, 8.0e7, 3.0e5, 0.02);
    let w = (k / m).sqrt();
    let one = |v: f64| Mat::from_fn(1, 1, |_, _| v);
    let b = Building::new(
        one(m),
        one(k),
        vec![1.0],
        vec![Floor::dof("floor 1", 0)],
        &[4.0],
    )
    .unwrap();
    let mut step = |_: &FrameState<'_>, f: &mut [f64]| -> Result<(), SimError> {
        f[0] = force;
        Ok(())
    };
    let ag = vec![0.0; 2000];
    let run = simulate_linear_building(&b, &ag, h, Some(&mut step)).unwrap();
    let opts = LinearBuildingOptions::default();
    let with = simulate_linear_building_with(&b, &ag, h, &opts, Some(&mut step)).unwrap();
    assert_eq!(run, with, "the plain form is the default options'");
    let theta = 2.0 * (w * h / 2.0).atan();
    let exact: Vec<f64> = (0..ag.len())
        .map(|n| force / k * (1.0 - (n as f64 * theta).cos()))
        .collect();
    let gap = max_gap(&run.displacement, &[exact]);
    eprintln!("step force: gap {gap:.2e} of the peak over 2000 steps");
    assert!(gap <= 1e-11, "{gap:e}");
    // its base shear is m times the absolute acceleration: F - k x
    let shear = run.base_shear[700];
    let x = run.displacement[0][700];
    assert!((shear - (force - k * x)).abs() <= 1e-9 * force, "{shear}");
    // the control force's work is all the input, and it balances
    assert!((run.energy.input - run.energy.control).abs() <= 1e-12 * run.energy.input.abs());
    assert!(run.energy.residual <= 1e-12, "{:e}", run.energy.residual);
}

/// The seed building (5 stories) with Rayleigh damping (2 % in modes 1 and 3) as a general
/// building, and its second-order system with the floor forces as inputs.
fn seed() -> (Building, SecondOrderSystem) {
    let b = seed_building()
        .to_building()
        .with_damping(&Damping::Rayleigh {
            ratio_i: 0.02,
            mode_i: 1,
            ratio_j: 0.02,
            mode_j: 3,
        })
        .unwrap();
    let n = b.ndof();
    let sys = SecondOrderSystem::new(
        b.mass().clone(),
        b.damping().clone(),
        b.stiffness().clone(),
        b.ground_influence().to_vec(),
        Mat::identity(n, n),
    )
    .unwrap();
    (b, sys)
}

fn floor_displacements(n: usize) -> SecondOrderOutputs {
    let mut out = SecondOrderOutputs::zeros(n, n, n);
    for i in 0..n {
        out.displacement[(i, i)] = 1.0;
    }
    out
}

/// An open-loop force law (a function of the sample time only) on floors 2 and 5, and the
/// same as the force samples `simulate_second_order` takes: the force held over
/// (t_k, t_(k+1)] enters Newmark's equilibrium at t_(k+1), so sample k + 1 carries the law's
/// value at t_k (and sample 0 its value at 0).
fn open_loop(t: f64, f: &mut [f64]) {
    f[1] = 4.0e5 * (3.1 * t).sin();
    f[4] = -2.5e5 * (1.0 - (0.7 * t).cos());
}

fn held_samples(n: usize, steps: usize, dt: f64) -> Vec<Vec<f64>> {
    let at: Vec<Vec<f64>> = (0..steps)
        .map(|k| {
            let mut f = vec![0.0; n];
            open_loop(k.saturating_sub(1) as f64 * dt, &mut f);
            f
        })
        .collect();
    (0..n).map(|c| at.iter().map(|f| f[c]).collect()).collect()
}

#[test]
fn ground_and_held_forces_are_simulate_second_orders_newmark_run() {
    let (b, sys) = seed();
    let n = b.ndof();
    let dt = 0.01;
    let ag = record("elcentro", 1.0, 20.0);
    let mut law = |s: &FrameState<'_>, f: &mut [f64]| -> Result<(), SimError> {
        open_loop(s.t, f);
        Ok(())
    };
    let run = simulate_linear_building(&b, &ag, dt, Some(&mut law)).unwrap();
    let forces = held_samples(n, ag.len(), dt);
    let out = floor_displacements(n);
    // in modal coordinates (Rayleigh damping) and in physical ones (dense Cholesky of K^)
    for coords in [Coordinates::Modal, Coordinates::Physical] {
        let opts = SecondOrderOptions::default().with_coordinates(coords);
        let reference = simulate_second_order_with(&sys, &out, &ag, &forces, dt, &opts).unwrap();
        let gap = max_gap(&run.displacement, &reference.y);
        eprintln!("{coords:?}: gap {gap:.2e} of the peak");
        assert!(gap <= 1e-11, "{coords:?}: {gap:e}");
    }
    assert!(run.energy.residual <= 1e-10, "{:e}", run.energy.residual);
    assert_eq!(run.steps, ag.len() - 1);
}

#[test]
fn substeps_and_non_classical_damping_match_the_physical_newmark_run() {
    // a damper between the ground and floor 1 only: C M^-1 K is not symmetric, the modes do
    // not decouple, and simulate_second_order takes physical coordinates
    let (b, _) = seed();
    let n = b.ndof();
    let mut c = b.damping().clone();
    c[(0, 0)] += 2.0e6;
    let floors: Vec<Floor> = (0..n)
        .map(|i| Floor::dof(format!("floor {i}"), i))
        .collect();
    let b2 = Building::new(
        b.mass().clone(),
        b.stiffness().clone(),
        vec![1.0; n],
        floors,
        b.heights(),
    )
    .unwrap()
    .with_damping(&Damping::Matrix(c.clone()))
    .unwrap();
    let sys = SecondOrderSystem::new(
        b.mass().clone(),
        c,
        b.stiffness().clone(),
        vec![1.0; n],
        Mat::zeros(n, 0),
    )
    .unwrap();
    let ag = record("kobe", 0.5, 15.0);
    let out = floor_displacements(n);
    let out = SecondOrderOutputs {
        force: Mat::zeros(n, 0),
        ..out
    };
    for substeps in [1, 3] {
        let run = simulate_linear_building_with(
            &b2,
            &ag,
            0.01,
            &LinearBuildingOptions::default().with_substeps(substeps),
            None,
        )
        .unwrap();
        let opts = SecondOrderOptions::default().with_substeps(substeps);
        let reference = simulate_second_order_with(&sys, &out, &ag, &[], 0.01, &opts).unwrap();
        assert_eq!(reference.coordinates, Coordinates::Physical);
        let gap = max_gap(&run.displacement, &reference.y);
        eprintln!("substeps {substeps}: gap {gap:.2e} of the peak");
        assert!(gap <= 1e-11, "substeps {substeps}: {gap:e}");
        assert_eq!(run.steps, substeps * (ag.len() - 1));
    }
}

#[test]
fn an_elastic_frame_in_the_loop_is_simulate_plastic_frames_run() {
    // El Centro at 0.5 leaves the benchmark frame elastic (peak ductility 0.47): the frame
    // loop's Newton step is the linear step, and the same sampled law (velocity feedback on
    // the floors, computed every 2 samples and held, i.e. a digital controller) in both loops
    // gives the same run
    let (mut pf, b) = benchmark20_plastic_frame().unwrap();
    let ag = record("elcentro", 0.5, 20.0);
    let w = b.floor_map();
    let law = || {
        let w = w.clone();
        let mut k = 0usize;
        let mut held = vec![0.0; w.ncols()];
        move |s: &FrameState<'_>, f: &mut [f64]| -> Result<(), SimError> {
            if k.is_multiple_of(2) {
                for (j, h) in held.iter_mut().enumerate() {
                    // a floor's force -c v_floor spread on its dofs by W'
                    *h = -(0..w.nrows())
                        .map(|i| {
                            w[(i, j)]
                                * 4.0e6
                                * (0..w.ncols()).map(|q| w[(i, q)] * s.v[q]).sum::<f64>()
                        })
                        .sum::<f64>();
                }
            }
            k += 1;
            f.copy_from_slice(&held);
            Ok(())
        }
    };
    let mut l1 = law();
    let frame = simulate_plastic_frame(&mut pf, &b, &ag, 0.01, Some(&mut l1)).unwrap();
    assert_eq!(frame.stats.yielding_steps, 0);
    let mut l2 = law();
    let lin = simulate_linear_building(&b, &ag, 0.01, Some(&mut l2)).unwrap();
    let gd = max_gap(&lin.displacement, &frame.displacement);
    let ga = max_gap(&lin.acceleration, &frame.acceleration);
    eprintln!("elastic frame in the loop: displacement gap {gd:.2e}, acceleration {ga:.2e}");
    assert!(gd <= 1e-10 && ga <= 1e-10, "{gd:e} {ga:e}");
    // the feedback acts: the peak roof drift is below the uncontrolled one
    let unc = simulate_linear_building(&b, &ag, 0.01, None).unwrap();
    let (rc, ru) = (lin.responses(b.heights()), unc.responses(b.heights()));
    let fr = frame.responses(b.heights());
    assert!(rc.d_max < 0.9 * ru.d_max, "{} {}", rc.d_max, ru.d_max);
    assert!((rc.d_max - fr.d_max).abs() <= 1e-10 * fr.d_max);
    assert!((rc.f_max_norm - fr.f_max_norm).abs() <= 1e-10 * fr.f_max_norm);
    // the control forces' work closes the balance as in the frame loop
    assert!(lin.energy.residual <= 1e-10, "{:e}", lin.energy.residual);
    assert!((lin.energy.control - frame.energy.control).abs() <= 1e-8 * frame.energy.control.abs());
    assert_eq!((rc.n_plastic, rc.phi_max), (0, 0.0));
}

#[test]
fn bad_inputs_are_named_errors() {
    let (b, _) = seed();
    let ag = vec![0.1; 100];
    let opts = LinearBuildingOptions::default();
    let e = simulate_linear_building_with(&b, &ag, 0.0, &opts, None).unwrap_err();
    assert!(matches!(e, SimError::TimeStep { what: "dt", .. }), "{e}");
    let e = simulate_linear_building_with(&b, &ag[..1], 0.01, &opts, None).unwrap_err();
    assert!(matches!(e, SimError::InputLength { found: 1, .. }), "{e}");
    let mut nan = ag.clone();
    nan[7] = f64::NAN;
    let e = simulate_linear_building_with(&b, &nan, 0.01, &opts, None).unwrap_err();
    assert!(matches!(e, SimError::NonFinite { sample: 7, .. }), "{e}");
    let e = simulate_linear_building_with(&b, &ag, 0.01, &opts.clone().with_substeps(0), None)
        .unwrap_err();
    assert!(e.to_string().contains("substeps"), "{e}");
    let mut blow = |s: &FrameState<'_>, f: &mut [f64]| -> Result<(), SimError> {
        f[2] = if s.t > 0.3 { f64::INFINITY } else { 0.0 };
        Ok(())
    };
    let e = simulate_linear_building_with(&b, &ag, 0.01, &opts, Some(&mut blow)).unwrap_err();
    assert!(
        matches!(
            e,
            SimError::NonFinite {
                what: "control force",
                channel: 2,
                sample: 31
            }
        ),
        "{e}"
    );
    // a law's own error stops the run with it
    let mut refuse = |_: &FrameState<'_>, _: &mut [f64]| -> Result<(), SimError> {
        Err(SimError::InvalidOption {
            what: "law",
            detail: "refused".into(),
        })
    };
    let e = simulate_linear_building_with(&b, &ag, 0.01, &opts, Some(&mut refuse)).unwrap_err();
    assert!(e.to_string().contains("refused"), "{e}");
}
