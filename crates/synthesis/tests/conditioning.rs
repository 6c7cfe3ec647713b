//! The conditioning step of hinfsyn on the paper's four designs: the targets of the
//! well-conditioned default (fastest controller pole, stability over perturbed buildings,
//! level and achieved norm), each checked independently of the synthesis' own report.

mod common;

use common::paper::{design_plant, perturbed_plants, stability_rate, DESIGNS, NCON, NMEAS};
use plumb_lti::StateSpace;
use plumb_synthesis::{
    controller_poles, hinfsyn, Conditioning, ConditioningOptions, HinfOptions, HinfSolution,
    SynthesisError,
};

/// Largest pole modulus and largest real part by nalgebra's eigenvalues (the oracle).
fn poles_by_nalgebra(k: &StateSpace) -> (f64, f64) {
    let n = k.nstates();
    if n == 0 {
        return (0.0, f64::NEG_INFINITY);
    }
    let a = nalgebra::DMatrix::from_fn(n, n, |i, j| k.a[(i, j)]);
    let ev = a.complex_eigenvalues();
    (
        ev.iter().map(|z| z.norm()).fold(0.0, f64::max),
        ev.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max),
    )
}

fn off() -> HinfOptions {
    HinfOptions::default().with_conditioning(Conditioning::Off)
}

/// Issue 13's targets for the four designs with default options: fastest pole <= 2e4 rad/s;
/// closed loop stable on >= 99 % of 200 buildings with stiffness +-10 % and mass +-5 % (the
/// robust designs >= 95 %); achieved norm <= gamma <= 1.25 gamma_opt; gamma_opt as without
/// conditioning.
#[test]
fn paper_designs_meet_the_targets() {
    let plants = perturbed_plants(200, 13);
    println!("| design | fastest pole (rad/s) | controller stable | gamma / gamma_opt | achieved norm / gamma_opt | modes removed | stable on perturbed buildings | without conditioning: fastest pole, controller stable, stable rate |");
    println!("|---|---|---|---|---|---|---|---|");
    for (name, sync, robust) in DESIGNS {
        let p = design_plant(sync, robust);
        let sol = hinfsyn(&p, NMEAS, NCON, &HinfOptions::default()).unwrap();
        let today = hinfsyn(&p, NMEAS, NCON, &off()).unwrap();
        let (fastest, max_re) = poles_by_nalgebra(&sol.controller);
        let norm = common::check_controller(
            name,
            &p,
            &sol.controller,
            (NMEAS, NCON),
            sol.gamma,
            &sol.achieved,
        );
        let rate = stability_rate(&sol.controller, &plants);
        let (today_fastest, today_re) = poles_by_nalgebra(&today.controller);
        let today_rate = stability_rate(&today.controller, &plants);
        println!(
            "| {name} | {fastest:.3e} | {} | {:.4} | {:.4} | {} | {:.1} % | {today_fastest:.2e}, {}, {:.1} % |",
            if max_re < 0.0 { "yes" } else { "no" },
            sol.gamma / sol.gamma_opt,
            norm / sol.gamma_opt,
            sol.conditioning.removed_modes,
            100.0 * rate,
            if today_re < 0.0 { "yes" } else { "no" },
            100.0 * today_rate,
        );
        assert_eq!(sol.gamma_opt, today.gamma_opt, "{name}: gamma_opt changed");
        assert!(sol.closed_loop_stable, "{name}: closed loop unstable");
        assert!(sol.gamma >= sol.gamma_opt && sol.gamma <= 1.25 * sol.gamma_opt);
        assert!(fastest <= 2e4, "{name}: fastest pole {fastest:e}");
        assert!((fastest / sol.fastest_pole - 1.0).abs() < 1e-8);
        assert_eq!(max_re < 0.0, sol.controller_stable);
        let need = if robust { 0.95 } else { 0.99 };
        assert!(rate >= need, "{name}: stable on {rate} of the buildings");
        assert!(
            sol.conditioning.reason.is_none(),
            "{name}: {:?}",
            sol.conditioning.reason
        );
    }
}

/// The pole limit alone (no output margin) stops just above gamma_opt, where the plain design
/// is still fragile: the reason the margin criterion is on by default.
#[test]
fn the_pole_limit_alone_leaves_the_plain_design_fragile() {
    let plants = perturbed_plants(200, 13);
    let p = design_plant(false, false);
    let mut criteria = ConditioningOptions::default();
    criteria.output_margin = None;
    let opts = HinfOptions::default().with_conditioning(Conditioning::On(criteria));
    let sol = hinfsyn(&p, NMEAS, NCON, &opts).unwrap();
    let rate = stability_rate(&sol.controller, &plants);
    println!(
        "hinf, pole limit only: gamma / gamma_opt {:.4}, fastest pole {:.3e}, stable on {:.1} %",
        sol.gamma / sol.gamma_opt,
        sol.fastest_pole,
        100.0 * rate
    );
    assert!(sol.fastest_pole <= sol.conditioning.pole_limit);
    assert!(sol.gamma < 1.01 * sol.gamma_opt);
}

