//! The structure-preserving Hamiltonian eigensolver (`plumb_riccati::hamiltonian`, symplectic
//! URV and periodic Schur form) against an independent dense QR (nalgebra's Schur form of the
//! full matrix), on random Hamiltonians, constructed spectra with exact imaginary pairs, a
//! near-tangent level of a transfer function where the QR algorithm leaves the axis, zero
//! eigenvalues, and scalings over many decades.

mod common;
use common::*;
use faer::linalg::solvers::DenseSolveCore;
use faer::{c64, Mat};
use plumb_riccati::hamiltonian::{self, HamiltonianEigenvalues};

/// The full Hamiltonian `[A G; Q -A']`.
fn full(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) -> Mat<f64> {
    let n = a.nrows();
    Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)],
        (true, false) => g[(i, j - n)],
        (false, true) => q[(i - n, j)],
        (false, false) => -a[(j - n, i - n)],
    })
}

/// nalgebra's eigenvalues of a real matrix (its own Hessenberg reduction and Schur QR).
fn qr_eigenvalues(h: &Mat<f64>) -> Vec<c64> {
    let m = nalgebra::DMatrix::<f64>::from_fn(h.nrows(), h.ncols(), |i, j| h[(i, j)]);
    m.complex_eigenvalues()
        .iter()
        .map(|z| c64::new(z.re, z.im))
        .collect()
}

