//! A digital controller (`sample_time_s`) through devices and on the yielding building: the
//! evaluation loop samples the controller. Through ideal actuators whose capacity is never
//! reached, the evaluation loop's run (DP45 with error control between the sample instants)
//! is the sampled-data loop's (plumb-sim's `SampledLoop`, exact between the instants) to the
//! integration tolerance; on the yielding building it runs and records the stories' energy.

mod common;
use common::{quiet, read_csv, replace_once, run_of, tmp_dir, workspace};

use serde_json::Value;

fn config() -> String {
    let text = std::fs::read_to_string(workspace().join("configs/devices.toml")).unwrap();
    let cut = text.replace(
        "file = \"records/RSN6_IMPVALL_ELC180.AT2\"",
        "file = \"records/RSN6_IMPVALL_ELC180.AT2\"\nwindow_s = [0.0, 3.0]",
    );
    let cut = replace_once(&cut, "free_vibration_s = 10.0", "free_vibration_s = 1.0");
    let cut = replace_once(&cut, "residual_window_s = 2.0", "residual_window_s = 0.5");
    replace_once(
        &cut,
        "[[excitations]]",
        "[[controllers]]\nname = \"hinf-digital\"\nkind = \"hinf\"\nsample_time_s = 0.005\n\n\
         [[controllers]]\nname = \"hinf-digital-ideal\"\nkind = \"hinf\"\nsample_time_s = 0.005\n\
         actuators = { saturate = true, capacity_n = 1.0e12 }\n\n[[excitations]]",
    )
}

#[test]
fn a_digital_controller_runs_through_devices_and_on_the_yielding_building() {
    let exp = xtask::config::parse(&workspace().join("configs/devices.toml"), &config())
        .unwrap_or_else(|e| panic!("{e}"));
    let out = tmp_dir("digital-devices");
    xtask::run_experiment(&exp, &out, &quiet(&out)).unwrap();
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let run = |c: &str, e: &str| run_of(&s, c, e);
    for c in ["hinf-digital", "hinf-digital-ideal"] {
        for e in ["elcentro", "elcentro-yielding", "elcentro-2x-yielding"] {
            assert_eq!(run(c, e)["status"], "ok", "{c}@{e}");
        }
    }
    let y = run("hinf-digital", "elcentro-yielding");
    assert_eq!(y["building"], "yielding");
    assert!(y["hysteretic_energy_J"]
        .as_array()
        .unwrap()
        .iter()
        .any(|x| x.as_f64().unwrap() > 0.0));
    // the same design (shared) through ideal actuators that never clip: the evaluation loop
    // against the sampled-data loop
    let (plain, ideal) = (
        run("hinf-digital", "elcentro"),
        run("hinf-digital-ideal", "elcentro"),
    );
    assert_eq!(plain["integrator"], "exact_foh");
    assert_eq!(ideal["actuator_model"], "ideal");
    assert_ne!(ideal["integrator"], "exact_foh");
    let a = read_csv(&out.join(plain["history_file"].as_str().unwrap()));
    let b = read_csv(&out.join(ideal["history_file"].as_str().unwrap()));
    assert_eq!(a["time_s"].len(), b["time_s"].len());
    let mut worst = 0.0_f64;
    for j in 1..=5 {
        for name in [format!("drift_story{j}_m"), format!("force_story{j}_N")] {
            let (x, z) = (&a[&name], &b[&name]);
            let scale = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            let e = x
                .iter()
                .zip(z)
                .fold(0.0_f64, |m, (p, q)| m.max((p - q).abs()))
                / scale;
            worst = worst.max(e);
        }
    }
    // DP45 at rtol 1e-6 between the instants against the exact recursion (seen 8.5e-7), 12x
    assert!(
        worst <= 1e-5,
        "the evaluation loop is {worst:e} off the sampled loop"
    );
    eprintln!("worst {worst:e}");
}
