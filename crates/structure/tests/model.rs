#![allow(clippy::needless_range_loop)]
use faer::Mat;
use plumb_structure::presets::{seed_actuators, seed_building, seed_sensors, SEED_MASSES};
use plumb_structure::{Actuators, Damping, Sensor, ShearBuilding, GROUND_INPUT};
use plumb_sync::{Alpha, RegulatedOutputs};

fn seed_plant(robust: bool) -> plumb_lti::StateSpace {
    let model = seed_building()
        .model(&seed_actuators(), &seed_sensors())
        .unwrap();
    let reg = RegulatedOutputs::new(5, 5)
        .coupled_error(Alpha::Scalar(1.0), 100.0)
        .effort(1.0)
        .build()
        .unwrap();
    let extra = if robust {
        let bf = Mat::from_fn(10, 1, |i, _| if i < 4 { 1.0 } else { 0.0 });
        vec![("f".to_string(), bf)]
    } else {
        vec![]
    };
    model
        .generalised_plant(&extra, &reg.c1, &reg.d12, &reg.names)
        .unwrap()
}

#[test]
fn seed_generalised_plant_dimensions_and_names() {
    for robust in [false, true] {
        let p = seed_plant(robust);
        let nw = if robust { 5 } else { 4 };
        assert_eq!(p.nstates(), 10);
        assert_eq!(p.ninputs(), nw + 5);
        assert_eq!(p.noutputs(), 13);
        let part = p.partition(3, 5).unwrap();
        assert_eq!((part.nw(), part.nu(), part.nz(), part.ny()), (nw, 5, 10, 3));
        assert_eq!(p.input_names[0], GROUND_INPUT);
        assert_eq!(p.input_names[1], "noise_acc_abs_floor1");
        assert_eq!(p.input_names[3], "noise_acc_abs_floor5");
        if robust {
            assert_eq!(p.input_names[4], "f");
        }
        assert_eq!(p.input_names[nw..], ["u1", "u2", "u3", "u4", "u5"]);
        assert_eq!(p.output_names[0], "z_sync_floor1");
        assert_eq!(p.output_names[5], "z_u1");
        assert_eq!(
            p.output_names[10..],
            ["acc_abs_floor1", "acc_abs_floor3", "acc_abs_floor5"]
        );
        // D21 = [0 | 0.01 I | 0], D11 = 0, D12 = [0; I].
        for i in 0..3 {
            for j in 0..nw {
                let e = if j == i + 1 { 0.01 } else { 0.0 };
                assert_eq!(part.d21[(i, j)], e);
            }
        }
        assert!((0..10).all(|i| (0..nw).all(|j| part.d11[(i, j)] == 0.0)));
        for i in 0..10 {
            for j in 0..5 {
                assert_eq!(part.d12[(i, j)], if i == j + 5 { 1.0 } else { 0.0 });
            }
        }
        // C1 = 100 [(I + T) 0; 0 0]: row 2 of (I+T) is [-1, 2, 0, 0, 0].
        assert_eq!(part.c1[(0, 0)], 200.0);
        assert_eq!(part.c1[(1, 0)], -100.0);
        assert_eq!(part.c1[(1, 1)], 200.0);
        if robust {
            for i in 0..10 {
                assert_eq!(part.b1[(i, 4)], if i < 4 { 1.0 } else { 0.0 });
            }
        }
    }
}

#[test]
fn seed_d22_is_minv_b0_rows() {
    let part = seed_plant(false).partition(3, 5).unwrap();
    let [m1, _, m3, _, m5] = SEED_MASSES;
    let expect = [
        [1.0 / m1, -1.0 / m1, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0 / m3, -1.0 / m3, 0.0],
        [0.0, 0.0, 0.0, 0.0, 1.0 / m5],
    ];
    for i in 0..3 {
        for j in 0..5 {
            let e = expect[i][j] * 1e6;
            assert!(
                (part.d22[(i, j)] - e).abs() <= 1e-14 * e.abs().max(1.0),
                "({i},{j})"
            );
        }
    }
    println!("D22 = {:?}", part.d22);
}

#[test]
fn ground_input_and_state_matrix() {
    let b = seed_building();
    let model = b.model(&seed_actuators(), &seed_sensors()).unwrap();
    for i in 0..10 {
        assert_eq!(model.b_ground[(i, 0)], if i < 5 { 0.0 } else { -1.0 });
    }
    // A [q; q'] second block row times M equals -[K C].
    let m = b.mass();
    for i in 0..5 {
        for j in 0..5 {
            let kq: f64 = (0..5).map(|r| m[(i, r)] * model.a[(5 + r, j)]).sum();
            let cq: f64 = (0..5).map(|r| m[(i, r)] * model.a[(5 + r, 5 + j)]).sum();
            assert!((kq + b.stiffness()[(i, j)]).abs() < 1e-6);
            assert!((cq + b.damping()[(i, j)]).abs() < 1e-8);
        }
    }
}