/// Off is the central controller at backoff * gamma_opt; a fixed level is never changed.
#[test]
fn off_and_fixed_levels_are_not_conditioned() {
    let p = design_plant(false, false);
    let sol = hinfsyn(&p, NMEAS, NCON, &off()).unwrap();
    assert_eq!(sol.gamma, sol.gamma_opt);
    assert!(!sol.conditioning.enabled);
    // the central controller at gamma_opt keeps its fast pole, far above the default limit
    // of 100 x 42.56 rad/s
    assert!(sol.fastest_pole > 1e4, "{}", sol.fastest_pole);
    let fixed = hinfsyn(&p, NMEAS, NCON, &HinfOptions::fixed(1.01 * sol.gamma_opt)).unwrap();
    assert_eq!(fixed.gamma, 1.01 * sol.gamma_opt);
    assert!(!fixed.conditioning.enabled);
    let backoff = hinfsyn(&p, NMEAS, NCON, &off().with_backoff(1.1)).unwrap();
    assert!((backoff.gamma / (1.1 * backoff.gamma_opt) - 1.0).abs() < 1e-12);
}

/// The robust design needs its fast mode removed: the reduced controller is verified
/// independently, and without the reduction the step says why it cannot meet the limit.
#[test]
fn fast_modes_are_removed_only_when_no_level_suffices() {
    let p = design_plant(true, true);
    let sol = hinfsyn(&p, NMEAS, NCON, &HinfOptions::default()).unwrap();
    let rep = &sol.conditioning;
    assert!(rep.removed_modes >= 1);
    assert!(rep.removed_poles.iter().all(|z| z.norm() > rep.pole_limit));
    assert_eq!(sol.controller.nstates(), 10 - rep.removed_modes);
    common::check_controller(
        "robust-hinf-sync, reduced",
        &p,
        &sol.controller,
        (NMEAS, NCON),
        sol.gamma,
        &sol.achieved,
    );
    // every level examined kept its fast pole above the limit
    assert!(rep
        .levels
        .iter()
        .filter_map(|l| l.central.as_ref())
        .all(|c| c.fastest_pole > rep.pole_limit));
    let mut criteria = ConditioningOptions::default();
    criteria.remove_fast_modes = false;
    let no_reduction = HinfOptions::default().with_conditioning(Conditioning::On(criteria));
    let kept = hinfsyn(&p, NMEAS, NCON, &no_reduction).unwrap();
    assert_eq!(kept.conditioning.removed_modes, 0);
    let why = kept.conditioning.reason.as_deref().unwrap_or_default();
    assert!(why.contains("fastest pole"), "{why}");
    println!("robust-hinf-sync without reduction: {why}");
}

/// An absolute pole limit overrides the default; the plain design meets 2e3 rad/s.
#[test]
fn an_absolute_pole_limit_is_used() {
    let p = design_plant(false, false);
    let mut opts = HinfOptions::default();
    opts.max_controller_pole = Some(2e3);
    let sol = hinfsyn(&p, NMEAS, NCON, &opts).unwrap();
    assert_eq!(sol.conditioning.pole_limit, 2e3);
    assert!(sol.fastest_pole <= 2e3);
    let default = hinfsyn(&p, NMEAS, NCON, &HinfOptions::default()).unwrap();
    // the default limit: 100 x the highest natural frequency, 42.56 rad/s
    assert!((default.conditioning.pole_limit / 4255.9 - 1.0).abs() < 1e-3);
}

#[test]
fn bad_conditioning_options_are_typed_errors() {
    let p = design_plant(false, false);
    // the default options with one criterion changed
    let with = |set: fn(&mut ConditioningOptions)| {
        let mut c = ConditioningOptions::default();
        set(&mut c);
        HinfOptions::default().with_conditioning(Conditioning::On(c))
    };
    let mut zero_pole_limit = HinfOptions::default();
    zero_pole_limit.max_controller_pole = Some(0.0);
    let cases = [
        (with(|c| c.level_cap = 0.9), "conditioning.level_cap"),
        (with(|c| c.pole_factor = 0.0), "conditioning.pole_factor"),
        (
            with(|c| c.output_margin = Some(-1.0)),
            "conditioning.output_margin",
        ),
        (with(|c| c.level_tol = f64::NAN), "conditioning.level_tol"),
        (zero_pole_limit, "max_controller_pole"),
    ];
    for (opts, field) in cases {
        match hinfsyn(&p, NMEAS, NCON, &opts) {
            Err(SynthesisError::InvalidOption { what, .. }) => assert_eq!(what, field),
            other => panic!("{field}: {:?}", other.map(|s: HinfSolution| s.gamma)),
        }
    }
}

#[test]
fn controller_poles_of_simple_controllers() {
    let k = StateSpace::new(
        faer::mat![[-3.0, 4.0], [-4.0, -3.0]],
        faer::mat![[1.0], [0.0]],
        faer::mat![[1.0, 0.0]],
        faer::mat![[0.0]],
    )
    .unwrap();
    let c = controller_poles(&k).unwrap();
    assert!((c.fastest_pole - 5.0).abs() < 1e-12);
    assert!((c.max_real_part + 3.0).abs() < 1e-12);
    assert!(c.stable);
    let gain = StateSpace::gain(faer::mat![[2.0]]).unwrap();
    let g = controller_poles(&gain).unwrap();
    assert_eq!(g.fastest_pole, 0.0);
    assert!(g.stable);
}
