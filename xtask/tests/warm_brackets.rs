//! Warm brackets of the trade-off sweep: each point's gamma iteration starts from the final
//! bracket of its neighbour nearer the experiment's own weights. The warm designs agree with
//! cold-started ones (gamma_opt within 1e-4, every controller's closed loop, closed and
//! swept again by tests/reference, stable with its norm at its level), need fewer levels in all, and a point designed
//! alone (as in a shard that holds it and not its neighbours) is the one the whole sweep
//! designs.

mod common;
mod reference;
use common::workspace;

use xtask::config;
use xtask::design;
use xtask::units::{self, Outcome, Unit};

/// configs/tradeoff.toml with a shorter record and sweep (both chains of each list: below and
/// above the experiment's effort weight 1 and alpha 1).
fn small() -> config::Experiment {
    let path = workspace().join("configs/tradeoff.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("window_s = [0.0, 20.0]", "window_s = [0.0, 2.0]")
        .replace(
            "effort_weights = [0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0]",
            "effort_weights = [0.2, 0.5, 1.0, 2.0, 5.0]",
        )
        .replace(
            "alphas = [0.0, 0.25, 0.5, 1.0, 2.0, 4.0]",
            "alphas = [0.0, 0.5, 1.0, 2.0]",
        );
    assert!(text.contains("effort_weights = [0.2,") && text.contains("alphas = [0.0, 0.5,"));
    config::parse(&path, &text).unwrap()
}

#[test]
fn warm_started_trade_off_designs_agree_with_cold_started_ones() {
    let exp = small();
    let t = exp.tradeoff.as_ref().unwrap();
    let jobs = xtask::sweeps::tradeoff_jobs(&exp, t);
    assert_eq!(jobs.len(), 5 + 5 + 4);
    assert!(jobs.iter().any(|p| p.previous.is_some()));
    let prep = units::prepare(&exp, false).unwrap();
    let (mut warm_levels, mut cold_levels) = (0, 0);
    for (i, p) in jobs.iter().enumerate() {
        let warm = prep.tradeoff_design(i).unwrap();
        let cold = design::design(&exp, &prep.model, p.controller, &p.shaping).unwrap();
        let what = format!(
            "{} {} = {}",
            exp.controllers[p.controller].name, p.parameter, p.value
        );
        let (gw, gc) = (warm.gamma_opt.unwrap(), cold.gamma_opt.unwrap());
        assert!(
            (gw - gc).abs() <= 1e-4 * gc,
            "{what}: gamma_opt warm {gw} vs cold {gc}"
        );
        for (d, how) in [(&warm, "warm"), (&cold, "cold")] {
            // the design loop closed and swept by the reference (tests/reference, nalgebra)
            let gamma = d.gamma.unwrap();
            let p = d.plant.as_ref().unwrap();
            let (stable, peak) = reference::oracle::closed_loop_check(
                &p.sys,
                d.controller.as_ref().unwrap(),
                p.nmeas,
                p.ncon,
            );
            assert!(
                stable && d.closed_loop_stable,
                "{what} ({how}): closed loop unstable"
            );
            // certified at its level (norm_slack 0): the sweep, a lower bound, within its
            // rounding (1e-12) of it
            assert!(
                peak.norm <= gamma * (1.0 + 1e-12),
                "{what} ({how}): swept norm {} above its level {gamma}",
                peak.norm
            );
            // plumb's norm (the attained end of its certified interval) against the sweep:
            // within the interval's target gap 1e-10 either way (seen 4e-13). Before the
            // interval norm it missed the flat peak of hinf-sync at effort_weight 0.2 by
            // 2.47e-7 (0.33991197 at 5.07 rad/s; it returned 0.33991189, the value at w = 0).
            let achieved = d.achieved_hinf_norm.unwrap();
            let rel = achieved / peak.norm - 1.0;
            assert!(
                (-1e-10..=1e-10).contains(&rel),
                "{what} ({how}): achieved_hinf_norm {achieved} vs swept {}",
                peak.norm
            );
        }
        let (lw, lc) = (warm.levels.unwrap(), cold.levels.unwrap());
        println!("{what}: gamma_opt warm {gw:.8} cold {gc:.8}, levels warm {lw} cold {lc}");
        warm_levels += lw;
        cold_levels += lc;
    }
    println!("levels in all: warm {warm_levels}, cold {cold_levels}");
    assert!(
        warm_levels < cold_levels,
        "warm brackets should save levels: {warm_levels} warm vs {cold_levels} cold"
    );
}

#[test]
fn a_trade_off_point_alone_is_the_point_of_the_whole_sweep() {
    let exp = small();
    let all: Vec<Unit> = units::all(&exp)
        .into_iter()
        .filter(|u| matches!(u, Unit::Tradeoff { .. }))
        .collect();
    let whole = units::prepare(&exp, false)
        .unwrap()
        .compute_all(&all, false)
        .unwrap();
    // the chain ends (the most steps from their heads), each in a fresh process state
    for index in [0, 4, 5, 10] {
        let alone = units::prepare(&exp, false)
            .unwrap()
            .compute(&Unit::Tradeoff { index })
            .unwrap();
        let (Outcome::Tradeoff(a), Outcome::Tradeoff(b)) = (&alone, &whole[index]) else {
            panic!("trade-off unit {index}: not a trade-off outcome");
        };
        assert_eq!(
            serde_json::to_string(a).unwrap(),
            serde_json::to_string(b).unwrap(),
            "trade-off point {index}"
        );
    }
}
