#![allow(clippy::needless_range_loop)]
use faer::Mat;
use plumb_dense::HistoryError;
use plumb_sync::*;

#[test]
fn drift_operator_is_lower_bidiagonal() {
    let t = drift_operator(4);
    for i in 0..4 {
        for j in 0..4 {
            let e = if i == j {
                1.0
            } else if i == j + 1 {
                -1.0
            } else {
                0.0
            };
            assert_eq!(t[(i, j)], e);
        }
    }
    assert_eq!(drift_operator(0).nrows(), 0);
}

#[test]
fn coupling_matrix_forms() {
    let c = coupling_matrix(3, &Alpha::Scalar(1.0)).unwrap();
    let e = [[2.0, 0.0, 0.0], [-1.0, 2.0, 0.0], [0.0, -1.0, 2.0]];
    for i in 0..3 {
        for j in 0..3 {
            assert_eq!(c[(i, j)], e[i][j]);
        }
    }
    let c0 = coupling_matrix(3, &Alpha::Scalar(0.0)).unwrap();
    assert_eq!(c0, Mat::<f64>::identity(3, 3));
    let cp = coupling_matrix(2, &Alpha::PerStory(vec![0.5, 2.0])).unwrap();
    assert_eq!((cp[(0, 0)], cp[(1, 0)], cp[(1, 1)]), (1.5, -2.0, 3.0));
    // Matrix alpha: A T with A = [[0, 0.5], [0, 0]] gives I + [[-0.5, 0.5], [0, 0]].
    let a = Mat::from_fn(2, 2, |i, j| if i == 0 && j == 1 { 0.5 } else { 0.0 });
    let cm = coupling_matrix(2, &Alpha::Matrix(a)).unwrap();
    assert_eq!(
        (cm[(0, 0)], cm[(0, 1)], cm[(1, 0)], cm[(1, 1)]),
        (0.5, 0.5, 0.0, 1.0)
    );
    // A = [[0, 1], [0, 0]] makes I + A T = [[0, 1], [0, 1]]: singular.
    let a = Mat::from_fn(2, 2, |i, j| if i == 0 && j == 1 { 1.0 } else { 0.0 });
    assert!(matches!(
        coupling_matrix(2, &Alpha::Matrix(a)),
        Err(SyncError::Singular { .. })
    ));
    let k = coupling_condition(5, &Alpha::Scalar(1.0)).unwrap();
    assert!(k > 1.0 && k < 10.0, "{k}");
}

#[test]
fn coupling_errors() {
    assert!(matches!(
        coupling_matrix(3, &Alpha::Scalar(-1.0)),
        Err(SyncError::Singular { .. })
    ));
    assert!(matches!(
        coupling_matrix(3, &Alpha::Scalar(-1.0 + 1e-15)),
        Err(SyncError::Singular { .. })
    ));
    assert!(matches!(
        coupling_matrix(0, &Alpha::Scalar(1.0)),
        Err(SyncError::Empty { .. })
    ));
    assert!(matches!(
        coupling_matrix(3, &Alpha::PerStory(vec![1.0])),
        Err(SyncError::Length {
            expected: 3,
            found: 1,
            ..
        })
    ));
    assert!(matches!(
        coupling_matrix(3, &Alpha::Matrix(Mat::zeros(2, 3))),
        Err(SyncError::Dense(plumb_dense::DenseError::Dimension { .. }))
    ));
    assert!(matches!(
        coupling_matrix(2, &Alpha::Scalar(f64::NAN)),
        Err(SyncError::NonFinite { .. })
    ));
    assert!(matches!(
        coupled_error(&[1.0, f64::NAN], &Alpha::Scalar(1.0)),
        Err(SyncError::NonFinite { .. })
    ));
}

