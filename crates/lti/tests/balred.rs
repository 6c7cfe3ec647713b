//! Hankel singular values against a system whose Gramians are known in closed form and
//! against Gramians computed by nalgebra; balanced truncation and singular-perturbation
//! approximation against their error bounds (Bruinsma-Steinbuch norm of the error system and
//! a frequency grid), the DC and high-frequency matches, unstable and non-minimal systems.

mod common;

use common::*;
use faer::{c64, Mat};
use nalgebra::DMatrix;
use plumb_lti::{BalredMethod, LtiError, ReducedOrder, StateSpace};
use rand_chacha::ChaCha8Rng;

/// `(A, B, B')` with `A_ij = -(B B')_ij / (sigma_i + sigma_j)`: A is symmetric negative
/// definite (Schur product of the positive definite Cauchy matrix `1/(sigma_i + sigma_j)`
/// and `B B'` with positive diagonal), and `A S + S A' + B B' = 0` with `S = diag(sigma)`,
/// so both Gramians are S and the Hankel singular values are sigma. A random similarity
/// hides the structure.
fn known_gramians(r: &mut ChaCha8Rng, sigma: &[f64], m: usize) -> StateSpace {
    let n = sigma.len();
    let b = Mat::from_fn(n, m, |i, j| {
        let v = rand::Rng::random_range(r, 0.5..1.5);
        if (i + j) % 2 == 0 {
            v
        } else {
            -v
        }
    });
    let bbt = &b * b.transpose();
    let a = Mat::from_fn(n, n, |i, j| -bbt[(i, j)] / (sigma[i] + sigma[j]));
    let c = b.transpose().to_owned();
    let t = &Mat::<f64>::identity(n, n) + &(random_mat(r, n, n) * faer::Scale(0.2));
    let tinv = from_na(&to_na(&t).try_inverse().unwrap());
    StateSpace::new(&(&tinv * &a) * &t, &tinv * &b, &c * &t, Mat::zeros(m, m)).unwrap()
}

#[test]
fn hankel_singular_values_of_known_gramians() {
    let mut r = rng(21);
    let sigma = [5.0, 2.0, 1.0, 0.5, 0.1, 0.01, 1e-3];
    let g = known_gramians(&mut r, &sigma, 2);
    let hsv = g.hsvd().unwrap();
    assert_eq!(hsv.unstable, 0);
    for (got, want) in hsv.values.iter().zip(sigma) {
        let e = (got / want - 1.0).abs();
        assert!(e < 1e-9, "hsv {got:e} vs {want:e}: rel err {e:e}");
    }
}

/// Gramians by nalgebra: `(I kron A + A kron I) vec(P) = -vec(B B')`, and the Hankel singular
/// values as the square roots of the eigenvalues of P Q.
fn hsv_by_nalgebra(g: &StateSpace) -> Vec<f64> {
    let n = g.nstates();
    let a = to_na(&g.a);
    let b = to_na(&g.b);
    let c = to_na(&g.c);
    let i = DMatrix::<f64>::identity(n, n);
    let gram = |a: &DMatrix<f64>, q: &DMatrix<f64>| {
        let k = i.kronecker(a) + a.kronecker(&i);
        let rhs = -DMatrix::from_column_slice(n * n, 1, q.as_slice());
        let x = k.lu().solve(&rhs).unwrap();
        DMatrix::from_column_slice(n, n, x.as_slice())
    };
    let p = gram(&a, &(&b * b.transpose()));
    let q = gram(&a.transpose(), &(c.transpose() * &c));
    let mut ev: Vec<f64> = (p * q)
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re.max(0.0).sqrt())
        .collect();
    ev.sort_by(|x, y| y.total_cmp(x));
    ev
}

#[test]
fn hankel_singular_values_match_nalgebra() {
    let mut r = rng(8);
    for n in [3, 6, 9] {
        let g = random_stable(&mut r, n, 2, 3, true);
        let ours = g.hsvd().unwrap().values;
        let theirs = hsv_by_nalgebra(&g);
        for (a, b) in ours.iter().zip(&theirs) {
            // eigenvalues of P Q lose accuracy on the small values: judge relative to sigma_1
            assert!((a - b).abs() < 1e-9 * theirs[0], "n {n}: {a:e} vs {b:e}");
        }
    }
}

