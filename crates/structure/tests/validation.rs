#![allow(clippy::needless_range_loop)]
//! Every validation error of plumb-structure.
use faer::Mat;
use plumb_dense::DenseError as D;
use plumb_dense::HistoryError;
use plumb_structure::metrics::{self, DriftCheckOptions};
use plumb_structure::presets::{seed_actuators, seed_building, seed_sensors};
use plumb_structure::{Actuators, Damping, Sensor, ShearBuilding, StructureError as E};

fn ok3() -> ShearBuilding {
    ShearBuilding::from_stories(&[1.0, 1.0, 1.0], &[3.0, 2.0, 1.0], &[3.0, 3.0, 3.0]).unwrap()
}

#[test]
fn from_stories_errors() {
    let h = [3.0, 3.0];
    assert!(matches!(
        ShearBuilding::from_stories(&[], &[], &[]),
        Err(E::Empty { what: "masses" })
    ));
    assert!(matches!(
        ShearBuilding::from_stories(&[1.0, 1.0], &[1.0], &h),
        Err(E::Length {
            what: "stiffnesses",
            expected: 2,
            found: 1
        })
    ));
    assert!(matches!(
        ShearBuilding::from_stories(&[1.0, 1.0], &[1.0, 1.0], &[3.0]),
        Err(E::Length {
            what: "heights",
            ..
        })
    ));
    assert!(matches!(
        ShearBuilding::from_stories(&[1.0, -1.0], &[1.0, 1.0], &h),
        Err(E::NonPositive {
            what: "masses",
            index: 2,
            ..
        })
    ));
    assert!(matches!(
        ShearBuilding::from_stories(&[1.0, 1.0], &[0.0, 1.0], &h),
        Err(E::NonPositive {
            what: "stiffnesses",
            index: 1,
            ..
        })
    ));
    assert!(matches!(
        ShearBuilding::from_stories(&[f64::NAN, 1.0], &[1.0, 1.0], &h),
        Err(E::NonFinite {
            what: "masses",
            index: 1
        })
    ));
    assert!(matches!(
        ShearBuilding::from_stories(&[1.0, 1.0], &[1.0, f64::INFINITY], &h),
        Err(E::NonFinite {
            what: "stiffnesses",
            index: 2
        })
    ));
    assert!(matches!(
        ShearBuilding::from_stories(&[1.0, 1.0], &[1.0, 1.0], &[3.0, 0.0]),
        Err(E::NonPositive {
            what: "heights",
            index: 2,
            ..
        })
    ));
}

#[test]
fn from_matrices_errors() {
    let id = |n| Mat::<f64>::identity(n, n);
    let h = [1.0, 1.0];
    assert!(matches!(
        ShearBuilding::from_matrices(id(0), id(0), &[]),
        Err(E::Empty { what: "M" })
    ));
    assert!(matches!(
        ShearBuilding::from_matrices(Mat::zeros(2, 3), id(2), &h),
        Err(E::Dense(D::Dimension { what: "M", .. }))
    ));
    assert!(matches!(
        ShearBuilding::from_matrices(id(2), id(3), &h),
        Err(E::Dense(D::Dimension { what: "K", .. }))
    ));
    assert!(matches!(
        ShearBuilding::from_matrices(id(2), id(2), &[1.0]),
        Err(E::Length {
            what: "heights",
            ..
        })
    ));
    let mut m = id(2);
    m[(0, 1)] = f64::NAN;
    assert!(matches!(
        ShearBuilding::from_matrices(m, id(2), &h),
        Err(E::Dense(D::NonFinite {
            what: "M",
            row: 0,
            col: 1
        }))
    ));
    let mut m = id(2);
    m[(0, 1)] = 0.5;
    assert!(matches!(
        ShearBuilding::from_matrices(m, id(2), &h),
        Err(E::Dense(D::NotSymmetric { what: "M", .. }))
    ));
    let mut k = id(2);
    k[(1, 0)] = 0.5;
    assert!(matches!(
        ShearBuilding::from_matrices(id(2), k, &h),
        Err(E::Dense(D::NotSymmetric { what: "K", .. }))
    ));
    let m = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 2.0 });
    assert!(matches!(
        ShearBuilding::from_matrices(m, id(2), &h),
        Err(E::Dense(D::NotPositiveDefinite { what: "M" }))
    ));
    let mut k = id(2);
    k[(1, 1)] = -1.0;
    assert!(matches!(
        ShearBuilding::from_matrices(id(2), k, &h),
        Err(E::Dense(D::NotPositiveDefinite { what: "K" }))
    ));
}