#[test]
fn signals_by_hand() {
    // 3 floors, 3 samples, one Vec per floor.
    let q = vec![
        vec![1.0, 0.0, -1.0],
        vec![3.0, 1.0, 0.0],
        vec![6.0, 1.0, 2.0],
    ];
    let d = drift_history(&q).unwrap();
    assert_eq!(
        d,
        vec![
            vec![1.0, 0.0, -1.0],
            vec![2.0, 1.0, 1.0],
            vec![3.0, 0.0, 2.0]
        ]
    );
    // alpha = 1: E_c = q + T q = q + drift.
    let e = coupled_error_history(&q, &Alpha::Scalar(1.0)).unwrap();
    assert_eq!(
        e,
        vec![
            vec![2.0, 0.0, -2.0],
            vec![5.0, 2.0, 1.0],
            vec![9.0, 1.0, 4.0]
        ]
    );
    // alpha = 0.5 per story on floor 2 only
    let e = coupled_error_history(&q, &Alpha::PerStory(vec![0.0, 0.5, 0.0])).unwrap();
    assert_eq!(e[1], vec![4.0, 1.5, 0.5]);
    assert_eq!(e[0], q[0]);
    let single = coupled_error(&[1.0, 3.0, 6.0], &Alpha::Scalar(1.0)).unwrap();
    assert_eq!(single, vec![2.0, 5.0, 9.0]);
    let s = SyncErrors::from_displacements(&q, &Alpha::Scalar(1.0)).unwrap();
    assert_eq!(s.drift_stats.peak, vec![1.0, 2.0, 3.0]);
    assert_eq!(s.coupled_stats.peak, vec![2.0, 5.0, 9.0]);
    assert!((s.drift_stats.rms[1] - (6.0f64 / 3.0).sqrt()).abs() < 1e-15);
    assert!((s.coupled_stats.rms[2] - (98.0f64 / 3.0).sqrt()).abs() < 1e-14);
}

#[test]
fn signal_errors() {
    assert!(matches!(
        drift_history(&[]),
        Err(SyncError::History(HistoryError::Empty { .. }))
    ));
    assert!(matches!(
        drift_history(&[vec![]]),
        Err(SyncError::History(HistoryError::Empty { .. }))
    ));
    assert!(matches!(
        drift_history(&[vec![1.0], vec![1.0, 2.0]]),
        Err(SyncError::History(HistoryError::Ragged { signal: 1, .. }))
    ));
    assert!(matches!(
        coupled_error_history(&[vec![1.0, f64::INFINITY]], &Alpha::Scalar(1.0)),
        Err(SyncError::History(HistoryError::NonFinite {
            signal: 0,
            step: 1,
            ..
        }))
    ));
    assert!(matches!(
        coupled_error_history(&[vec![1.0]], &Alpha::Scalar(-1.0)),
        Err(SyncError::Singular { .. })
    ));
    assert!(matches!(
        signal_stats(&[]),
        Err(SyncError::History(HistoryError::Empty { .. }))
    ));
}

#[test]
fn seed_regulated_outputs() {
    let r = RegulatedOutputs::new(5, 5)
        .coupled_error(Alpha::Scalar(1.0), 100.0)
        .effort(1.0)
        .build()
        .unwrap();
    assert_eq!(r.nz(), 10);
    assert_eq!((r.c1.nrows(), r.c1.ncols(), r.d12.ncols()), (10, 10, 5));
    assert_eq!(r.names[0], "z_sync_floor1");
    assert_eq!(r.names[9], "z_u5");
    assert!(r.d12_full_column_rank());
    assert!(!r.has_ground_feedthrough());
    for i in 0..5 {
        for j in 0..10 {
            let e = if j == i {
                200.0
            } else if j + 1 == i {
                -100.0
            } else {
                0.0
            };
            assert_eq!(r.c1[(i, j)], e);
            assert_eq!(r.c1[(5 + i, j)], 0.0);
        }
        for j in 0..5 {
            assert_eq!(r.d12[(i, j)], 0.0);
            assert_eq!(r.d12[(5 + i, j)], if i == j { 1.0 } else { 0.0 });
        }
    }
    // Plain H-infinity: alpha = 0 gives 100 q.
    let p = RegulatedOutputs::new(5, 5)
        .coupled_error(Alpha::Scalar(0.0), 100.0)
        .build()
        .unwrap();
    let d = RegulatedOutputs::new(5, 5)
        .displacement(100.0)
        .build()
        .unwrap();
    assert_eq!(p.c1, d.c1);
}

