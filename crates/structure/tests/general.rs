//! The general linear model: a shear building's plant (through it) equals the one written out
//! by hand from its matrices, and a model
//! over more degrees of freedom than floors gives the same floor responses as the shear
//! building it is equivalent to (transfer matrices compared by an independent nalgebra solve).
#![allow(clippy::needless_range_loop)]

use faer::Mat;
use nalgebra::{Complex, DMatrix};
use plumb_structure::presets::{seed_actuators, seed_building, seed_sensors};
use plumb_structure::{Actuators, Building, Damping, Floor, Sensor, ShearBuilding, StructureError};
use plumb_sync::{Alpha, RegulatedOutputs};

/// The faer matrix as nalgebra's.
fn na(a: &Mat<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

/// `max |a - b| / max |b|` (b the reference; absolute where b is zero).
fn rel_to(a: &Mat<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!((a.nrows(), a.ncols()), b.shape());
    let scale = b.amax();
    let d = (0..b.nrows())
        .flat_map(|i| (0..b.ncols()).map(move |j| (i, j)))
        .fold(0.0f64, |s, (i, j)| s.max((a[(i, j)] - b[(i, j)]).abs()));
    if scale == 0.0 {
        d
    } else {
        d / scale
    }
}

/// The seed building's generalised plant (its model is the general model of its
/// `to_building`) against the plant written out by hand from its M, K, C, the actuator
/// placement and the sensors, with nalgebra's LU for M^-1 (the seed's eq. 6):
/// `A = [0 I; -M^-1 K  -M^-1 C]`, `B = [[0; -1], 0, [0; M^-1 B0 s]]`, the sensors the absolute
/// acceleration rows `[-M^-1 K  -M^-1 C]` of floors 1, 3, 5 with feedthrough `M^-1 B0 s` and
/// noise gains, and z = C1 x + D12 u (plumb-sync's rows on the floor state, which is the state).
#[test]
fn shear_building_plant_equals_the_hand_assembled_one() {
    let sb = seed_building();
    let (act, sensors) = (seed_actuators(), seed_sensors());
    let reg = RegulatedOutputs::new(5, 5)
        .coupled_error(Alpha::Scalar(1.0), 100.0)
        .effort(1.0)
        .build()
        .unwrap();
    let model = sb.model(&act, &sensors).unwrap();
    let c1 = model.lift_floor_rows(&reg.c1).unwrap();
    let p = model
        .generalised_plant(&[], &c1, &reg.d12, &reg.names)
        .unwrap();

    let n = sb.nfloors();
    let lu = na(sb.mass()).lu();
    let minv = |x: &Mat<f64>| lu.solve(&na(x)).unwrap();
    let (mk, mc) = (minv(sb.stiffness()), minv(sb.damping()));
    let mb = lu.solve(&(na(&act.placement) * act.unit_newtons)).unwrap();
    let nu = mb.ncols();
    let floors: Vec<usize> = sensors.iter().map(|s| s.floor - 1).collect();
    let ny = floors.len();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&(-&mk));
    a.view_mut((n, n), (n, n)).copy_from(&(-&mc));
    let nin = 1 + ny + nu;
    let mut b = DMatrix::zeros(2 * n, nin);
    for i in 0..n {
        b[(n + i, 0)] = -1.0;
    }
    b.view_mut((n, 1 + ny), (n, nu)).copy_from(&mb);
    let nz = reg.c1.nrows();
    let mut c = DMatrix::zeros(nz + ny, 2 * n);
    c.view_mut((0, 0), (nz, 2 * n)).copy_from(&na(&reg.c1));
    let mut d = DMatrix::zeros(nz + ny, nin);
    d.view_mut((0, 1 + ny), (nz, nu)).copy_from(&na(&reg.d12));
    for (r, (&f, s)) in floors.iter().zip(&sensors).enumerate() {
        for j in 0..n {
            c[(nz + r, j)] = -mk[(f, j)];
            c[(nz + r, n + j)] = -mc[(f, j)];
        }
        for j in 0..nu {
            d[(nz + r, 1 + ny + j)] = mb[(f, j)];
        }
        d[(nz + r, 1 + r)] = s.noise_gain;
    }
    for (what, got, want) in [
        ("A", &p.a, &a),
        ("B", &p.b, &b),
        ("C", &p.c, &c),
        ("D", &p.d, &d),
    ] {
        let e = rel_to(got, want);
        assert!(e <= 1e-13, "{what}: {e:e} of its largest entry");
    }
    // the ground enters no output directly, and the regulated rows see no noise
    assert!((0..nz + ny).all(|i| p.d[(i, 0)] == 0.0));
    let names: Vec<String> = sensors.iter().map(Sensor::name).collect();
    assert_eq!(p.output_names[nz..], names[..]);
    // the frequencies of the shear building are those of its general form
    assert_eq!(
        sb.natural_frequencies().unwrap(),
        sb.to_building().natural_frequencies().unwrap()
    );
}

