//! The uncertain building as an LFT against the directly built perturbed building: the upper
//! LFT at sample parameter values must give the same state-space matrices (same state
//! coordinates) as the building assembled from the perturbed masses and stiffnesses.

use faer::Mat;
use plumb_lti::StateSpace;
use plumb_structure::presets::{seed_actuators, seed_building, seed_sensors};
use plumb_structure::{
    Actuators, Damping, ParametricUncertainty, Sensor, ShearBuilding, StructureError,
    UncertainModel, UncertainParameter, UncertainPlant,
};
use plumb_sync::{Alpha, RegulatedOutputs};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rel_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    let scale = b.norm_max().max(1e-300);
    (a - b).norm_max() / scale
}

fn worst(a: &StateSpace, b: &StateSpace) -> f64 {
    [
        rel_diff(&a.a, &b.a),
        rel_diff(&a.b, &b.b),
        rel_diff(&a.c, &b.c),
        rel_diff(&a.d, &b.d),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

fn sync_outputs() -> plumb_sync::Regulated {
    RegulatedOutputs::new(5, 5)
        .coupled_error(Alpha::Scalar(1.0), 100.0)
        .effort(1.0)
        .build()
        .unwrap()
}

/// The seed building with radii of 20 % on the stiffnesses and 10 % on the masses: its
/// uncertain model, the synchronisation outputs, and the generalised plant with Delta pulled
/// out.
fn seed_uncertain() -> (UncertainModel, plumb_sync::Regulated, UncertainPlant) {
    let unc = ParametricUncertainty::uniform(5, 0.2, 0.1);
    let um = seed_building()
        .uncertain_model(&seed_actuators(), &seed_sensors(), &unc)
        .unwrap();
    let reg = sync_outputs();
    let up = um
        .generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)
        .unwrap();
    (um, reg, up)
}

#[test]
fn seed_lft_matches_directly_built_buildings() {
    let b = seed_building();
    let (um, reg, up) = seed_uncertain();
    assert_eq!(um.ndelta(), 10);
    assert_eq!(
        (up.plant.ninputs(), up.plant.noutputs()),
        (10 + 4 + 5, 10 + 10 + 3)
    );
    assert_eq!(up.plant.input_names[0], "w_delta_k1");
    assert_eq!(up.plant.output_names[9], "z_delta_m5");

    // delta = 0 gives the nominal plant exactly, and so does nominal().
    let p0 = um
        .nominal
        .generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)
        .unwrap();
    assert_eq!(up.nominal().unwrap(), p0);
    assert!(worst(&up.upper_lft(&[0.0; 10]).unwrap(), &p0) < 1e-15);

    let mut rng = ChaCha8Rng::seed_from_u64(16);
    let mut deltas: Vec<Vec<f64>> = (0..20)
        .map(|_| (0..10).map(|_| rng.random_range(-1.0..=1.0)).collect())
        .collect();
    deltas.push(vec![1.0; 10]);
    deltas.push(vec![-1.0; 10]);
    deltas.push(
        (0..10)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect(),
    );
    let mut w = 0.0f64;
    for d in &deltas {
        let lft = up.upper_lft(d).unwrap();
        let direct = um
            .perturbed_model(d)
            .unwrap()
            .generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)
            .unwrap();
        let e = worst(&lft, &direct);
        w = w.max(e);
        assert!(e < 1e-12, "delta {d:?}: {e:e}");
        assert_eq!(lft.input_names, direct.input_names);
        assert_eq!(lft.output_names, direct.output_names);
    }
    eprintln!("seed LFT vs direct: worst relative matrix difference {w:e}");

    // The perturbed building has the stated masses and stiffnesses and the nominal C.
    let d = &deltas[0];
    let pb = um.perturbed_building(d).unwrap();
    let (m0, k0) = um.story_data();
    let (m, k) = (pb.story_masses().unwrap(), pb.story_stiffnesses().unwrap());
    for i in 0..5 {
        assert!((k[i] / (k0[i] * (1.0 + 0.2 * d[i])) - 1.0).abs() < 1e-14);
        assert!((m[i] / (m0[i] * (1.0 + 0.1 * d[5 + i])) - 1.0).abs() < 1e-14);
    }
    assert_eq!(pb.damping(), b.damping());
}

