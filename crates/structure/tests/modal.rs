#![allow(clippy::needless_range_loop)]
use faer::Mat;
use plumb_structure::presets::{
    seed_building, seed_damping_matrix, SEED_HEIGHTS, SEED_MASSES, SEED_STIFFNESSES,
};
use plumb_structure::{Damping, ShearBuilding};

const SEED_W: [f64; 5] = [6.3347, 17.7475, 28.2295, 36.4262, 42.5594];

fn fro(a: &Mat<f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s += a[(i, j)] * a[(i, j)];
        }
    }
    s.sqrt()
}

fn bare() -> ShearBuilding {
    ShearBuilding::from_stories(&SEED_MASSES, &SEED_STIFFNESSES, &SEED_HEIGHTS).unwrap()
}

#[test]
fn seed_frequencies_match_notes() {
    let m = seed_building().modal().unwrap();
    for (w, w0) in m.frequencies_rad_s.iter().zip(SEED_W) {
        let rel = (w - w0).abs() / w0;
        println!("w = {w:.6} (NOTES {w0}), rel {rel:.2e}");
        assert!(rel < 1e-4, "{w} vs {w0}");
    }
}

#[test]
fn seed_frequencies_match_nalgebra_oracle() {
    // Independent: M^-1/2 K M^-1/2 with nalgebra's symmetric eigen-solver.
    let b = bare();
    let n = 5;
    let k = b.stiffness();
    let a = nalgebra::DMatrix::from_fn(n, n, |i, j| {
        k[(i, j)] / (SEED_MASSES[i].sqrt() * SEED_MASSES[j].sqrt())
    });
    let mut ev: Vec<f64> = a
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .map(|l| l.sqrt())
        .collect();
    ev.sort_by(f64::total_cmp);
    let w = b.natural_frequencies().unwrap();
    for (x, y) in w.iter().zip(&ev) {
        assert!((x - y).abs() <= 1e-12 * y, "{x} vs {y}");
    }
}

#[test]
fn stiffness_is_the_printed_k() {
    let k = bare().stiffness().clone();
    let printed = [
        [260.0, -113.0, 0.0, 0.0, 0.0],
        [-113.0, 212.0, -99.0, 0.0, 0.0],
        [0.0, -99.0, 188.0, -89.0, 0.0],
        [0.0, 0.0, -89.0, 173.0, -84.0],
        [0.0, 0.0, 0.0, -84.0, 84.0],
    ];
    for i in 0..5 {
        for j in 0..5 {
            assert_eq!(k[(i, j)], printed[i][j] * 1e6);
        }
    }
}

#[test]
fn shapes_mass_normalised_roof_positive_and_orthogonal() {
    let b = seed_building();
    let m = b.modal().unwrap();
    let phi = &m.shapes;
    let ptmp = phi.transpose().to_owned() * b.mass() * phi;
    let ptkp = phi.transpose().to_owned() * b.stiffness() * phi;
    for i in 0..5 {
        assert!(phi[(4, i)] > 0.0);
        for j in 0..5 {
            let id = if i == j { 1.0 } else { 0.0 };
            assert!((ptmp[(i, j)] - id).abs() < 1e-12);
            let kk = if i == j {
                m.frequencies_rad_s[i].powi(2)
            } else {
                0.0
            };
            assert!((ptkp[(i, j)] - kk).abs() < 1e-10 * m.frequencies_rad_s[4].powi(2));
        }
    }
}

#[test]
fn effective_masses_sum_to_total_mass() {
    let b = seed_building();
    let m = b.modal().unwrap();
    let total: f64 = SEED_MASSES.iter().sum();
    let s: f64 = m.effective_mass.iter().sum();
    println!(
        "sum effective = {s}, total = {total}, first mode {:.4}",
        m.effective_mass[0] / total
    );
    assert!((s - total).abs() < 1e-10 * total);
    assert!((b.total_mass() - total).abs() < 1e-9);
    for (g, e) in m.participation.iter().zip(&m.effective_mass) {
        assert!((g * g - e).abs() <= 1e-12 * e.max(1.0));
    }
}

#[test]
fn rayleigh_reproduces_printed_damping() {
    let b = bare()
        .with_damping(&Damping::Rayleigh {
            ratio_i: 0.05,
            mode_i: 1,
            ratio_j: 0.05,
            mode_j: 5,
        })
        .unwrap();
    let c = b.damping().clone();
    let p = seed_damping_matrix();
    let diff = Mat::from_fn(5, 5, |i, j| c[(i, j)] - p[(i, j)]);
    let rel = fro(&diff) / fro(&p);
    println!("Rayleigh vs printed C: relative Frobenius {rel:.3e}");
    assert!(rel < 1e-4, "{rel}");
    let z = b.modal().unwrap().damping_ratios;
    assert!((z[0] - 0.05).abs() < 1e-13 && (z[4] - 0.05).abs() < 1e-13);
    println!("Rayleigh modal ratios {z:?}");
    let zp = seed_building().modal().unwrap().damping_ratios;
    println!("printed-C modal ratios {zp:?}");
    let expect = [0.050, 0.034, 0.039, 0.045, 0.050];
    for (a, e) in zp.iter().zip(expect) {
        assert!((a - e).abs() < 6e-4, "{a} vs {e}");
    }
}

