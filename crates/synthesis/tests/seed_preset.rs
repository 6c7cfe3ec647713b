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
    let elapsed = t0.elapsed();
    let norm = common::check_controller(
        name,
        p,
        &sol.controller,
        (NMEAS, NCON),
        sol.gamma,
        &sol.achieved,
    );
    let d = &sol.diagnostics;
    println!(
        "{name}: gamma_opt = {:.7}, achieved = {:.7} (swept by the reference {:.7}) at {:.3} rad/s, {} levels, {:.1} ms; last infeasible: {}",
        sol.gamma_opt,
        sol.achieved_norm,
        norm,
        sol.peak_frequency,
        d.iterations,
        elapsed.as_secs_f64() * 1e3,
        d.last_infeasible.as_ref().map(|l| format!("gamma {:.7}: {}", l.gamma, l.failure_text())).unwrap_or_default()
    );
    assert!(sol.closed_loop_stable);
    // the level 0.1 % below gamma_opt fails the reference's DGKF conditions
    assert!(!common::reference_feasible(
        p,
        NMEAS,
        NCON,
        sol.gamma_opt * (1.0 - 1e-3)
    ));
    sol
}

/// The optimum of the DGKF conditions (ZDG Thm 17.1) of configs/paper.toml's four designs,
/// computed by the test reference (tests/common/oracle.rs: nalgebra, Riccati equations from
/// the Hamiltonians' eigenvectors; the upper end of a bisection bracket of relative width
/// 1e-9), recorded once and recomputed by `gamma_opt_within_tolerance_of_the_optimum`.
/// Peers on the same plants (benches/peers/sb10ad_optima.py, slycot 0.7.1 and
/// python-control 0.10.2; docs/TESTING.md): the lowest level at which SLICOT's SB10AD builds
/// a controller at a fixed level (job 4), by bisection to 1e-9: 1.621944030, 1.640879769,
/// 13.49853076, 15.20931973 (the plain designs equal these to 1e-9; the robust ones are 1e-6
/// and 5e-7 below); SB10AD's own gamma search (job 1) reports 1.5434, 1.5757, 13.49860 and
/// 15.20966, the first two below the optimum (its controllers there achieve 6.17 and 6.36).
const REFERENCE_OPTIMA: [f64; 4] = [1.621944030, 1.640879770, 13.49854648, 15.20932657];

/// The gamma search returns gamma_opt within its tolerance (1e-4) of the optimum, and not
/// below it (a certified level is at least the optimum), on the four designs of
/// configs/paper.toml and the hand-built seed plants: the optimum of the DGKF conditions
/// computed independently by the test reference, bracketed to 1e-9 (and for the paper
/// designs equal to the recorded REFERENCE_OPTIMA). The returned controller at gamma_opt
/// passes the reference's closed-loop check at gamma_opt.
#[test]
fn gamma_opt_within_tolerance_of_the_optimum() {
    let robust =
        |alpha| add_unmodelled_input(&seed_plant(alpha, false), NMEAS, NCON, &bf(), None, None);
    let mut designs: Vec<(String, StateSpace, Option<f64>)> = DESIGNS
        .iter()
        .zip(REFERENCE_OPTIMA)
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
    for (name, p, recorded) in designs {
        let sol = hinfsyn(&p, NMEAS, NCON, &opts).unwrap();
        let g = sol.gamma_opt;
        let (lo, hi) = sol.diagnostics.bracket;
        assert!(hi / lo <= 1.0 + tol && hi == g && sol.gamma == g, "{name}");
        let norm =
            common::check_controller(&name, &p, &sol.controller, (NMEAS, NCON), g, &sol.achieved);
        let (rlo, rhi) = common::reference_gamma_opt(&p, NMEAS, NCON, g / 2.0, 2.0 * g, 1e-9);
        println!(
            "{name}: gamma_opt {g:.9} in {} levels (swept norm {norm:.9}), reference optimum in [{rlo:.9}, {rhi:.9}] ({:+.2e}), recorded {recorded:?}",
            sol.diagnostics.iterations,
            g / rhi - 1.0
        );
        assert!(
            g / rhi - 1.0 <= tol && g >= rlo * (1.0 - 1e-9),
            "{name}: {g} against the reference's optimum in [{rlo}, {rhi}]"
        );
        if let Some(opt) = recorded {
            // the reference's bisection to 1e-9 (the recorded values to 10 digits)
            assert!(
                rlo <= opt * (1.0 + 1e-9) && opt <= rhi * (1.0 + 1e-9),
                "{name}: the reference's optimum [{rlo}, {rhi}] moved from {opt}"
            );
        }
    }
}

/// Below the accuracy of the closed-loop verification near the optimum (relative 1e-5 on
/// the robust designs) the search still brackets the optimum of the reference's DGKF
/// conditions between a level failing the conditions and a certified level: to rel_tol
/// 1e-6 where certified levels that close are found, and with a wider bracket where none is
/// (rel_tol 1e-8).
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
            let (rlo, rhi) = common::reference_gamma_opt(&p, NMEAS, NCON, g / 2.0, 2.0 * g, 1e-10);
            let peak = common::check_level(
                &format!("robust {rob}, rel_tol {rel_tol:e}"),
                &p,
                &sol.controller,
                (NMEAS, NCON),
                g,
            );
            // The controllers this close to the optimum have poles at 1.2e8 rad/s (rel_tol
            // 1e-6) and 1.1e10 rad/s (1e-8). plumb-lti's Hessenberg frequency response was off
            // by 9.1e-7 and 1.6e-4 there before its refinement step (crates/lti/src/freq.rs);
            // now achieved_norm is within 8.1e-8 (1e-5, 1e-6) and 4.8e-7 (1e-8) of the swept norm,
            // which itself carries the reference's rounding on these loops. Bounds 2x the
            // errors seen.
            let rel = sol.achieved_norm / peak.norm - 1.0;
            let allowed = if rel_tol == 1e-8 { 1e-6 } else { 2e-7 };
            assert!(
                rel.abs() < allowed,
                "rel_tol {rel_tol:e}: achieved_norm {} vs swept {peak:?} ({rel:+.2e})",
                sol.achieved_norm
            );
            println!(
                "robust {rob}, rel_tol {rel_tol:e}: gamma_opt {g:.10} in {} levels, bracket [{lo:.10}, {hi:.10}], reference [{rlo:.10}, {rhi:.10}], achieved_norm / swept - 1 = {rel:+.2e}",
                sol.diagnostics.iterations,
            );
            assert!(hi == g && lo < rhi && rlo <= g * (1.0 + 1e-9));
            if rel_tol == 1e-6 {
                assert!(hi / lo <= 1.0 + rel_tol);
            }
            // gamma_opt within rel_tol of the optimum where certified levels that close
            // exist; at 1e-8, below the certification's accuracy (the central controllers
            // within 1e-7 of the optimum have attained norms above their level, 2.4e-6 above
            // at 4e-9), within the distance where certification becomes possible, found by
            // the search's walk up from the bracket (seen +1.64e-6 hinf-sync, +1.24e-5
            // robust; bound 2x the larger; was +1.0e-2 before the walk)
            let allowed_above = if rel_tol == 1e-8 { 2.5e-5 } else { rel_tol };
            assert!(
                g / rhi - 1.0 <= allowed_above,
                "robust {rob}, rel_tol {rel_tol:e}: gamma_opt {g} against the optimum {rhi} ({:+.2e})",
                g / rhi - 1.0
            );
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