/// `C (jw I - A)^-1 B + D` by nalgebra's LU (independent of plumb's kernels).
fn freq_response(
    a: &Mat<f64>,
    b: &Mat<f64>,
    c: &Mat<f64>,
    d: &Mat<f64>,
    w: f64,
) -> DMatrix<Complex<f64>> {
    let n = a.nrows();
    let m = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(0.0, if i == j { w } else { 0.0 }) - Complex::new(a[(i, j)], 0.0)
    });
    let bb = DMatrix::from_fn(n, b.ncols(), |i, j| Complex::new(b[(i, j)], 0.0));
    let x = m.lu().solve(&bb).expect("jw not a pole");
    let cc = DMatrix::from_fn(c.nrows(), n, |i, j| Complex::new(c[(i, j)], 0.0));
    let dd = DMatrix::from_fn(d.nrows(), d.ncols(), |i, j| Complex::new(d[(i, j)], 0.0));
    cc * x + dd
}

/// Two identical shear columns side by side (DOFs 2i and 2i+1 at floor i, each with half the
/// mass and half the story stiffness, not connected) and the floor as the mean of the two: the
/// floor responses to the ground and to floor forces (split equally by the floor map) are those
/// of the shear building with the full masses and stiffnesses.
#[test]
fn twin_columns_with_mean_floors_respond_as_the_shear_building() {
    let masses = [3.0e5, 2.8e5, 2.5e5];
    let ks = [2.0e8, 1.6e8, 1.2e8];
    let heights = [4.0, 3.5, 3.5];
    let n = 3;
    let sb = ShearBuilding::from_stories(&masses, &ks, &heights)
        .unwrap()
        .with_damping(&Damping::Rayleigh {
            ratio_i: 0.03,
            mode_i: 1,
            ratio_j: 0.03,
            mode_j: 3,
        })
        .unwrap();
    let kh: Vec<f64> = ks.iter().map(|k| k / 2.0).collect();
    let k1 = plumb_structure::shear_stiffness(&kh);
    let mut m = Mat::zeros(2 * n, 2 * n);
    let mut k = Mat::zeros(2 * n, 2 * n);
    for col in 0..2 {
        for i in 0..n {
            m[(2 * i + col, 2 * i + col)] = masses[i] / 2.0;
            for j in 0..n {
                k[(2 * i + col, 2 * j + col)] = k1[(i, j)];
            }
        }
    }
    let floors = (0..n)
        .map(|i| {
            Floor::weighted(
                format!("floor{}", i + 1),
                vec![(2 * i, 0.5), (2 * i + 1, 0.5)],
            )
        })
        .collect();
    // Rayleigh coefficients of the shear building (its modes 1 and 3 are the twin's 1 and 5
    // or 6, repeated): give C = a0 M + a1 K directly
    let (a0, a1) = sb.rayleigh_coefficients(0.03, 1, 0.03, 3).unwrap();
    let c = Mat::from_fn(2 * n, 2 * n, |i, j| a0 * m[(i, j)] + a1 * k[(i, j)]);
    let b = Building::new(m, k, vec![1.0; 2 * n], floors, &heights)
        .unwrap()
        .with_damping(&Damping::Matrix(c))
        .unwrap();
    assert_eq!((b.ndof(), b.nfloors()), (6, 3));
    let w_twin = b.natural_frequencies().unwrap();
    let w_sb = sb.natural_frequencies().unwrap();
    for i in 0..n {
        for t in 0..2 {
            assert!((w_twin[2 * i + t] - w_sb[i]).abs() < 1e-12 * w_sb[i]);
        }
    }
    let act = Actuators::inter_story(n, &[1, 3], 1e6).unwrap();
    let sensors = vec![
        Sensor::absolute_acceleration(2, 0.01),
        Sensor::drift(3, 0.0),
    ];
    let mt = b.model(&act, &sensors).unwrap();
    let ms = sb.model(&act, &sensors).unwrap();
    let (pt, ps) = (
        mt.physical_outputs().unwrap(),
        ms.physical_outputs().unwrap(),
    );
    let (yt, ys) = (mt.measurements().unwrap(), ms.measurements().unwrap());
    for w in [0.3, 7.0, 19.0, 55.0] {
        for (x, y) in [(&pt, &ps), (&yt, &ys)] {
            let gt = freq_response(&x.a, &x.b, &x.c, &x.d, w);
            let gs = freq_response(&y.a, &y.b, &y.c, &y.d, w);
            let scale = gs.iter().fold(0.0f64, |s, v| s.max(v.norm()));
            let err = (gt - gs).iter().fold(0.0f64, |s, v| s.max(v.norm()));
            // two LU solves of conditioning ~1e3 at these frequencies: 1e-11 of the peak
            assert!(err <= 1e-11 * scale, "w = {w}: {err:e} of {scale:e}");
        }
    }
    // base shear: sum of floor masses x absolute accelerations, both models
    let bt = freq_response(
        &mt.a,
        &mt.b_ground,
        &mt.base_shear.0,
        &Mat::zeros(1, 1),
        5.0,
    );
    let bs = freq_response(
        &ms.a,
        &ms.b_ground,
        &ms.base_shear.0,
        &Mat::zeros(1, 1),
        5.0,
    );
    assert!((bt[(0, 0)] - bs[(0, 0)]).norm() <= 1e-11 * bs[(0, 0)].norm());
    // the lifted regulated rows: drifts of the floors
    let reg = RegulatedOutputs::new(n, 2).drift(1.0).build().unwrap();
    let c1 = mt.lift_floor_rows(&reg.c1).unwrap();
    let x: Vec<f64> = (0..12).map(|i| (i as f64 * 0.37).sin()).collect();
    let floor = |i: usize| 0.5 * (x[2 * i] + x[2 * i + 1]);
    for j in 0..n {
        let got: f64 = (0..12).map(|c| c1[(j, c)] * x[c]).sum();
        let exact = floor(j) - if j > 0 { floor(j - 1) } else { 0.0 };
        assert!((got - exact).abs() < 1e-15);
    }
    // effective masses sum to r' M r
    let modal = b.modal().unwrap();
    let total: f64 = modal.effective_mass.iter().sum();
    assert!((total - masses.iter().sum::<f64>()).abs() < 1e-9 * total);
}

