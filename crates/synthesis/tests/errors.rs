//! Each assumption violation gives its own typed error; nothing panics.

mod common;

use common::{m, plant};
use faer::Mat;
use plumb_dense::DenseError;
use plumb_synthesis::{
    add_unmodelled_input, h2syn, hinf_state_feedback, hinfsyn, HinfOptions, SynthesisError,
};

/// A good 2-state plant: oscillator-free, controllable and observable; each test breaks one
/// block.
struct Blocks {
    a: Mat<f64>,
    b1: Mat<f64>,
    b2: Mat<f64>,
    c1: Mat<f64>,
    c2: Mat<f64>,
    d11: Mat<f64>,
    d12: Mat<f64>,
    d21: Mat<f64>,
    d22: Mat<f64>,
}

fn good() -> Blocks {
    Blocks {
        a: m(2, 2, &[0.0, 1.0, -1.0, -0.2]),
        b1: m(2, 2, &[1.0, 0.0, 1.0, 0.0]),
        b2: m(2, 1, &[0.0, 1.0]),
        c1: m(2, 2, &[1.0, 0.0, 0.0, 0.0]),
        c2: m(1, 2, &[1.0, 0.0]),
        d11: Mat::zeros(2, 2),
        d12: m(2, 1, &[0.0, 1.0]),
        d21: m(1, 2, &[0.0, 1.0]),
        d22: Mat::zeros(1, 1),
    }
}

fn build(b: Blocks) -> plumb_lti::StateSpace {
    plant(b.a, b.b1, b.b2, b.c1, b.c2, b.d11, b.d12, b.d21, b.d22)
}

fn syn(b: Blocks) -> Result<plumb_synthesis::HinfSolution, SynthesisError> {
    hinfsyn(&build(b), 1, 1, &HinfOptions::default())
}

/// The good plant is accepted by both syntheses (their results are checked against the
/// test reference: stable, the swept norm within the level, the reported norm the swept one).
#[test]
fn good_plant_works() {
    let sol = syn(good()).unwrap();
    common::check_controller(
        "good plant",
        &build(good()),
        &sol.controller,
        (1, 1),
        sol.gamma,
        &sol.achieved,
    );
    let h2 = h2syn(&build(good()), 1, 1).unwrap();
    let (stable, _) = common::closed_loop_norm(&build(good()), &h2.controller, 1, 1);
    assert!(stable);
}