#[test]
fn rayleigh_coefficients_closed_form() {
    let b = bare();
    let w = b.natural_frequencies().unwrap();
    let (a0, a1) = b.rayleigh_coefficients(0.05, 1, 0.05, 5).unwrap();
    // Equal ratios: a1 = 2 z / (wi + wj), a0 = a1 wi wj (Chopra eq. 11.4.9).
    let a1e = 0.1 / (w[0] + w[4]);
    assert!((a1 - a1e).abs() < 1e-15 * a1e.max(1.0));
    assert!((a0 - a1e * w[0] * w[4]).abs() < 1e-12 * a0);
}

#[test]
fn modal_damping_reproduces_ratios() {
    let ratios = vec![0.02, 0.03, 0.05, 0.07, 0.11];
    let b = bare()
        .with_damping(&Damping::Modal(ratios.clone()))
        .unwrap();
    let z = b.modal().unwrap().damping_ratios;
    for (a, e) in z.iter().zip(&ratios) {
        assert!((a - e).abs() < 1e-12, "{a} vs {e}");
    }
    let b = bare().with_damping(&Damping::Modal(vec![0.05])).unwrap();
    let m = b.modal().unwrap();
    let phi = &m.shapes;
    let ptcp = phi.transpose().to_owned() * b.damping() * phi;
    for i in 0..5 {
        assert!((m.damping_ratios[i] - 0.05).abs() < 1e-12);
        for j in 0..5 {
            if i != j {
                // classical: Phi' C Phi diagonal
                assert!(ptcp[(i, j)].abs() < 1e-12 * ptcp[(0, 0)]);
            }
        }
    }
}

#[test]
fn general_matrices_and_uneven_building() {
    // A 3-story building with a non-diagonal (consistent) mass matrix via from_matrices;
    // compare frequencies with nalgebra via Cholesky-free route: eig of M^-1 K.
    let m = Mat::from_fn(3, 3, |i, j| {
        if i == j {
            4.0
        } else if i.abs_diff(j) == 1 {
            1.0
        } else {
            0.0
        }
    });
    let k = plumb_structure::shear_stiffness(&[3.0, 2.0, 1.0]);
    let b = ShearBuilding::from_matrices(m.clone(), k.clone(), &[3.0, 3.0, 3.0]).unwrap();
    let w = b.natural_frequencies().unwrap();
    let mn = nalgebra::DMatrix::from_fn(3, 3, |i, j| m[(i, j)]);
    let kn = nalgebra::DMatrix::from_fn(3, 3, |i, j| k[(i, j)]);
    let ev = (mn.try_inverse().unwrap() * kn).complex_eigenvalues();
    let mut ev: Vec<f64> = ev.iter().map(|c| c.re.sqrt()).collect();
    ev.sort_by(f64::total_cmp);
    for (x, y) in w.iter().zip(&ev) {
        assert!((x - y).abs() < 1e-12 * y, "{x} vs {y}");
    }
    let md = b.modal().unwrap();
    let s: f64 = md.effective_mass.iter().sum();
    assert!((s - b.total_mass()).abs() < 1e-12 * b.total_mass());
}

#[test]
fn random_buildings_against_nalgebra() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for n in [1usize, 2, 7, 20] {
        let m: Vec<f64> = (0..n).map(|_| rng.random_range(1e5..3e5)).collect();
        let k: Vec<f64> = (0..n).map(|_| rng.random_range(5e7..2e8)).collect();
        let h = vec![3.5; n];
        let b = ShearBuilding::from_stories(&m, &k, &h).unwrap();
        let kk = b.stiffness();
        let a = nalgebra::DMatrix::from_fn(n, n, |i, j| kk[(i, j)] / (m[i] * m[j]).sqrt());
        let mut ev: Vec<f64> = a
            .symmetric_eigen()
            .eigenvalues
            .iter()
            .map(|l| l.sqrt())
            .collect();
        ev.sort_by(f64::total_cmp);
        let ratios: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..0.2)).collect();
        let b = b.with_damping(&Damping::Modal(ratios.clone())).unwrap();
        let md = b.modal().unwrap();
        for i in 0..n {
            assert!(
                (md.frequencies_rad_s[i] - ev[i]).abs() < 1e-10 * ev[n - 1],
                "n={n} mode {i}"
            );
            assert!(
                (md.damping_ratios[i] - ratios[i]).abs() < 1e-12,
                "n={n} mode {i}"
            );
            assert!(md.shapes[(n - 1, i)] >= 0.0);
        }
        let s: f64 = md.effective_mass.iter().sum();
        assert!((s - b.total_mass()).abs() < 1e-10 * b.total_mass(), "n={n}");
        if n == 1 {
            let r = b.damping_matrix(&Damping::Rayleigh {
                ratio_i: 0.05,
                mode_i: 1,
                ratio_j: 0.05,
                mode_j: 2,
            });
            assert!(matches!(
                r,
                Err(plumb_structure::StructureError::Mode {
                    mode: 2,
                    nmodes: 1,
                    ..
                })
            ));
        }
    }
}
