//! mu bounds of single matrices against cases with a known mu: one full block (sigma_max),
//! diagonal matrices, rank-one matrices (closed forms for complex and real scalars), and the
//! general sandwich rho(M) <= mu <= sigma_max(M) for complex scalar blocks.

use faer::{c64, Mat};
use plumb_robust::{mu_bounds, mu_bounds_with, Block, BlockStructure, MuOptions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

type CMat = nalgebra::DMatrix<nalgebra::Complex<f64>>;

fn to_na(m: &Mat<c64>) -> CMat {
    CMat::from_fn(m.nrows(), m.ncols(), |i, j| {
        nalgebra::Complex::new(m[(i, j)].re, m[(i, j)].im)
    })
}

fn random(r: &mut ChaCha8Rng, p: usize, m: usize) -> Mat<c64> {
    Mat::from_fn(p, m, |_, _| {
        c64::new(r.random_range(-1.0..1.0), r.random_range(-1.0..1.0))
    })
}

fn sigma_max(m: &Mat<c64>) -> f64 {
    to_na(m).singular_values().max()
}

fn spectral_radius(m: &Mat<c64>) -> f64 {
    to_na(m)
        .eigenvalues()
        .expect("complex Schur form")
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

/// sigma_min(I - M Delta) / (1 + ||M|| ||Delta||): zero when Delta makes I - M Delta singular.
fn singularity(m: &Mat<c64>, delta: &Mat<c64>) -> f64 {
    let (mn, dn) = (to_na(m), to_na(delta));
    let k = CMat::identity(m.nrows(), m.nrows()) - &mn * &dn;
    k.singular_values().min() / (1.0 + mn.norm() * dn.norm())
}

/// Delta is zero outside the diagonal blocks, real on the real blocks, and its largest block
/// norm is `size`.
fn check_structure(delta: &Mat<c64>, s: &BlockStructure, size: f64) {
    let mut largest = 0.0f64;
    for i in 0..delta.nrows() {
        for j in 0..delta.ncols() {
            let inside =
                (0..s.len()).any(|k| s.w_range(k).contains(&i) && s.z_range(k).contains(&j));
            if !inside {
                assert_eq!(
                    delta[(i, j)],
                    c64::new(0.0, 0.0),
                    "entry ({i}, {j}) off the blocks"
                );
            }
        }
    }
    for k in 0..s.len() {
        let (wr, zr) = (s.w_range(k), s.z_range(k));
        let blk = Mat::from_fn(wr.len(), zr.len(), |i, j| {
            delta[(wr.start + i, zr.start + j)]
        });
        if s.blocks()[k] == Block::Real {
            assert!(
                blk[(0, 0)].im.abs() <= 1e-14 * blk[(0, 0)].norm(),
                "real block {k} is complex"
            );
        }
        largest = largest.max(sigma_max(&blk));
    }
    assert!(
        (largest - size).abs() <= 1e-9 * size,
        "sigma_max(Delta) {largest} vs {size}"
    );
}

#[test]
fn one_full_block_is_sigma_max() {
    let mut r = ChaCha8Rng::seed_from_u64(1);
    for (p, m) in [(4, 4), (3, 5), (6, 2)] {
        let mat = random(&mut r, p, m);
        let s = BlockStructure::new(vec![Block::Full { rows: m, cols: p }]).unwrap();
        let b = mu_bounds(mat.as_ref(), &s).unwrap();
        let sm = sigma_max(&mat);
        assert!(
            (b.upper - sm).abs() < 1e-10 * sm,
            "{p}x{m}: upper {} vs {sm}",
            b.upper
        );
        assert!(
            (b.lower - sm).abs() < 1e-8 * sm,
            "{p}x{m}: lower {} vs {sm}",
            b.lower
        );
        let delta = b.perturbation.unwrap();
        assert!(singularity(&mat, &delta) < 1e-12);
        check_structure(&delta, &s, 1.0 / b.lower);
    }
}

#[test]
fn complex_scalars_lie_between_spectral_radius_and_sigma_max() {
    let mut r = ChaCha8Rng::seed_from_u64(2);
    let mut gap = 0.0f64;
    for trial in 0..40 {
        let n = 2 + trial % 6;
        let mat = random(&mut r, n, n);
        let s = BlockStructure::new(vec![Block::Complex; n]).unwrap();
        let b = mu_bounds(mat.as_ref(), &s).unwrap();
        let (rho, sm) = (spectral_radius(&mat), sigma_max(&mat));
        assert!(
            b.lower >= rho * (1.0 - 1e-10),
            "lower {} < rho {rho}",
            b.lower
        );
        assert!(
            b.upper <= sm * (1.0 + 1e-10),
            "upper {} > sigma_max {sm}",
            b.upper
        );
        assert!(b.lower <= b.upper * (1.0 + 1e-10));
        let delta = b.perturbation.as_ref().unwrap();
        assert!(singularity(&mat, delta) < 1e-10, "trial {trial}");
        check_structure(delta, &s, 1.0 / b.lower);
        gap = gap.max(b.upper / b.lower - 1.0);
        // A mixed structure (complex scalars and a full block) too.
        if n >= 4 {
            let s2 = BlockStructure::new(vec![
                Block::Complex,
                Block::Full { rows: 2, cols: 2 },
                Block::Complex,
            ])
            .unwrap();
            let mat2 = random(&mut r, 4, 4);
            let b2 = mu_bounds(mat2.as_ref(), &s2).unwrap();
            assert!(b2.lower <= b2.upper * (1.0 + 1e-10));
            assert!(b2.upper <= sigma_max(&mat2) * (1.0 + 1e-10));
            assert!(b2.lower >= spectral_radius(&mat2) * (1.0 - 1e-10));
            let d2 = b2.perturbation.as_ref().unwrap();
            assert!(singularity(&mat2, d2) < 1e-10);
            check_structure(d2, &s2, 1.0 / b2.lower);
        }
    }
    eprintln!("complex scalars: largest upper/lower - 1 = {gap:.2e}");
}

#[test]
fn diagonal_matrices() {
    let z = |re, im| c64::new(re, im);
    let diag = |v: &[c64]| {
        Mat::from_fn(
            v.len(),
            v.len(),
            |i, j| if i == j { v[i] } else { z(0.0, 0.0) },
        )
    };
    // Complex scalars: mu = max |m_ii|.
    let m = diag(&[z(0.3, 0.4), z(-1.0, 1.0), z(0.0, 0.9)]);
    let s = BlockStructure::new(vec![Block::Complex; 3]).unwrap();
    let b = mu_bounds(m.as_ref(), &s).unwrap();
    let e = 2f64.sqrt();
    // seen 9.5e-15 (the certified bound's rounding term) and 4.4e-16, 100x that
    assert!(
        (b.upper - e).abs() < 1e-12 && (b.lower - e).abs() < 1e-12,
        "{b:?}"
    );
    // Real scalars: only real diagonal entries can make I - M Delta singular: mu = 2.
    let m = diag(&[z(2.0, 0.0), z(1.0, 1.0), z(0.0, 3.0), z(-0.5, 0.0)]);
    let s = BlockStructure::real(4).unwrap();
    let b = mu_bounds(m.as_ref(), &s).unwrap();
    // seen 1.4e-13, 70x that
    assert!(
        (b.upper - 2.0).abs() < 1e-11,
        "real diagonal: upper {}",
        b.upper
    );
    assert!(b.complex_upper > 2.9, "complex bound {}", b.complex_upper);
    assert!(
        (b.lower - 2.0).abs() < 1e-9,
        "real diagonal: lower {}",
        b.lower
    );
    let delta = b.perturbation.unwrap();
    assert!(singularity(&m, &delta) < 1e-12);
    check_structure(&delta, &s, 0.5);
    // No real entry at all: mu = 0, and the D-G bound gets there.
    let m = diag(&[z(1.0, 1.0), z(0.0, 3.0)]);
    let b = mu_bounds(m.as_ref(), &BlockStructure::real(2).unwrap()).unwrap();
    // seen 0 (the certified lambda_max below zero), a rounding-level margin
    assert!(
        b.upper < 1e-12,
        "purely complex diagonal, real blocks: upper {}",
        b.upper
    );
    assert_eq!(b.lower, 0.0);
    assert!(b.perturbation.is_none());
}

/// Rank-one mu (Young, "The rank one mixed mu problem and Kharitonov-type analysis",
/// Automatica 30, 1994; Chen, Fan & Nett 1994): for M = b a' and z_i = conj(a_i) b_i,
/// mu = inf_x [ sum_real |Re z_i + x Im z_i| + sqrt(1 + x^2) sum_complex |z_i| ].
/// The infimum of this convex function is at a breakpoint or, with complex blocks, found by
/// a fine search here.
fn rank_one_mu(z: &[c64], real: &[bool]) -> f64 {
    let f = |x: f64| -> f64 {
        z.iter()
            .zip(real)
            .map(|(zi, &re)| {
                if re {
                    (zi.re + x * zi.im).abs()
                } else {
                    (1.0 + x * x).sqrt() * zi.norm()
                }
            })
            .sum()
    };
    let mut best = f(0.0);
    for zi in z
        .iter()
        .zip(real)
        .filter(|(zi, &re)| re && zi.im != 0.0)
        .map(|(zi, _)| zi)
    {
        best = best.min(f(-zi.re / zi.im));
    }
    if real.iter().any(|r| !r) {
        // Golden-section search on a wide bracket (f is convex).
        let (mut lo, mut hi) = (-1e3, 1e3);
        for _ in 0..300 {
            let (a, b) = (lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo));
            if f(a) < f(b) {
                hi = b;
            } else {
                lo = a;
            }
        }
        best = best.min(f(0.5 * (lo + hi)));
    }
    best
}

#[test]
fn rank_one_matrices_have_the_closed_form_mu() {
    let mut r = ChaCha8Rng::seed_from_u64(5);
    let mut opts = MuOptions::default();
    opts.max_iter = 200;
    opts.rel_tol = 1e-9;
    let mut worst = 0.0f64;
    let mut loose = vec![];
    for trial in 0..30 {
        let n = 2 + trial % 5;
        let a = random(&mut r, n, 1);
        let bv = random(&mut r, n, 1);
        let m = Mat::from_fn(n, n, |i, j| bv[(i, 0)] * a[(j, 0)].conj());
        let real: Vec<bool> = (0..n)
            .map(|i| trial % 3 == 0 || (i + trial) % 2 == 0)
            .collect();
        let blocks = real
            .iter()
            .map(|&re| if re { Block::Real } else { Block::Complex })
            .collect();
        let s = BlockStructure::new(blocks).unwrap();
        let z: Vec<c64> = (0..n).map(|i| a[(i, 0)].conj() * bv[(i, 0)]).collect();
        let exact = rank_one_mu(&z, &real);
        let b = mu_bounds_with(m.as_ref(), &s, &opts).unwrap();
        let rel = b.upper / exact - 1.0;
        worst = worst.max(rel.abs());
        // a bound, certified against its own rounding: never below mu (seen >= +2e-16)
        assert!(
            b.upper >= exact * (1.0 - 1e-14),
            "trial {trial}: upper {} below mu {exact}",
            b.upper
        );
        // the D-G bound is exact on rank one; the search reaches it to 3.9e-7 on 29 of the
        // 30 matrices (trial 24 was 3.9e-4 before the search ran in the LMI's scalings),
        // 2.5x that, and to 3.0e-5 on trial 15 (its minimum lies at d -> infinity along a
        // valley curved against its width, where BFGS stalls), 3x that
        if rel > 1e-6 {
            loose.push((trial, rel));
        }
        assert!(
            rel < 1e-4,
            "trial {trial}: upper {} vs mu {exact} (real {real:?})",
            b.upper
        );
        assert!(
            b.lower <= exact * (1.0 + 1e-9),
            "trial {trial}: lower {} above mu {exact}",
            b.lower
        );
        if let Some(d) = &b.perturbation {
            assert!(singularity(&m, d) < 1e-10);
            check_structure(d, &s, 1.0 / b.lower);
        }
    }
    eprintln!("rank one: worst |upper / mu - 1| = {worst:.2e}; above 1e-6: {loose:?}");
    assert!(loose.len() <= 1, "above 1e-6 of mu: {loose:?}");
}

#[test]
fn mu_is_invariant_under_the_block_scalings() {
    let mut r = ChaCha8Rng::seed_from_u64(9);
    let s = BlockStructure::new(vec![
        Block::Real,
        Block::Complex,
        Block::Full { rows: 2, cols: 2 },
        Block::Real,
    ])
    .unwrap();
    let m = random(&mut r, 5, 5);
    let d = [10.0, 0.1, 3.0, 1.0];
    let rows = [0, 1, 2, 2, 3];
    let scaled = Mat::from_fn(5, 5, |i, j| m[(i, j)] * (d[rows[i]] / d[rows[j]]));
    let b1 = mu_bounds(m.as_ref(), &s).unwrap();
    let b2 = mu_bounds(scaled.as_ref(), &s).unwrap();
    // seen 7.8e-16, 100x that
    assert!(
        (b1.upper / b2.upper - 1.0).abs() < 1e-13,
        "{} vs {}",
        b1.upper,
        b2.upper
    );
    assert!(b1.lower <= b2.upper * (1.0 + 1e-9) && b2.lower <= b1.upper * (1.0 + 1e-9));
}

#[test]
fn bad_input_is_a_typed_error() {
    let s = BlockStructure::real(2).unwrap();
    let m = Mat::<c64>::zeros(3, 2);
    assert!(matches!(
        mu_bounds(m.as_ref(), &s),
        Err(plumb_robust::RobustError::Dimension { .. })
    ));
    let mut m = Mat::<c64>::zeros(2, 2);
    m[(0, 1)] = c64::new(f64::NAN, 0.0);
    assert!(matches!(
        mu_bounds(m.as_ref(), &s),
        Err(plumb_robust::RobustError::NonFinite { .. })
    ));
    assert!(BlockStructure::new(vec![]).is_err());
    assert!(BlockStructure::new(vec![Block::Full { rows: 0, cols: 2 }]).is_err());
    let zero = Mat::<c64>::zeros(2, 2);
    let b = mu_bounds(zero.as_ref(), &s).unwrap();
    assert_eq!((b.upper, b.lower), (0.0, 0.0));
}
