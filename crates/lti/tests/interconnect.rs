//! Interconnections against transfer-matrix evaluation, lft_lower against a hand-built loop,
//! poles and selection.

mod common;

use common::*;
use faer::c64;
use plumb_lti::{LtiError, StateSpace};

fn g_at(sys: &StateSpace, w: f64) -> CMat {
    to_cmat(&sys.freqresp(w).unwrap())
}

fn g_ref(sys: &StateSpace, w: f64) -> CMat {
    g_dense(sys, c64::new(0.0, w))
}

fn cdiff(a: &CMat, b: &CMat) -> f64 {
    (a - b).norm() / b.norm().max(1e-300)
}

const FREQS: [f64; 5] = [0.0, 0.1, 0.9, 3.0, 40.0];

#[test]
fn freqresp_matches_nalgebra() {
    let mut r = rng(1);
    let sys = random_stable(&mut r, 6, 2, 3, true);
    for w in FREQS {
        let e = cdiff(&g_at(&sys, w), &g_ref(&sys, w));
        assert!(e < 1e-12, "w {w}: {e:e}");
    }
    let integ = StateSpace::new(
        mat(1, 1, &[0.0]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[0.0]),
    )
    .unwrap();
    assert!(integ.freqresp(0.0).is_err());
    assert!(integ.freqresp(f64::INFINITY).is_err());
}

#[test]
fn series_parallel_feedback_against_transfer_matrices() {
    let mut r = rng(2);
    let g1 = random_stable(&mut r, 4, 2, 3, true);
    let g2 = random_stable(&mut r, 3, 3, 2, true);
    let g3 = random_stable(&mut r, 2, 2, 3, true);
    let k = random_stable(&mut r, 2, 3, 2, true);
    let ser = g1.series(&g2).unwrap();
    let par = g1.parallel(&g3).unwrap();
    let mut worst: f64 = 0.0;
    for sign in [-1.0, 1.0] {
        let fb = g1.feedback(&k, sign).unwrap();
        for w in FREQS {
            let g = g_ref(&g1, w);
            let kk = g_ref(&k, w) * nalgebra::Complex::new(sign, 0.0);
            let i = CMat::identity(3, 3);
            let expect = (i - &g * kk).lu().solve(&g).unwrap(); // (I - s G K)^-1 G
            let e = cdiff(&g_at(&fb, w), &expect);
            worst = worst.max(e);
            assert!(e < 1e-10, "feedback sign {sign} w {w}: {e:e}");
        }
    }
    for w in FREQS {
        let e1 = cdiff(&g_at(&ser, w), &(g_ref(&g2, w) * g_ref(&g1, w)));
        let e2 = cdiff(&g_at(&par, w), &(g_ref(&g1, w) + g_ref(&g3, w)));
        worst = worst.max(e1).max(e2);
        assert!(
            e1 < 1e-11 && e2 < 1e-11,
            "w {w}: series {e1:e}, parallel {e2:e}"
        );
    }
    let app = g1.append(&g2).unwrap();
    for w in FREQS {
        let ga = g_at(&app, w);
        let e1 = cdiff(&ga.view((0, 0), (3, 2)).clone_owned(), &g_ref(&g1, w));
        let e2 = cdiff(&ga.view((3, 2), (2, 3)).clone_owned(), &g_ref(&g2, w));
        let off = ga.view((0, 2), (3, 3)).norm() + ga.view((3, 0), (2, 2)).norm();
        assert!(e1 < 1e-12 && e2 < 1e-12 && off == 0.0, "append w {w}");
    }
    eprintln!("series/parallel/feedback: worst rel diff {worst:e}");
    assert_eq!(ser.input_names, g1.input_names);
    assert_eq!(ser.output_names, g2.output_names);
    assert!(matches!(
        g1.series(&g3),
        Err(LtiError::Dense(plumb_dense::DenseError::Dimension { .. }))
    ));
    assert!(matches!(
        g1.parallel(&g2),
        Err(LtiError::Dense(plumb_dense::DenseError::Dimension { .. }))
    ));
}

/// `weight_outputs`: the weighted block is `W(jw) G_block(jw)`, the other rows unchanged, a
/// first-order lead weight against its closed form `r (jw + w1) / (jw + r w1)`.
#[test]
fn weight_outputs_against_transfer_matrices() {
    let mut r = rng(7);
    let g = random_stable(&mut r, 5, 3, 6, true);
    let (w1, ratio) = (2.0, 50.0);
    let eye = |n: usize| faer::Mat::<f64>::identity(n, n);
    let lead = StateSpace::new(
        eye(2) * faer::Scale(-ratio * w1),
        eye(2),
        eye(2) * faer::Scale(ratio * w1 * (1.0 - ratio)),
        eye(2) * faer::Scale(ratio),
    )
    .unwrap();
    let gw = g.weight_outputs(3, &lead).unwrap();
    assert_eq!(gw.nstates(), 7);
    assert_eq!(gw.output_names, g.output_names);
    for w in FREQS {
        let (a, b) = (g_ref(&g, w), g_at(&gw, w));
        let s = nalgebra::Complex::new(0.0, w);
        let shape = (s + w1) * ratio / (s + ratio * w1);
        for i in 0..6 {
            for j in 0..3 {
                let expect = if (3..5).contains(&i) {
                    a[(i, j)] * shape
                } else {
                    a[(i, j)]
                };
                let e = (b[(i, j)] - expect).norm() / a.norm();
                assert!(e < 1e-12, "w {w}, ({i}, {j}): {e:e}");
            }
        }
    }
    assert!(matches!(
        g.weight_outputs(5, &lead),
        Err(LtiError::Dense(plumb_dense::DenseError::Dimension { .. }))
    ));
}

