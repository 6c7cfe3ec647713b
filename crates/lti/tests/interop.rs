//! nalgebra conversions (run with `--features nalgebra`).
#![cfg(feature = "nalgebra")]

use faer::Mat;
use nalgebra::DMatrix;
use plumb_lti::nalgebra_interop::{from_dmatrix, to_dmatrix};
use plumb_lti::StateSpace;

#[test]
fn round_trip() {
    let m = Mat::from_fn(3, 2, |i, j| (i * 10 + j) as f64 - 4.5);
    let d: DMatrix<f64> = to_dmatrix(m.as_ref());
    assert_eq!(d[(2, 1)], 16.5);
    assert_eq!(from_dmatrix(&d), m);
    let sys = StateSpace::new(
        Mat::from_fn(2, 2, |i, j| if i == j { -1.0 } else { 0.5 }),
        Mat::from_fn(2, 1, |i, _| i as f64),
        Mat::from_fn(1, 2, |_, j| j as f64 + 1.0),
        Mat::zeros(1, 1),
    )
    .unwrap();
    let (a, b, c, d) = sys.to_nalgebra();
    let back = StateSpace::from_nalgebra(&a, &b, &c, &d).unwrap();
    assert_eq!(back, sys);
    let bad = DMatrix::from_element(1, 3, 0.0);
    assert!(StateSpace::from_nalgebra(&a, &b, &bad, &d).is_err());
}
