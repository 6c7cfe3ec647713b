//! plumb's one stability rule and one well-posedness rule, at their boundaries.

use faer::mat;
use plumb_lti::{
    loop_rcond, stable_abscissa, well_posed_loop, LtiError, StateSpace, STABILITY_MARGIN,
    WELL_POSED_RCOND,
};

#[test]
fn stability_needs_the_margin_relative_to_the_size_of_a() {
    let a = mat![[-1e3, 0.0], [0.0, -1e-3]];
    // the margin scales with max |a_ij| = 1e3
    assert!(stable_abscissa(-1e-3, a.as_ref()));
    assert!(!stable_abscissa(-0.5 * STABILITY_MARGIN * 1e3, a.as_ref()));
    assert!(!stable_abscissa(0.0, a.as_ref()));
    assert!(!stable_abscissa(f64::NAN, a.as_ref()));
    // no states: stable
    assert!(stable_abscissa(
        f64::NEG_INFINITY,
        faer::Mat::<f64>::zeros(0, 0).as_ref()
    ));
    // the method applies the same rule to the poles
    let sys = StateSpace::new(a, mat![[1.0], [1.0]], mat![[1.0, 1.0]], mat![[0.0]]).unwrap();
    assert!(sys.is_stable().unwrap());
    let marginal = StateSpace::new(
        mat![[-1.0, 0.0], [0.0, -1e-14]],
        mat![[1.0], [1.0]],
        mat![[1.0, 1.0]],
        mat![[0.0]],
    )
    .unwrap();
    assert!(
        !marginal.is_stable().unwrap(),
        "a pole at -1e-14 ||A|| is not trusted"
    );
}

#[test]
fn well_posedness_counts_cancellation() {
    // 1 - d22 k = 1e-13 with d22 = k = sqrt(1 - 1e-13): a 1x1 matrix of condition 1, yet
    // relative to its data 1 + |d22||k| = 2 it is 5e-14 from singular
    let g = (1.0f64 - 1e-13).sqrt();
    let (l, rc) = loop_rcond(mat![[g]].as_ref(), mat![[g]].as_ref()).unwrap();
    assert!((l[(0, 0)] - 1e-13).abs() < 1e-15);
    assert!(rc < WELL_POSED_RCOND);
    assert!(matches!(
        well_posed_loop(mat![[g]].as_ref(), mat![[g]].as_ref(), "loop"),
        Err(LtiError::Singular { what: "loop", .. })
    ));
    // a loop well away from singular passes and returns I - D22 Dk
    let d22 = mat![[0.5, 0.0], [0.1, 0.2]];
    let dk = mat![[1.0, -1.0], [0.0, 2.0]];
    let l = well_posed_loop(d22.as_ref(), dk.as_ref(), "loop").unwrap();
    let want = mat![[0.5, 0.5], [-0.1, 0.7]];
    assert!((&l - &want).norm_max() < 1e-15);
    // shapes are checked
    assert!(matches!(
        loop_rcond(d22.as_ref(), mat![[1.0, 2.0]].as_ref()),
        Err(LtiError::Dense(plumb_dense::DenseError::Dimension { .. }))
    ));
}
