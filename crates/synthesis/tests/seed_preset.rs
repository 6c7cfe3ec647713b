//! The seed preset of docs/SEED.md, built by hand.

mod common;

use common::paper::{design_plant, DESIGNS};
use common::seed::{drift_operator, seed_plant};
use faer::Mat;
use plumb_lti::StateSpace;
use plumb_synthesis::{
    add_unmodelled_input, h2syn, hinfsyn, Conditioning, HinfOptions, HinfSolution, SynthesisError,
};

const NMEAS: usize = 3;
const NCON: usize = 5;

fn bf() -> Mat<f64> {
    Mat::from_fn(10, 1, |i, _| if i < 4 { 1.0 } else { 0.0 })
}

/// Closed loop of a controller on the evaluation plant: ground acceleration -> coupled
/// error (I + T) q (m per m/s^2).
fn coupled_error_loop(k: &StateSpace) -> StateSpace {
    let eval = seed_plant(1.0, false);
    let cl = eval.lft_lower(k, NMEAS, NCON).unwrap();
    // outputs 0..5 = 100 (I + T) q; input 0 = ground acceleration
    let e = cl
        .select_outputs(&[0, 1, 2, 3, 4])
        .unwrap()
        .select_inputs(&[0])
        .unwrap();
    let c = Mat::from_fn(e.c.nrows(), e.c.ncols(), |i, j| e.c[(i, j)] / 100.0);
    let d = Mat::from_fn(e.d.nrows(), e.d.ncols(), |i, j| e.d[(i, j)] / 100.0);
    StateSpace::new(e.a.clone(), e.b.clone(), c, d).unwrap()
}

