//! Closed-form H-infinity and H2 answers.

mod common;

use common::{m, plant, scalar_output_plant};
use faer::Mat;
use plumb_synthesis::{
    h2syn, hinf_state_feedback, hinf_state_feedback_with, hinfsyn, lqe, lqr, HinfOptions,
    SynthesisError,
};

/// `gamma_opt` (found with the default options) lies within the default tolerance above the
/// closed form `exact`, and `solve` at a tight tolerance (1e-8) finds the closed form.
fn check_gamma_opt(gamma_opt: f64, exact: f64, solve: impl Fn(&HinfOptions) -> f64) {
    let tol = HinfOptions::default().rel_tol;
    let rel = gamma_opt / exact - 1.0;
    assert!(rel > -1e-9 && rel <= tol, "{gamma_opt} vs {exact}");
    let tight = HinfOptions::default().with_rel_tol(1e-8);
    let g = solve(&tight);
    assert!(
        (g / exact - 1.0).abs() < 2e-8,
        "{g} vs {exact} at rel_tol 1e-8"
    );
}

/// x' = a x + w + u, z = [x; u], state feedback u = f x: the closed loop is
/// [1; f] / (s - a - f), peak at w = 0, and min_f (1 + f^2)/(a + f)^2 = 1/(1 + a^2) at
/// f = 1/a (a < 0): gamma_opt = 1/sqrt(1 + a^2).
#[test]
fn scalar_state_feedback_gamma_opt() {
    for a in [-1.0f64, -0.5, -3.0] {
        let solve = |opts: &HinfOptions| {
            hinf_state_feedback_with(
                &m(1, 1, &[a]),
                &m(1, 1, &[1.0]),
                &m(1, 1, &[1.0]),
                &m(2, 1, &[1.0, 0.0]),
                &m(2, 1, &[0.0, 1.0]),
                opts,
            )
            .unwrap()
        };
        let sol = solve(&HinfOptions::default());
        // the plain form is the default options'
        let plain = hinf_state_feedback(
            &m(1, 1, &[a]),
            &m(1, 1, &[1.0]),
            &m(1, 1, &[1.0]),
            &m(2, 1, &[1.0, 0.0]),
            &m(2, 1, &[0.0, 1.0]),
        )
        .unwrap();
        assert_eq!((plain.gamma, plain.gamma_opt), (sol.gamma, sol.gamma_opt));
        assert_eq!((&plain.f, plain.achieved_norm), (&sol.f, sol.achieved_norm));
        let exact = 1.0 / (1.0 + a * a).sqrt();
        println!(
            "FI a = {a}: gamma_opt = {:.9} (exact {exact:.9}), achieved {:.9}",
            sol.gamma_opt, sol.achieved_norm
        );
        check_gamma_opt(sol.gamma_opt, exact, |o| solve(o).gamma_opt);
        // the closed loop of the returned gain by hand: [1; f] / (s - a - f), stable, its
        // peak at w = 0: sqrt(1 + f^2) / |a + f|
        let f = sol.f[(0, 0)];
        assert!(a + f < 0.0, "a {a}: closed loop pole {}", a + f);
        let by_hand = (1.0 + f * f).sqrt() / (a + f).abs();
        // certified: the exact norm is at most gamma (the formula's rounding, 1e-16, 100x)
        assert!(by_hand <= sol.gamma * (1.0 + 1e-14));
        // rounding (seen 1.1e-16), 100x that
        let rel = sol.achieved_norm / by_hand - 1.0;
        assert!(
            rel.abs() < 1e-14,
            "a {a}: achieved_norm {} vs {by_hand}",
            sol.achieved_norm
        );
        let below = hinf_state_feedback_with(
            &m(1, 1, &[a]),
            &m(1, 1, &[1.0]),
            &m(1, 1, &[1.0]),
            &m(2, 1, &[1.0, 0.0]),
            &m(2, 1, &[0.0, 1.0]),
            &HinfOptions::fixed(exact * 0.999),
        );
        assert!(matches!(below, Err(SynthesisError::Infeasible { .. })));
    }
}

