#![allow(clippy::needless_range_loop)]
use plumb_structure::metrics::{self, DriftCheckOptions, DriftProcedure, ResponseSummary};

#[test]
fn peaks_rms_and_drifts_by_hand() {
    // Two floors, four samples, one Vec per floor.
    let q = vec![vec![0.0, 0.01, -0.02, 0.005], vec![0.0, 0.03, -0.01, 0.0]];
    let p = metrics::peaks(&q, "q").unwrap();
    assert_eq!(p, vec![0.02, 0.03]);
    let r = metrics::rms(&q, "q").unwrap();
    let r0 = ((0.01f64.powi(2) + 0.02f64.powi(2) + 0.005f64.powi(2)) / 4.0).sqrt();
    assert!((r[0] - r0).abs() < 1e-15);
    let d = metrics::drifts_from_displacements(&q).unwrap();
    assert_eq!(d[0], q[0]);
    let d2 = [0.0, 0.02, 0.01, -0.005];
    for (a, b) in d[1].iter().zip(d2) {
        assert!((a - b).abs() < 1e-15);
    }
    let acc = vec![vec![1.0, -3.0, 0.0, 0.0], vec![0.5, 0.5, 0.5, 0.5]];
    let force = vec![vec![1e5, -2e5, 0.0, 0.0]];
    let s = ResponseSummary::from_histories(&q, &acc, &force, &[4.0, 2.0]).unwrap();
    assert_eq!(s.peak_abs_acceleration_mps2, vec![3.0, 0.5]);
    assert!((s.rms_abs_acceleration_mps2[1] - 0.5).abs() < 1e-15);
    assert_eq!(s.peak_force_n, vec![2e5]);
    assert!((s.peak_drift_m[1] - 0.02).abs() < 1e-15);
    assert!((s.peak_drift_ratio[0] - 0.005).abs() < 1e-15);
    assert!((s.peak_drift_ratio[1] - 0.01).abs() < 1e-15);
    let none = ResponseSummary::from_histories(&q, &acc, &[], &[4.0, 2.0]).unwrap();
    assert!(none.peak_force_n.is_empty());
    // the run's drift check is the free function's, with its defaults or the options given
    let h = [4.0, 2.0];
    let plain = s.drift_check(&h).unwrap();
    assert_eq!(plain, metrics::drift_check(&s.peak_drift_m, &h).unwrap());
    assert_eq!(plain, s.drift_check_with(&h, &Default::default()).unwrap());
    let nl = DriftCheckOptions::default().with_procedure(DriftProcedure::NonlinearResponseHistory);
    assert_eq!(
        s.drift_check_with(&h, &nl).unwrap()[1].inelastic_drift,
        s.peak_drift_m[1]
    );
}

#[test]
fn drift_check_by_hand() {
    // ASCE 7-16 for a linear response history: delta = (Ie / R) (Cd / Ie) delta_e, with the
    // defaults Cd = 5.5, R = 8 (steel special moment frame), Ie = 1: 0.6875 delta_e.
    // Story 1: h = 4.2, allowed 0.063 m; delta_e = 0.08 -> delta = 0.055 passes (0.873).
    // Story 2: h = 3.6, allowed 0.054 m; delta_e = 0.08 -> 0.055 fails (1.0185).
    // Story 3: negative peak sign ignored; delta_e = 0.016 -> 0.011, ratio 0.2037.
    let opts = DriftCheckOptions::default();
    assert_eq!((opts.cd, opts.r, opts.ie), (5.5, 8.0, 1.0));
    assert_eq!(opts.procedure, DriftProcedure::LinearResponseHistory);
    assert_eq!(opts.limit_ratio, 0.015);
    let c = metrics::drift_check(&[0.08, 0.08, -0.016], &[4.2, 3.6, 3.6]).unwrap();
    let with = metrics::drift_check_with(&[0.08, 0.08, -0.016], &[4.2, 3.6, 3.6], &opts);
    assert_eq!(c, with.unwrap());
    assert_eq!(c[0].story, 1);
    assert!((c[0].inelastic_drift - 0.055).abs() < 1e-15);
    assert!((c[0].allowed - 0.063).abs() < 1e-15);
    assert!((c[0].ratio - 0.055 / 0.063).abs() < 1e-15);
    assert!(c[0].passes);
    assert!((c[1].allowed - 0.054).abs() < 1e-15);
    assert!(!c[1].passes);
    assert!((c[1].ratio - 0.055 / 0.054).abs() < 1e-14);
    assert_eq!(c[2].elastic_drift, 0.016);
    assert!(c[2].passes);
    // The importance factor scales forces, not the drift check: Ie = 1.5 gives the same.
    let mut ie = opts;
    ie.ie = 1.5;
    let c15 = metrics::drift_check_with(&[0.08], &[4.2], &ie).unwrap();
    assert!((c15[0].inelastic_drift - 0.055).abs() < 1e-15);
    // A nonlinear response history: the drift itself (no R, no Cd).
    let nl = opts.with_procedure(DriftProcedure::NonlinearResponseHistory);
    let c = metrics::drift_check_with(&[0.06], &[3.6], &nl).unwrap();
    assert_eq!(c[0].inelastic_drift, 0.06);
    assert!(!c[0].passes && (c[0].ratio - 0.06 / 0.054).abs() < 1e-15);
    // The seed's eq. 16-17 (Cd times the drift, as if the history were R-reduced): r = 1;
    // another lateral system: Cd = 3, limit 0.02.
    let mut opts = DriftCheckOptions::default();
    opts.r = 1.0;
    let c = metrics::drift_check_with(&[0.01], &[4.2], &opts).unwrap();
    assert!((c[0].inelastic_drift - 0.055).abs() < 1e-15);
    opts.cd = 3.0;
    opts.limit_ratio = 0.02;
    let c = metrics::drift_check_with(&[0.01], &[3.6], &opts).unwrap();
    assert!((c[0].inelastic_drift - 0.03).abs() < 1e-15 && c[0].passes);
}

#[test]
fn reductions() {
    let r = metrics::reductions_percent(&[0.5, 0.2, 1.5], &[1.0, 1.0, 1.0]).unwrap();
    assert!(
        (r[0] - 50.0).abs() < 1e-12 && (r[1] - 80.0).abs() < 1e-12 && (r[2] + 50.0).abs() < 1e-12
    );
    let q = metrics::ratios_to_baseline(&[1.0, 3.0], &[2.0, 4.0]).unwrap();
    assert_eq!(q, vec![0.5, 0.75]);
}

#[test]
fn capacity() {
    let r = metrics::capacity_ratios(&[1e6, -3e6], &[2e6, 2e6]).unwrap();
    assert_eq!(r, vec![0.5, 1.5]);
    assert!(metrics::capacity_ratios(&[1e6], &[2e6, 2e6]).is_err());
    assert!(metrics::capacity_ratios(&[1e6], &[0.0]).is_err());
}