fn design(name: &str, p: &StateSpace) -> HinfSolution {
    let t0 = std::time::Instant::now();
    let sol =
        hinfsyn(p, NMEAS, NCON, &HinfOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
    let (stable, norm) = common::closed_loop_norm(p, &sol.controller, NMEAS, NCON);
    let d = &sol.diagnostics;
    println!(
        "{name}: gamma_opt = {:.7}, achieved = {:.7} (verified {:.7}) at {:.3} rad/s, {} levels, {:.1} ms; last infeasible: {}",
        sol.gamma_opt,
        sol.achieved_norm,
        norm,
        sol.peak_frequency,
        d.iterations,
        t0.elapsed().as_secs_f64() * 1e3,
        d.last_infeasible.as_ref().map(|l| format!("gamma {:.7}: {}", l.gamma, l.failure_text())).unwrap_or_default()
    );
    if let Some(l) = &d.last_feasible {
        println!(
            "    last feasible: rho(XY)/g^2 = {:?}, min eig X = {:?}, min eig Y = {:?}, residuals {:?} {:?}",
            l.rho_xy_over_gamma2, l.min_eig_x, l.min_eig_y, l.x_residual, l.y_residual
        );
    }
    assert!(stable, "{name}: closed loop unstable");
    assert!(sol.closed_loop_stable);
    assert!(
        norm <= sol.gamma * (1.0 + 1e-6),
        "{name}: achieved {norm} > gamma {}",
        sol.gamma
    );
    assert!(matches!(
        hinfsyn(
            p,
            NMEAS,
            NCON,
            &HinfOptions::fixed(sol.gamma_opt * (1.0 - 1e-3))
        ),
        Err(SynthesisError::Infeasible { .. })
    ));
    sol
}

/// gamma_opt of configs/paper.toml's four designs by fine log bisection (to 1e-7) over fixed,
/// fully verified levels, computed once, independently of the search.
const PAPER_OPTIMA: [f64; 4] = [1.62194469, 1.64088038, 13.4985960, 15.2094047];

/// The optimum of Zhou-Doyle-Glover Thm 17.1 (DGKF 1989): the lowest level whose Riccati
/// conditions hold (X, Y stabilising, positive semidefinite, rho(XY) < gamma^2), by log
/// bisection over fixed levels between `lo` (failing them) and `hi` (meeting them) to
/// `rel_tol`. A fixed level meets them when hinfsyn accepts it or rejects it only after
/// rho(XY) < gamma^2, in the verification of its controller.
fn theorem_gamma_opt(p: &StateSpace, lo: f64, hi: f64, rel_tol: f64) -> f64 {
    let meets = |g: f64| match hinfsyn(p, NMEAS, NCON, &HinfOptions::fixed(g)) {
        Ok(_) => true,
        Err(SynthesisError::Infeasible { diagnostics, .. }) => {
            diagnostics.rho_xy_over_gamma2.is_some_and(|r| r < 1.0)
        }
        Err(e) => panic!("level {g}: {e}"),
    };
    common::log_bisection(lo, hi, rel_tol, meets)
}

/// The gamma search returns gamma_opt within its tolerance (1e-4) of the optimum, and not
/// below it by more than the verification slack (1e-6), on the four designs of
/// configs/paper.toml, against two independent references: the fine verified bisection
/// (PAPER_OPTIMA) and the optimum of the theorem's conditions; and on the hand-built seed
/// plants against the latter. Near the robust designs' optimum the verified feasibility of
/// single levels is not monotone in gamma (levels meeting the conditions whose controller's
/// norm exceeds gamma by more than 1e-6), so the returned level is also checked: its
/// controller is stable with a closed-loop norm at most gamma_opt (1 + 1e-6).
#[test]
fn gamma_opt_within_tolerance_of_the_optimum() {
    let robust =
        |alpha| add_unmodelled_input(&seed_plant(alpha, false), NMEAS, NCON, &bf(), None, None);
    let mut designs: Vec<(String, StateSpace, Option<f64>)> = DESIGNS
        .iter()
        .zip(PAPER_OPTIMA)
        .map(|(&(name, sync, rob), opt)| {
            (format!("paper {name}"), design_plant(sync, rob), Some(opt))
        })
        .collect();
    designs.push(("seed hinf".into(), seed_plant(0.0, false), None));
    designs.push(("seed hinf-sync".into(), seed_plant(1.0, false), None));
    designs.push(("seed robust-hinf".into(), robust(0.0).unwrap(), None));
    designs.push(("seed robust-hinf-sync".into(), robust(1.0).unwrap(), None));
    let opts = HinfOptions::default().with_conditioning(Conditioning::Off);
    let tol = opts.rel_tol;
    assert_eq!(tol, 1e-4);
    for (name, p, bisected) in designs {
        let sol = hinfsyn(&p, NMEAS, NCON, &opts).unwrap();
        let g = sol.gamma_opt;
        let (lo, hi) = sol.diagnostics.bracket;
        assert!(hi / lo <= 1.0 + tol && hi == g && sol.gamma == g, "{name}");
        let (stable, norm) = common::closed_loop_norm(&p, &sol.controller, NMEAS, NCON);
        assert!(
            stable && norm <= sol.achieved.upper_bound && sol.achieved.upper_bound <= g,
            "{name}: norm {norm} (certified {}) at gamma_opt {g}",
            sol.achieved.upper_bound
        );
        let theorem = theorem_gamma_opt(&p, g / 2.0, 2.0 * g, 1e-9);
        println!(
            "{name}: gamma_opt {g:.9} in {} levels (norm {norm:.9}), theorem {theorem:.9} ({:+.1e}), bisection {bisected:?}",
            sol.diagnostics.iterations,
            g / theorem - 1.0
        );
        assert!(
            g / theorem - 1.0 <= tol && g >= theorem * (1.0 - 1e-6),
            "{name}: {g} against the theorem's {theorem}"
        );
        if let Some(opt) = bisected {
            assert!(
                (g / opt - 1.0).abs() <= tol && g >= opt * (1.0 - 1e-6),
                "{name}: {g} against {opt}"
            );
        }
    }
}

/// Below the accuracy of the closed-loop verification near the optimum the search still
/// brackets the theorem's optimum between a level failing the conditions and a certified
/// level: to rel_tol where certified levels that close are found (1e-5), within twice it at
/// 1e-6 (observed 1.1e-6 and 1.5e-6: the central closed loops within 1e-6 of the optimum are
/// all-pass to about 1e-8 and their norms certified to 1e-7-1e-8, with norm_slack 0), and
/// with a wider bracket where none is (rel_tol 1e-8: the controllers within 1e-7 of the
/// optimum miss their level by up to 1e-2, and certify only levels far above it).
#[test]
fn tight_tolerances_bracket_the_optimum() {
    for rob in [false, true] {
        let p = design_plant(true, rob);
        for rel_tol in [1e-5, 1e-6, 1e-8] {
            let opts = HinfOptions::default()
                .with_rel_tol(rel_tol)
                .with_conditioning(Conditioning::Off);
            let sol = hinfsyn(&p, NMEAS, NCON, &opts).unwrap();
            let g = sol.gamma_opt;
            let (lo, hi) = sol.diagnostics.bracket;
            let theorem = theorem_gamma_opt(&p, g / 2.0, 2.0 * g, 1e-10);
            let (stable, norm) = common::closed_loop_norm(&p, &sol.controller, NMEAS, NCON);
            println!(
                "robust {rob}, rel_tol {rel_tol:e}: gamma_opt {g:.10} in {} levels, bracket width {:.1e}, theorem {theorem:.10}",
                sol.diagnostics.iterations,
                hi / lo - 1.0
            );
            assert!(
                stable && norm <= sol.achieved.upper_bound,
                "norm {norm} at {g}"
            );
            assert!(sol.achieved.upper_bound <= g);
            assert!(hi == g && lo < theorem && theorem <= g * (1.0 + 1e-9));
            if rel_tol >= 1e-6 {
                let allowed = if rel_tol == 1e-6 { 2.0 } else { 1.0 } * rel_tol;
                assert!(hi / lo <= 1.0 + allowed, "width {:e}", hi / lo - 1.0);
            }
        }
    }
}

/// A bracket hint gives the cold search's optimum, whether it is the plant's own final
/// bracket (a redesign of the same plant: two levels), one just above the optimum, one far
/// above it or one below it.
#[test]
fn bracket_hint_warm_and_wrong() {
    let plain = seed_plant(0.0, false);
    let cold = hinfsyn(&plain, NMEAS, NCON, &HinfOptions::default()).unwrap();
    let tol = HinfOptions::default().rel_tol;
    let (lo, hi) = cold.diagnostics.bracket;
    for (what, hint) in [
        ("own", (lo, hi)),
        ("above", (1.01 * lo, 1.01 * hi)),
        ("far above", (40.0, 50.0)),
        ("below", (0.5, 0.6)),
    ] {
        let opts = HinfOptions::default().with_bracket_hint(hint);
        let sol = hinfsyn(&plain, NMEAS, NCON, &opts).unwrap();
        println!(
            "{what} hint {hint:?}: gamma_opt {:.7} in {} levels (cold {:.7} in {})",
            sol.gamma_opt, sol.diagnostics.iterations, cold.gamma_opt, cold.diagnostics.iterations
        );
        assert!(
            (sol.gamma_opt / cold.gamma_opt - 1.0).abs() <= 1.5 * tol,
            "{what}"
        );
        let (l, h) = sol.diagnostics.bracket;
        assert!(h / l <= 1.0 + tol, "{what}");
        if what == "own" {
            assert_eq!(sol.diagnostics.iterations, 2);
            assert_eq!(sol.gamma_opt, cold.gamma_opt);
        }
    }
    let bad = HinfOptions::default().with_bracket_hint((2.0, 1.0));
    assert!(matches!(
        hinfsyn(&plain, NMEAS, NCON, &bad),
        Err(SynthesisError::InvalidOption {
            what: "bracket_hint",
            ..
        })
    ));
}

#[test]
fn unmodelled_input_matches_hand_built() {
    for alpha in [0.0, 1.0] {
        let p = add_unmodelled_input(&seed_plant(alpha, false), NMEAS, NCON, &bf(), None, None)
            .unwrap();
        let q = seed_plant(alpha, true);
        assert_eq!(p.b, q.b);
        assert_eq!(p.d, q.d);
        assert_eq!(p.input_names, q.input_names);
        assert_eq!(p.input_names[4], "f");
    }
}

#[test]
fn seed_designs() {
    let plain = seed_plant(0.0, false);
    let sync = seed_plant(1.0, false);
    let rplain = add_unmodelled_input(&plain, NMEAS, NCON, &bf(), None, None).unwrap();
    let rsync = add_unmodelled_input(&sync, NMEAS, NCON, &bf(), None, None).unwrap();
    let h = design("hinf", &plain);
    let hs = design("hinf-sync", &sync);
    let rh = design("robust-hinf", &rplain);
    let rhs = design("robust-hinf-sync", &rsync);
    // coupled error (I + T) q from ground acceleration
    let mut rows = vec![];
    for (name, sol) in [
        ("hinf", &h),
        ("hinf-sync", &hs),
        ("robust-hinf", &rh),
        ("robust-hinf-sync", &rhs),
    ] {
        let e = coupled_error_loop(&sol.controller);
        let hinf = e.hinf_norm().unwrap().norm;
        let h2 = e.h2_norm().unwrap();
        println!("{name}: ground accel -> (I+T)q: Hinf {hinf:.6e} m/(m/s^2), H2 {h2:.6e}");
        rows.push((hinf, h2));
    }
    let lqg = h2syn(&plain, NMEAS, NCON).unwrap();
    println!(
        "lqg (H2 of the hinf plant): closed-loop H2 norm {:.6} (formula {:.6})",
        lqg.h2_norm, lqg.h2_norm_formula
    );
    // synchronised designs reduce the coupled error relative to the plain ones
    assert!(
        rows[1].0 < rows[0].0,
        "hinf-sync Hinf {} !< hinf {}",
        rows[1].0,
        rows[0].0
    );
    assert!(
        rows[3].0 < rows[2].0,
        "robust-hinf-sync Hinf {} !< robust-hinf {}",
        rows[3].0,
        rows[2].0
    );
    let _ = drift_operator(5);
}

/// The hand-built building has the natural frequencies of docs/SEED.md and 5 % damping in
/// modes 1 and 5 (eigenvalues of A: zeta = -Re / |lambda|).
#[test]
fn hand_built_building_matches_notes() {
    let p = seed_plant(0.0, false);
    let mut ev: Vec<faer::c64> = p
        .poles()
        .unwrap()
        .into_iter()
        .filter(|z| z.im > 0.0)
        .collect();
    ev.sort_by(|a, b| a.norm().partial_cmp(&b.norm()).unwrap());
    let notes = [6.3347, 17.7475, 28.2295, 36.4262, 42.5594];
    let zeta_notes = [0.050, 0.034, 0.039, 0.045, 0.050];
    for (i, z) in ev.iter().enumerate() {
        let w = z.norm();
        let zeta = -z.re / w;
        assert!(
            (w / notes[i] - 1.0).abs() < 1e-4,
            "mode {}: {w} vs {}",
            i + 1,
            notes[i]
        );
        assert!(
            (zeta - zeta_notes[i]).abs() < 1e-3,
            "mode {}: zeta {zeta}",
            i + 1
        );
    }
}
