//! Hard cases: the solver returns an accurate solution or the matching typed error, never a
//! silently wrong X.
//! - Hamiltonian eigenvalues approaching the imaginary axis (H-infinity-type gamma sweep);
//! - badly scaled data like the seed building (stiffness 1e8 N/m, mass 2e5 kg, forces in N);
//! - a nearly uncontrollable unstable mode;
//! - large G relative to A (the residual floor).

mod common;
use common::*;
use faer::Mat;
use plumb_riccati::{care_lqr_with, care_with, Care, CareMethod, CareOptions, RiccatiError};

fn opts(method: CareMethod) -> CareOptions {
    CareOptions::default().with_method(method)
}

fn diag(v: &[f64]) -> Mat<f64> {
    let n = v.len();
    Mat::from_fn(n, n, |i, j| if i == j { v[i] } else { 0.0 })
}

/// An orthogonal matrix (product of Givens rotations) to hide the diagonal structure.
fn rotation(n: usize) -> Mat<f64> {
    let mut t = Mat::<f64>::identity(n, n);
    for k in 0..n - 1 {
        let th = 0.3 + 0.7 * k as f64;
        let (c, s) = (th.cos(), th.sin());
        for i in 0..n {
            let x = t[(i, k)];
            let y = t[(i, k + 1)];
            t[(i, k)] = c * x - s * y;
            t[(i, k + 1)] = s * x + c * y;
        }
    }
    t
}

/// Stabilising scalar root of 2 a x - g x^2 + q = 0.
fn scalar_root(a: f64, g: f64, q: f64) -> f64 {
    let d = (a * a + g * q).sqrt();
    if g == 0.0 {
        -q / (2.0 * a)
    } else if a > 0.0 {
        (a + d) / g
    } else {
        // cancellation-free form of (a + d) / g
        q / (d - a)
    }
}

/// Independent check of a returned solution: recomputed residual and closed-loop stability.
fn verify(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>, s: &Care, tol: f64) {
    let x = &s.x;
    let atx = a.transpose() * x;
    let xgx = x * g * x;
    let r = &atx + x * a - &xgx + q;
    let rel = fro(&r) / (fro(q) + 2.0 * fro(&atx) + fro(&xgx));
    assert!(rel <= tol, "recomputed residual {rel:.2e}");
    assert!(x.norm_l2().is_finite());
    let cl = (a - g * x).eigenvalues().unwrap();
    assert!(cl.iter().all(|l| l.re < 0.0), "closed loop not stable");
}

/// gamma sweep: H eigenvalues +-sqrt(a^2 + g q) with g = b2^2 - gamma^-2 b1^2 approaching
/// -a^2/q, where the eigenvalues meet at 0 on the imaginary axis; below it they are on the axis.
#[test]
fn eigenvalues_approaching_the_imaginary_axis() {
    let n = 4;
    let t = rotation(n);
    let ad = [-1.0, -2.0, 0.5, -0.3];
    let qd = [1.0, 1.0, 1.0, 1.0];
    for method in [CareMethod::Schur, CareMethod::Sign] {
        for k in [1, 2, 4, 6, 8, 10, 12, 14, 16] {
            let eps = 10f64.powi(-k);
            // first mode approaches a^2 + g q = 0
            let gd = [-1.0 + eps, 1.0, 1.0, 0.5];
            let a = &t * diag(&ad) * t.transpose();
            let g = &t * diag(&gd) * t.transpose();
            let q = &t * diag(&qd) * t.transpose();
            let xd: Vec<f64> = (0..n).map(|i| scalar_root(ad[i], gd[i], qd[i])).collect();
            let xe = &t * diag(&xd) * t.transpose();
            match care_with(a.as_ref(), g.as_ref(), q.as_ref(), &opts(method)) {
                Ok(s) => {
                    let d = rel_diff(&s.x, &xe);
                    // forward error bounded by the conditioning: sep ~ sqrt(eps)
                    let bound = 1e-12 / eps.sqrt();
                    println!(
                        "{method:?} a^2+gq = {eps:.0e}: ok, err {d:.2e} (bound {bound:.1e}), residual {:.2e}, axis {:.2e}",
                        s.residual, s.axis_distance.unwrap_or(f64::NAN)
                    );
                    verify(&a, &g, &q, &s, 1e-10);
                    assert!(
                        d < bound,
                        "{method:?} eps={eps}: silently inaccurate X, error {d}"
                    );
                }
                Err(e) => {
                    println!("{method:?} a^2+gq = {eps:.0e}: {e}");
                    assert!(
                        matches!(e, RiccatiError::ImaginaryAxis { .. }),
                        "unexpected error {e:?}"
                    );
                    assert!(k >= 10, "{method:?}: gave up too early at eps = {eps}");
                }
            }
        }
        // on and beyond the axis: typed error with the distance
        for gd0 in [-1.0, -1.5, -4.0] {
            let gd = [gd0, 1.0, 1.0, 0.5];
            let a = &t * diag(&ad) * t.transpose();
            let g = &t * diag(&gd) * t.transpose();
            let q = &t * diag(&qd) * t.transpose();
            let e = care_with(a.as_ref(), g.as_ref(), q.as_ref(), &opts(method)).unwrap_err();
            println!("{method:?} g = {gd0}: {e}");
            match e {
                RiccatiError::ImaginaryAxis { distance } => assert!(distance < 1e-7),
                other => panic!("expected ImaginaryAxis, got {other:?}"),
            }
        }
    }
}