/// `weight_inputs`: the shaped columns are `G_block(jw) W(jw)`, the other columns unchanged;
/// a Kanai-Tajimi filter on one input against its closed form
/// `(2 z wg jw + wg^2) / (wg^2 - w^2 + 2 z wg jw)`.
#[test]
fn weight_inputs_against_transfer_matrices() {
    let mut r = rng(11);
    let g = random_stable(&mut r, 5, 4, 3, true);
    let (wg, z) = (15.6, 0.6);
    let kt = StateSpace::new(
        faer::mat![[0.0, 1.0], [-wg * wg, -2.0 * z * wg]],
        faer::mat![[0.0], [1.0]],
        faer::mat![[wg * wg, 2.0 * z * wg]],
        faer::Mat::zeros(1, 1),
    )
    .unwrap();
    let gw = g.weight_inputs(1, &kt).unwrap();
    assert_eq!(gw.nstates(), 7);
    assert_eq!(gw.input_names, g.input_names);
    assert_eq!(gw.output_names, g.output_names);
    for w in FREQS {
        let (a, b) = (g_ref(&g, w), g_at(&gw, w));
        let s = nalgebra::Complex::new(0.0, w);
        let shape = (s * (2.0 * z * wg) + wg * wg) / (s * s + s * (2.0 * z * wg) + wg * wg);
        for i in 0..3 {
            for j in 0..4 {
                let expect = if j == 1 { a[(i, j)] * shape } else { a[(i, j)] };
                let e = (b[(i, j)] - expect).norm() / a.norm();
                assert!(e < 1e-12, "w {w}, ({i}, {j}): {e:e}");
            }
        }
    }
    assert!(matches!(
        g.weight_inputs(4, &kt),
        Err(LtiError::Dense(plumb_dense::DenseError::Dimension { .. }))
    ));
}

#[test]
fn lft_lower_against_transfer_matrices_with_d22() {
    let mut r = rng(3);
    // plant: w (2), u (2) -> z (3), y (2); all D blocks non-zero, D22 included
    let p = random_stable(&mut r, 5, 4, 5, true);
    let k = random_stable(&mut r, 3, 2, 2, true);
    let (nmeas, ncon) = (2, 2);
    let cl = p.lft_lower(&k, nmeas, ncon).unwrap();
    assert_eq!((cl.nstates(), cl.ninputs(), cl.noutputs()), (8, 2, 3));
    let mut worst: f64 = 0.0;
    for w in FREQS {
        let pg = g_ref(&p, w);
        let kg = g_ref(&k, w);
        let p11 = pg.view((0, 0), (3, 2)).clone_owned();
        let p12 = pg.view((0, 2), (3, 2)).clone_owned();
        let p21 = pg.view((3, 0), (2, 2)).clone_owned();
        let p22 = pg.view((3, 2), (2, 2)).clone_owned();
        // F_l = P11 + P12 K (I - P22 K)^-1 P21
        let inner = (CMat::identity(2, 2) - &p22 * &kg)
            .lu()
            .solve(&p21)
            .unwrap();
        let expect = p11 + p12 * kg * inner;
        let e = cdiff(&g_at(&cl, w), &expect);
        worst = worst.max(e);
        assert!(e < 1e-10, "w {w}: {e:e}");
    }
    eprintln!("lft_lower vs P11 + P12 K (I - P22 K)^-1 P21: worst rel diff {worst:e}");
    assert_eq!(cl.input_names, p.input_names[..2].to_vec());
    assert_eq!(cl.output_names, p.output_names[..3].to_vec());
}

