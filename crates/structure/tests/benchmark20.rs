//! The ASCE 20-story benchmark frame (Ohtori, Christenson, Spencer & Dyke 2004) from
//! `configs/benchmark20/frame.json`: its size, frequencies and damping against the benchmark's
//! published values.

use plumb_structure::frame_data::FrameData;
use plumb_structure::presets::{benchmark20_building, benchmark20_frame};

#[test]
fn benchmark_frame_has_291_dofs_and_its_published_frequencies() {
    let data = benchmark20_frame();
    assert_eq!(data.nodes.len(), 138);
    assert_eq!(data.elements.len(), 242);
    let b = benchmark20_building().unwrap();
    // 414 DOFs - 18 fixed - 105 slaves (Ohtori et al. 2004; Bld_NLBM.m)
    assert_eq!(b.ndof(), 291);
    assert_eq!(b.nfloors(), 20);
    let modal = b.modal().unwrap();
    let f = modal.frequencies_hz();
    // the paper's first three natural frequencies, 0.261, 0.753 and 1.30 Hz, as the
    // benchmark's definition files print them (to 4 digits), checked to 1e-4 relative; the
    // model gives 0.2613039, 0.7526463, 1.2989878
    for (fi, target) in f.iter().zip([0.2613, 0.7527, 1.2990]) {
        assert!((fi - target).abs() <= 1e-4 * target, "{fi} vs {target}");
    }
    // Rayleigh 2 % in modes 1 and 5 (the benchmark's Damp_type 3, nCutOff 5)
    for mode in [0, 4] {
        assert!((modal.damping_ratios[mode] - 0.02).abs() < 1e-12);
    }
    // between them below 2 %, above them rising (zeta = a0 / 2w + a1 w / 2)
    assert!(modal.damping_ratios[1..4].iter().all(|&z| z < 0.02));
    assert!(modal.damping_ratios[5] > 0.02);
    // the masses: seismic mass r' M r is the one-frame total of levels B1 and 3..22 (the
    // ground level's ux is fixed), 5,549,970 kg; the effective masses sum to it
    let m_seismic = b.seismic_mass();
    let one_frame: f64 = [265610.0, 281660.0, 291880.0].iter().sum::<f64>() + 18.0 * 275820.0;
    assert!(
        (m_seismic - one_frame).abs() < 1e-9 * one_frame,
        "{m_seismic}"
    );
    let total: f64 = modal.effective_mass.iter().sum();
    // to the completeness of the M-orthonormal modal basis (rounding: 6e-16)
    assert!((total - m_seismic).abs() < 1e-12 * m_seismic);
    // the base shear uses the whole building's floor masses (EvalNLBM.m's mi, two frames)
    assert_eq!(b.base_shear_masses()[0], 563320.0);
    assert_eq!(b.base_shear_masses()[19], 583760.0);
}

#[test]
fn frame_data_errors_name_the_field() {
    let mut d = benchmark20_frame();
    d.elements[5].section = "99".into();
    let e = d.building().unwrap_err().to_string();
    assert!(
        e.contains("elements[5] (id 6).section") && e.contains("99"),
        "{e}"
    );
    let mut d = benchmark20_frame();
    d.rigid_floors[0].slaves.push(1000);
    let e = d.building().unwrap_err().to_string();
    assert!(
        e.contains("rigid_floors[0].slaves") && e.contains("1000"),
        "{e}"
    );
    let err = FrameData::from_json_str("{\"nodes\": [], \"sectionz\": {}}", "x.json").unwrap_err();
    let e = err.to_string();
    assert!(e.contains("x.json") && e.contains("sectionz"), "{e}");
}

/// The benchmark frame's modes (M lumped, rotational masses 1.6e-8 of the floors', w_n^2 /
/// w_1^2 = 1.3e11) against nalgebra's symmetric eigensolver on both reduced forms (the K-form
/// below `sqrt(w_1^2 w_n^2)`, the M-form above, each where its error bound is the smaller),
/// with scale-free residuals and the M-orthonormality of the basis.
#[test]
fn benchmark_modes_match_an_independent_two_form_solution() {
    let b = benchmark20_building().unwrap();
    let (w2, phi) =
        plumb_dense::generalized_eigen(b.mass(), b.stiffness(), plumb_dense::Par::Seq).unwrap();
    let c = check_modes(b.mass(), b.stiffness(), &w2, &phi);
    // the oracle's own bound at the split: eps sqrt(w_n^2 / w_1^2) = 8e-11
    assert!(c[0] < 1e-10, "eigenvalues differ by {:e}", c[0]);
    assert!(
        c[1] < 1e-13,
        "||K v - w^2 M v|| / (||K|| ||v||) = {:e}",
        c[1]
    );
    assert!(c[3] < 1e-12, "||Phi' M Phi - I||_max = {:e}", c[3]);
    println!("benchmark modes: eigenvalues within {:.2e} of the oracle; residuals {:.2e} (K-scaled), {:.2e} (w^2 M-scaled); Phi' M Phi - I {:.2e}", c[0], c[1], c[2], c[3]);
}

