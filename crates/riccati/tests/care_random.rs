//! Random stabilisable problems (seeded): residual <= 4e-13 and agreement of the Schur and
//! sign methods (two algorithms) to 2e-12 relative, n = 10, 50, 200.

mod common;
use common::*;
use plumb_riccati::{care_with, CareMethod, CareOptions};

fn run(seed: u64, n: usize) {
    let (a, g, q) = random_care(seed, n);
    let mut sols = Vec::new();
    for method in [CareMethod::Schur, CareMethod::Sign] {
        let opts = CareOptions::default().with_method(method);
        let t = std::time::Instant::now();
        let s = care_with(a.as_ref(), g.as_ref(), q.as_ref(), &opts).unwrap();
        println!(
            "n={n} seed={seed} {method:?}: residual {:.2e}, axis distance {:.2e}, refine steps {}, {:.1} ms",
            s.residual,
            s.axis_distance.unwrap_or(f64::NAN),
            s.refine_steps,
            t.elapsed().as_secs_f64() * 1e3
        );
        // rounding (seen 3.9e-15), 100x that
        assert!(s.residual <= 4e-13, "{method:?} residual {}", s.residual);
        assert!(s.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0));
        sols.push(s.x);
    }
    let d = rel_diff(&sols[0], &sols[1]);
    println!("n={n} seed={seed}: Schur vs sign rel diff {d:.2e}");
    // rounding of two algorithms (seen 2.4e-14), 100x that
    assert!(d <= 2e-12, "methods disagree: {d}");
}

#[test]
fn random_n10() {
    for seed in 0..5 {
        run(100 + seed, 10);
    }
}

#[test]
fn random_n50() {
    run(200, 50);
    run(201, 50);
}

#[test]
fn random_n200() {
    run(300, 200);
}

/// `refine_tol`: Newton refinement runs only while the relative residual is above it. On a
/// random problem whose direct solve is refined by default, a tolerance above the direct
/// solve's residual leaves X unrefined (and its residual that of the direct solve, still
/// within the tolerance); 0 means rounding level, the default.
#[test]
fn refine_tol_gates_newton_refinement() {
    let (a, g, q) = random_care(200, 50);
    let solve = |opts: CareOptions| care_with(a.as_ref(), g.as_ref(), q.as_ref(), &opts).unwrap();
    let refined = solve(CareOptions::default());
    assert!(
        refined.refine_steps >= 1,
        "the default refines this problem"
    );
    let direct = solve(CareOptions::default().with_refine_tol(1e-6));
    println!(
        "refined: {} steps, residual {:.2e}; gated at 1e-6: {} steps, residual {:.2e}",
        refined.refine_steps, refined.residual, direct.refine_steps, direct.residual
    );
    assert_eq!(direct.refine_steps, 0);
    assert!(direct.residual <= 1e-6);
    assert!(
        direct.residual > refined.residual,
        "refinement lowers the residual"
    );
    assert!(rel_diff(&direct.x, &refined.x) <= 1e-9);
    let zero = solve(CareOptions::default().with_refine_tol(0.0));
    assert_eq!(zero.refine_steps, refined.refine_steps);
    assert_eq!(zero.x, refined.x);
}