#[test]
fn regulated_rows_and_rank() {
    let c_acc = Mat::from_fn(2, 4, |i, j| (i + j) as f64);
    let d_acc = Mat::from_fn(2, 1, |i, _| i as f64 + 1.0);
    let g = Mat::from_fn(2, 1, |_, _| -1.0);
    let r = RegulatedOutputs::new(2, 1)
        .drift(2.0)
        .acceleration(0.5, &c_acc, &d_acc)
        .acceleration_with_ground(1.0, &c_acc, &d_acc, &g)
        .build()
        .unwrap();
    assert_eq!(
        r.names,
        [
            "z_drift_story1",
            "z_drift_story2",
            "z_acc1",
            "z_acc2",
            "z_acc1",
            "z_acc2"
        ]
    );
    assert_eq!(r.c1[(1, 0)], -2.0);
    assert_eq!(r.c1[(3, 3)], 2.0);
    assert_eq!(r.d12[(3, 0)], 1.0);
    assert_eq!(r.d11_ground[(4, 0)], -1.0);
    assert_eq!(r.d11_ground[(2, 0)], 0.0);
    assert!(r.has_ground_feedthrough());
    assert!(r.d12_full_column_rank()); // acceleration rows carry u
                                       // No effort row: D12 = 0, rank deficient but allowed.
    let r = RegulatedOutputs::new(3, 2)
        .displacement(1.0)
        .drift(1.0)
        .build()
        .unwrap();
    assert_eq!(r.d12_rank(), 0);
    assert!(!r.d12_full_column_rank());
    // Rank 1 of 2.
    let d = Mat::from_fn(2, 2, |_, _| 1.0);
    let r = RegulatedOutputs::new(1, 2)
        .rows(
            "custom",
            1.0,
            vec!["a".into(), "b".into()],
            &Mat::zeros(2, 2),
            &d,
            &Mat::zeros(2, 1),
        )
        .build()
        .unwrap();
    assert_eq!(r.d12_rank(), 1);
    assert!(!r.d12_full_column_rank());
}

#[test]
fn regulated_errors() {
    assert!(matches!(
        RegulatedOutputs::new(0, 1).effort(1.0).build(),
        Err(SyncError::Empty { .. })
    ));
    assert!(matches!(
        RegulatedOutputs::new(2, 1).build(),
        Err(SyncError::NoRows)
    ));
    assert!(matches!(
        RegulatedOutputs::new(2, 1).drift(-1.0).build(),
        Err(SyncError::NegativeWeight { .. })
    ));
    assert!(matches!(
        RegulatedOutputs::new(2, 1).effort(f64::NAN).build(),
        Err(SyncError::NonFinite { .. })
    ));
    assert!(matches!(
        RegulatedOutputs::new(2, 1)
            .coupled_error(Alpha::Scalar(-1.0), 1.0)
            .build(),
        Err(SyncError::Singular { .. })
    ));
    let c = Mat::zeros(1, 3);
    let d = Mat::zeros(1, 1);
    assert!(matches!(
        RegulatedOutputs::new(2, 1)
            .acceleration(1.0, &c, &d)
            .build(),
        Err(SyncError::Dense(plumb_dense::DenseError::Dimension {
            what: "C rows",
            ..
        }))
    ));
    let c = Mat::zeros(1, 4);
    assert!(matches!(
        RegulatedOutputs::new(2, 1)
            .acceleration(1.0, &c, &Mat::zeros(1, 2))
            .build(),
        Err(SyncError::Dense(plumb_dense::DenseError::Dimension {
            what: "D rows",
            ..
        }))
    ));
    let mut cn = Mat::zeros(1, 4);
    cn[(0, 2)] = f64::NAN;
    assert!(matches!(
        RegulatedOutputs::new(2, 1)
            .acceleration(1.0, &cn, &d)
            .build(),
        Err(SyncError::NonFinite { .. })
    ));
    assert!(matches!(
        RegulatedOutputs::new(2, 1)
            .rows("x", 1.0, vec![], &c, &d, &Mat::zeros(1, 1))
            .build(),
        Err(SyncError::Length { .. })
    ));
    // The first error wins, later rows are ignored.
    assert!(matches!(
        RegulatedOutputs::new(2, 1)
            .drift(-1.0)
            .effort(f64::NAN)
            .build(),
        Err(SyncError::NegativeWeight { .. })
    ));
}

/// The one coupling rule: conditioning, not the determinant. alpha = -0.5 on 40 stories is
/// well conditioned (its determinant is 0.5^40); alpha = -1 is singular; the matrix builder
/// and the check agree.
#[test]
fn coupling_check_decides_by_conditioning() {
    use plumb_sync::{check_coupling, coupling_matrix, Alpha, SyncError, MAX_COUPLING_CONDITION};
    let cond = check_coupling(40, &Alpha::Scalar(-0.5)).unwrap();
    assert!(cond < 1e3, "condition {cond}");
    assert!(coupling_matrix(40, &Alpha::Scalar(-0.5)).is_ok());
    for alpha in [-1.0, -1.0 + 1e-14] {
        assert!(matches!(
            check_coupling(40, &Alpha::Scalar(alpha)),
            Err(SyncError::Singular { condition }) if condition.is_nan() || condition > MAX_COUPLING_CONDITION
        ));
        assert!(coupling_matrix(40, &Alpha::Scalar(alpha)).is_err());
    }
}