/// `G - Gr` as a system (its poles are those of G and Gr).
fn error_system(g: &StateSpace, gr: &StateSpace) -> StateSpace {
    let neg = StateSpace::new(
        gr.a.clone(),
        gr.b.clone(),
        &gr.c * faer::Scale(-1.0),
        &gr.d * faer::Scale(-1.0),
    )
    .unwrap();
    g.parallel(&neg).unwrap()
}

/// max over a log grid of sigma_max(G(jw) - Gr(jw)).
fn grid_error(g: &StateSpace, gr: &StateSpace) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..=400 {
        let w = if i == 0 {
            0.0
        } else {
            10f64.powf(-3.0 + 6.0 * i as f64 / 400.0)
        };
        let e = &g.freqresp(w).unwrap() - &gr.freqresp(w).unwrap();
        let s = e.singular_values().unwrap()[0];
        worst = worst.max(s);
    }
    worst
}

#[test]
fn truncation_and_spa_respect_the_error_bound() {
    let mut r = rng(4);
    let g = random_stable(&mut r, 12, 2, 2, true);
    for method in [BalredMethod::Truncate, BalredMethod::MatchDc] {
        for k in [2, 5, 8] {
            let red = g.balred(ReducedOrder::Order(k), method).unwrap();
            let gr = &red.system;
            assert_eq!(gr.nstates(), k);
            assert!(gr.is_stable().unwrap());
            let bound: f64 = 2.0 * red.hsv[k..].iter().sum::<f64>();
            assert!((red.bound - bound).abs() <= 1e-15 * bound);
            let e = error_system(&g, gr).hinf_norm().unwrap().norm;
            let grid = grid_error(&g, gr);
            println!(
                "{method:?} k {k}: sigma_k+1 {:.3e} <= ||G - Gr|| {e:.3e} (grid {grid:.3e}) <= bound {bound:.3e}",
                red.hsv[k]
            );
            assert!(
                e <= bound * (1.0 + 1e-8),
                "{method:?} k {k}: {e:e} > {bound:e}"
            );
            assert!(grid <= bound * (1.0 + 1e-8));
            assert!(
                e >= red.hsv[k] * (1.0 - 1e-6),
                "{method:?} k {k}: {e:e} below sigma_k+1"
            );
            match method {
                // exact at infinite frequency: the same D
                BalredMethod::Truncate => assert_eq!(gr.d, g.d),
                // exact at s = 0
                BalredMethod::MatchDc => {
                    let d0 = &g.dcgain().unwrap() - &gr.dcgain().unwrap();
                    assert!(d0.norm_max() < 1e-11 * g.dcgain().unwrap().norm_max());
                }
            }
        }
    }
}

#[test]
fn error_bound_target_gives_the_smallest_order() {
    let mut r = rng(12);
    let g = random_stable(&mut r, 10, 1, 2, false);
    let hsv = g.hsvd().unwrap().values;
    for k in [1, 3, 6] {
        let tol = 2.0 * hsv[k..].iter().sum::<f64>() * (1.0 + 1e-12);
        let red = g
            .balred(ReducedOrder::ErrorBound(tol), BalredMethod::Truncate)
            .unwrap();
        assert_eq!(red.system.nstates(), k, "tolerance {tol:e}");
        assert!(red.bound <= tol);
    }
    assert!(matches!(
        g.balred(ReducedOrder::ErrorBound(-1.0), BalredMethod::Truncate),
        Err(LtiError::InvalidArgument { .. })
    ));
}

/// Unstable poles are kept exactly; the order counts them.
#[test]
fn unstable_poles_are_kept() {
    let mut r = rng(30);
    let s = random_stable(&mut r, 6, 2, 2, true);
    // + 0.5 and 1 +- 2j
    let u = StateSpace::new(
        mat(3, 3, &[0.5, 0.0, 0.0, 0.0, 1.0, 2.0, 0.0, -2.0, 1.0]),
        random_mat(&mut r, 3, 2),
        random_mat(&mut r, 2, 3),
        Mat::zeros(2, 2),
    )
    .unwrap();
    let g = s.parallel(&u).unwrap();
    let t = &Mat::<f64>::identity(9, 9) + &(random_mat(&mut r, 9, 9) * faer::Scale(0.2));
    let tinv = from_na(&to_na(&t).try_inverse().unwrap());
    let g = StateSpace::new(&(&tinv * &g.a) * &t, &tinv * &g.b, &g.c * &t, g.d.clone()).unwrap();
    assert_eq!(g.hsvd().unwrap().unstable, 3);
    let red = g
        .balred(ReducedOrder::Order(5), BalredMethod::MatchDc)
        .unwrap();
    assert_eq!(red.unstable, 3);
    assert_eq!(red.system.nstates(), 5);
    let poles = red.system.poles().unwrap();
    for want in [c64::new(0.5, 0.0), c64::new(1.0, 2.0), c64::new(1.0, -2.0)] {
        assert!(
            poles.iter().any(|p| (p - want).norm() < 1e-9),
            "{want} missing from {poles:?}"
        );
    }
    assert!(grid_error(&g, &red.system) <= red.bound * (1.0 + 1e-8));
    for k in [2, 9, 12] {
        assert!(matches!(
            g.balred(ReducedOrder::Order(k), BalredMethod::Truncate),
            Err(LtiError::ReductionOrder { requested, full: 9, unstable: 3 }) if requested == k
        ));
    }
}