fn scalar_output_gamma_opt(a: f64) -> f64 {
    // bisection on h(gamma) = gamma b - a - sqrt(a^2 + b), increasing for gamma > 1
    let h = |g: f64| {
        let b = 1.0 - 1.0 / (g * g);
        g * b - a - (a * a + b).sqrt()
    };
    let (mut lo, mut hi) = (1.0 + 1e-12, 1e3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if h(mid) > 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    hi
}

#[test]
fn scalar_output_feedback_gamma_opt() {
    assert!((scalar_output_gamma_opt(0.0) - 2f64.sqrt()).abs() < 1e-12);
    for a in [0.0, 1.0, 3.0] {
        let p = scalar_output_plant(a);
        let exact = scalar_output_gamma_opt(a);
        let sol = hinfsyn(&p, 1, 1, &HinfOptions::default()).unwrap();
        println!(
            "output feedback a = {a}: gamma_opt = {:.9} (closed form {exact:.9}), achieved {:.9}, {} levels",
            sol.gamma_opt, sol.achieved_norm, sol.diagnostics.iterations
        );
        check_gamma_opt(sol.gamma_opt, exact, |o| {
            hinfsyn(&p, 1, 1, o).unwrap().gamma_opt
        });
        common::check_controller(
            &format!("a {a}"),
            &p,
            &sol.controller,
            (1, 1),
            sol.gamma,
            &sol.achieved,
        );
        assert!(matches!(
            hinfsyn(&p, 1, 1, &HinfOptions::fixed(exact * 0.999)),
            Err(SynthesisError::Infeasible { .. })
        ));
    }
}

/// The DGKF central controller of the scalar a = 0 problem at gamma = 2, by hand:
/// b = 3/4, X = Y = 1/sqrt(b), Z = 1/(1 - X^2/4), F = -X, L = -Y,
/// Ak = gamma^-2 X + F + Z L, Bk = -Z L, Ck = F.
#[test]
fn scalar_central_controller_by_hand() {
    let p = scalar_output_plant(0.0);
    let g = 2.0f64;
    let b = 1.0 - 1.0 / (g * g);
    let x = 1.0 / b.sqrt();
    let z = 1.0 / (1.0 - x * x / (g * g));
    let ak = x / (g * g) - x - z * x;
    let bk = z * x;
    let ck = -x;
    let sol = hinfsyn(&p, 1, 1, &HinfOptions::fixed(g)).unwrap();
    let k = &sol.controller;
    // transfer function at a few frequencies (coordinate-free)
    for w in [0.0, 0.3, 1.0, 5.0] {
        let s = faer::c64::new(0.0, w);
        let mine = faer::c64::new(k.c[(0, 0)] * k.b[(0, 0)], 0.0) / (s - k.a[(0, 0)]) + k.d[(0, 0)];
        let hand = faer::c64::new(ck * bk, 0.0) / (s - ak);
        // rounding of a one-state controller (seen 0): a few ulps
        assert!(
            (mine - hand).norm() < 1e-14 * hand.norm(),
            "w = {w}: {mine:?} vs {hand:?}"
        );
    }
}

/// H2 = LQR + Kalman (separation): z = [Q^{1/2} x; R^{1/2} u], x' = A x + G w1 + B u,
/// y = C x + V^{1/2} w2. h2syn must reproduce K = [A - B Kc - Lf C, Lf; -Kc, 0] with Kc from
/// lqr(A, B, Q, R) and Lf from lqe(A, G, C, I, V), and the closed-loop H2 norm
/// tr(C1 P C1') + tr(R^{1/2} Kc S Kc' R^{1/2}) ... checked against the Lyapunov norm.
#[test]
fn h2_is_lqr_plus_kalman() {
    let a = m(3, 3, &[0.1, 1.0, 0.0, -2.0, -0.3, 1.0, 0.5, 0.0, -1.0]);
    let gw = m(3, 2, &[1.0, 0.0, 0.0, 1.0, 0.3, 0.2]);
    let b = m(3, 1, &[0.0, 1.0, 0.5]);
    let c = m(2, 3, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    let q = m(3, 3, &[2.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.5]);
    let qh = m(
        3,
        3,
        &[
            2f64.sqrt(),
            0.0,
            0.0,
            0.0,
            1.0,
            0.0,
            0.0,
            0.0,
            0.5f64.sqrt(),
        ],
    );
    let r = 0.3f64;
    let v = m(2, 2, &[0.04, 0.0, 0.0, 0.09]);
    let vh = m(2, 2, &[0.2, 0.0, 0.0, 0.3]);
    // plant: w = [w1 (2); w2 (2)], z = [qh x (3); sqrt(r) u]
    let b1 = Mat::from_fn(3, 4, |i, j| if j < 2 { gw[(i, j)] } else { 0.0 });
    let c1 = Mat::from_fn(4, 3, |i, j| if i < 3 { qh[(i, j)] } else { 0.0 });
    let d12 = m(4, 1, &[0.0, 0.0, 0.0, r.sqrt()]);
    let d21 = Mat::from_fn(2, 4, |i, j| if j >= 2 { vh[(i, j - 2)] } else { 0.0 });
    let p = plant(
        a.clone(),
        b1,
        b.clone(),
        c1,
        c.clone(),
        Mat::zeros(4, 4),
        d12,
        d21,
        Mat::zeros(2, 1),
    );
    let sol = h2syn(&p, 2, 1).unwrap();
    let rr = m(1, 1, &[r]);
    let kc = lqr(a.as_ref(), b.as_ref(), q.as_ref(), rr.as_ref(), None).unwrap();
    let lf = lqe(
        a.as_ref(),
        gw.as_ref(),
        c.as_ref(),
        Mat::<f64>::identity(2, 2).as_ref(),
        v.as_ref(),
        None,
    )
    .unwrap();
    let ak = &a - &b * &kc.k - &lf.l * &c;
    let kk = plumb_lti::StateSpace::new(ak, lf.l.clone(), -&kc.k, Mat::zeros(1, 2)).unwrap();
    // the loop of LQR + Kalman closed by the test reference, its H2 norm by a Lyapunov
    // equation (tests/common/oracle.rs)
    let cl = common::oracle::closed_loop(&p, &kk, 2, 1);
    let (h2_sep, _) = common::oracle::h2_lyapunov(&cl).unwrap();
    // separation formula: ||T||^2 = tr(G'XG) + tr(R Kc P Kc')  (ZDG Thm 14.7 in LQG form)
    let gxg = (gw.transpose() * &kc.x * &gw)
        .diagonal()
        .column_vector()
        .iter()
        .sum::<f64>();
    let kpk = (&kc.k * &lf.p * kc.k.transpose())
        .diagonal()
        .column_vector()
        .iter()
        .sum::<f64>()
        * r;
    let h2_formula = (gxg + kpk).sqrt();
    println!("H2: h2syn {:.12} formula(lib) {:.12} LQR+Kalman {h2_sep:.12} trace formula {h2_formula:.12}", sol.h2_norm, sol.h2_norm_formula);
    // rounding (seen 6.7e-16), 100x that
    assert!((sol.h2_norm / h2_sep - 1.0).abs() < 1e-13);
    assert!((sol.h2_norm_formula / h2_sep - 1.0).abs() < 1e-13);
    assert!((h2_formula / h2_sep - 1.0).abs() < 1e-13);
    assert!(sol.closed_loop_stable);
    // same controller transfer function
    for w in [0.0, 0.7, 3.0] {
        let g1 = sol.controller.freqresp(w).unwrap();
        let g2 = kk.freqresp(w).unwrap();
        for i in 0..1 {
            for j in 0..2 {
                // rounding (seen 6.9e-16), 100x that
                assert!((g1[(i, j)] - g2[(i, j)]).norm() < 1e-13 * g2[(i, j)].norm().max(1.0));
            }
        }
    }
    // lqr closed-loop poles stable, lqe too
    assert!(kc.poles.iter().all(|z| z.re < 0.0));
    assert!(lf.poles.iter().all(|z| z.re < 0.0));
}

/// lqr residual: A'X + XA - X B R^-1 B' X + Q = 0, with cross term S.
#[test]
fn lqr_with_cross_term_residual() {
    let a = m(2, 2, &[0.0, 1.0, 2.0, -1.0]);
    let b = m(2, 1, &[0.0, 1.0]);
    let q = m(2, 2, &[1.0, 0.0, 0.0, 1.0]);
    let r = m(1, 1, &[1.0]);
    let s = m(2, 1, &[0.1, 0.2]);
    let sol = lqr(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        Some(s.as_ref()),
    )
    .unwrap();
    let xb_s = &sol.x * &b + &s;
    let res = a.transpose() * &sol.x + &sol.x * &a - &xb_s * xb_s.transpose() + &q;
    // rounding (seen 3.8e-16), 50x that
    assert!(res.norm_max() < 2e-14 * sol.x.norm_max());
    let k_expect = b.transpose() * &sol.x + s.transpose();
    // rounding (seen 0): a few ulps
    assert!((&sol.k - &k_expect).norm_max() < 1e-14 * k_expect.norm_max().max(1.0));
    assert!(sol.poles.iter().all(|z| z.re < 0.0));
}

/// The S/KS mixed-sensitivity design of Skogestad and Postlethwaite, *Multivariable Feedback
/// Control* (2005), Example 2.11 (G = 200 / ((10 s + 1)(0.05 s + 1)^2), W1 = (s/M + wb) /
/// (s + wb A) with M = 1.5, wb = 10, A = 1e-4, W2 = 1), as python-control's `augw` builds it
/// (its mixsyn test expects gamma 1.37 +- 0.01; SLICOT SB10AD gives 1.3659). y = r - G u with
/// w entering y directly, so the Y equation has Q = 0 and Y = 0: its rounding-level negative
/// eigenvalues (-3e-14 against a largest of 1e-40) once made every level near the optimum fail
/// the positive semidefiniteness test, and the search reported 1.4147. The gamma search
/// against the independent reference (nalgebra, ZDG Thm 17.1; 1.3659252) and the textbook value.
#[test]
fn skogestad_postlethwaite_mixed_sensitivity() {
    let wb_a = 1e-3;
    let mm = 1.5;
    let p = plant(
        m(
            4,
            4,
            &[
                -wb_a, 0.0, 0.0, 80.0, 0.0, -40.1, 40.4, -0.4, 0.0, -10.0, 0.0, 0.0, 0.0, 0.0,
                -10.0, 0.0,
            ],
        ),
        m(4, 1, &[1.0, 0.0, 0.0, 0.0]),
        m(4, 1, &[0.0, -1.0, 0.0, 0.0]),
        m(
            2,
            4,
            &[10.0 - wb_a / mm, 0.0, 0.0, 80.0 / mm, 0.0, 0.0, 0.0, 0.0],
        ),
        m(1, 4, &[0.0, 0.0, 0.0, 80.0]),
        m(2, 1, &[1.0 / mm, 0.0]),
        m(2, 1, &[0.0, 1.0]),
        m(1, 1, &[1.0]),
        m(1, 1, &[0.0]),
    );
    let opts = HinfOptions::default();
    let sol = hinfsyn(&p, 1, 1, &opts).unwrap();
    let (fails, holds) = common::reference_gamma_opt(&p, 1, 1, 1.0, 2.0, 1e-7);
    eprintln!(
        "S&P example 2.11: gamma_opt {:.6} (reference in [{fails:.7}, {holds:.7}]), level {:.6}, achieved {:.6}",
        sol.gamma_opt, sol.gamma, sol.achieved_norm
    );
    // the search stops within its 1e-4 of the optimum the independent reference brackets
    assert!(sol.gamma_opt >= fails * (1.0 - 1e-6) && sol.gamma_opt <= holds * (1.0 + 2e-4));
    assert!((sol.gamma_opt - 1.37).abs() < 0.01);
    assert!(sol.achieved_norm <= sol.gamma * (1.0 + opts.norm_slack));
}
