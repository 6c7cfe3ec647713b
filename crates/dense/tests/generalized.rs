//! `generalized_eigen` against nalgebra's symmetric eigensolver on both reduced forms (the
//! K-form for the modes below `sqrt(w_1^2 w_n^2)`, the M-form above: each form where its
//! error bound is the smaller), on pencils whose masses span many decades (light rotational
//! masses on a cantilever, a consistent mass matrix, random graded masses): a fast path
//! that lost the low modes' accuracy would fail here.

#![allow(clippy::needless_range_loop)] // index loops over modes read as the formulas

use faer::Mat;
use nalgebra::{DMatrix, SymmetricEigen};
use plumb_dense::{generalized_eigen, Par};

fn na(a: &Mat<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

/// `L^-1 A L^-T` for the Cholesky factor L of `b`, by nalgebra.
fn na_reduced(b: &DMatrix<f64>, a: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let l = b.clone().cholesky().expect("SPD").l();
    let x = l.solve_lower_triangular(a).unwrap();
    let y = l.solve_lower_triangular(&x.transpose()).unwrap();
    (0.5 * (&y + y.transpose()), l)
}

/// The oracle's `w^2` (ascending) and M-orthonormal shapes.
fn oracle(m: &Mat<f64>, k: &Mat<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let (m, k) = (na(m), na(k));
    let n = m.nrows();
    let (a, lm) = na_reduced(&m, &k);
    let (b, lk) = na_reduced(&k, &m);
    let sort = |e: SymmetricEigen<f64, nalgebra::Dyn>| {
        let mut idx: Vec<usize> = (0..n).collect();
        idx.sort_by(|&i, &j| e.eigenvalues[i].total_cmp(&e.eigenvalues[j]));
        let vals: Vec<f64> = idx.iter().map(|&i| e.eigenvalues[i]).collect();
        let vecs = DMatrix::from_fn(n, n, |r, c| e.eigenvectors[(r, idx[c])]);
        (vals, vecs)
    };
    let (lam, v) = sort(SymmetricEigen::new(a));
    let (mu, u) = sort(SymmetricEigen::new(b));
    let phi_m = lm.transpose().solve_upper_triangular(&v).unwrap();
    let phi_k = lk.transpose().solve_upper_triangular(&u).unwrap();
    let split = (lam[n - 1] / mu[n - 1]).sqrt();
    let mut w2 = Vec::new();
    let mut phi = DMatrix::zeros(n, n);
    for c in 0..n {
        let from_k = 1.0 / mu[n - 1 - c];
        if from_k < split {
            w2.push(from_k);
            phi.set_column(c, &(phi_k.column(n - 1 - c) * from_k.sqrt()));
        } else {
            w2.push(lam[c]);
            phi.set_column(c, &phi_m.column(c));
        }
    }
    (w2, phi)
}

/// Largest relative difference of the eigenvalues, largest `1 - |phi_i' M phi_oracle_i|` over
/// the modes whose eigenvalue is apart from its neighbours by `sep` (relative), the largest
/// scale-free residual `||K v - w^2 M v|| / (||K|| ||v||)`, the largest K-form residual
/// `||M v - K v / w^2|| / (||M|| ||v||)` (sensitive to the low modes) and `||Phi' M Phi - I||`
/// (max entry).
struct Check {
    eig: f64,
    shape: f64,
    res_k: f64,
    res_m: f64,
    orth: f64,
}

fn check(m: &Mat<f64>, k: &Mat<f64>, sep: f64) -> Check {
    let (w2, phi) = generalized_eigen(m, k, Par::Seq).unwrap();
    let (w2o, phio) = oracle(m, k);
    let (mn, kn) = (na(m), na(k));
    let n = m.nrows();
    let p = DMatrix::from_fn(n, n, |i, j| phi[(i, j)]);
    let eig = (0..n)
        .map(|i| ((w2[i] - w2o[i]) / w2o[i]).abs())
        .fold(0.0, f64::max);
    let mp = &mn * &p;
    let mpo = &mn * &phio;
    let mut shape = 0.0f64;
    for i in 0..n {
        let apart = (i == 0 || w2o[i] > w2o[i - 1] * (1.0 + sep))
            && (i + 1 == n || w2o[i + 1] > w2o[i] * (1.0 + sep));
        if apart {
            shape = shape.max(1.0 - p.column(i).dot(&mpo.column(i)).abs());
        }
    }
    let kp = &kn * &p;
    let (knorm, mnorm) = (kn.norm(), mn.norm());
    let (mut res_k, mut res_m) = (0.0f64, 0.0f64);
    for i in 0..n {
        let v = p.column(i);
        let r = kp.column(i) - mp.column(i) * w2[i];
        res_k = res_k.max(r.norm() / (knorm * v.norm()));
        res_m = res_m.max(r.norm() / (w2[i] * mnorm * v.norm()));
    }
    let g = p.transpose() * &mp - DMatrix::identity(n, n);
    let orth = g.amax();
    Check {
        eig,
        shape,
        res_k,
        res_m,
        orth,
    }
}

/// A cantilever of `ne` Euler-Bernoulli elements (length `le`, EI) over (v, theta) per free
/// node, with lumped translational masses `mt` and rotational inertias `mt * le^2 * rot`, plus
/// `consistent` times each element's consistent mass.
fn cantilever(ne: usize, rot: f64, consistent: f64) -> (Mat<f64>, Mat<f64>) {
    let (le, ei, mt): (f64, f64, f64) = (3.5, 2.0e8, 3.0e4);
    let n = 2 * ne;
    let mut k = Mat::<f64>::zeros(n, n);
    let mut m = Mat::<f64>::zeros(n, n);
    let ke = [
        [12.0, 6.0 * le, -12.0, 6.0 * le],
        [6.0 * le, 4.0 * le * le, -6.0 * le, 2.0 * le * le],
        [-12.0, -6.0 * le, 12.0, -6.0 * le],
        [6.0 * le, 2.0 * le * le, -6.0 * le, 4.0 * le * le],
    ];
    // the consistent mass of a uniform element, rho A le / 420 [...]
    let me = [
        [156.0, 22.0 * le, 54.0, -13.0 * le],
        [22.0 * le, 4.0 * le * le, 13.0 * le, -3.0 * le * le],
        [54.0, 13.0 * le, 156.0, -22.0 * le],
        [-13.0 * le, -3.0 * le * le, -22.0 * le, 4.0 * le * le],
    ];
    for e in 0..ne {
        // element e joins node e (fixed when e = 0) and node e + 1; free node j has DOFs 2(j-1), 2(j-1)+1
        let dofs: Vec<Option<usize>> = (0..4)
            .map(|a| {
                let node = e + a / 2;
                (node > 0).then(|| 2 * (node - 1) + a % 2)
            })
            .collect();
        for a in 0..4 {
            for b in 0..4 {
                if let (Some(i), Some(j)) = (dofs[a], dofs[b]) {
                    k[(i, j)] += ei / le.powi(3) * ke[a][b];
                    m[(i, j)] += consistent * mt / 420.0 * me[a][b];
                }
            }
        }
    }
    for j in 0..ne {
        m[(2 * j, 2 * j)] += mt;
        m[(2 * j + 1, 2 * j + 1)] += mt * le * le * rot;
    }
    (m, k)
}

/// A deterministic generator (splitmix64) in [0, 1).
fn uniform(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *seed;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn light_rotational_masses_keep_both_ends_of_the_spectrum() {
    // 60 DOFs, rotational inertias 1e-9 of m le^2: w_n^2 / w_1^2 about 1e14
    let (m, k) = cantilever(30, 1e-9, 0.0);
    let c = check(&m, &k, 1e-6);
    // the oracle's own error at the split is eps sqrt(w_n^2 / w_1^2), about 2e-9
    assert!(c.eig < 1e-9, "eigenvalues differ by {:e}", c.eig);
    assert!(c.shape < 1e-9, "shapes differ by {:e}", c.shape);
    assert!(c.res_k < 1e-12, "residual {:e}", c.res_k);
    assert!(c.orth < 1e-12, "Phi' M Phi - I = {:e}", c.orth);
    // the low modes against the oracle's (K-form) ones: the M-form alone is off by about
    // eps w_n^2 / w_1^2 (2e-1) there; plumb's w^2 are within 1e-11 of a 32-digit solution of
    // the same matrices (mpmath), the oracle's within 2.2e-11
    let (w2, _) = generalized_eigen(&m, &k, Par::Seq).unwrap();
    let (w2o, _) = oracle(&m, &k);
    for i in 0..5 {
        assert!(
            ((w2[i] - w2o[i]) / w2o[i]).abs() < 1e-10,
            "mode {}: {} vs {}",
            i + 1,
            w2[i],
            w2o[i]
        );
    }
    // the K-form residual of the low modes: to rounding
    assert!(c.res_m < 1e-9, "K-form residual {:e}", c.res_m);
}

#[test]
fn a_graded_pencil_past_the_divide_and_conquer_order() {
    // 140 DOFs (faer switches to divide and conquer from order 128, inaccurate on a pencil
    // this graded), rotational inertias 1e-4 of m le^2, w_n^2 / w_1^2 = 2.4e11; against a
    // 32-digit solution (mpmath) of these matrices, plumb's w^2 are within 3e-10, the
    // oracle's within 1.1e-10
    let (m, k) = cantilever(70, 1e-4, 0.0);
    let c = check(&m, &k, 1e-6);
    assert!(c.eig < 1e-9, "eigenvalues differ by {:e}", c.eig);
    assert!(c.res_k < 1e-12, "residual {:e}", c.res_k);
    assert!(c.orth < 1e-12, "Phi' M Phi - I = {:e}", c.orth);
    println!(
        "{:e} {:e} {:e} {:e} {:e}",
        c.eig, c.shape, c.res_k, c.res_m, c.orth
    );
}

#[test]
fn a_consistent_mass_matrix_takes_the_cholesky_path() {
    // M not diagonal: lumped masses, light rotational lumps and 1e-6 of the consistent element
    // mass (rotational inertias about 1e-8 of m le^2)
    let (m, k) = cantilever(25, 1e-9, 1e-6);
    let c = check(&m, &k, 1e-6);
    assert!(c.eig < 1e-9, "eigenvalues differ by {:e}", c.eig);
    assert!(c.shape < 1e-9, "shapes differ by {:e}", c.shape);
    assert!(c.res_k < 1e-12, "residual {:e}", c.res_k);
    assert!(c.orth < 1e-12, "Phi' M Phi - I = {:e}", c.orth);
}

#[test]
fn random_pencils_with_graded_masses_match_the_oracle() {
    let mut seed = 7u64;
    for (n, decades) in [(12, 4.0), (40, 8.0), (90, 10.0)] {
        // K = A A' + n I / 10 (A standard-ish), masses log-uniform over `decades` decades
        let a = Mat::from_fn(n, n, |_, _| uniform(&mut seed) - 0.5);
        let mut k = plumb_dense::mul(&a, a.transpose(), Par::Seq);
        for i in 0..n {
            k[(i, i)] += n as f64 / 10.0;
        }
        let m = Mat::from_fn(n, n, |i, j| {
            if i == j {
                10f64.powf(-decades * uniform(&mut seed))
            } else {
                0.0
            }
        });
        let c = check(&m, &k, 1e-4);
        assert!(c.eig < 1e-9, "n = {n}: eigenvalues differ by {:e}", c.eig);
        assert!(c.shape < 1e-8, "n = {n}: shapes differ by {:e}", c.shape);
        assert!(c.res_k < 1e-12, "n = {n}: residual {:e}", c.res_k);
        assert!(c.orth < 1e-12, "n = {n}: Phi' M Phi - I = {:e}", c.orth);
    }
}

#[test]
fn a_uniform_spectrum_without_a_gap() {
    // a shear building of 50 equal stories: no gap between low and high modes, the subspace
    // takes the guard's extra modes
    let n = 50;
    let (ks, ms) = (2.0e8, 3.0e5);
    let k = Mat::from_fn(n, n, |i, j| {
        if i == j {
            if i + 1 == n {
                ks
            } else {
                2.0 * ks
            }
        } else if i.abs_diff(j) == 1 {
            -ks
        } else {
            0.0
        }
    });
    let m = Mat::from_fn(n, n, |i, j| if i == j { ms } else { 0.0 });
    let c = check(&m, &k, 1e-6);
    assert!(c.eig < 1e-12, "eigenvalues differ by {:e}", c.eig);
    assert!(c.shape < 1e-10, "shapes differ by {:e}", c.shape);
    // closed form: w_j^2 = 4 k/m sin^2((2j - 1) pi / (2 (2n + 1)))
    let (w2, _) = generalized_eigen(&m, &k, Par::Seq).unwrap();
    for (j, w) in w2.iter().enumerate() {
        let s = ((2 * j + 1) as f64 * std::f64::consts::PI / (2.0 * (2 * n + 1) as f64)).sin();
        let exact = 4.0 * ks / ms * s * s;
        assert!(
            ((w - exact) / exact).abs() < 1e-12,
            "mode {}: {w} vs {exact}",
            j + 1
        );
    }
}

#[test]
fn a_mass_or_stiffness_that_is_not_positive_definite_is_an_error() {
    let (mut m, k) = cantilever(3, 1e-6, 0.0);
    m[(1, 1)] = 0.0;
    assert!(generalized_eigen(&m, &k, Par::Seq).is_err());
    let (m, mut k) = cantilever(3, 1e-6, 0.0);
    k[(0, 0)] = -1.0;
    assert!(generalized_eigen(&m, &k, Par::Seq).is_err());
}