#[test]
fn general_model_input_errors() {
    let m = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 0.0 });
    let k = Mat::from_fn(2, 2, |i, j| [[2.0, -1.0], [-1.0, 1.0]][i][j]);
    let floors = || vec![Floor::dof("a", 0), Floor::dof("b", 1)];
    assert!(matches!(
        Building::new(m.clone(), k.clone(), vec![1.0], floors(), &[3.0, 3.0]),
        Err(StructureError::Length { .. })
    ));
    assert!(matches!(
        Building::new(
            m.clone(),
            k.clone(),
            vec![1.0, 1.0],
            vec![Floor::dof("a", 2)],
            &[3.0]
        ),
        Err(StructureError::FloorDof {
            dof: 2,
            ndof: 2,
            ..
        })
    ));
    assert!(matches!(
        Building::new(
            m.clone(),
            k.clone(),
            vec![1.0, 1.0],
            vec![Floor::dof("a", 0), Floor::dof("a", 1)],
            &[3.0, 3.0]
        ),
        Err(StructureError::Duplicate { .. })
    ));
    let singular = Mat::from_fn(2, 2, |i, j| [[1.0, -1.0], [-1.0, 1.0]][i][j]);
    assert!(matches!(
        Building::new(m.clone(), singular, vec![1.0, 1.0], floors(), &[3.0, 3.0]),
        Err(StructureError::Dense(
            plumb_dense::DenseError::NotPositiveDefinite { what: "K" }
        ))
    ));
    // a floor that does not move with the ground
    let b = Building::new(m, k, vec![1.0, 0.0], floors(), &[3.0, 3.0]).unwrap();
    let act = Actuators::every_story(2, 1.0).unwrap();
    assert!(matches!(
        b.model(&act, &[]),
        Err(StructureError::Numerical {
            what: "floor map",
            ..
        })
    ));
}

