//! A user's own M and K (issue 28): a `[building]` of matrix files, a 5-story shear building
//! written as Matrix Market (M) and CSV (K), run through the linear loop (plumb-sim
//! `simulate_linear_building`) with an uncontrolled and two designed controllers. Checked
//! against an independent computation of the same building (plumb_structure::ShearBuilding
//! from its story masses and stiffnesses, simulated by plumb-sim's modal second-order
//! integrator and by the exact first-order-hold solution), and the file errors.

mod common;

use std::path::{Path, PathBuf};

use faer::Mat;
use plumb_sim::{
    simulate_second_order_with, SecondOrderMethod, SecondOrderOptions, SecondOrderOutputs,
    SecondOrderSystem,
};
use plumb_structure::{Damping, ShearBuilding};
use serde_json::Value;

const MASSES: [f64; 5] = [215.2e3, 209.2e3, 207.0e3, 204.8e3, 266.1e3];
const STIFFNESSES: [f64; 5] = [147e6, 113e6, 99e6, 89e6, 84e6];
const HEIGHTS: [f64; 5] = [4.2, 3.6, 3.6, 3.6, 3.6];
const DURATION_S: f64 = 15.0;

/// The shear building's K assembled by hand (story j between floors j-1 and j).
fn stiffness() -> [[f64; 5]; 5] {
    let mut k = [[0.0; 5]; 5];
    for (j, kj) in STIFFNESSES.iter().enumerate() {
        k[j][j] += kj;
        if j + 1 < 5 {
            k[j][j] += STIFFNESSES[j + 1];
            k[j][j + 1] = -STIFFNESSES[j + 1];
            k[j + 1][j] = -STIFFNESSES[j + 1];
        }
    }
    k
}

/// M as a Matrix Market coordinate file (1-based), K as CSV rows, of `n` floors of the
/// building (n < 5: a wrong size).
fn write_matrices(dir: &Path, n: usize) {
    let mut mtx =
        "%%MatrixMarket matrix coordinate real general\n% floor masses (kg)\n5 5 5\n".to_string();
    for (i, m) in MASSES.iter().enumerate() {
        mtx.push_str(&format!("{} {} {m:e}\n", i + 1, i + 1));
    }
    std::fs::write(dir.join("m.mtx"), mtx).unwrap();
    let k = stiffness();
    let csv: String = k[..n]
        .iter()
        .map(|row| {
            row[..n]
                .iter()
                .map(|v| format!("{v:e}"))
                .collect::<Vec<_>>()
                .join(",")
                + "\n"
        })
        .collect();
    std::fs::write(dir.join("k.csv"), csv).unwrap();
}

fn config_text() -> String {
    let record = common::workspace().join("records/benchmark20/elcentro.csv");
    format!(
        r#"name = "user5"
description = "A 5-story shear building from a user's M and K files."

[building]
mass = "m.mtx"
stiffness = "k.csv"
floor_dofs = [0, 1, 2, 3, 4]
heights_m = [4.2, 3.6, 3.6, 3.6, 3.6]
rayleigh_modes = [1, 3]
rayleigh_ratios = [0.02, 0.02]
design_modes = 5

[actuators]
devices_per_story = [1, 1, 1, 1, 1]
unit_n = 1e6
capacity_n = 1e7

[sensors]
floors = [1, 3, 5]

[[controllers]]
name = "uncontrolled"
kind = "none"

[[controllers]]
name = "hinf-sync"
kind = "hinf"
sync = true
effort_weight = 1.0
noise_gain = 1.0

[[controllers]]
name = "lqg"
kind = "benchmark_lqg"

[[excitations]]
name = "elcentro"
file = "{}"
scale = 1.0
duration_s = {DURATION_S}
"#,
        record.display()
    )
}

/// A scratch folder with the matrices and the config.
fn setup(tag: &str, n: usize) -> PathBuf {
    let dir = common::empty_dir(tag);
    write_matrices(&dir, n);
    let cfg = dir.join("user5.toml");
    std::fs::write(&cfg, config_text()).unwrap();
    cfg
}

/// El Centro as the config reads it (the CSV interpolated at 0.01 s to the duration).
fn ground() -> Vec<f64> {
    let text =
        std::fs::read_to_string(common::workspace().join("records/benchmark20/elcentro.csv"))
            .unwrap();
    let (mut t, mut a) = (Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let mut it = line.split(',');
        t.push(it.next().unwrap().parse::<f64>().unwrap());
        a.push(it.next().unwrap().parse::<f64>().unwrap());
    }
    plumb_excitation::Record::from_points("elcentro", &t, &a, 0.01, DURATION_S)
        .unwrap()
        .accel_mps2
}

