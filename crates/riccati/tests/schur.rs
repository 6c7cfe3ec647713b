//! Real Schur form: Z orthogonal, Z T Z' = A, T quasi-triangular with standardised 2x2 blocks,
//! eigenvalues against faer's, reordering puts exactly the stable eigenvalues first.

mod common;
use common::*;
use faer::Mat;
use plumb_riccati::schur::{real_schur, reorder_stable_first, RealSchur};

fn check_schur(a: &Mat<f64>, s: &RealSchur, label: &str) {
    let n = a.nrows();
    let i = Mat::<f64>::identity(n, n);
    let orth = fro(&(s.z.transpose() * &s.z - &i)) / (n as f64).sqrt();
    let recon = fro(&(&s.z * &s.t * s.z.transpose() - a)) / fro(a).max(1e-300);
    println!("{label} n={n}: ||Z'Z - I||/sqrt(n) = {orth:.2e}, ||ZTZ' - A||/||A|| = {recon:.2e}");
    assert!(orth < 1e-13, "{label}: orthogonality {orth}");
    assert!(recon < 1e-13, "{label}: reconstruction {recon}");
    // quasi-triangular: zero below the first subdiagonal, no two consecutive subdiagonals
    for j in 0..n {
        for r in j + 2..n {
            assert_eq!(s.t[(r, j)], 0.0, "{label}: T({r},{j})");
        }
    }
    for j in 0..n.saturating_sub(2) {
        assert!(
            s.t[(j + 1, j)] == 0.0 || s.t[(j + 2, j + 1)] == 0.0,
            "{label}: consecutive subdiagonals at {j}"
        );
    }
    // standardised 2x2 blocks: equal diagonal, b c < 0
    for (j, size) in s.blocks() {
        if size == 2 {
            let (a11, a12, a21, a22) = (
                s.t[(j, j)],
                s.t[(j, j + 1)],
                s.t[(j + 1, j)],
                s.t[(j + 1, j + 1)],
            );
            assert_eq!(a11, a22, "{label}: block at {j} not standardised");
            assert!(
                a12 * a21 < 0.0,
                "{label}: block at {j} has real eigenvalues"
            );
        }
    }
}

fn sorted(mut v: Vec<faer::c64>) -> Vec<faer::c64> {
    v.sort_by(|x, y| {
        x.re.partial_cmp(&y.re)
            .unwrap()
            .then(x.im.partial_cmp(&y.im).unwrap())
    });
    v
}

#[test]
fn schur_random_matrices() {
    for (seed, n) in [
        (1u64, 1usize),
        (2, 2),
        (3, 3),
        (4, 7),
        (5, 20),
        (6, 64),
        (7, 150),
    ] {
        let mut r = rng(seed);
        let a = randn(&mut r, n, n);
        let s = real_schur(a.as_ref()).unwrap();
        check_schur(&a, &s, "random");
        // eigenvalues agree with faer's
        let mine = sorted(s.eigenvalues());
        let theirs = sorted(a.eigenvalues().unwrap());
        let scale = fro(&a);
        for (x, y) in mine.iter().zip(theirs.iter()) {
            assert!((x - y).norm() < 1e-10 * scale, "{x} vs {y}");
        }
    }
}

#[test]
fn schur_structured_matrices() {
    // companion-like, triangular, zero, identity, rotation blocks, repeated eigenvalues
    let n = 12;
    let shift = Mat::from_fn(n, n, |i, j| if i == j + 1 { 1.0 } else { 0.0 });
    let jordan = Mat::from_fn(n, n, |i, j| {
        if i == j {
            2.0
        } else if j == i + 1 {
            1.0
        } else {
            0.0
        }
    });
    let rot = Mat::from_fn(n, n, |i, j| {
        let b = i / 2;
        if j / 2 != b {
            0.0
        } else if i == j {
            -0.1 * b as f64
        } else if i < j {
            1.0 + b as f64
        } else {
            -(1.0 + b as f64)
        }
    });
    let mut cyc = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        cyc[((i + 1) % n, i)] = 1.0;
    }
    for (label, a) in [
        ("shift", shift),
        ("jordan", jordan),
        ("rotations", rot),
        ("cyclic", cyc),
        ("zero", Mat::<f64>::zeros(n, n)),
        ("identity", Mat::<f64>::identity(n, n)),
    ] {
        let s = real_schur(a.as_ref()).unwrap();
        check_schur(&a, &s, label);
    }
    // the zero and identity matrices are their own Schur forms: T = 0 and T = I, every
    // eigenvalue 0 and 1
    let zero = real_schur(Mat::<f64>::zeros(n, n).as_ref()).unwrap();
    assert!(fro(&zero.t) == 0.0, "zero: T = {:?}", zero.t);
    assert!(zero
        .eigenvalues()
        .iter()
        .all(|l| l.re == 0.0 && l.im == 0.0));
    let eye = Mat::<f64>::identity(n, n);
    let one = real_schur(eye.as_ref()).unwrap();
    assert!(fro(&(&one.t - &eye)) < 1e-15, "identity: T = {:?}", one.t);
    assert!(one
        .eigenvalues()
        .iter()
        .all(|l| (l.re - 1.0).abs() < 1e-15 && l.im == 0.0));
}