/// A shear building like the seed: masses 2e5 kg, stiffnesses 1e8 N/m, 2 % Rayleigh damping,
/// one actuator force (N) per story, drift and velocity weights, R for forces in newtons.
fn building(nf: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let m = 2.0e5;
    let k = 1.0e8;
    let kk = Mat::from_fn(nf, nf, |i, j| {
        if i == j {
            if i + 1 < nf {
                2.0 * k
            } else {
                k
            }
        } else if i.abs_diff(j) == 1 {
            -k
        } else {
            0.0
        }
    });
    // Rayleigh damping ~2 % around the first modes: C = alpha M + beta K
    let (alpha, beta) = (0.1, 1.0e-3);
    let n = 2 * nf;
    let a = Mat::from_fn(n, n, |i, j| {
        if i < nf {
            if j == i + nf {
                1.0
            } else {
                0.0
            }
        } else {
            let r = i - nf;
            if j < nf {
                -kk[(r, j)] / m
            } else {
                -(alpha * if r == j - nf { m } else { 0.0 } + beta * kk[(r, j - nf)]) / m
            }
        }
    });
    // inter-story actuators: force f_s acts +f on floor s, -f on floor s-1
    let b = Mat::from_fn(n, nf, |i, s| {
        if i < nf {
            0.0
        } else {
            let r = i - nf;
            if r == s {
                1.0 / m
            } else if r + 1 == s {
                -1.0 / m
            } else {
                0.0
            }
        }
    });
    // drift weights (1/m^2 per drift^2, scaled by 1e10 ~ stiffness-like) and small velocity weight
    let drift = Mat::from_fn(nf, nf, |i, j| {
        if i == j {
            1.0
        } else if i == j + 1 {
            -1.0
        } else {
            0.0
        }
    });
    let qd = drift.transpose() * &drift * faer::Scale(1.0e8);
    let q = Mat::from_fn(n, n, |i, j| {
        if i < nf && j < nf {
            qd[(i, j)]
        } else if i == j {
            1.0e2
        } else {
            0.0
        }
    });
    let r = Mat::<f64>::identity(nf, nf) * faer::Scale(1.0e-6);
    (a, b, q, r)
}

#[test]
fn badly_scaled_building() {
    for nf in [3usize, 5, 10] {
        let (a, b, q, r) = building(nf);
        let mut xs = Vec::new();
        for method in [CareMethod::Schur, CareMethod::Sign] {
            let sol = care_lqr_with(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
                &opts(method),
            )
            .unwrap();
            let g = &b * b.transpose() * faer::Scale(1.0 / r[(0, 0)]); // R = r I
            verify(&a, &g, &q, &sol.care, 1e-12);
            println!(
                "building {nf} floors {method:?}: residual {:.2e}, ||X|| {:.2e}, max|K| {:.2e}, axis {:.2e}",
                sol.care.residual,
                fro(&sol.x),
                sol.k.norm_max(),
                sol.care.axis_distance.unwrap_or(f64::NAN)
            );
            xs.push(sol.x);
        }
        let d = rel_diff(&xs[0], &xs[1]);
        println!("building {nf}: Schur vs sign {d:.2e}");
        // rounding of two algorithms (seen 4.3e-16), 100x that
        assert!(d < 5e-14);
        // the same problem in other units (mm, kN): x_mm = 1e3 x, forces u_kN = 1e-3 u.
        // With state scaling S = diag(1e3), input scaling u = 1e3 u_kN:
        // A same, B_new = S B 1e3, Q_new = S^-1 Q S^-1, R_new = 1e6 R; X_new = S^-1 X S^-1.
        let s = 1e3;
        let b2 = &b * faer::Scale(s * 1e3);
        let q2 = &q * faer::Scale(1.0 / (s * s));
        let r2 = &r * faer::Scale(1e6);
        let sol2 = care_lqr_with(
            a.as_ref(),
            b2.as_ref(),
            q2.as_ref(),
            r2.as_ref(),
            None,
            &opts(CareMethod::Sign),
        )
        .unwrap();
        let back = &sol2.x * faer::Scale(s * s);
        let du = rel_diff(&back, &xs[1]);
        println!("building {nf}: units invariance {du:.2e}");
        // rounding (seen 8.6e-16), 100x that
        assert!(du < 1e-13);
    }
}