/// The peak drift ratio of each story of the same building, built from its stories by
/// plumb_structure::ShearBuilding and run by simulate_second_order with `method`.
fn independent_peak_drift_ratios(method: SecondOrderMethod) -> Vec<f64> {
    let sb = ShearBuilding::from_stories(&MASSES, &STIFFNESSES, &HEIGHTS)
        .unwrap()
        .with_damping(&Damping::Rayleigh {
            ratio_i: 0.02,
            mode_i: 1,
            ratio_j: 0.02,
            mode_j: 3,
        })
        .unwrap();
    let n = 5;
    let sys = SecondOrderSystem::new(
        sb.mass().clone(),
        sb.damping().clone(),
        sb.stiffness().clone(),
        vec![1.0; n],
        Mat::zeros(n, 0),
    )
    .unwrap();
    // drift of story i: q_i - q_(i-1)
    let mut out = SecondOrderOutputs::zeros(n, n, 0);
    for i in 0..n {
        out.displacement[(i, i)] = 1.0;
        if i > 0 {
            out.displacement[(i, i - 1)] = -1.0;
        }
    }
    let opts = SecondOrderOptions::default().with_method(method);
    let run = simulate_second_order_with(&sys, &out, &ground(), &[], 0.01, &opts).unwrap();
    run.y
        .iter()
        .zip(HEIGHTS)
        .map(|(d, h)| d.iter().fold(0.0f64, |m, v| m.max(v.abs())) / h)
        .collect()
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn a_users_matrices_run_designed_controllers_in_the_linear_loop() {
    let cfg = setup("run", 5);
    let out = common::tmp_dir("run-out");
    let done = xtask::run_general(&cfg, &common::quiet(&out)).unwrap();
    assert!(!done.failed, "{}", done.screen_summary);
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["structure"]["degrees_of_freedom"], 5);
    assert_eq!(s["structure"]["yielding"], false);
    eprintln!("w (rad/s): {}", s["structure"]["natural_frequencies_rad_s"]);

    // the uncontrolled run is the same building's Newmark run by another code path
    let unc = common::run_of(&s, "uncontrolled", "elcentro");
    assert_eq!(unc["status"], "ok");
    let ours = numbers(&unc["peak_drift_ratio"]);
    let newmark = independent_peak_drift_ratios(SecondOrderMethod::AVERAGE_ACCELERATION);
    let exact = independent_peak_drift_ratios(SecondOrderMethod::ExactFoh);
    eprintln!("peak drift ratios: ours {ours:?}\n  newmark {newmark:?}\n  exact FOH {exact:?}");
    for i in 0..5 {
        assert!(
            (ours[i] - newmark[i]).abs() <= 1e-9 * newmark[i],
            "story {}: {} against {}",
            i + 1,
            ours[i],
            newmark[i]
        );
        // and within Newmark's period error of the exact solution: average acceleration at
        // h = 0.01 s lengthens the highest mode's period (w5 = 42.6 rad/s) by 1.5 %; the top
        // story, where the higher modes weigh most, is 2.2 % off, the others under 0.7 %
        assert!(
            (ours[i] - exact[i]).abs() <= 3e-2 * exact[i],
            "story {}: {} against the exact {}",
            i + 1,
            ours[i],
            exact[i]
        );
    }
    let bench = &unc["benchmark"];
    assert!(
        (bench["d_max"].as_f64().unwrap() - ours.iter().fold(0.0, |a: f64, &b| a.max(b))).abs()
            <= 1e-15
    );
    // no hinges: the connections' quantities and J7-J10 are null
    for key in [
        "phi_max",
        "E_max_kN_m",
        "plastic_connections",
        "phi_max_norm",
    ] {
        assert!(bench[key].is_null(), "{key}: {}", bench[key]);
    }

    // the designs act: J1 below 1, stable sampled loops on the whole building
    for name in ["hinf-sync", "lqg"] {
        let c = s["controllers"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == name)
            .unwrap();
        assert_eq!(c["status"], "ok", "{name}: {}", c["message"]);
        assert_eq!(c["full_loop_stable"], true, "{name}");
        let crit = s["criteria"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["controller"] == name)
            .unwrap();
        let j = &crit["by_excitation"][0];
        let j1 = j["J1"].as_f64().unwrap();
        eprintln!("{name}: J1 {j1:.4}, J2 {}, J11 {}", j["J2"], j["J11"]);
        assert!(j1 < 0.9, "{name}: J1 {j1}");
        for k in ["J7", "J8", "J9", "J10"] {
            assert!(j[k].is_null(), "{name} {k}: {}", j[k]);
        }
        // its peak drift ratios are those J1 is made of
        let run = common::run_of(&s, name, "elcentro");
        let peak = numbers(&run["peak_drift_ratio"])
            .into_iter()
            .fold(0.0f64, f64::max);
        let base = ours.iter().copied().fold(0.0f64, f64::max);
        assert!((peak / base - j1).abs() <= 1e-12, "{name}");
    }
    // the report prints them as `-`, says why, and draws no hinge map
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("The building has no hinges"), "{report}");
    assert!(report.contains("| J7 | - | - |"), "{report}");
    assert!(!report.contains("hinge_map"));
    let svgs = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "svg")
        })
        .count();
    assert_eq!(svgs, 0);
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(cfg.parent().unwrap());
}