/// Uncontrollable states have zero Hankel singular values and are never kept.
#[test]
fn non_minimal_states_are_dropped() {
    let mut r = rng(17);
    let n = 6;
    let a = Mat::from_fn(n, n, |i, j| {
        if i == j {
            -1.0 - i as f64
        } else if j == i + 1 {
            0.3
        } else {
            0.0
        }
    });
    // the last two states are not reached by B (upper triangular A, zero rows of B)
    let b = Mat::from_fn(n, 1, |i, _| if i < 4 { 1.0 + i as f64 } else { 0.0 });
    let c = random_mat(&mut r, 2, n);
    let g = StateSpace::new(a, b, c, Mat::zeros(2, 1)).unwrap();
    let hsv = g.hsvd().unwrap().values;
    assert!(
        hsv[4] < 1e-12 * hsv[0] && hsv[5] < 1e-12 * hsv[0],
        "{hsv:?}"
    );
    for method in [BalredMethod::Truncate, BalredMethod::MatchDc] {
        let red = g.balred(ReducedOrder::Order(5), method).unwrap();
        assert_eq!(red.system.nstates(), 4, "{method:?}");
        assert!(grid_error(&g, &red.system) < 1e-9 * g.hinf_norm().unwrap().norm);
    }
}

/// MATLAB's `balred` of the controllable canonical realization of
/// (s^3 + 11 s^2 + 45 s + 32) / (s^4 + 15 s^3 + 60 s^2 + 200 s + 60) to order 2, as printed (4
/// to 8 digits) in python-control's `modelsimp_test.py` (testBalredTruncate,
/// testBalredMatchDC): the same balanced states, signs included (`balred` makes the dominant
/// entry of each state's row of B positive).
#[test]
fn matches_matlab_balred_with_its_signs() {
    let g = StateSpace::new(
        mat(
            4,
            4,
            &[
                -15.0, -7.5, -6.25, -1.875, 8.0, 0.0, 0.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 0.0, 1.0,
                0.0,
            ],
        ),
        mat(4, 1, &[2.0, 0.0, 0.0, 0.0]),
        mat(1, 4, &[0.5, 0.6875, 0.7031, 0.5]),
        mat(1, 1, &[0.0]),
    )
    .unwrap();
    let cases = [
        (
            BalredMethod::Truncate,
            [-1.958, -1.194, -1.194, -0.8344],
            [0.9057, 0.4068],
            0.0,
            // A printed to 3-4 digits, B and C to 4
            (2e-3, 1e-4),
        ),
        (
            BalredMethod::MatchDc,
            [-4.43094773, -4.55232904, -4.55232904, -5.36195206],
            [1.36235673, 1.03114388],
            -0.08383902,
            // printed to 8 digits; C's 0.7031 is itself rounded (to 4 digits) in the test
            (1e-3, 1e-4),
        ),
    ];
    for (method, a, b, d, (ta, tb)) in cases {
        let r = g.balred(ReducedOrder::Order(2), method).unwrap().system;
        for i in 0..2 {
            for j in 0..2 {
                assert!(
                    (r.a[(i, j)] - a[2 * i + j]).abs() < ta,
                    "{method:?} A {:?}",
                    r.a
                );
            }
            assert!((r.b[(i, 0)] - b[i]).abs() < tb, "{method:?} B {:?}", r.b);
            assert!((r.c[(0, i)] - b[i]).abs() < tb, "{method:?} C {:?}", r.c);
        }
        assert!((r.d[(0, 0)] - d).abs() < tb, "{method:?} D {:?}", r.d);
    }
}

