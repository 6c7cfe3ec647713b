//! The one closed-loop path: a design's loop simulated by plumb-sim, linear (exact) or with a
//! device law (Dormand-Prince); a saturation that never engages reproduces the exact linear
//! run, and one that does bounds the applied force.

mod common;
use common::{paper_text, quiet, saturate, tmp_dir, without_mu, workspace};

use plumb_sim::ForceLaw;
use xtask::config::{self, Device, Quantity};
use xtask::design::{self, Shaping};

#[test]
fn saturated_runs_go_through_the_nonlinear_loop() {
    let text = paper_text(3.0);
    let exp = config::parse(&workspace().join("configs/paper.toml"), &text).unwrap();
    let model = xtask::model::nominal_model(&exp).unwrap();
    let lqg = exp
        .controllers
        .iter()
        .position(|c| c.name == "lqg")
        .unwrap();
    let d = design::design(&exp, &model, lqg, &Shaping::of(&exp)).unwrap();
    let sig = xtask::excite::signals(&exp, &exp.excitations[0]).unwrap();
    let run = |device: Device| {
        let lp = d.run_loop(&exp, &model, &device).unwrap();
        let h = lp.simulate(&sig).unwrap();
        xtask::run::history(&exp, h, "test").unwrap()
    };
    let linear = run(Device::Linear);
    // Capacities far above any force (controls in MN): the same run as the exact one.
    let loose = run(Device::Law(ForceLaw::Saturated {
        capacity: vec![1e3; 5],
    }));
    for q in [Quantity::Drift, Quantity::Force] {
        let (a, b) = (linear.get(q), loose.get(q));
        assert_eq!(a.unit, b.unit);
        let scale = a
            .values
            .iter()
            .flatten()
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        let worst = a
            .values
            .iter()
            .flatten()
            .zip(b.values.iter().flatten())
            .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(worst <= 1e-6 * scale, "{q:?}: {worst:e} of {scale:e}");
    }
    // A capacity of 0.02 MN, below the linear run's peak: the applied force stays within it.
    let cap_n = 0.02e6;
    let peak = |h: &xtask::run::RunHistory| {
        h.get(Quantity::Force)
            .values
            .iter()
            .flatten()
            .fold(0.0_f64, |m, v| m.max(v.abs()))
    };
    assert!(peak(&linear) > 2.0 * cap_n, "{:e}", peak(&linear));
    let tight = run(Device::Law(ForceLaw::Saturated {
        capacity: vec![cap_n / 1e6; 5],
    }));
    assert!(peak(&tight) <= cap_n * (1.0 + 1e-12), "{:e}", peak(&tight));
}

/// A controller's device reaches its runs: the experiment's saturated LQG never exceeds the
/// capacity in summary.json, and the other controllers are unaffected.
#[test]
fn the_runner_simulates_each_controller_through_its_device() {
    let text = without_mu(&paper_text(3.0));
    let mut exp = config::parse(&workspace().join("configs/paper.toml"), &text).unwrap();
    saturate(&mut exp, "lqg", vec![0.02; 5]);
    let out = tmp_dir("device");
    let opts = quiet(&out);
    let done = xtask::run_experiment(&exp, &out, &opts).unwrap();
    let peak = |c: &str| {
        done.summary
            .runs
            .iter()
            .find(|r| r.controller == c && r.excitation == "elcentro")
            .unwrap()
            .peak_force_n
            .iter()
            .copied()
            .fold(0.0_f64, f64::max)
    };
    assert!(peak("lqg") <= 0.02e6 * (1.0 + 1e-12), "{:e}", peak("lqg"));
    assert!(peak("hinf") > 0.04e6, "{:e}", peak("hinf"));
    let _ = std::fs::remove_dir_all(out);
}