#[test]
fn reordering_puts_exactly_the_stable_eigenvalues_first() {
    for (seed, n) in [(21u64, 5usize), (22, 16), (23, 40), (24, 101)] {
        let mut r = rng(seed);
        let a = randn(&mut r, n, n);
        let mut s = real_schur(a.as_ref()).unwrap();
        let before = s.eigenvalues();
        let nstable = before.iter().filter(|l| l.re < 0.0).count();
        let k = reorder_stable_first(&mut s);
        check_schur(&a, &s, "reordered");
        assert_eq!(k, nstable);
        let after = s.eigenvalues();
        for (i, l) in after.iter().enumerate() {
            assert_eq!(l.re < 0.0, i < k, "eigenvalue {i} = {l} on the wrong side");
        }
        // same spectrum
        let (b, c) = (sorted(before), sorted(after));
        for (x, y) in b.iter().zip(c.iter()) {
            assert!((x - y).norm() < 1e-10 * fro(&a));
        }
        // the leading k columns of Z span an invariant subspace: A Z1 = Z1 T11
        let z1 = s.z.as_ref().submatrix(0, 0, n, k);
        let t11 = s.t.as_ref().submatrix(0, 0, k, k);
        let inv = fro(&(&a * z1 - z1 * t11)) / fro(&a);
        println!("n={n}: {k} stable, invariance residual {inv:.2e}");
        assert!(inv < 1e-13);
    }
}

/// The eigenvalues-only QR (`wantt = wantz = false`, what `eigvals` runs below order 128)
/// against known eigenvalues: `Q D Q'`,
/// Q orthogonal, D block diagonal with real eigenvalues and complex pairs of moduli from
/// 1e-3 to 1e3; and against the full Schur form's and faer's on random matrices.
#[test]
fn eigenvalues_only_qr_matches_known_spectrum_and_schur() {
    use faer::c64;
    use plumb_riccati::schur::{eigvals as eigenvalues, BLOCKED_QR_MIN_ORDER};
    for (seed, n) in [(11u64, 9usize), (12, 40), (13, 121)] {
        assert!(n < BLOCKED_QR_MIN_ORDER);
        let mut r = rng(seed);
        let q = randn(&mut r, n, n).qr().compute_Q();
        let mut d = Mat::<f64>::zeros(n, n);
        let mut known = Vec::new();
        let mut k = 0;
        while k < n {
            let mag = 10f64.powf(-3.0 + 6.0 * k as f64 / n as f64);
            if k + 1 < n && k % 3 != 0 {
                let (re, im) = (-0.3 * mag, mag);
                d[(k, k)] = re;
                d[(k + 1, k + 1)] = re;
                d[(k, k + 1)] = im;
                d[(k + 1, k)] = -im;
                known.push(c64::new(re, im));
                known.push(c64::new(re, -im));
                k += 2;
            } else {
                d[(k, k)] = 0.7 * mag;
                known.push(c64::new(0.7 * mag, 0.0));
                k += 1;
            }
        }
        let a = &q * &d * q.transpose();
        let mine = sorted(eigenvalues(a.as_ref()).unwrap());
        let known = sorted(known);
        assert_eq!(mine.len(), n);
        for (x, y) in mine.iter().zip(known.iter()) {
            // a well-conditioned (normal) spectrum: backward stable to eps ||A||
            assert!((x - y).norm() < 1e-12 * 1e3, "n = {n}: {x} vs {y}");
        }
        let rand = randn(&mut r, n, n);
        let mine = sorted(eigenvalues(rand.as_ref()).unwrap());
        let schur = sorted(real_schur(rand.as_ref()).unwrap().eigenvalues());
        let theirs = sorted(rand.eigenvalues().unwrap());
        let scale = fro(&rand);
        for ((x, y), z) in mine.iter().zip(schur.iter()).zip(theirs.iter()) {
            assert!((x - y).norm() < 1e-10 * scale, "n = {n}: {x} vs Schur {y}");
            assert!((x - z).norm() < 1e-10 * scale, "n = {n}: {x} vs faer {z}");
        }
    }
    assert!(eigenvalues(Mat::<f64>::zeros(0, 0).as_ref())
        .unwrap()
        .is_empty());
    let one = Mat::from_fn(1, 1, |_, _| -2.5);
    assert_eq!(
        eigenvalues(one.as_ref()).unwrap(),
        vec![c64::new(-2.5, 0.0)]
    );
}

/// From [`BLOCKED_QR_MIN_ORDER`] on, `eigvals` runs faer's blocked QR: against nalgebra's
/// eigenvalues (an independent implementation), sequential and on rayon.
///
/// [`BLOCKED_QR_MIN_ORDER`]: plumb_riccati::schur::BLOCKED_QR_MIN_ORDER
#[test]
fn blocked_qr_matches_nalgebra() {
    use faer::c64;
    use plumb_dense::Parallelism;
    use plumb_riccati::schur::{eigvals_with, BLOCKED_QR_MIN_ORDER};
    let n = BLOCKED_QR_MIN_ORDER + 22;
    let a = randn(&mut rng(21), n, n);
    let na = nalgebra::DMatrix::from_fn(n, n, |i, j| a[(i, j)]);
    let theirs: Vec<c64> = na
        .complex_eigenvalues()
        .iter()
        .map(|z| c64::new(z.re, z.im))
        .collect();
    let scale = fro(&a);
    for parallelism in [Parallelism::Sequential, Parallelism::Rayon { threads: 2 }] {
        let mut left = theirs.clone();
        let mine = eigvals_with(a.as_ref(), parallelism).unwrap();
        assert_eq!(mine.len(), n);
        for x in mine {
            // each of ours against the nearest of theirs not yet matched
            let (k, d) = left
                .iter()
                .map(|y| (x - y).norm())
                .enumerate()
                .min_by(|p, q| p.1.total_cmp(&q.1))
                .unwrap();
            assert!(
                d < 1e-10 * scale,
                "{parallelism:?}: {x} is {d:e} from nalgebra's"
            );
            left.swap_remove(k);
        }
    }
}