fn load_err(cfg: &Path) -> xtask::config::ConfigError {
    match xtask::general::config::load(cfg) {
        Ok(_) => panic!("{}: accepted", cfg.display()),
        Err(e) => e,
    }
}

#[test]
fn bad_matrix_files_name_the_file_and_the_field() {
    use xtask::config::ConfigErrorKind as K;
    // K of 4 floors for M of 5: the stiffness file and field named
    let cfg = setup("bad-size", 4);
    let e = load_err(&cfg);
    assert_eq!(e.field, "building.stiffness", "{e}");
    assert_eq!(e.kind, K::Invalid, "{e}");
    let msg = e.to_string();
    assert!(msg.contains("k.csv"), "{msg}");
    // a file that is not there
    std::fs::remove_file(cfg.parent().unwrap().join("k.csv")).unwrap();
    let e = load_err(&cfg);
    assert_eq!(e.field, "building.stiffness", "{e}");
    assert_eq!(e.kind, K::MissingRecord, "{e}");
    assert!(e.to_string().contains("k.csv"), "{e}");
    // a mass file that is not a matrix
    write_matrices(cfg.parent().unwrap(), 5);
    std::fs::write(
        cfg.parent().unwrap().join("m.mtx"),
        "%%MatrixMarket matrix coordinate real general\n5 5 1\n1 1 x\n",
    )
    .unwrap();
    let e = load_err(&cfg);
    assert_eq!(e.field, "building.mass", "{e}");
    assert!(e.to_string().contains("m.mtx"), "{e}");
    let _ = std::fs::remove_dir_all(cfg.parent().unwrap());
}

/// configs/benchmark20.toml cut to El Centro 0.5 for 10 s (elastic) and the uncontrolled and
/// sample controllers, its paths absolute; without `hinges` when `hinged` is false.
fn benchmark20_elastic(hinged: bool) -> PathBuf {
    let root = common::workspace();
    let text = std::fs::read_to_string(root.join("configs/benchmark20.toml")).unwrap();
    let mut out = String::new();
    for block in text.split("\n[[") {
        let keep = block.starts_with("controllers]]\nname = \"uncontrolled\"")
            || block.starts_with("controllers]]\nname = \"sample-lqg\"")
            || block.starts_with("excitations]]\nname = \"elcentro-0.5\"")
            || !block.starts_with(['c', 'e']);
        if keep {
            if !out.is_empty() {
                out.push_str("\n[[");
            }
            out.push_str(block);
        }
    }
    let tag = if hinged { "hinged" } else { "linear" };
    let mut out = out
        .replace("name = \"benchmark20\"", &format!("name = \"b20-{tag}\""))
        .replace("duration_s = 100.0", "duration_s = 10.0")
        .replace(
            "= \"benchmark20/",
            &format!("= \"{}/configs/benchmark20/", root.display()),
        )
        .replace("= \"records/", &format!("= \"{}/records/", root.display()));
    if !hinged {
        out = common::replace_once(
            &out,
            &format!(
                "hinges = \"{}/configs/benchmark20/hinges.json\"\n",
                root.display()
            ),
            "",
        );
    }
    assert_eq!(out.matches("[[controllers]]").count(), 2);
    assert_eq!(out.matches("[[excitations]]").count(), 1);
    let dir = common::empty_dir(&format!("b20-{tag}"));
    let p = dir.join("b20.toml");
    std::fs::write(&p, out).unwrap();
    p
}