#[test]
fn acceleration_outputs_mixed_sensors_and_partial_radii() {
    // Rayleigh-damped 4-story building, a displacement and two acceleration sensors,
    // acceleration and drift in z, the robust designs' extra input, radii on some stories.
    let b = ShearBuilding::from_stories(
        &[3.0e5, 2.5e5, 2.5e5, 2.0e5],
        &[2.0e8, 1.6e8, 1.2e8, 0.9e8],
        &[4.0, 3.5, 3.5, 3.5],
    )
    .unwrap()
    .with_damping(&Damping::Rayleigh {
        ratio_i: 0.03,
        mode_i: 1,
        ratio_j: 0.04,
        mode_j: 3,
    })
    .unwrap();
    let act = Actuators::inter_story(4, &[1, 2, 4], 1e6).unwrap();
    let sensors = vec![
        Sensor::absolute_acceleration(4, 0.02),
        Sensor::displacement(2, 0.001),
        Sensor::absolute_acceleration(1, 0.02),
    ];
    let unc = ParametricUncertainty {
        stiffness: vec![0.15, 0.0, 0.3, 0.1],
        mass: vec![0.0, 0.2, 0.05, 0.0],
    };
    let um = b.uncertain_model(&act, &sensors, &unc).unwrap();
    assert_eq!(
        um.parameters,
        vec![
            UncertainParameter::Stiffness {
                story: 1,
                radius: 0.15
            },
            UncertainParameter::Stiffness {
                story: 3,
                radius: 0.3
            },
            UncertainParameter::Stiffness {
                story: 4,
                radius: 0.1
            },
            UncertainParameter::Mass {
                floor: 2,
                radius: 0.2
            },
            UncertainParameter::Mass {
                floor: 3,
                radius: 0.05
            },
        ]
    );
    let nx = 8;
    let wa = Mat::from_fn(2, 4, |i, j| {
        if (i, j) == (0, 3) || (i, j) == (1, 1) {
            0.5
        } else {
            0.0
        }
    });
    let reg = RegulatedOutputs::new(4, 3)
        .drift(10.0)
        .effort(0.3)
        .build()
        .unwrap();
    // z = [drift rows (4); effort rows (3); 2 acceleration rows]
    let nz = reg.c1.nrows() + 2;
    let c1 = Mat::from_fn(nz, nx, |i, j| {
        if i < reg.c1.nrows() {
            reg.c1[(i, j)]
        } else {
            0.0
        }
    });
    let d12 = Mat::from_fn(nz, 3, |i, j| {
        if i < reg.c1.nrows() {
            reg.d12[(i, j)]
        } else {
            0.0
        }
    });
    let wa_full = Mat::from_fn(nz, 4, |i, j| {
        if i >= reg.c1.nrows() {
            wa[(i - reg.c1.nrows(), j)]
        } else {
            0.0
        }
    });
    let mut names = reg.names.clone();
    names.extend(["acc_a".to_string(), "acc_b".to_string()]);
    let bf = Mat::from_fn(nx, 1, |i, _| if i < 3 { 1.0 } else { 0.0 });
    let extra = vec![("f".to_string(), bf)];
    let up = um
        .generalised_plant_full(&extra, &c1, None, &d12, Some(&wa_full), &names)
        .unwrap();
    assert_eq!(up.ndelta(), 5);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..10 {
        let d: Vec<f64> = (0..5).map(|_| rng.random_range(-1.0..=1.0)).collect();
        let lft = up.upper_lft(&d).unwrap();
        let pm = um.perturbed_model(&d).unwrap();
        let c1p = &c1 + &wa_full * &pm.abs_acceleration.0;
        let d12p = &d12 + &wa_full * &pm.abs_acceleration.1;
        let direct = pm.generalised_plant(&extra, &c1p, &d12p, &names).unwrap();
        let e = worst(&lft, &direct);
        assert!(e < 1e-12, "delta {d:?}: {e:e}");
    }
}

#[test]
fn lft_transfer_function_matches_at_frequencies() {
    // The same check on G(jw) (a different route: the frequency response of F_u).
    let (um, reg, up) = seed_uncertain();
    let d: Vec<f64> = (0..10).map(|i| ((i as f64) * 0.77).sin()).collect();
    let lft = up.upper_lft(&d).unwrap();
    let direct = um
        .perturbed_model(&d)
        .unwrap()
        .generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)
        .unwrap();
    for w in [0.0, 3.0, 6.0, 17.0, 30.0, 45.0, 200.0] {
        let g1 = lft.freqresp(w).unwrap();
        let g2 = direct.freqresp(w).unwrap();
        let diff = (&g1 - &g2).norm_l2() / g2.norm_l2();
        assert!(diff < 1e-10, "w {w}: {diff:e}");
    }
}

