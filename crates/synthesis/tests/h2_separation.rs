//! `h2syn` with D22 != 0 (the paper's LQG baseline: the forces reach the measured
//! accelerations directly) against the separation principle, by the test reference of
//! tests/common/oracle.rs (nalgebra only): the closed loop of h2syn's controller, built
//! separately with D22, has the H2 norm (a Lyapunov equation by a Kronecker product) that the
//! two Riccati solutions predict, `tr(B1'X2 B1) + tr(R1 F2 Y2 F2')` (ZDG Thm 14.7), with X2
//! and Y2 solved by the reference from the Hamiltonians' eigenvectors; and any change of the
//! controller raises that norm.

mod common;

use common::oracle::{self, Sys};
use common::paper::{design_plant, NCON, NMEAS};
use common::random::{random_plant, Variant};
use plumb_lti::StateSpace;
use plumb_synthesis::h2syn;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// What the reference says about h2syn's controller on `p`: the Lyapunov norm of the closed
/// loop, the separation formula, the Lyapunov residual, the largest relative difference of
/// h2syn's `h2_norm` and `h2_norm_formula` from the Lyapunov norm, and the relative
/// differences of h2syn's X2 and Y2 from the reference's.
struct H2Check {
    lyapunov: f64,
    formula: f64,
    residual: f64,
    reported_diff: f64,
    x2_diff: f64,
    y2_diff: f64,
}

fn rel_diff(a: &faer::Mat<f64>, b: &oracle::M) -> f64 {
    let d = oracle::M::from_fn(b.nrows(), b.ncols(), |i, j| a[(i, j)] - b[(i, j)]);
    d.norm() / b.norm()
}

fn check(what: &str, p: &StateSpace, nmeas: usize, ncon: usize) -> H2Check {
    let sol = h2syn(p, nmeas, ncon).unwrap_or_else(|e| panic!("{what}: {e}"));
    let cl = oracle::closed_loop(p, &sol.controller, nmeas, ncon);
    assert!(
        oracle::max_real_pole(&cl.a) < 0.0,
        "{what}: closed loop unstable (nalgebra's eigenvalues)"
    );
    // a strictly proper controller: the closed loop has no feedthrough (D11 = 0)
    assert!(
        cl.d.iter().all(|v| *v == 0.0),
        "{what}: closed-loop D {}",
        cl.d
    );
    let (lyapunov, residual) = oracle::h2_lyapunov(&cl).unwrap();
    let (formula, x2, y2) = oracle::h2_separation(&oracle::blocks(p, nmeas, ncon));
    let reported_diff = [sol.h2_norm, sol.h2_norm_formula]
        .iter()
        .map(|v| (v / lyapunov - 1.0).abs())
        .fold(0.0, f64::max);
    H2Check {
        lyapunov,
        formula,
        residual,
        reported_diff,
        x2_diff: rel_diff(&sol.x2, &x2.x),
        y2_diff: rel_diff(&sol.y2, &y2.x),
    }
}

/// The closed loop's H2 norm with the controller's output matrix scaled by `1 + eps`
/// (infinite when that loop is unstable).
fn perturbed_norm(p: &StateSpace, nmeas: usize, ncon: usize, eps: f64) -> f64 {
    let k = h2syn(p, nmeas, ncon).unwrap().controller;
    let c = faer::Mat::from_fn(k.c.nrows(), k.c.ncols(), |i, j| k.c[(i, j)] * (1.0 + eps));
    let k = StateSpace::new(k.a.clone(), k.b.clone(), c, k.d.clone()).unwrap();
    let cl: Sys = oracle::closed_loop(p, &k, nmeas, ncon);
    if oracle::max_real_pole(&cl.a) >= 0.0 {
        return f64::INFINITY;
    }
    oracle::h2_lyapunov(&cl).unwrap().0
}

/// The paper's lqg design (the hinf plant: D22 = the forces' direct feed into the measured
/// accelerations) and the synchronised plant.
#[test]
fn seed_lqg_meets_the_separation_principle() {
    for (name, sync) in [
        ("lqg (hinf plant)", false),
        ("lqg on the hinf-sync plant", true),
    ] {
        let p = design_plant(sync, false);
        let d22 = oracle::blocks(&p, NMEAS, NCON).d22;
        assert!(d22.norm() > 1.0, "{name}: D22 = {d22}");
        let c = check(name, &p, NMEAS, NCON);
        let rel = c.lyapunov / c.formula - 1.0;
        println!(
            "{name}: closed-loop H2 norm {:.12} (Lyapunov, residual {:.1e}), separation formula {:.12} ({rel:+.1e}); h2syn's X2, Y2 against the reference's: {:.1e}, {:.1e}",
            c.lyapunov, c.residual, c.formula, c.x2_diff, c.y2_diff
        );
        // seen: 1.1e-11 (a Kronecker system of order 400), 100x that
        assert!(rel.abs() < 1e-9, "{name}: {rel:e}");
        assert!(
            c.reported_diff < 1e-9,
            "{name}: h2syn's norms {:e}",
            c.reported_diff
        );
        // seen: 8e-15, 100x that
        assert!(
            c.residual < 1e-12,
            "{name}: Lyapunov residual {:e}",
            c.residual
        );
        // seen: 1.1e-14, 100x that
        assert!(c.x2_diff < 1e-12 && c.y2_diff < 1e-12, "{name}");
        // optimal: changing the controller's gain by 1 % either way raises the norm
        for eps in [-0.01, 0.01] {
            let other = perturbed_norm(&p, NMEAS, NCON, eps);
            assert!(other > c.lyapunov * (1.0 + 1e-9), "{name}: {eps}: {other}");
        }
    }
}

/// Random plants with D22 != 0, with and without cross terms.
#[test]
fn random_plants_with_d22_meet_the_separation_principle() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261214);
    let (mut worst, mut worst_reported, mut worst_xy): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let mut count = 0;
    for cross in [false, true] {
        let v = Variant {
            d11: false,
            d22: true,
            cross,
        };
        for trial in 0..8 {
            let (p, ny, nu) = random_plant(&mut rng, v);
            let what = format!("cross {cross} trial {trial}");
            let c = check(&what, &p, ny, nu);
            let rel = c.lyapunov / c.formula - 1.0;
            worst = worst.max(rel.abs());
            worst_reported = worst_reported.max(c.reported_diff);
            worst_xy = worst_xy.max(c.x2_diff).max(c.y2_diff);
            // the Kronecker Lyapunov solve of loops whose poles spread over four decades:
            // seen 4.6e-9, 40x that
            assert!(
                rel.abs() < 2e-7 && c.reported_diff < 2e-7,
                "{what}: {} vs {} ({rel:e}), h2syn's norms {:e}",
                c.lyapunov,
                c.formula,
                c.reported_diff
            );
            // seen 5.5e-11, 100x that
            assert!(
                c.x2_diff < 5e-9 && c.y2_diff < 5e-9,
                "{what}: {:e} {:e}",
                c.x2_diff,
                c.y2_diff
            );
            for eps in [-0.01, 0.01] {
                let other = perturbed_norm(&p, ny, nu, eps);
                assert!(other > c.lyapunov, "{what}: {eps}: {other}");
            }
            count += 1;
        }
    }
    println!(
        "{count} random plants with D22: worst |Lyapunov / formula - 1| = {worst:.1e}, h2syn's norms against the Lyapunov norm {worst_reported:.1e}, X2 and Y2 {worst_xy:.1e}"
    );
}