#[test]
fn lft_lower_hand_built_scalar_loop() {
    // x' = a x + b1 w + b2 u, z = c1 x + d11 w + d12 u, y = c2 x + d21 w + d22 u, u = k y
    let (a, b1, b2, c1, c2) = (-1.0, 0.5, 2.0, 3.0, 1.5);
    let (d11, d12, d21, d22) = (0.1, 0.2, 0.3, 0.4);
    let kg = -0.7;
    let p = StateSpace::new(
        mat(1, 1, &[a]),
        mat(1, 2, &[b1, b2]),
        mat(2, 1, &[c1, c2]),
        mat(2, 2, &[d11, d12, d21, d22]),
    )
    .unwrap();
    let k = StateSpace::gain(mat(1, 1, &[kg])).unwrap();
    let cl = p.lft_lower(&k, 1, 1).unwrap();
    // u = k y, y = c2 x + d21 w + d22 u  =>  u = k (c2 x + d21 w) / (1 - k d22)
    let f = kg / (1.0 - kg * d22);
    let acl = a + b2 * f * c2;
    let bcl = b1 + b2 * f * d21;
    let ccl = c1 + d12 * f * c2;
    let dcl = d11 + d12 * f * d21;
    for (got, want) in [
        (cl.a[(0, 0)], acl),
        (cl.b[(0, 0)], bcl),
        (cl.c[(0, 0)], ccl),
        (cl.d[(0, 0)], dcl),
    ] {
        assert!(
            (got - want).abs() < 1e-15 * want.abs().max(1.0),
            "{got} vs {want}"
        );
    }
    // ill-posed loop: k d22 = 1, and nearly so
    for kk in [1.0 / d22, (1.0 / d22) * (1.0 + 1e-13)] {
        let k = StateSpace::gain(mat(1, 1, &[kk])).unwrap();
        assert!(
            matches!(p.lft_lower(&k, 1, 1), Err(LtiError::Singular { .. })),
            "k = {kk}"
        );
    }
    assert!(matches!(
        p.lft_lower(&k, 2, 1),
        Err(LtiError::Dense(plumb_dense::DenseError::Dimension { .. }))
    ));
    assert!(matches!(
        p.lft_lower(&k, 3, 1),
        Err(LtiError::Partition { .. })
    ));
}

#[test]
fn select_and_names() {
    let mut r = rng(4);
    let sys = random_stable(&mut r, 3, 3, 3, true)
        .with_input_names(["ground", "f1", "f2"])
        .unwrap()
        .with_output_names(["q1", "q2", "q3"])
        .unwrap();
    let s = sys
        .select_outputs(&[2, 0])
        .unwrap()
        .select_inputs(&[1])
        .unwrap();
    assert_eq!(s.output_names, vec!["q3".to_string(), "q1".to_string()]);
    assert_eq!(s.input_names, vec!["f1".to_string()]);
    for w in FREQS {
        let g = g_ref(&sys, w);
        let gs = g_at(&s, w);
        assert!((gs[(0, 0)] - g[(2, 1)]).norm() < 1e-14 && (gs[(1, 0)] - g[(0, 1)]).norm() < 1e-14);
    }
    assert!(matches!(
        sys.select_outputs(&[3]),
        Err(LtiError::Index {
            index: 3,
            len: 3,
            ..
        })
    ));
    assert!(matches!(
        sys.select_inputs(&[0, 5]),
        Err(LtiError::Index { index: 5, .. })
    ));
}

#[test]
fn poles_and_stability() {
    let sys = second_order(0.1, 2.0);
    let mut p = sys.poles().unwrap();
    p.sort_by(|a, b| a.im.total_cmp(&b.im));
    let wd = 2.0 * (1.0f64 - 0.01).sqrt();
    let expect = [c64::new(-0.2, -wd), c64::new(-0.2, wd)];
    for (a, b) in p.iter().zip(expect.iter()) {
        assert!((a - b).norm() < 1e-14);
    }
    assert!(sys.is_stable().unwrap());
    let unstable = StateSpace::new(
        mat(1, 1, &[1e-9]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[0.0]),
    )
    .unwrap();
    assert!(!unstable.is_stable().unwrap());
    assert!(StateSpace::gain(mat(1, 1, &[2.0]))
        .unwrap()
        .is_stable()
        .unwrap());
}

#[test]
fn lft_upper_against_transfer_matrices() {
    let mut r = rng(11);
    // plant: w_delta (2), w (2) -> z_delta (2), z (3); Delta a dynamic 2x2 system
    let p = random_stable(&mut r, 4, 4, 5, true);
    let delta = random_stable(&mut r, 2, 2, 2, true);
    let cl = p.lft_upper(&delta, 2, 2).unwrap();
    assert_eq!((cl.nstates(), cl.ninputs(), cl.noutputs()), (6, 2, 3));
    for w in FREQS {
        let pg = g_ref(&p, w);
        let dg = g_ref(&delta, w);
        let p11 = pg.view((0, 0), (2, 2)).clone_owned();
        let p12 = pg.view((0, 2), (2, 2)).clone_owned();
        let p21 = pg.view((2, 0), (3, 2)).clone_owned();
        let p22 = pg.view((2, 2), (3, 2)).clone_owned();
        // F_u = P22 + P21 Delta (I - P11 Delta)^-1 P12
        let inner = (CMat::identity(2, 2) - &p11 * &dg)
            .lu()
            .solve(&p12)
            .unwrap();
        let expect = p22 + p21 * dg * inner;
        let e = cdiff(&g_at(&cl, w), &expect);
        assert!(e < 1e-10, "w {w}: {e:e}");
    }
    assert_eq!(cl.input_names, p.input_names[2..].to_vec());
    assert_eq!(cl.output_names, p.output_names[2..].to_vec());
    assert!(matches!(
        p.lft_upper(&delta, 6, 2),
        Err(LtiError::Dense(plumb_dense::DenseError::Dimension { .. }))
    ));
}