#[test]
fn damping_errors() {
    let b = ok3();
    let rayleigh = |zi, i, zj, j| Damping::Rayleigh {
        ratio_i: zi,
        mode_i: i,
        ratio_j: zj,
        mode_j: j,
    };
    assert!(matches!(
        b.damping_matrix(&rayleigh(0.05, 0, 0.05, 2)),
        Err(E::Mode {
            mode: 0,
            nmodes: 3,
            ..
        })
    ));
    assert!(matches!(
        b.damping_matrix(&rayleigh(0.05, 1, 0.05, 4)),
        Err(E::Mode { mode: 4, .. })
    ));
    assert!(matches!(
        b.damping_matrix(&rayleigh(0.05, 2, 0.05, 2)),
        Err(E::SameModes { mode: 2 })
    ));
    assert!(matches!(
        b.damping_matrix(&rayleigh(-0.05, 1, 0.05, 2)),
        Err(E::Negative { index: 1, .. })
    ));
    assert!(matches!(
        b.damping_matrix(&rayleigh(0.05, 1, f64::NAN, 2)),
        Err(E::NonFinite { index: 2, .. })
    ));
    // Rayleigh with 0 % in mode 2 and 20 % in mode 1 gives a1 < 0 and a negative ratio in mode 3.
    assert!(matches!(
        b.damping_matrix(&rayleigh(0.2, 1, 0.0, 2)),
        Err(E::NotPositiveSemidefinite { what: "C", .. })
    ));
    assert!(matches!(
        b.damping_matrix(&Damping::Modal(vec![0.1, 0.1])),
        Err(E::Length { .. })
    ));
    assert!(matches!(
        b.damping_matrix(&Damping::Modal(vec![0.1, -0.1, 0.1])),
        Err(E::Negative { index: 2, .. })
    ));
    assert!(matches!(
        b.damping_matrix(&Damping::Modal(vec![f64::NAN])),
        Err(E::NonFinite { .. })
    ));
    assert!(matches!(
        b.damping_matrix(&Damping::Matrix(Mat::zeros(2, 2))),
        Err(E::Dense(D::Dimension { what: "C", .. }))
    ));
    let mut c = Mat::<f64>::identity(3, 3);
    c[(0, 2)] = 1.0;
    assert!(matches!(
        b.damping_matrix(&Damping::Matrix(c)),
        Err(E::Dense(D::NotSymmetric { what: "C", .. }))
    ));
    let mut c = Mat::<f64>::identity(3, 3);
    c[(1, 1)] = f64::INFINITY;
    assert!(matches!(
        b.damping_matrix(&Damping::Matrix(c)),
        Err(E::Dense(D::NonFinite { what: "C", .. }))
    ));
    let mut c = Mat::<f64>::identity(3, 3);
    c[(2, 2)] = -1.0;
    assert!(matches!(
        b.damping_matrix(&Damping::Matrix(c)),
        Err(E::NotPositiveSemidefinite { .. })
    ));
    assert!(b.clone().with_damping(&Damping::None).is_ok());
}

#[test]
fn actuator_and_sensor_errors() {
    assert!(matches!(
        Actuators::inter_story(0, &[1], 1.0),
        Err(E::Empty { .. })
    ));
    assert!(matches!(
        Actuators::inter_story(3, &[], 1.0),
        Err(E::Empty {
            what: "actuator stories"
        })
    ));
    assert!(matches!(
        Actuators::inter_story(3, &[0], 1.0),
        Err(E::Floor { floor: 0, .. })
    ));
    assert!(matches!(
        Actuators::inter_story(3, &[4], 1.0),
        Err(E::Floor {
            floor: 4,
            nfloors: 3,
            ..
        })
    ));
    assert!(matches!(
        Actuators::inter_story(3, &[2, 2], 1.0),
        Err(E::Duplicate { index: 2, .. })
    ));
    assert!(matches!(
        Actuators::inter_story(3, &[1], 0.0),
        Err(E::NonPositive {
            what: "unit_newtons",
            ..
        })
    ));
    assert!(matches!(
        Actuators::custom(Mat::zeros(3, 0), 1.0),
        Err(E::Empty { .. })
    ));
    let mut p = Mat::<f64>::zeros(3, 1);
    p[(1, 0)] = f64::NAN;
    assert!(matches!(
        Actuators::custom(p, 1.0),
        Err(E::Dense(D::NonFinite { .. }))
    ));
    let a = Actuators::inter_story(3, &[1, 2], 1.0).unwrap();
    assert!(matches!(
        a.clone().with_capacity(&[1.0]),
        Err(E::Length { .. })
    ));
    assert!(matches!(
        a.clone().with_capacity(&[1.0, -2.0]),
        Err(E::NonPositive { index: 2, .. })
    ));
    assert!(matches!(a.clone().with_names(["a"]), Err(E::Names { .. })));
    let b = ok3();
    assert!(matches!(
        b.model(&seed_actuators(), &[]),
        Err(E::Dense(D::Dimension {
            what: "actuator placement",
            ..
        }))
    ));
    assert!(matches!(
        b.model(&a, &[Sensor::drift(4, 0.0)]),
        Err(E::Floor {
            what: "sensor",
            floor: 4,
            ..
        })
    ));
    assert!(matches!(
        b.model(&a, &[Sensor::drift(0, 0.0)]),
        Err(E::Floor { floor: 0, .. })
    ));
    assert!(matches!(
        b.model(&a, &[Sensor::velocity(1, -0.1)]),
        Err(E::Negative { .. })
    ));
    assert!(matches!(
        b.model(&a, &[Sensor::velocity(1, f64::NAN)]),
        Err(E::NonFinite { .. })
    ));
}