/// A 150-state lightly damped structure in modal coordinates (75 modes, 0.5 to 50 rad/s, 1 %
/// damping, 2 inputs and 2 outputs), hidden by a random well-conditioned similarity.
fn lightly_damped(r: &mut ChaCha8Rng) -> StateSpace {
    let modes = 75;
    let n = 2 * modes;
    let mut a = Mat::<f64>::zeros(n, n);
    for k in 0..modes {
        let w = 0.5 * 100f64.powf(k as f64 / (modes - 1) as f64);
        a[(2 * k, 2 * k + 1)] = 1.0;
        a[(2 * k + 1, 2 * k)] = -w * w;
        a[(2 * k + 1, 2 * k + 1)] = -2.0 * 0.01 * w;
    }
    let b = random_mat(r, n, 2);
    let c = random_mat(r, 2, n);
    let t = &Mat::<f64>::identity(n, n) + &(random_mat(r, n, n) * faer::Scale(0.5 / n as f64));
    let tinv = from_na(&to_na(&t).try_inverse().unwrap());
    StateSpace::new(&(&tinv * &a) * &t, &tinv * &b, &c * &t, Mat::zeros(2, 2)).unwrap()
}

/// Largest `||P v - lambda v|| / (||P|| ||v||)`, largest `|U'U - I|` entry and largest
/// eigenvalue distance from nalgebra's over `||P||` of `plumb_dense::self_adjoint_eigen` on P.
fn symmetric_eigen_accuracy(p: &Mat<f64>) -> (f64, f64, f64) {
    let n = p.nrows();
    let (lam, u) = plumb_dense::self_adjoint_eigen(p, plumb_dense::Par::Seq).unwrap();
    let (pn, un) = (to_na(p), to_na(&u));
    let pn = 0.5 * (&pn + pn.transpose());
    let mut oracle: Vec<f64> = nalgebra::SymmetricEigen::new(pn.clone())
        .eigenvalues
        .iter()
        .copied()
        .collect();
    oracle.sort_by(f64::total_cmp);
    let norm = oracle[0].abs().max(oracle[n - 1].abs());
    let pu = &pn * &un;
    let residual = (0..n)
        .map(|j| (pu.column(j) - un.column(j) * lam[j]).norm() / (norm * un.column(j).norm()))
        .fold(0.0, f64::max);
    let orth = (un.transpose() * &un - DMatrix::<f64>::identity(n, n)).amax();
    let eig = lam
        .iter()
        .zip(&oracle)
        .map(|(x, y)| (x - y).abs() / norm)
        .fold(0.0, f64::max);
    (residual, orth, eig)
}

/// The Gramians balanced truncation factors (graded: eigenvalues over 16 decades) at 150
/// states: their symmetric eigendecompositions backward stable to `2 n eps`, and the Hankel
/// singular values above `1e-6 sigma_1` against nalgebra's `sqrt(eig(P Q))`.
#[test]
fn gramian_eigendecompositions_of_a_lightly_damped_150_state_system() {
    let g = lightly_damped(&mut rng(150));
    let n = g.nstates();
    let bbt = &g.b * g.b.transpose();
    let ctc = g.c.transpose() * &g.c;
    let p = plumb_riccati::lyap(g.a.as_ref(), bbt.as_ref()).unwrap();
    let q = plumb_riccati::lyap(g.a.transpose(), ctc.as_ref()).unwrap();
    let tol = 2.0 * n as f64 * f64::EPSILON;
    for (name, x) in [("P", &p), ("Q", &q)] {
        let (residual, orth, eig) = symmetric_eigen_accuracy(x);
        println!("Gramian {name} (n = {n}): residual {residual:.2e}, |U'U - I| {orth:.2e}, eigenvalues {eig:.2e} of ||{name}||");
        assert!(residual < tol, "{name}: residual {residual:e}");
        assert!(orth < tol, "{name}: |U'U - I| {orth:e}");
        assert!(eig < tol, "{name}: eigenvalues {eig:e}");
    }
    let ours = g.hsvd().unwrap().values;
    let pq = to_na(&p) * to_na(&q);
    let mut want: Vec<f64> = pq
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re.max(0.0).sqrt())
        .collect();
    want.sort_by(|x, y| y.total_cmp(x));
    let worst = ours
        .iter()
        .zip(&want)
        .take_while(|(_, w)| **w > 1e-6 * want[0])
        .map(|(o, w)| (o / w - 1.0).abs())
        .fold(0.0, f64::max);
    println!("Hankel singular values above 1e-6 sigma_1: within {worst:.2e} of nalgebra's");
    assert!(worst < 1e-8, "{worst:e}");
}