/// Unstable mode with input gain beta -> 0: x_1 = (1 + sqrt(1 + beta^2)) / beta^2 grows like
/// 2 / beta^2; at beta = 0 there is no stabilising solution.
#[test]
fn nearly_uncontrollable_unstable_mode() {
    let n = 3;
    let t = rotation(n);
    let ad = [1.0, -1.0, -3.0];
    let qd = [1.0, 2.0, 0.5];
    for method in [CareMethod::Schur, CareMethod::Sign] {
        for k in [1, 2, 3, 4, 5, 6, 7] {
            let beta = 10f64.powi(-k);
            let gd = [beta * beta, 1.0, 1.0];
            let a = &t * diag(&ad) * t.transpose();
            let g = &t * diag(&gd) * t.transpose();
            let q = &t * diag(&qd) * t.transpose();
            let xd: Vec<f64> = (0..n).map(|i| scalar_root(ad[i], gd[i], qd[i])).collect();
            let xe = &t * diag(&xd) * t.transpose();
            match care_with(a.as_ref(), g.as_ref(), q.as_ref(), &opts(method)) {
                Ok(s) => {
                    let d = rel_diff(&s.x, &xe);
                    println!(
                        "{method:?} beta = {beta:.0e}: ok, ||X|| {:.2e}, err {d:.2e}, residual {:.2e}",
                        fro(&s.x),
                        s.residual
                    );
                    // accepted solutions satisfy the documented residual tolerance (1e-8)
                    verify(&a, &g, &q, &s, 1e-8);
                    assert!(d < 1e-6, "{method:?} beta={beta}: X error {d}");
                }
                Err(e) => {
                    println!("{method:?} beta = {beta:.0e}: {e}");
                    assert!(matches!(
                        e,
                        RiccatiError::NoStabilizingSolution { .. }
                            | RiccatiError::ImaginaryAxis { .. }
                            | RiccatiError::Inaccurate { .. }
                    ));
                    assert!(k >= 5, "{method:?}: gave up too early at beta = {beta}");
                }
            }
        }
        let gd = [0.0, 1.0, 1.0];
        let a = &t * diag(&ad) * t.transpose();
        let g = &t * diag(&gd) * t.transpose();
        let q = &t * diag(&qd) * t.transpose();
        let e = care_with(a.as_ref(), g.as_ref(), q.as_ref(), &opts(method)).unwrap_err();
        println!("{method:?} beta = 0: {e}");
        assert!(
            matches!(e, RiccatiError::NoStabilizingSolution { .. }),
            "{e:?}"
        );
    }
}

/// B with O(1) entries at n = 60 (||G|| ~ n^2 / 9 against ||A|| ~ 1): the relative residual
/// has a floor of about n eps ||X||^2 ||G|| / ||XGX|| from forming XGX.
#[test]
fn large_g_residual_floor() {
    let n = 60;
    let mut r = rng(77);
    let a = randn(&mut r, n, n) * faer::Scale(1.0 / (n as f64).sqrt());
    let b = randn(&mut r, n, n / 3);
    let c = randn(&mut r, n / 3, n);
    let g = &b * b.transpose();
    let q = c.transpose() * &c;
    let s1 = care_with(a.as_ref(), g.as_ref(), q.as_ref(), &opts(CareMethod::Schur)).unwrap();
    let s2 = care_with(a.as_ref(), g.as_ref(), q.as_ref(), &opts(CareMethod::Sign)).unwrap();
    let d = rel_diff(&s1.x, &s2.x);
    println!(
        "large G: residuals {:.2e} / {:.2e}, agreement {d:.2e}",
        s1.residual, s2.residual
    );
    assert!(s1.residual < 1e-12 && s2.residual < 1e-12);
    assert!(d < 1e-9);
}
/// With Q = 0 and A stable the stabilising solution is X = 0 (A - G X = A). On this data (the
/// H-infinity Y equation of python-control's mixsyn example, Skogestad-Postlethwaite's S/KS
/// design at gamma = 2: a weight pole at -1e-3, a double plant pole at -20, G indefinite) the
/// converged sign iteration's X missed the residual tolerance (0.95); `care` then solves by
/// the Schur method.
#[test]
fn inaccurate_sign_solution_falls_back_to_schur() {
    let ay = [
        [-1.0e-3, 0.0, 0.0, 0.0],
        [0.0, -40.1, 40.4, -0.4],
        [0.0, -10.0, 0.0, 0.0],
        [0.0, 0.0, -10.0, 0.0],
    ];
    // A = Ay', G = C' R~^-1 C (indefinite), Q = 0
    let a = Mat::from_fn(4, 4, |i, j| ay[j][i]);
    let g = Mat::from_fn(4, 4, |i, j| match (i, j) {
        (0, 0) => -24.996666777777772,
        (3, 3) => 6400.0,
        _ => 0.0,
    });
    let q = Mat::<f64>::zeros(4, 4);
    for method in [CareMethod::Sign, CareMethod::Schur] {
        let sol = care_with(
            a.as_ref(),
            g.as_ref(),
            q.as_ref(),
            &CareOptions::default().with_method(method),
        )
        .unwrap();
        assert!(
            sol.residual <= 1e-8,
            "{method:?}: residual {:e}",
            sol.residual
        );
        let size = (0..4)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .fold(0.0_f64, |m, (i, j)| m.max(sol.x[(i, j)].abs()));
        assert!(
            size < 1e-12,
            "{method:?}: X should be 0, max |x_ij| = {size:e}"
        );
    }
}