/// Largest distance from each reference eigenvalue to its nearest unmatched computed one
/// (greedy matching, each computed eigenvalue used once).
fn match_error(reference: &[c64], computed: &[c64]) -> f64 {
    assert_eq!(reference.len(), computed.len());
    let mut used = vec![false; computed.len()];
    let mut worst = 0.0f64;
    for r in reference {
        let (k, d) = computed
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .map(|(k, c)| (k, (*c - *r).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap();
        used[k] = true;
        worst = worst.max(d);
    }
    worst
}

fn sym(m: Mat<f64>) -> Mat<f64> {
    let t = m.transpose().to_owned();
    (&m + &t) * faer::Scale(0.5)
}

fn random_hamiltonian(seed: u64, n: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let mut r = rng(seed);
    let a = randn(&mut r, n, n);
    let g = sym(randn(&mut r, n, n));
    let q = sym(randn(&mut r, n, n));
    (a, g, q)
}

fn norm1(h: &Mat<f64>) -> f64 {
    (0..h.ncols())
        .map(|j| (0..h.nrows()).map(|i| h[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Random Hamiltonians of orders 2 to 160: every eigenvalue within `2e-12 ||H||_1` of
/// nalgebra's QR (observed at most 2.4e-14 at n = 80: random eigenvalues are well
/// conditioned, and the bound allows the QR's own error as well), and the pairing exact.
#[test]
fn random_hamiltonians_match_the_qr_eigenvalues() {
    for (seed, n) in [
        (1u64, 1usize),
        (2, 2),
        (3, 3),
        (4, 5),
        (5, 10),
        (6, 17),
        (7, 40),
        (8, 80),
    ] {
        let (a, g, q) = random_hamiltonian(seed, n);
        let h = full(&a, &g, &q);
        let e = hamiltonian::eigvals(a.as_ref(), g.as_ref(), q.as_ref()).unwrap();
        assert_eq!(e.half.len(), n);
        for l in &e.half {
            assert!(l.re > 0.0 || (l.re == 0.0 && l.im >= 0.0), "n = {n}: {l:?}");
        }
        let all = e.all();
        let err = match_error(&qr_eigenvalues(&h), &all) / norm1(&h);
        println!("n = {n}: max |lambda - lambda_QR| / ||H||_1 = {err:.2e}");
        assert!(err < 2e-12, "n = {n}: {err:e}");
    }
}

/// A symplectic matrix `S = [L 0; 0 L^-T] [I 0; K I] [I M; 0 I]` (K, M symmetric), with its
/// inverse, for similarities that keep a matrix Hamiltonian.
fn symplectic(seed: u64, n: usize, spread: f64) -> (Mat<f64>, Mat<f64>) {
    let mut r = rng(seed);
    let l = &Mat::<f64>::identity(n, n) + randn(&mut r, n, n) * faer::Scale(spread);
    let k = sym(randn(&mut r, n, n)) * faer::Scale(spread);
    let m = sym(randn(&mut r, n, n)) * faer::Scale(spread);
    let li = l.partial_piv_lu().inverse();
    let eye = Mat::<f64>::identity(n, n);
    let z = Mat::<f64>::zeros(n, n);
    let blk = |a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: &Mat<f64>| {
        Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
            (true, true) => a[(i, j)],
            (true, false) => b[(i, j - n)],
            (false, true) => c[(i - n, j)],
            (false, false) => d[(i - n, j - n)],
        })
    };
    let s1 = blk(&l, &z, &z, &li.transpose().to_owned());
    let s2 = blk(&eye, &z, &k, &eye);
    let s3 = blk(&eye, &m, &z, &eye);
    let s = &s1 * &s2 * &s3;
    let mk = k * faer::Scale(-1.0);
    let mm = m * faer::Scale(-1.0);
    let si = blk(&eye, &mm, &z, &eye)
        * blk(&eye, &z, &mk, &eye)
        * blk(&li, &z, &z, &l.transpose().to_owned());
    (s, si)
}

/// The blocks (A, G, Q) of a Hamiltonian matrix, G and Q symmetrised.
fn split(h: &Mat<f64>) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let n = h.nrows() / 2;
    let a = Mat::from_fn(n, n, |i, j| h[(i, j)]);
    let g = sym(Mat::from_fn(n, n, |i, j| h[(i, n + j)]));
    let q = sym(Mat::from_fn(n, n, |i, j| h[(n + i, j)]));
    (a, g, q)
}

/// A Hamiltonian with a constructed spectrum: imaginary pairs `+-j w_k` (2x2 blocks
/// `[0 g; q 0]` in the plane (k, n+k), g q = -w^2, of either sign characteristic), real pairs
/// `+-s`, and a complex quadruple, moved by a symplectic similarity.
fn constructed(
    seed: u64,
    ws: &[(f64, f64)],
    reals: &[f64],
    quad: Option<(f64, f64)>,
    spread: f64,
) -> (Mat<f64>, Vec<c64>) {
    let n = ws.len() + reals.len() + if quad.is_some() { 2 } else { 0 };
    let mut h0 = Mat::<f64>::zeros(2 * n, 2 * n);
    let mut spec = Vec::new();
    let mut k = 0;
    for &(w, sign) in ws {
        h0[(k, n + k)] = sign;
        h0[(n + k, k)] = -sign * w * w;
        spec.push(c64::new(0.0, w));
        spec.push(c64::new(0.0, -w));
        k += 1;
    }
    for &s in reals {
        h0[(k, k)] = s;
        h0[(n + k, n + k)] = -s;
        spec.push(c64::new(s, 0.0));
        spec.push(c64::new(-s, 0.0));
        k += 1;
    }
    if let Some((re, im)) = quad {
        h0[(k, k)] = re;
        h0[(k, k + 1)] = im;
        h0[(k + 1, k)] = -im;
        h0[(k + 1, k + 1)] = re;
        for r in 0..2 {
            for c in 0..2 {
                h0[(n + k + r, n + k + c)] = -h0[(k + c, k + r)];
            }
        }
        for z in [
            c64::new(re, im),
            c64::new(re, -im),
            c64::new(-re, im),
            c64::new(-re, -im),
        ] {
            spec.push(z);
        }
    }
    let (s, si) = symplectic(seed, n, spread);
    (&s * &h0 * &si, spec)
}

/// Constructed imaginary pairs are computed with real part exactly zero, their frequencies to
/// `1e-12` relative of the known ones (observed 3e-15 to 2e-13), every other eigenvalue within
/// `1e-11 ||H||`; the QR algorithm on the same matrix returns nonzero real parts for them.
#[test]
fn constructed_imaginary_pairs_stay_on_the_axis() {
    let ws = [
        (0.3, 1.0),
        (1.0, -1.0),
        (2.5, 1.0),
        (7.0, -1.0),
        (20.0, 1.0),
    ];
    let (h, spec) = constructed(21, &ws, &[0.5, 3.0], Some((0.2, 4.0)), 0.3);
    let (a, g, q) = split(&h);
    let e = hamiltonian::eigvals(a.as_ref(), g.as_ref(), q.as_ref()).unwrap();
    let w = e.imaginary();
    assert_eq!(w.len(), ws.len(), "{:?}", e.half);
    for (got, (want, _)) in w.iter().zip(ws.iter()) {
        assert!((got / want - 1.0).abs() < 1e-12, "{got} vs {want}");
    }
    let err = match_error(&spec, &e.all()) / norm1(&h);
    println!("constructed: max error / ||H|| = {err:.2e}");
    assert!(err < 1e-11);
    let qr = qr_eigenvalues(&h);
    let off: Vec<f64> = qr
        .iter()
        .filter(|z| ws.iter().any(|(w, _)| (z.im.abs() / w - 1.0).abs() < 1e-8))
        .map(|z| z.re.abs())
        .collect();
    println!("QR real parts of the imaginary pairs: {off:?}");
    assert_eq!(off.len(), 2 * ws.len());
    assert!(off.iter().any(|&r| r > 0.0));
}

/// A near-tangent level of a maximally flat peak: the Butterworth low-pass of order 16 (8
/// second-order sections in series, in random orthogonal state coordinates), `|G(jw)|^2 =
/// 1 / (1 + w^32)`, peak 1 at w = 0. At `gamma = 1 - delta` the level is crossed once, at
/// `w_c = (1/gamma^2 - 1)^(1/32)`, and the flat peak makes the crossing a nearly multiple root
/// (the 16 roots of `s^32 = ...` near it): what the QR algorithm on H meets on the 20-story
/// building's flat closed loop. Down to `delta = 1e-14` the structured solver finds exactly one
/// imaginary pair, where `|G(jw)| = gamma` holds to `1e-13` relative (observed 2e-16 to 5e-15: exact for
/// a nearby level, while the frequency itself is ill-conditioned, 3e-4 off at 1e-14); the QR
/// algorithm's eigenvalues near `j w_c` leave the axis by 4.9e-3 relative there, far outside
/// any axis tolerance a level test could afford.
#[test]
fn near_tangent_level_of_a_flat_peak_stays_on_the_axis() {
    let sections = 8usize;
    let order = 2 * sections;
    let n = order;
    let mut a = Mat::<f64>::zeros(n, n);
    let mut b = Mat::<f64>::zeros(n, 1);
    let mut c = Mat::<f64>::zeros(1, n);
    for k in 0..sections {
        // the section 1 / (s^2 + 2 sin(theta_k) s + 1), theta_k = pi (2k + 1) / (2 order)
        let theta = std::f64::consts::PI * (2 * k + 1) as f64 / (2 * order) as f64;
        let i = 2 * k;
        a[(i, i + 1)] = 1.0;
        a[(i + 1, i)] = -1.0;
        a[(i + 1, i + 1)] = -2.0 * theta.sin();
        if k > 0 {
            a[(i + 1, i - 2)] = 1.0;
        } else {
            b[(i + 1, 0)] = 1.0;
        }
    }
    c[(0, n - 2)] = 1.0;
    let mut r = rng(3);
    let u = randn(&mut r, n, n).qr().compute_Q();
    let a = &u * &a * u.transpose();
    let b = &u * &b;
    let c = &c * u.transpose();
    let mag = |w: f64| 1.0 / (1.0 + w.powi(2 * order as i32)).sqrt();
    let mut qr_off = 0.0f64;
    for delta in [1e-4, 1e-8, 1e-12, 1e-14] {
        let gamma: f64 = 1.0 - delta;
        let wc = (1.0 / (gamma * gamma) - 1.0).powf(1.0 / (2 * order) as f64);
        let g = sym(&b * b.transpose() * faer::Scale(1.0 / (gamma * gamma)));
        let q = sym(c.transpose() * &c * faer::Scale(-1.0));
        let e = hamiltonian::eigvals(a.as_ref(), g.as_ref(), q.as_ref()).unwrap();
        let w = e.imaginary();
        assert_eq!(w.len(), 1, "delta {delta:e}: {:?}", e.half);
        let level = (mag(w[0]) / gamma - 1.0).abs();
        println!(
            "delta {delta:e}: crossing {:.12} (exact {wc:.12}), |G| / gamma - 1 = {level:.1e}",
            w[0]
        );
        assert!(level < 1e-13);
        let qr = qr_eigenvalues(&full(&a, &g, &q));
        qr_off = qr
            .iter()
            .filter(|z| (**z - c64::new(0.0, wc)).norm() < 0.1 * wc)
            .map(|z| z.re.abs() / z.norm())
            .fold(0.0, f64::max);
        println!("delta {delta:e}: QR's largest |Re| / |lambda| near j w_c = {qr_off:.1e}");
    }
    assert!(qr_off > 1e-6, "QR stayed near the axis: {qr_off:e}");
}

/// Zero eigenvalues (A singular, G = Q = 0: the periodic Schur form's triangular factor has a
/// zero on its diagonal, split off by the zero-chasing sweeps) and purely imaginary spectra.
#[test]
fn zero_eigenvalues_and_purely_imaginary_spectra() {
    // A = [0 1 0; 0 0 1; 0 0 -2] (eigenvalues 0, 0, -2), G = Q = 0
    let a = faer::mat![[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -2.0]];
    let z = Mat::<f64>::zeros(3, 3);
    let e = hamiltonian::eigvals(a.as_ref(), z.as_ref(), z.as_ref()).unwrap();
    let mut mags: Vec<f64> = e.half.iter().map(|l| l.norm()).collect();
    mags.sort_by(f64::total_cmp);
    println!("zero: {:?}", e.half);
    assert!(mags[0] < 1e-7 && mags[1] < 1e-7, "{mags:?}");
    assert!((mags[2] - 2.0).abs() < 1e-14);
    // a random symplectic image of a purely imaginary spectrum with one double zero pair
    let (h, spec) = constructed(5, &[(0.0, 1.0), (1.5, 1.0), (4.0, -1.0)], &[], None, 0.2);
    let (a, g, q) = split(&h);
    let e = hamiltonian::eigvals(a.as_ref(), g.as_ref(), q.as_ref()).unwrap();
    let err = match_error(&spec, &e.all()) / norm1(&h);
    println!("imaginary with zero: {:?}, error {err:.1e}", e.half);
    // the zero pair is a Jordan block of size 2: its computed values move by sqrt(eps)
    assert!(err < 1e-7);
    assert!(e.half.iter().filter(|l| l.re == 0.0 && l.im > 1.0).count() == 2);
}

/// Scaling over many decades: a symplectic diagonal similarity `diag(D, D^-1)` with D from
/// 1e-8 to 1e8 and an overall factor 1e+-150 change nothing but the overall factor (the
/// balancing undoes D; the eigenvalues are computed to 1e-12 relative of the unscaled
/// ones, observed 2e-15); the unscaled problem's imaginary pairs stay imaginary.
#[test]
fn scaling_over_many_decades() {
    let ws = [(0.5, 1.0), (2.0, -1.0), (9.0, 1.0)];
    let (h, _) = constructed(8, &ws, &[1.0], Some((0.3, 2.0)), 0.25);
    let (a, g, q) = split(&h);
    let n = a.nrows();
    let base = hamiltonian::eigvals(a.as_ref(), g.as_ref(), q.as_ref()).unwrap();
    let d: Vec<f64> = (0..n)
        .map(|i| 10f64.powf(-8.0 + 16.0 * i as f64 / (n - 1) as f64))
        .collect();
    for factor in [1.0, 1e150, 1e-150] {
        let a2 = Mat::from_fn(n, n, |i, j| factor * a[(i, j)] * d[i] / d[j]);
        let g2 = Mat::from_fn(n, n, |i, j| factor * g[(i, j)] * d[i] * d[j]);
        let q2 = Mat::from_fn(n, n, |i, j| factor * q[(i, j)] / (d[i] * d[j]));
        let e = hamiltonian::eigvals(a2.as_ref(), g2.as_ref(), q2.as_ref()).unwrap();
        let scaled: Vec<c64> = base.all().iter().map(|z| *z * factor).collect();
        let err = match_error(&scaled, &e.all()) / (factor * norm1(&h));
        println!("factor {factor:e}: error {err:.1e}");
        assert!(err < 1e-12, "factor {factor:e}: {err:e}");
        assert_eq!(e.imaginary().len(), ws.len());
    }
}

/// Bad input is a typed error: shapes, non-finite entries, an asymmetric G.
#[test]
fn bad_input_is_a_typed_error() {
    let a = Mat::<f64>::identity(2, 2);
    let g = faer::mat![[1.0, 2.0], [0.0, 1.0]];
    let q = Mat::<f64>::zeros(2, 2);
    assert!(matches!(
        hamiltonian::eigvals(a.as_ref(), g.as_ref(), q.as_ref()),
        Err(plumb_riccati::RiccatiError::Dense(
            plumb_dense::DenseError::NotSymmetric { what: "G", .. }
        ))
    ));
    let q3 = Mat::<f64>::zeros(3, 3);
    assert!(matches!(
        hamiltonian::eigvals(a.as_ref(), q.as_ref(), q3.as_ref()),
        Err(plumb_riccati::RiccatiError::Dense(
            plumb_dense::DenseError::Dimension { .. }
        ))
    ));
    let mut bad = Mat::<f64>::zeros(2, 2);
    bad[(0, 1)] = f64::NAN;
    assert!(matches!(
        hamiltonian::eigvals(bad.as_ref(), q.as_ref(), q.as_ref()),
        Err(plumb_riccati::RiccatiError::Dense(
            plumb_dense::DenseError::NonFinite { .. }
        ))
    ));
    let e: HamiltonianEigenvalues = hamiltonian::eigvals(
        Mat::<f64>::zeros(0, 0).as_ref(),
        Mat::<f64>::zeros(0, 0).as_ref(),
        Mat::<f64>::zeros(0, 0).as_ref(),
    )
    .unwrap();
    assert!(e.half.is_empty());
}