#[test]
fn not_stabilisable() {
    let mut b = good();
    b.a = m(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    b.b2 = m(2, 1, &[0.0, 1.0]);
    let e = syn(b).unwrap_err();
    assert!(
        matches!(e, SynthesisError::NotStabilisable { re, .. } if (re - 1.0).abs() < 1e-12),
        "{e}"
    );
    println!("{e}");
}

#[test]
fn not_detectable() {
    let mut b = good();
    b.a = m(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    b.b2 = m(2, 1, &[1.0, 1.0]);
    b.c2 = m(1, 2, &[0.0, 1.0]);
    let e = syn(b).unwrap_err();
    assert!(
        matches!(e, SynthesisError::NotDetectable { re, .. } if (re - 1.0).abs() < 1e-12),
        "{e}"
    );
    println!("{e}");
}

#[test]
fn d12_rank_deficient() {
    let mut b = good();
    b.d12 = Mat::zeros(2, 1);
    let e = syn(b).unwrap_err();
    assert!(matches!(e, SynthesisError::D12RankDeficient { .. }), "{e}");
    println!("{e}");
}

#[test]
fn d21_rank_deficient() {
    let mut b = good();
    b.d21 = Mat::zeros(1, 2);
    let e = syn(b).unwrap_err();
    assert!(matches!(e, SynthesisError::D21RankDeficient { .. }), "{e}");
    println!("{e}");
}

#[test]
fn control_axis_zero() {
    // undamped oscillator at 2 rad/s not seen by z = [0; u]
    let mut b = good();
    b.a = m(2, 2, &[0.0, 1.0, -4.0, 0.0]);
    b.c1 = Mat::zeros(2, 2);
    let e = syn(b).unwrap_err();
    assert!(
        matches!(e, SynthesisError::ControlAxisZero { frequency } if (frequency - 2.0).abs() < 1e-8),
        "{e}"
    );
    println!("{e}");
}

#[test]
fn measurement_axis_zero() {
    let mut b = good();
    b.a = m(2, 2, &[0.0, 1.0, -4.0, 0.0]);
    b.b1 = Mat::zeros(2, 2);
    let e = syn(b).unwrap_err();
    assert!(
        matches!(e, SynthesisError::MeasurementAxisZero { frequency } if (frequency - 2.0).abs() < 1e-8),
        "{e}"
    );
    println!("{e}");
}

#[test]
fn h2_needs_zero_d11() {
    let mut b = good();
    b.d11 = m(2, 2, &[0.1, 0.0, 0.0, 0.0]);
    let e = h2syn(&build(b), 1, 1).unwrap_err();
    assert!(matches!(e, SynthesisError::D11NonzeroH2 { .. }), "{e}");
    // hinfsyn accepts it
    let mut b = good();
    b.d11 = m(2, 2, &[0.1, 0.0, 0.0, 0.0]);
    syn(b).unwrap();
}

#[test]
fn fixed_gamma_too_low_is_infeasible_with_diagnostics() {
    let e = hinfsyn(&build(good()), 1, 1, &HinfOptions::fixed(1e-3)).unwrap_err();
    match &e {
        SynthesisError::Infeasible { gamma, diagnostics } => {
            assert_eq!(*gamma, 1e-3);
            assert!(diagnostics.failure.is_some());
        }
        _ => panic!("{e}"),
    }
    println!("{e}");
}

#[test]
fn d11_bound() {
    // z1 = 2 w1 directly: gamma must exceed 2
    let mut b = good();
    b.d11 = m(2, 2, &[2.0, 0.0, 0.0, 0.0]);
    let p = build(b);
    let sol = hinfsyn(&p, 1, 1, &HinfOptions::default()).unwrap();
    assert!(sol.gamma_opt > 2.0);
    assert_eq!(sol.diagnostics.d11_bound, 2.0);
    let e = hinfsyn(&p, 1, 1, &HinfOptions::fixed(1.9)).unwrap_err();
    assert!(
        matches!(&e, SynthesisError::Infeasible { diagnostics, .. }
        if matches!(diagnostics.failure, Some(plumb_synthesis::LevelFailure::D11Bound { .. }))),
        "{e}"
    );
}

#[test]
fn bad_options_and_partitions() {
    let p = build(good());
    let mut no_iterations = HinfOptions::default();
    no_iterations.max_iter = 0;
    for opts in [
        HinfOptions::default().with_backoff(0.5),
        HinfOptions::default().with_rel_tol(0.0),
        HinfOptions::default().with_gamma(f64::NAN),
        no_iterations,
    ] {
        assert!(matches!(
            hinfsyn(&p, 1, 1, &opts),
            Err(SynthesisError::InvalidOption { .. })
        ));
    }
    assert!(matches!(
        hinfsyn(&p, 5, 1, &HinfOptions::default()),
        Err(SynthesisError::Lti(_))
    ));
    assert!(matches!(
        hinfsyn(&p, 1, 0, &HinfOptions::default()),
        Err(SynthesisError::Empty { .. })
    ));
    assert!(matches!(
        hinfsyn(&p, 0, 1, &HinfOptions::default()),
        Err(SynthesisError::Empty { .. })
    ));
    // wrong Bf shape
    assert!(matches!(
        add_unmodelled_input(&p, 1, 1, &Mat::zeros(3, 1), None, None),
        Err(SynthesisError::Dimension { .. })
    ));
    assert!(matches!(
        add_unmodelled_input(&p, 1, 1, &Mat::zeros(2, 1), Some(&Mat::zeros(1, 1)), None),
        Err(SynthesisError::Dimension { .. })
    ));
    // a non-finite entry is named with its position, in Bf and in a state-feedback D12
    let mut bf = Mat::zeros(2, 1);
    bf[(1, 0)] = f64::NAN;
    let e = add_unmodelled_input(&p, 1, 1, &bf, None, None).unwrap_err();
    assert!(
        matches!(
            e,
            SynthesisError::Dense(DenseError::NonFinite {
                what: "Bf",
                row: 1,
                col: 0
            })
        ),
        "{e}"
    );
    assert!(
        e.to_string()
            .contains("Bf has a non-finite entry at (1, 0)"),
        "{e}"
    );
    let e = hinf_state_feedback(
        &m(1, 1, &[1.0]),
        &m(1, 1, &[1.0]),
        &m(1, 1, &[1.0]),
        &m(1, 1, &[1.0]),
        &m(1, 1, &[f64::INFINITY]),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            SynthesisError::Dense(DenseError::NonFinite { what: "D12", .. })
        ),
        "{e}"
    );
    // state feedback: D12 rank
    let e = hinf_state_feedback(
        &m(1, 1, &[1.0]),
        &m(1, 1, &[1.0]),
        &m(1, 1, &[1.0]),
        &m(1, 1, &[1.0]),
        &m(1, 1, &[0.0]),
    )
    .unwrap_err();
    assert!(matches!(e, SynthesisError::D12RankDeficient { .. }));
}