#[test]
fn the_frame_without_hinges_runs_as_the_elastic_frame_loop() {
    // where the frame stays elastic, the config's two loops are the same Newmark step: the
    // frame loop's (Newton on the hinges' elements) and the linear one's (K of the frame),
    // uncontrolled and with the sample controller (designed once: the building is the same)
    use xtask::general::{config, design, evaluate};
    let load = |hinged: bool| {
        let cfg = benchmark20_elastic(hinged);
        let exp = config::load(&cfg).unwrap_or_else(|e| panic!("{e}"));
        let _ = std::fs::remove_dir_all(cfg.parent().unwrap());
        exp
    };
    let (hinged, linear) = (load(true), load(false));
    assert!(hinged.plastic.is_some() && linear.plastic.is_none());
    let lqg = hinged
        .controllers
        .iter()
        .find(|c| c.name == "sample-lqg")
        .unwrap();
    let (law, info) = design::design(&hinged, lqg).unwrap();
    assert!(info.full_loop_stable);
    let counts = evaluate::Counts {
        devices: 25,
        sensors: 5,
        states: law.a.nrows(),
    };
    let weight = 1.0e8;
    let runs = |exp: &config::GeneralExperiment| {
        let case = &exp.cases[0];
        let unc = evaluate::run(exp, None, case, "uncontrolled").unwrap();
        let ctl = evaluate::run(exp, Some(&law), case, "sample-lqg").unwrap();
        let js = evaluate::criteria(&ctl, &unc, counts, weight);
        (unc, ctl, js)
    };
    let (a, b) = (runs(&hinged), runs(&linear));
    for (name, x, y) in [("uncontrolled", &a.0, &b.0), ("sample-lqg", &a.1, &b.1)] {
        let map = x.hinge_map.as_ref().unwrap();
        assert_eq!(map.plastic_connections(), 0, "{name}: elastic");
        assert!(y.hinge_map.is_none());
        let top = x.peak_drift_ratio.iter().copied().fold(0.0f64, f64::max);
        let gap = x
            .peak_drift_ratio
            .iter()
            .zip(&y.peak_drift_ratio)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
            / top;
        eprintln!("{name}: peak drift ratios differ by {gap:.1e} of the largest");
        assert!(gap <= 1e-10, "{name}: {gap:e}");
        let (dx, dy) = (&x.devices, &y.devices);
        for (key, p, q) in [
            ("f_max", dx.f_max, dy.f_max),
            ("power_max", dx.power_max, dy.power_max),
            ("x_max", dx.x_max, dy.x_max),
            ("base shear", x.responses.f_max, y.responses.f_max),
            ("acceleration", x.responses.xdd_max, y.responses.xdd_max),
        ] {
            assert!((p - q).abs() <= 1e-9 * p.abs(), "{name} {key}: {p} {q}");
        }
    }
    assert!(a.1.devices.f_max > 0.0, "the controller acts");
    let (ja, jb) = (a.2.values(), b.2.values());
    for k in (0..6).chain(10..14) {
        let (p, q) = (ja[k].unwrap(), jb[k].unwrap());
        assert!((p - q).abs() <= 1e-9 * p, "J{}: {p} {q}", k + 1);
    }
    // J7 and J10 on the elastic frame (J8, J9 need a yielding uncontrolled run), none without
    // hinges
    assert!(ja[6].is_some() && ja[9].is_some());
    assert!(jb[6..10].iter().all(Option::is_none), "{jb:?}");
}

/// The user building with one H-infinity design at the default sensor noise (0.01), devices
/// that never clip (1e12 N), no fragility check, at `substeps` Newmark steps per record step
/// (None: the field left out).
fn newmark_config(tag: &str, substeps: Option<&str>) -> PathBuf {
    let text = config_text()
        .replace("capacity_n = 1e7", "capacity_n = 1e12")
        .replace("noise_gain = 1.0\n", "")
        .replace(
            "design_modes = 5\n",
            &match substeps {
                Some(s) => format!("design_modes = 5\nsubsteps = {s}\n"),
                None => "design_modes = 5\n".into(),
            },
        );
    // only the uncontrolled building and the H-infinity design
    let text = match text.find("[[controllers]]\nname = \"lqg\"") {
        Some(i) => {
            let rest = &text[i..];
            let end = rest.find("[[excitations]]").unwrap();
            format!("{}{}", &text[..i], &rest[end..])
        }
        None => panic!("the config lost its lqg"),
    };
    let text = format!("{text}\n[controller_fragility]\nbuildings = 0\n");
    let dir = common::empty_dir(tag);
    write_matrices(&dir, 5);
    let cfg = dir.join("user5.toml");
    std::fs::write(&cfg, text).unwrap();
    cfg
}