fn sorted_poles(a: &Mat<f64>) -> Vec<faer::c64> {
    let mut p = a.eigenvalues().unwrap();
    p.sort_by(|x, y| x.im.total_cmp(&y.im));
    p
}

fn check_poles(b: &ShearBuilding, tol: f64) {
    let model = b.model(&seed_actuators(), &seed_sensors()).unwrap();
    let md = b.modal().unwrap();
    let p = sorted_poles(&model.a);
    let mut expect = Vec::new();
    for (w, z) in md.frequencies_rad_s.iter().zip(&md.damping_ratios) {
        let wd = w * (1.0 - z * z).sqrt();
        expect.push(faer::c64::new(-z * w, wd));
        expect.push(faer::c64::new(-z * w, -wd));
    }
    expect.sort_by(|x, y| x.im.total_cmp(&y.im));
    let mut worst = 0.0f64;
    for (x, e) in p.iter().zip(&expect) {
        let d = ((x.re - e.re).powi(2) + (x.im - e.im).powi(2)).sqrt() / e.norm();
        worst = worst.max(d);
    }
    println!("open-loop poles vs modal -zw +- i wd: worst relative {worst:.2e}");
    assert!(worst < tol, "{worst}");
}

#[test]
fn open_loop_poles_are_modal() {
    // Classical damping: exact.
    let r = ShearBuilding::from_stories(
        &plumb_structure::presets::SEED_MASSES,
        &plumb_structure::presets::SEED_STIFFNESSES,
        &plumb_structure::presets::SEED_HEIGHTS,
    )
    .unwrap()
    .with_damping(&Damping::Rayleigh {
        ratio_i: 0.05,
        mode_i: 1,
        ratio_j: 0.05,
        mode_j: 5,
    })
    .unwrap();
    check_poles(&r, 1e-12);
    // The printed C is Rayleigh to 8e-5; its modal coupling moves the poles only at second
    // order (measured 1e-11), so the diagonal modal ratios predict them closely.
    check_poles(&seed_building(), 1e-9);
}

#[test]
fn physical_outputs_blocks() {
    let b = seed_building();
    let model = b.model(&seed_actuators(), &seed_sensors()).unwrap();
    let ph = model.physical_outputs().unwrap();
    assert_eq!(ph.noutputs(), 25);
    assert_eq!(ph.ninputs(), 6);
    assert_eq!(ph.output_names[0], "disp_floor1");
    assert_eq!(ph.output_names[10], "acc_abs_floor1");
    assert_eq!(ph.output_names[19], "drift_story5");
    assert_eq!(ph.output_names[24], "force_u5");
    // no ground feedthrough anywhere
    assert!((0..25).all(|i| ph.d[(i, 0)] == 0.0));
    // abs acc = q'' + a_g: x' rows plus a_g equal the abs-acc rows for any x, u, a_g.
    let x: Vec<f64> = (0..10).map(|i| 0.01 * (i as f64 + 1.0).sin()).collect();
    let u = [0.3, -0.2, 0.1, 0.05, -0.4];
    let ag = 2.5;
    for f in 0..5 {
        let qdd: f64 = (0..10).map(|j| model.a[(5 + f, j)] * x[j]).sum::<f64>()
            + (0..5)
                .map(|j| model.b_force[(5 + f, j)] * u[j])
                .sum::<f64>()
            + model.b_ground[(5 + f, 0)] * ag;
        let y: f64 = (0..10).map(|j| ph.c[(10 + f, j)] * x[j]).sum::<f64>()
            + (0..5).map(|j| ph.d[(10 + f, 1 + j)] * u[j]).sum::<f64>()
            + ph.d[(10 + f, 0)] * ag;
        assert!((qdd + ag - y).abs() < 1e-12 * y.abs().max(1.0));
    }
    // drift rows and force in N
    assert_eq!(ph.c[(16, 1)], 1.0);
    assert_eq!(ph.c[(16, 0)], -1.0);
    assert_eq!(ph.d[(20, 1)], 1e6);
    assert_eq!(ph.d[(24, 5)], 1e6);
}