/// The largest relative difference of `w2` from the oracle's, the largest residuals
/// `||K v - w^2 M v||` over `||K|| ||v||` and over `w^2 ||M|| ||v||`, and `max |Phi' M Phi - I|`.
#[allow(clippy::needless_range_loop)] // index loops over modes read as the formulas
fn check_modes(
    m: &faer::Mat<f64>,
    k: &faer::Mat<f64>,
    w2: &[f64],
    phi: &faer::Mat<f64>,
) -> [f64; 4] {
    use nalgebra::{DMatrix, SymmetricEigen};
    let n = m.nrows();
    let na = |a: &faer::Mat<f64>| DMatrix::from_fn(n, n, |i, j| a[(i, j)]);
    let (mn, kn, p) = (na(m), na(k), na(phi));
    // the oracle's eigenvalues of L^-1 A L^-T (B = L L'), ascending
    let reduced_eigenvalues = |bm: &DMatrix<f64>, am: &DMatrix<f64>| {
        let l = bm.clone().cholesky().unwrap().l();
        let x = l.solve_lower_triangular(am).unwrap();
        let y = l.solve_lower_triangular(&x.transpose()).unwrap();
        let mut e: Vec<f64> = SymmetricEigen::new(0.5 * (&y + y.transpose()))
            .eigenvalues
            .iter()
            .copied()
            .collect();
        e.sort_by(f64::total_cmp);
        e
    };
    let lam = reduced_eigenvalues(&mn, &kn);
    let mu = reduced_eigenvalues(&kn, &mn);
    let split = (lam[n - 1] / mu[n - 1]).sqrt();
    let mut worst = 0.0f64;
    for i in 0..n {
        let from_k = 1.0 / mu[n - 1 - i];
        let oracle = if from_k < split { from_k } else { lam[i] };
        worst = worst.max(((w2[i] - oracle) / oracle).abs());
    }
    let (mp, kp) = (&mn * &p, &kn * &p);
    let (mut res_k, mut res_m) = (0.0f64, 0.0f64);
    for i in 0..n {
        let r = kp.column(i) - mp.column(i) * w2[i];
        let v = p.column(i).norm();
        res_k = res_k.max(r.norm() / (kn.norm() * v));
        res_m = res_m.max(r.norm() / (w2[i] * mn.norm() * v));
    }
    let orth = (p.transpose() * &mp - DMatrix::<f64>::identity(n, n)).amax();
    [worst, res_k, res_m, orth]
}

/// The benchmark frame's M-reduced stiffness `L^-1 K L^-T` (M = L L', order 291, spectrum over
/// 11 decades from the light rotational masses): the symmetric eigensolver that
/// `ModeSolver::MassReduced` and every other `self_adjoint_eigen` caller uses must be backward
/// stable on it (scale-free residuals and orthogonality at rounding) and its eigenvalues must
/// match nalgebra's symmetric QR to rounding of `||A||`.
#[test]
fn mass_reduced_frame_stiffness_eigenpairs_are_backward_stable() {
    use nalgebra::{DMatrix, SymmetricEigen};
    let b = benchmark20_building().unwrap();
    let n = b.ndof();
    let na = |a: &faer::Mat<f64>| DMatrix::from_fn(n, n, |i, j| a[(i, j)]);
    let l = na(b.mass()).cholesky().unwrap().l();
    let x = l.solve_lower_triangular(&na(b.stiffness())).unwrap();
    let y = l.solve_lower_triangular(&x.transpose()).unwrap();
    let a = 0.5 * (&y + y.transpose());
    let af = faer::Mat::from_fn(n, n, |i, j| a[(i, j)]);
    let (lam, u) = plumb_dense::self_adjoint_eigen(&af, plumb_dense::Par::Seq).unwrap();
    let only = plumb_dense::self_adjoint_eigenvalues(&af, plumb_dense::Par::Seq).unwrap();
    let mut oracle: Vec<f64> = SymmetricEigen::new(a.clone())
        .eigenvalues
        .iter()
        .copied()
        .collect();
    oracle.sort_by(f64::total_cmp);
    let norm = oracle[n - 1].abs().max(oracle[0].abs());
    let un = na(&u);
    let au = &a * &un;
    let residual = (0..n)
        .map(|j| (au.column(j) - un.column(j) * lam[j]).norm() / (norm * un.column(j).norm()))
        .fold(0.0, f64::max);
    let orth = (un.transpose() * &un - DMatrix::<f64>::identity(n, n)).amax();
    let diff = |l: &[f64]| {
        l.iter()
            .zip(&oracle)
            .map(|(p, q)| (p - q).abs() / norm)
            .fold(0.0, f64::max)
    };
    let (eig, eig_only) = (diff(&lam), diff(&only));
    println!(
        "frame M-reduced stiffness (n = {n}): residual {residual:.2e}, |U'U - I| {orth:.2e}, eigenvalues {eig:.2e} (values only {eig_only:.2e}) of ||A||"
    );
    // 2 n eps (faer's divide and conquer gave a residual of 9e-4 and eigenvalues 1e-5 off)
    let tol = 2.0 * n as f64 * f64::EPSILON;
    assert!(residual < tol, "residual {residual:e}");
    assert!(orth < tol, "|U'U - I| {orth:e}");
    assert!(
        eig < tol && eig_only < tol,
        "eigenvalues {eig:e}, {eig_only:e}"
    );
}