fn controller<'a>(s: &'a Value, name: &str) -> &'a Value {
    s["controllers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap()
}

#[test]
fn a_loop_the_runs_newmark_step_destabilises_is_a_verdict_that_substeps_clear() {
    // at one Newmark step per record step the design's exact (ZOH) sampled loop is stable but
    // the loop the runs integrate is not, and the run grows past the building's height
    let cfg = newmark_config("newmark-1", None);
    let out = common::tmp_dir("newmark-1-out");
    let done = xtask::run_general(&cfg, &common::quiet(&out)).unwrap();
    assert!(done.failed, "the diverged run is a run that did not finish");
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let c = controller(&s, "hinf-sync");
    eprintln!(
        "substeps 1: ZOH radius {}, Newmark radius {}",
        c["full_loop_spectral_radius"], c["integrator_loop_spectral_radius"]
    );
    assert_eq!(c["full_loop_stable"], true);
    assert_eq!(c["integrator_loop_stable"], false);
    assert!(c["integrator_loop_spectral_radius"].as_f64().unwrap() > 1.0);
    let run = common::run_of(&s, "hinf-sync", "elcentro");
    assert_eq!(run["status"], "diverged", "{}", run["message"]);
    assert!(
        run["message"]
            .as_str()
            .unwrap()
            .contains("divergence bound of 18."),
        "{}",
        run["message"]
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let top: Vec<&str> = report
        .lines()
        .take_while(|l| !l.starts_with("Building:"))
        .collect();
    let verdict = |tag: &str| {
        top.iter()
            .any(|l| l.starts_with(tag) && l.contains("hinf-sync"))
    };
    assert!(verdict("**UNSTABLE IN THE RUNS**"), "{report}");
    assert!(verdict("**DIVERGED**"), "{report}");
    assert!(report.contains("raise `building.substeps`"), "{report}");
    // the terminal's verdicts are the report's
    assert!(
        done.screen_summary.contains("**UNSTABLE IN THE RUNS**"),
        "{}",
        done.screen_summary
    );
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(cfg.parent().unwrap());

    // two steps per record step: the same design (the substeps do not enter it), a stable
    // loop in the runs, a run that acts
    let cfg = newmark_config("newmark-2", Some("2"));
    let out = common::tmp_dir("newmark-2-out");
    let done = xtask::run_general(&cfg, &common::quiet(&out)).unwrap();
    assert!(!done.failed, "{}", done.screen_summary);
    let s2: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let c2 = controller(&s2, "hinf-sync");
    eprintln!(
        "substeps 2: Newmark radius {}",
        c2["integrator_loop_spectral_radius"]
    );
    assert_eq!(
        c2["full_loop_spectral_radius"],
        c["full_loop_spectral_radius"]
    );
    assert_eq!(c2["integrator_loop_stable"], true);
    let j1 = s2["criteria"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["controller"] == "hinf-sync")
        .unwrap()["by_excitation"][0]["J1"]
        .as_f64()
        .unwrap();
    eprintln!("substeps 2: J1 {j1}");
    assert!(j1 < 1.0, "{j1}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(!report.contains("**UNSTABLE"), "{report}");
    assert!(!report.contains("**DIVERGED"), "{report}");
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(cfg.parent().unwrap());

    // and more substeps keep it stable (the loop alone, not the runs)
    let cfg = newmark_config("newmark-10", Some("10"));
    let exp = xtask::general::config::load(&cfg).unwrap();
    let hinf = exp
        .controllers
        .iter()
        .find(|c| c.name == "hinf-sync")
        .unwrap();
    let (_, info) = xtask::general::design::design(&exp, hinf).unwrap();
    eprintln!(
        "substeps 10: Newmark radius {}",
        info.integrator_loop_spectral_radius
    );
    assert!(info.integrator_loop_stable);
    let _ = std::fs::remove_dir_all(cfg.parent().unwrap());
}

#[test]
fn substeps_out_of_range_name_the_file_and_the_field() {
    use xtask::config::ConfigErrorKind as K;
    for bad in ["0", "1001"] {
        let cfg = newmark_config(&format!("substeps-{bad}"), Some(bad));
        let e = load_err(&cfg);
        assert_eq!(e.field, "building.substeps", "{e}");
        assert_eq!(e.kind, K::Invalid, "{e}");
        assert_eq!(e.file, cfg, "{e}");
        assert!(e.message.contains(bad), "{e}");
        let _ = std::fs::remove_dir_all(cfg.parent().unwrap());
    }
}

/// `synthesis = "sampled"` at a coarse sample time: the design in discrete time (plumb-synthesis
/// `hinfsyn_discrete` on the ZOH-sampled design model) keeps the sampled loop that the
/// continuous design, sampled afterwards, loses; on this building the design model is the
/// whole building (5 modes), so the sampled loop on the full building is the design's own.
#[test]
fn a_sampled_design_holds_the_loop_a_sampled_continuous_design_loses() {
    let text = config_text()
        .replace("noise_gain = 1.0\n", "noise_gain = 0.01\nsample_time_s = 0.05\n")
        .replace(
            "[[controllers]]\nname = \"lqg\"\nkind = \"benchmark_lqg\"\n",
            "[[controllers]]\nname = \"hinf-sampled\"\nkind = \"hinf\"\nsync = true\neffort_weight = 1.0\nnoise_gain = 0.01\nsample_time_s = 0.05\nsynthesis = \"sampled\"\n\n[[controllers]]\nname = \"hinf-rolloff\"\nkind = \"hinf\"\nsync = true\neffort_weight = 1.0\nnoise_gain = 0.01\nsample_time_s = 0.05\nsynthesis = \"sampled\"\neffort_rolloff_hz = 2.0\n",
        );
    let dir = common::empty_dir("sampled-synthesis");
    write_matrices(&dir, 5);
    let cfg = dir.join("user5.toml");
    std::fs::write(
        &cfg,
        format!("{text}\n[controller_fragility]\nbuildings = 0\n"),
    )
    .unwrap();
    let exp = xtask::general::config::load(&cfg).unwrap();
    let by = |name: &str| exp.controllers.iter().find(|c| c.name == name).unwrap();
    let (_, cont) = xtask::general::design::design(&exp, by("hinf-sync")).unwrap();
    let (law, samp) = xtask::general::design::design(&exp, by("hinf-sampled")).unwrap();
    eprintln!(
        "continuous then ZOH: gamma {:?}, full loop radius {}; sampled: gamma {:?}, radius {}",
        cont.gamma, cont.full_loop_spectral_radius, samp.gamma, samp.full_loop_spectral_radius
    );
    assert!(!cont.full_loop_stable, "{}", cont.full_loop_spectral_radius);
    assert!(samp.design_loop_stable && samp.full_loop_stable);
    assert_eq!(law.method, plumb_lti::Discretisation::Tustin);
    // the rolled-off effort weight: one more controller state per story, a level above the
    // flat weight's (the weight only grows), the loop kept
    let (_, roll) = xtask::general::design::design(&exp, by("hinf-rolloff")).unwrap();
    assert_eq!(roll.controller_states, samp.controller_states + 5);
    assert!(roll.gamma_opt.unwrap() >= samp.gamma_opt.unwrap() * (1.0 - 1e-4));
    assert!(roll.design_loop_stable && roll.full_loop_stable);
    // the sampled problem cannot do better than the continuous one (the hold only delays)
    assert!(samp.gamma_opt.unwrap() >= cont.gamma_opt.unwrap() * (1.0 - 1e-4));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_synthesis_or_effort_rolloff_names_the_field() {
    use xtask::config::ConfigErrorKind as K;
    for (field, bad, kind) in [
        ("synthesis", "\"exact\"", "hinf"),
        ("synthesis", "\"sampled\"", "benchmark_lqg"),
        ("effort_rolloff_hz", "0.0", "hinf"),
        ("effort_rolloff_hz", "80.0", "hinf"),
        ("effort_rolloff_ratio", "1.0", "hinf"),
        ("effort_rolloff_hz", "1.0", "benchmark_lqg"),
    ] {
        let extra = if field == "effort_rolloff_ratio" {
            format!("effort_rolloff_hz = 1.0\n{field} = {bad}\n")
        } else {
            format!("{field} = {bad}\n")
        };
        let text = config_text().replace(
            &format!("kind = \"{kind}\"\n"),
            &format!("kind = \"{kind}\"\n{extra}"),
        );
        let dir = common::empty_dir(&format!("synthesis-{field}-{kind}-{}", bad.len()));
        write_matrices(&dir, 5);
        let cfg = dir.join("user5.toml");
        std::fs::write(&cfg, text).unwrap();
        let e = load_err(&cfg);
        assert!(e.field.ends_with(field), "{field} = {bad} on {kind}: {e}");
        assert_eq!(e.kind, K::Invalid, "{e}");
        assert_eq!(e.file, cfg, "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// A state-space system's transfer matrix at `s = j w`, by nalgebra's LU (the oracle).
fn transfer_at(p: &plumb_lti::StateSpace, w: f64) -> nalgebra::DMatrix<nalgebra::Complex<f64>> {
    use nalgebra::{Complex, DMatrix};
    let c =
        |m: &Mat<f64>| DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| Complex::new(m[(i, j)], 0.0));
    let n = p.nstates();
    let shifted = DMatrix::<Complex<f64>>::identity(n, n) * Complex::new(0.0, w) - c(&p.a);
    let x = shifted.lu().solve(&c(&p.b)).unwrap();
    c(&p.c) * x + c(&p.d)
}

/// The regulated drift-ratio and absolute-acceleration rows and the Kanai-Tajimi ground
/// filter of an `hinf` design plant, against the closed forms of the user's own M, K and
/// Rayleigh damping: q(jw) = (K - w^2 M + jw C)^-1 (B0 u - M r a_g), a drift ratio
/// (q_i - q_(i-1)) / h_i, an absolute acceleration -w^2 q (+ a_g), the ground column shaped
/// by (2 z wg jw + wg^2) / (wg^2 - w^2 + 2 z wg jw).
#[test]
fn drift_ratio_and_acceleration_rows_and_the_ground_filter_match_the_closed_forms() {
    use nalgebra::{Complex, DMatrix};
    let (wd, wr, wa, fg, zg) = (0.5, 7.0, 0.3, 2.0, 0.4);
    let text = config_text().replace(
        "sync = true\neffort_weight = 1.0\nnoise_gain = 1.0\n",
        &format!(
            "displacement_weight = {wd}\ndrift_weight = {wr}\nabsolute_acceleration_weight = {wa}\nground_filter_hz = {fg}\nground_filter_damping = {zg}\neffort_weight = 1.0\nnoise_gain = 1.0\n"
        ),
    );
    let dir = common::empty_dir("shaped-hinf");
    write_matrices(&dir, 5);
    let cfg = dir.join("user5.toml");
    std::fs::write(
        &cfg,
        format!("{text}\n[controller_fragility]\nbuildings = 0\n"),
    )
    .unwrap();
    let exp = xtask::general::config::load(&cfg).unwrap();
    let c = exp
        .controllers
        .iter()
        .find(|c| c.name == "hinf-sync")
        .unwrap();
    let p = xtask::general::design::hinf_plant(&exp, c).unwrap();
    // [a_g; 3 noises; 5 forces] -> [5 displacements; 5 drift ratios; 5 accelerations; 5
    // efforts; 3 sensors]; the model's 10 states and the filter's 2
    assert_eq!((p.nstates(), p.ninputs(), p.noutputs()), (12, 9, 23));
    assert_eq!(p.output_names[5], "z_drift_ratio_story1");
    assert_eq!(p.output_names[10], "z_abs_acc_floor1");

    // the building's closed form (Rayleigh on modes 1 and 3 at 2 %, Chopra eq. 11.4.9)
    let m = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&MASSES));
    let k = DMatrix::from_fn(5, 5, |i, j| stiffness()[i][j]);
    let mh = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        5,
        MASSES.iter().map(|x| 1.0 / x.sqrt()),
    ));
    let mut w2: Vec<f64> = (&mh * &k * &mh)
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .collect();
    w2.sort_by(f64::total_cmp);
    let (w1, w3) = (w2[0].sqrt(), w2[2].sqrt());
    let (a0, a1) = (2.0 * 0.02 * w1 * w3 / (w1 + w3), 2.0 * 0.02 / (w1 + w3));
    let damping = &m * a0 + &k * a1;
    let b0 = DMatrix::from_fn(5, 5, |i, j| {
        1e6 * if i == j {
            1.0
        } else if i + 1 == j {
            -1.0
        } else {
            0.0
        }
    });
    let cx = |a: &DMatrix<f64>| a.map(|x| Complex::new(x, 0.0));
    let wgr = 2.0 * std::f64::consts::PI * fg;
    for w in [0.3, 1.7, 5.0, 12.0, 40.0] {
        let jw = Complex::new(0.0, w);
        let dyn_stiffness = cx(&k) - cx(&m) * Complex::new(w * w, 0.0) + cx(&damping) * jw;
        let lu = dyn_stiffness.lu();
        let q_u = lu.solve(&cx(&b0)).unwrap();
        let q_g = lu
            .solve(
                &(cx(&m)
                    * Complex::new(-1.0, 0.0)
                    * DMatrix::from_element(5, 1, Complex::new(1.0, 0.0))),
            )
            .unwrap();
        let kt =
            (jw * (2.0 * zg * wgr) + wgr * wgr) / (jw * jw + jw * (2.0 * zg * wgr) + wgr * wgr);
        let g = transfer_at(&p, w);
        // each block's error relative to its column's largest entry (scale-free: the
        // accelerations' static cancellation leaves small entries with absolute errors)
        let mut worst: f64 = 0.0;
        for (col, q, shape, acc_g) in std::iter::once((0, &q_g, kt, Complex::new(1.0, 0.0)))
            .chain((0..5).map(|j| (4 + j, &q_u, Complex::new(1.0, 0.0), Complex::new(0.0, 0.0))))
        {
            let qc = if col == 0 { 0 } else { col - 4 };
            let below = |i: usize| {
                if i == 0 {
                    Complex::new(0.0, 0.0)
                } else {
                    q[(i - 1, qc)]
                }
            };
            let blocks: [Vec<Complex<f64>>; 3] = [
                (0..5).map(|i| q[(i, qc)] * wd * shape).collect(),
                (0..5)
                    .map(|i| (q[(i, qc)] - below(i)) / HEIGHTS[i] * wr * shape)
                    .collect(),
                (0..5)
                    .map(|i| (q[(i, qc)] * (-w * w) + acc_g) * wa * shape)
                    .collect(),
            ];
            for (b, expect) in blocks.iter().enumerate() {
                let scale = expect.iter().map(|x| x.norm()).fold(0.0, f64::max);
                for (i, x) in expect.iter().enumerate() {
                    worst = worst.max((g[(5 * b + i, col)] - x).norm() / scale);
                }
            }
        }
        assert!(worst < 1e-9, "w {w}: worst relative error {worst:e}");
    }
    // the design with these rows keeps its loops
    let (_, info) = xtask::general::design::design(&exp, c).unwrap();
    assert_eq!(info.controller_states, 12);
    assert!(info.design_loop_stable && info.full_loop_stable, "{info:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_drift_acceleration_or_ground_filter_key_names_the_field() {
    use xtask::config::ConfigErrorKind as K;
    for (field, bad, kind) in [
        ("drift_weight", "-1.0", "hinf"),
        ("absolute_acceleration_weight", "nan", "hinf"),
        ("ground_filter_hz", "0.0", "hinf"),
        ("ground_filter_hz", "60.0", "hinf"),
        ("ground_filter_damping", "0.0", "hinf"),
        ("ground_filter_damping", "0.5", "hinf"),
        ("drift_weight", "1.0", "benchmark_lqg"),
        ("ground_filter_hz", "1.0", "none"),
    ] {
        // a damping needs its frequency, except where the frequency alone is refused
        let extra = if field == "ground_filter_damping" && bad == "0.0" {
            format!("ground_filter_hz = 1.0\n{field} = {bad}\n")
        } else {
            format!("{field} = {bad}\n")
        };
        let text = config_text().replace(
            &format!("kind = \"{kind}\"\n"),
            &format!("kind = \"{kind}\"\n{extra}"),
        );
        let dir = common::empty_dir(&format!("shaped-{field}-{kind}-{}", bad.len()));
        write_matrices(&dir, 5);
        let cfg = dir.join("user5.toml");
        std::fs::write(&cfg, text).unwrap();
        let e = load_err(&cfg);
        assert!(
            e.field.ends_with(field) || (kind != "hinf" && e.field.ends_with("kind")),
            "{field} = {bad} on {kind}: {e}"
        );
        assert_eq!(e.kind, K::Invalid, "{e}");
        assert_eq!(e.file, cfg, "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