#[test]
fn subset_actuators_and_other_sensors() {
    let b = seed_building();
    let act = Actuators::inter_story(5, &[1, 5], 1e3).unwrap();
    assert_eq!(act.placement[(0, 0)], 1.0);
    assert_eq!(act.placement[(4, 1)], 1.0);
    assert_eq!(act.placement[(3, 1)], -1.0);
    assert_eq!(act.names, ["u1", "u5"]);
    let sensors = [
        Sensor::displacement(2, 0.0),
        Sensor::velocity(3, 0.1),
        Sensor::drift(4, 0.2),
    ];
    let model = b.model(&act, &sensors).unwrap();
    assert_eq!(model.c_sensor[(0, 1)], 1.0);
    assert_eq!(model.c_sensor[(1, 7)], 1.0);
    assert_eq!(model.c_sensor[(2, 3)], 1.0);
    assert_eq!(model.c_sensor[(2, 2)], -1.0);
    assert!((0..3).all(|i| (0..2).all(|j| model.d_sensor_force[(i, j)] == 0.0)));
    assert_eq!(model.sensor_noise[(2, 2)], 0.2);
    let meas = model.measurements().unwrap();
    assert_eq!(
        meas.input_names,
        [
            GROUND_INPUT,
            "noise_disp_floor2",
            "noise_vel_floor3",
            "noise_drift_story4",
            "u1",
            "u5"
        ]
    );
    let cap = act.with_capacity(&[1e6, 2e6]).unwrap();
    assert_eq!(cap.capacity_units().unwrap(), vec![1e3, 2e3]);
}

#[test]
fn d11_ground_column() {
    let model = seed_building()
        .model(&seed_actuators(), &seed_sensors())
        .unwrap();
    let c1 = Mat::from_fn(1, 10, |_, j| if j == 0 { 1.0 } else { 0.0 });
    let d12 = Mat::zeros(1, 5);
    let g = Mat::from_fn(1, 1, |_, _| -1.0);
    let p = model
        .generalised_plant_full(&[], &c1, Some(&g), &d12, &["z".to_string()])
        .unwrap();
    assert_eq!(p.d[(0, 0)], -1.0);
}

#[test]
fn physical_plant_matches_generalised_plant_layout() {
    let model = seed_building()
        .model(&seed_actuators(), &seed_sensors())
        .unwrap();
    let bf = Mat::from_fn(10, 1, |i, _| if i < 4 { 1.0 } else { 0.0 });
    let extra = vec![("f".to_string(), bf)];
    let pp = model.physical_plant(&extra).unwrap();
    let ph = model.physical_outputs().unwrap();
    assert_eq!(pp.ninputs(), 1 + 3 + 1 + 5);
    assert_eq!(pp.noutputs(), 25 + 3);
    assert_eq!(pp.output_names[..25], ph.output_names[..]);
    assert_eq!(pp.output_names[25], "acc_abs_floor1");
    assert_eq!(pp.input_names[4], "f");
    // Physical rows: same C; D on u equals physical_outputs' D on u; no feed of w.
    for i in 0..25 {
        for j in 0..10 {
            assert_eq!(pp.c[(i, j)], ph.c[(i, j)]);
        }
        for j in 0..5 {
            assert_eq!(pp.d[(i, 5 + j)], ph.d[(i, 1 + j)]);
        }
        assert!((0..5).all(|j| pp.d[(i, j)] == 0.0));
    }
    assert_eq!(pp.b[(2, 4)], 1.0);
    assert_eq!(pp.b[(7, 0)], -1.0);
}

#[test]
fn static_response_to_story_forces() {
    // Steady state of x' = A x + b_force u is q = K^-1 B0 s u (nalgebra as oracle).
    let b = seed_building();
    let model = b.model(&seed_actuators(), &seed_sensors()).unwrap();
    let u = [0.1, -0.2, 0.3, 0.05, 0.4];
    let an = nalgebra::DMatrix::from_fn(10, 10, |i, j| model.a[(i, j)]);
    let bu = nalgebra::DVector::from_fn(10, |i, _| {
        (0..5).map(|j| model.b_force[(i, j)] * u[j]).sum::<f64>()
    });
    let x = an.lu().solve(&(-bu)).unwrap();
    let k = nalgebra::DMatrix::from_fn(5, 5, |i, j| b.stiffness()[(i, j)]);
    let f = nalgebra::DVector::from_fn(5, |i, _| {
        1e6 * (u[i] - if i + 1 < 5 { u[i + 1] } else { 0.0 })
    });
    let q = k.lu().solve(&f).unwrap();
    for i in 0..5 {
        assert!((x[i] - q[i]).abs() < 1e-10 * q.amax(), "{i}");
        assert!(x[5 + i].abs() < 1e-12);
    }
    // Story drifts of a shear building under story forces: drift_j = u_j s / k_j... only with
    // one actuator; check story 3 alone: drift_3 = 1e6 * 0.3 / 99e6, others zero.
    let f3 = nalgebra::DVector::from_fn(5, |i, _| match i {
        2 => 0.3e6,
        1 => -0.3e6,
        _ => 0.0,
    });
    let q3 = nalgebra::DMatrix::from_fn(5, 5, |i, j| b.stiffness()[(i, j)])
        .lu()
        .solve(&f3)
        .unwrap();
    assert!((q3[2] - q3[1] - 0.3e6 / 99e6).abs() < 1e-15);
    assert!(q3[0].abs() < 1e-15 && (q3[4] - q3[2]).abs() < 1e-15);
}