#[test]
fn invalid_uncertainty_is_a_typed_error() {
    let b = seed_building();
    let (a, s) = (seed_actuators(), seed_sensors());
    let bad_r = ParametricUncertainty::uniform(5, 1.0, 0.1);
    assert!(matches!(
        b.uncertain_model(&a, &s, &bad_r),
        Err(StructureError::Radius { index: 1, .. })
    ));
    let neg = ParametricUncertainty {
        stiffness: vec![0.1; 5],
        mass: vec![0.1, 0.1, -0.1, 0.1, 0.1],
    };
    assert!(matches!(
        b.uncertain_model(&a, &s, &neg),
        Err(StructureError::Radius { index: 3, .. })
    ));
    let short = ParametricUncertainty::uniform(4, 0.1, 0.1);
    assert!(matches!(
        b.uncertain_model(&a, &s, &short),
        Err(StructureError::Length { .. })
    ));
    let nan = ParametricUncertainty {
        stiffness: vec![0.1, f64::NAN, 0.1, 0.1, 0.1],
        mass: vec![0.1; 5],
    };
    assert!(b.uncertain_model(&a, &s, &nan).is_err());
    // A full mass matrix is not a shear building.
    let m = Mat::from_fn(2, 2, |i, j| if i == j { 2.0 } else { 0.5 });
    let k = plumb_structure::shear_stiffness(&[10.0, 8.0]);
    let full = ShearBuilding::from_matrices(m, k, &[3.0, 3.0]).unwrap();
    let two = ParametricUncertainty::uniform(2, 0.1, 0.1);
    let act = Actuators::every_story(2, 1.0).unwrap();
    assert!(matches!(
        full.uncertain_model(&act, &[], &two),
        Err(StructureError::NotShearBuilding { .. })
    ));
    let um = b
        .uncertain_model(&a, &s, &ParametricUncertainty::uniform(5, 0.2, 0.1))
        .unwrap();
    let reg = sync_outputs();
    let up = um
        .generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)
        .unwrap();
    assert!(matches!(
        up.upper_lft(&[0.0; 3]),
        Err(StructureError::Length { .. })
    ));
    assert!(up.upper_lft(&[f64::INFINITY; 10]).is_err());
}

#[test]
fn story_data_of_buildings() {
    let b = seed_building();
    let k = b.story_stiffnesses().unwrap();
    for (a, e) in k.iter().zip(plumb_structure::presets::SEED_STIFFNESSES) {
        assert!((a / e - 1.0).abs() < 1e-14);
    }
    assert_eq!(
        b.story_masses().unwrap(),
        plumb_structure::presets::SEED_MASSES.to_vec()
    );
    // A stiffness matrix with a coupling beyond neighbours is not a shear assembly.
    let mut kk = plumb_structure::shear_stiffness(&[10.0, 8.0, 6.0]);
    kk[(0, 2)] = -0.5;
    kk[(2, 0)] = -0.5;
    kk[(0, 0)] += 1.0;
    kk[(2, 2)] += 1.0;
    let m = Mat::from_fn(3, 3, |i, j| if i == j { 1.0 } else { 0.0 });
    let nb = ShearBuilding::from_matrices(m, kk, &[3.0; 3]).unwrap();
    assert!(nb.story_stiffnesses().is_err());
    assert!(nb.story_masses().is_some());
}

#[test]
fn closed_loops_with_a_controller() {
    // A static acceleration feedback u = K y (5 x 3): the uncertainty loop closed with Delta
    // is the directly built building's closed loop.
    let (um, reg, up) = seed_uncertain();
    let k = StateSpace::gain(Mat::from_fn(5, 3, |i, j| {
        -0.02 * (1.0 + i as f64 + j as f64)
    }))
    .unwrap();
    let cl = up.closed_loop(&k).unwrap();
    assert_eq!((cl.ninputs(), cl.noutputs()), (10 + 4, 10 + 10));
    let ul = up.uncertainty_loop(&k).unwrap();
    assert_eq!((ul.ninputs(), ul.noutputs()), (10, 10));
    let d: Vec<f64> = (0..10).map(|i| ((i as f64) * 1.3).cos()).collect();
    let gain =
        StateSpace::gain(Mat::from_fn(10, 10, |i, j| if i == j { d[i] } else { 0.0 })).unwrap();
    let via_lft = cl.lft_upper(&gain, 10, 10).unwrap();
    let direct = um
        .perturbed_model(&d)
        .unwrap()
        .generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)
        .unwrap()
        .lft_lower(&k, 3, 5)
        .unwrap();
    for w in [0.0, 5.0, 20.0, 60.0] {
        let (g1, g2) = (via_lft.freqresp(w).unwrap(), direct.freqresp(w).unwrap());
        let diff = (&g1 - &g2).norm_l2() / g2.norm_l2();
        assert!(diff < 1e-10, "w {w}: {diff:e}");
    }
}