/// Modal truncation: the reduced building keeps the first modes, and the error of its ground ->
/// floor-displacement response on a frequency grid (a lower bound of the H-infinity error) stays
/// below the a-priori bound, which is not vacuous (within 100x of the grid's largest error).
#[test]
fn modal_truncation_error_is_within_its_bound() {
    let b = plumb_structure::presets::benchmark20_building().unwrap();
    let t = b.modal_truncation(12).unwrap();
    let (wf, wr) = (
        b.natural_frequencies().unwrap(),
        t.building.natural_frequencies().unwrap(),
    );
    for i in 0..12 {
        assert!((wf[i] - wr[i]).abs() < 1e-9 * wf[i]);
    }
    let act = Actuators::every_story(20, 1e6).unwrap();
    let full = b.model(&act, &[]).unwrap();
    let red = t.building.model(&act, &[]).unwrap();
    let mut worst = 0.0f64;
    // 24 frequencies from 0.5 to 160 rad/s (the 582-state full model's LU costs)
    for k in 0..24 {
        let w = 0.5 * 1.285f64.powi(k);
        let gf = freq_response(
            &full.a,
            &full.b_ground,
            &full.displacement.0,
            &Mat::zeros(20, 1),
            w,
        );
        let gr = freq_response(
            &red.a,
            &red.b_ground,
            &red.displacement.0,
            &Mat::zeros(20, 1),
            w,
        );
        let e = (gf - gr).iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
        worst = worst.max(e);
    }
    eprintln!(
        "modal truncation to 12 modes: grid error {worst:e}, bound {:e}",
        t.bound_ground_to_displacement
    );
    assert!(
        worst <= t.bound_ground_to_displacement,
        "{worst:e} > {:e}",
        t.bound_ground_to_displacement
    );
    assert!(
        t.bound_ground_to_displacement < 100.0 * worst,
        "{worst:e} vs {:e}",
        t.bound_ground_to_displacement
    );
    assert!(t.mass_ratio > 0.9 && t.mass_ratio < 1.0);
}

/// `Building::scaled` against the building assembled from the scaled matrices with the
/// nominal damping matrix given (an independent construction): the same plant, frequencies
/// scaled by sqrt(k / m) (the closed form of K -> k K, M -> m M), and the damping unchanged.
#[test]
fn a_scaled_building_is_the_one_assembled_from_scaled_matrices() {
    let sb = seed_building();
    let nominal = sb.to_building();
    let (kf, mf) = (0.9, 1.05);
    let p = nominal.scaled(mf, kf, 1.0).unwrap();
    let floors: Vec<Floor> = (0..5).map(|i| Floor::dof(format!("f{i}"), i)).collect();
    let direct = Building::new(
        sb.mass() * faer::Scale(mf),
        sb.stiffness() * faer::Scale(kf),
        vec![1.0; 5],
        floors,
        sb.heights(),
    )
    .unwrap()
    .with_damping(&Damping::Matrix(sb.damping().clone()))
    .unwrap();
    let (w0, w1) = (
        nominal.natural_frequencies().unwrap(),
        p.natural_frequencies().unwrap(),
    );
    for (a, b) in w0.iter().zip(&w1) {
        assert!((b / a - (kf / mf).sqrt()).abs() < 1e-12);
    }
    assert_eq!(p.damping(), nominal.damping());
    for (a, b) in p.base_shear_masses().iter().zip(direct.base_shear_masses()) {
        assert!((a - b).abs() <= 1e-12 * b);
    }
    let (act, sensors) = (seed_actuators(), seed_sensors());
    let (mp, md) = (
        p.model(&act, &sensors).unwrap(),
        direct.model(&act, &sensors).unwrap(),
    );
    for (a, b) in [
        (&mp.a, &md.a),
        (&mp.b_force, &md.b_force),
        (&mp.b_ground, &md.b_ground),
        (&mp.c_sensor, &md.c_sensor),
        (&mp.d_sensor_force, &md.d_sensor_force),
    ] {
        assert!(rel_to(a, &na(b)) < 1e-12);
    }
    let half = nominal.scaled(1.0, 1.0, 0.5).unwrap();
    assert!(rel_to(half.damping(), &(na(nominal.damping()) * 0.5)) < 1e-15);
    assert!(matches!(
        nominal.scaled(0.0, 1.0, 1.0),
        Err(StructureError::NonPositive { index: 1, .. })
    ));
    assert!(matches!(
        nominal.scaled(1.0, f64::NAN, 1.0),
        Err(StructureError::NonPositive { index: 2, .. })
    ));
    assert!(matches!(
        nominal.scaled(1.0, 1.0, -1.0),
        Err(StructureError::Negative { .. })
    ));
}
