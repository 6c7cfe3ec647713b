//! The power criterion (J13 / J14, summary.json `peak_power_W`, `rms_power_W`) from the story
//! drift rates with every input acting and the devices' actual forces, in every loop the
//! application runs: the exact linear loop, the digital controller's sampled loop (and the
//! evaluation loop sampling it on the yielding building), saturated
//! ideal actuators, first-order and hydraulic actuators, MR dampers, and the yielding
//! building. The reference is the closed form of the drift rate where the seed's unmodelled
//! input f enters the displacement rows of floors 1-4 (Bf = [1, 1, 1, 1, 0, ...]):
//! `d_j' = v_j - v_(j-1) + f(t) (bf_j - bf_(j-1))`, with the floor velocities v and the forces
//! read back from the history files and f(t) = 0.02 sin(10 t) written out here.

mod common;
use common::{quiet, read_csv, replace_once, tmp_dir, workspace};

use std::collections::BTreeSet;

use serde_json::Value;

/// The seed's unmodelled input on the displacement rows of floors 1-5.
const BF: [f64; 5] = [1.0, 1.0, 1.0, 1.0, 0.0];
const F_AMPLITUDE: f64 = 0.02;
const F_OMEGA: f64 = 10.0;
const RECORD_S: f64 = 3.0;

/// configs/devices.toml cut to 3 s (1 s of rest after the yielding runs), f acting in every
/// run, and a digital copy of `hinf` (sample time 5 ms).
fn config() -> String {
    let text = std::fs::read_to_string(workspace().join("configs/devices.toml")).unwrap();
    let cut = text.replace(
        "file = \"records/RSN6_IMPVALL_ELC180.AT2\"",
        &format!(
            "file = \"records/RSN6_IMPVALL_ELC180.AT2\"\nwindow_s = [0.0, {RECORD_S}]\nunmodelled = true"
        ),
    );
    let cut = replace_once(
        &cut,
        "[yielding]",
        &format!(
            "[unmodelled]\nbf = [1, 1, 1, 1, 0, 0, 0, 0, 0, 0]\namplitude = {F_AMPLITUDE}\nomega_rad_s = {F_OMEGA}\n\n[yielding]"
        ),
    );
    let cut = replace_once(&cut, "free_vibration_s = 10.0", "free_vibration_s = 1.0");
    let cut = replace_once(&cut, "residual_window_s = 2.0", "residual_window_s = 0.5");
    replace_once(
        &cut,
        "[[excitations]]",
        "[[controllers]]\nname = \"hinf-digital\"\nkind = \"hinf\"\nsample_time_s = 0.005\n\n[[excitations]]",
    )
}

/// f(t) as the loops take it: the record's samples `F_AMPLITUDE sin(F_OMEGA k dt)`, k < `n`,
/// linear between them, 0 after the record (the rest after a yielding run).
fn f_at(t: f64, dt: f64, n: usize) -> f64 {
    let sample = |k: usize| {
        if k < n {
            F_AMPLITUDE * (F_OMEGA * k as f64 * dt).sin()
        } else {
            0.0
        }
    };
    let s = t / dt;
    let k = (s + 1e-9).floor().max(0.0) as usize;
    let th = (s - k as f64).max(0.0);
    sample(k) + th * (sample(k + 1) - sample(k))
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs())
}

#[test]
fn power_reads_the_drift_rates_with_every_input_and_the_actual_forces() {
    let text = config();
    let exp = xtask::config::parse(&workspace().join("configs/devices.toml"), &text)
        .unwrap_or_else(|e| panic!("{e}"));
    let out = tmp_dir("power");
    xtask::run_experiment(&exp, &out, &quiet(&out)).unwrap();
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let dt = 0.01; // the El Centro record's step
    let n_samples = (RECORD_S / dt).round() as usize + 1;
    let (mut worst, mut off_by_velocities) = (0.0_f64, 0.0_f64);
    let mut loops = BTreeSet::new();
    for r in s["runs"].as_array().unwrap() {
        let controller = r["controller"].as_str().unwrap();
        assert_eq!(r["status"], "ok", "{controller}");
        if controller == "uncontrolled" {
            assert_eq!(r["benchmark"]["peak_power_W"], 0.0);
            continue;
        }
        let h = read_csv(&out.join(r["history_file"].as_str().unwrap()));
        let col = |name: String| &h[&name];
        let t = &h["time_s"];
        let (mut p, mut p_vel) = (vec![0.0; t.len()], vec![0.0; t.len()]);
        for j in 1..=5 {
            let (force, v) = (
                col(format!("force_story{j}_N")),
                col(format!("vel_floor{j}_mps")),
            );
            let below = (j > 1).then(|| col(format!("vel_floor{}_mps", j - 1)));
            let dbf = BF[j - 1] - if j > 1 { BF[j - 2] } else { 0.0 };
            for k in 0..t.len() {
                let dv = v[k] - below.map_or(0.0, |b| b[k]);
                p[k] += (force[k] * (dv + dbf * f_at(t[k], dt, n_samples))).abs();
                p_vel[k] += (force[k] * dv).abs();
            }
        }
        let peak = |x: &[f64]| x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
        let b = &r["benchmark"];
        let (peak_w, rms_w) = (
            b["peak_power_W"].as_f64().unwrap(),
            b["rms_power_W"].as_f64().unwrap(),
        );
        let run = format!("{controller}@{}", r["excitation"].as_str().unwrap());
        let e = relative(peak(&p), peak_w).max(relative(rms(&p), rms_w));
        // rounding of the recorded drift rates against v_j - v_(j-1) + f (seen 1.6e-15), 100x
        assert!(e <= 2e-13, "{run}: power {e:e} off the closed form");
        worst = worst.max(e);
        off_by_velocities = off_by_velocities.max(relative(peak(&p_vel), peak_w));
        loops.insert(format!(
            "{} {}",
            r["actuator_model"].as_str().unwrap(),
            r["building"].as_str().unwrap()
        ));
    }
    // The sampled loop records at its own step (5 ms): more samples than the record's.
    let digital = s["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["controller"] == "hinf-digital")
        .unwrap();
    let h = read_csv(&out.join(digital["history_file"].as_str().unwrap()));
    assert!(
        h["time_s"].len() > n_samples,
        "the digital run is not the sampled loop's"
    );
    for want in [
        "ideal linear",
        "ideal yielding",
        "first_order yielding",
        "hydraulic linear",
        "hydraulic yielding",
        "mr_damper linear",
        "mr_damper yielding",
    ] {
        assert!(loops.contains(want), "no `{want}` run among {loops:?}");
    }
    // The difference of the floor velocities misses f: the old power was that far off (seen
    // 18 %).
    assert!(
        off_by_velocities > 0.05,
        "the velocity difference is within {off_by_velocities:e}: f does not show"
    );
    eprintln!("worst {worst:e}, velocity difference off by {off_by_velocities:e}");
}