#[test]
fn generalised_plant_errors() {
    let m = seed_building()
        .model(&seed_actuators(), &seed_sensors())
        .unwrap();
    let c1 = Mat::zeros(2, 10);
    let d12 = Mat::zeros(2, 5);
    let names = vec!["a".to_string(), "b".to_string()];
    assert!(matches!(
        m.generalised_plant(&[], &Mat::zeros(2, 9), &d12, &names),
        Err(E::Dense(D::Dimension { what: "C1", .. }))
    ));
    assert!(matches!(
        m.generalised_plant(&[], &c1, &Mat::zeros(2, 4), &names),
        Err(E::Dense(D::Dimension { what: "D12", .. }))
    ));
    assert!(matches!(
        m.generalised_plant(&[], &c1, &d12, &names[..1]),
        Err(E::Names { .. })
    ));
    let mut bad = Mat::zeros(2, 10);
    bad[(1, 3)] = f64::NAN;
    assert!(matches!(
        m.generalised_plant(&[], &bad, &d12, &names),
        Err(E::Dense(D::NonFinite { what: "C1", .. }))
    ));
    let extra = vec![("f".to_string(), Mat::zeros(8, 1))];
    assert!(matches!(
        m.generalised_plant(&extra, &c1, &d12, &names),
        Err(E::Dense(D::Dimension { .. }))
    ));
    let extra = vec![("f".to_string(), Mat::from_fn(10, 1, |_, _| f64::NAN))];
    assert!(matches!(
        m.generalised_plant(&extra, &c1, &d12, &names),
        Err(E::Dense(D::NonFinite { .. }))
    ));
    assert!(matches!(
        m.generalised_plant_full(&[], &c1, Some(&Mat::zeros(3, 1)), &d12, &names),
        Err(E::Dense(D::Dimension { .. }))
    ));
}

#[test]
fn metrics_errors() {
    let h = [3.0, 3.0];
    assert!(matches!(
        metrics::peaks(&[], "x"),
        Err(E::History(HistoryError::Empty { what: "x" }))
    ));
    assert!(matches!(
        metrics::peaks(&[vec![]], "x"),
        Err(E::History(HistoryError::Empty { .. }))
    ));
    assert!(matches!(
        metrics::rms(&[vec![1.0, 2.0], vec![1.0]], "x"),
        Err(E::History(HistoryError::Ragged {
            signal: 1,
            expected: 2,
            found: 1,
            ..
        }))
    ));
    assert!(matches!(
        metrics::rms(&[vec![1.0, f64::NAN]], "x"),
        Err(E::History(HistoryError::NonFinite {
            signal: 0,
            step: 1,
            ..
        }))
    ));
    assert!(matches!(
        metrics::drift_ratios(&[1.0], &h),
        Err(E::Length { .. })
    ));
    assert!(matches!(
        metrics::drift_ratios(&[], &[]),
        Err(E::Empty { .. })
    ));
    assert!(matches!(
        metrics::drift_ratios(&[1.0, f64::NAN], &h),
        Err(E::NonFinite { .. })
    ));
    assert!(matches!(
        metrics::drift_ratios(&[1.0, 1.0], &[3.0, -1.0]),
        Err(E::NonPositive { .. })
    ));
    let mut o = DriftCheckOptions::default();
    o.cd = 0.0;
    assert!(matches!(
        metrics::drift_check_with(&[0.01, 0.01], &h, &o),
        Err(E::NonPositive {
            what: "drift check cd",
            ..
        })
    ));
    let mut o = DriftCheckOptions::default();
    o.limit_ratio = f64::NAN;
    assert!(matches!(
        metrics::drift_check_with(&[0.01, 0.01], &h, &o),
        Err(E::NonFinite { .. })
    ));
    assert!(matches!(
        metrics::ratios_to_baseline(&[1.0], &[0.0]),
        Err(E::ZeroBaseline { index: 1, .. })
    ));
    assert!(matches!(
        metrics::ratios_to_baseline(&[1.0], &[1.0, 2.0]),
        Err(E::Length { .. })
    ));
    assert_eq!(
        metrics::ratios_to_baseline(&[0.0], &[0.0]).unwrap(),
        vec![0.0]
    );
}

#[test]
fn errors_display() {
    let e = ShearBuilding::from_stories(&[1.0, -1.0], &[1.0, 1.0], &[1.0, 1.0]).unwrap_err();
    assert_eq!(e.to_string(), "masses[2] = -1 must be positive");
}

#[test]
fn rayleigh_on_repeated_frequencies() {
    let id = Mat::<f64>::identity(2, 2);
    let b = ShearBuilding::from_matrices(id.clone(), id, &[1.0, 1.0]).unwrap();
    let r = b.damping_matrix(&Damping::Rayleigh {
        ratio_i: 0.05,
        mode_i: 1,
        ratio_j: 0.05,
        mode_j: 2,
    });
    assert!(
        matches!(
            r,
            Err(E::Numerical {
                what: "Rayleigh damping",
                ..
            })
        ),
        "{r:?}"
    );
}
