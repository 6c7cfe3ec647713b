//! The benchmark evaluation criteria, frequency responses and warnings: the criteria in
//! summary.json follow from the history files; the base shear from the floor masses and
//! accelerations equals the first story's spring, damper and actuator forces; an SDOF
//! frequency response and its peak match the closed form; the recorded measurements equal
//! the closed loop's own; the motivating 10-story case warns; every number of report.md is
//! in summary.json.

#![allow(clippy::needless_range_loop)]

mod common;
use common::{quiet, read_csv, workspace};

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use serde_json::Value;
use xtask::config;

/// The output folder of a run: one per config under cargo's test scratch folder, replaced by
/// the next run (the shared runs stay after the tests for a look, and do not pile up).
fn tmp_dir(tag: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("criteria-{tag}"));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A shipped config with every record cut to its first `seconds` seconds.
fn shipped(name: &str, seconds: f64) -> String {
    let text = std::fs::read_to_string(workspace().join(format!("configs/{name}.toml"))).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        out.push_str(line);
        out.push('\n');
        if line.starts_with("file = \"records/") {
            out.push_str(&format!("window_s = [0.0, {seconds}]\n"));
        }
    }
    out
}

/// Runs config text as `configs/<name>.toml`; returns the output folder and summary.json.
fn run(name: &str, text: &str) -> (PathBuf, Value, xtask::Completed) {
    let exp = config::parse(&workspace().join(format!("configs/{name}.toml")), text)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let out = tmp_dir(name);
    let opts = quiet(&out);
    let done = xtask::run_experiment(&exp, &out, &opts).unwrap();
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (out, s, done)
}

/// A run shared by the tests of this file (each config runs once, into its own folder).
struct Ran {
    out: PathBuf,
    s: Value,
    done: xtask::Completed,
}

/// configs/ten_story.toml, records cut to 12 s.
fn ten_story() -> &'static Ran {
    static RAN: OnceLock<Ran> = OnceLock::new();
    RAN.get_or_init(|| {
        let (out, s, done) = run("ten_story", &shipped("ten_story", 12.0));
        Ran { out, s, done }
    })
}

/// configs/paper.toml, records cut to 10 s.
fn paper() -> &'static Ran {
    static RAN: OnceLock<Ran> = OnceLock::new();
    RAN.get_or_init(|| {
        let (out, s, done) = run("paper", &shipped("paper", 10.0));
        Ran { out, s, done }
    })
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

fn close(what: &str, a: f64, b: f64, rel: f64) {
    let scale = a.abs().max(b.abs());
    assert!(
        (a - b).abs() <= rel * scale + 1e-300,
        "{what}: {a:e} against {b:e}"
    );
}

/// The measures of one run recomputed from its history file: (peak drift ratio, peak
/// acceleration, peak base shear, rms drift ratio, rms acceleration, rms base shear, peak
/// force / weight, peak stroke, peak power, rms power).
fn measures(h: &HashMap<String, Vec<f64>>, s: &Value) -> [f64; 10] {
    let st = &s["structure"];
    let heights = f64s(&st["heights_m"]);
    let masses = f64s(&st["masses_kg"]);
    let n = heights.len();
    let col = |name: String| h.get(&name).unwrap_or_else(|| panic!("column {name}"));
    let drift: Vec<&Vec<f64>> = (1..=n).map(|j| col(format!("drift_story{j}_m"))).collect();
    let acc: Vec<&Vec<f64>> = (1..=n)
        .map(|i| col(format!("acc_abs_floor{i}_mps2")))
        .collect();
    let vel: Vec<&Vec<f64>> = (1..=n).map(|i| col(format!("vel_floor{i}_mps"))).collect();
    let len = drift[0].len();
    let shear: Vec<f64> = (0..len)
        .map(|k| (0..n).map(|i| masses[i] * acc[i][k]).sum())
        .collect();
    let max_over = |f: &dyn Fn(usize) -> f64| (0..n).map(f).fold(0.0, f64::max);
    let weight = 9.80665 * masses.iter().sum::<f64>();
    // Actuator stories are those with a control column.
    let stories: Vec<usize> = (1..=n)
        .filter(|j| h.keys().any(|k| k.starts_with(&format!("u_story{j}_"))))
        .collect();
    let force: Vec<&Vec<f64>> = (1..=n).map(|j| col(format!("force_story{j}_N"))).collect();
    let controlled = stories
        .iter()
        .any(|&j| force[j - 1].iter().any(|f| *f != 0.0));
    let (mut fw, mut stroke, mut pp, mut pr) = (0.0, 0.0, 0.0, 0.0);
    if controlled {
        fw = stories
            .iter()
            .map(|&j| peak(force[j - 1]) / weight)
            .fold(0.0, f64::max);
        stroke = stories
            .iter()
            .map(|&j| peak(drift[j - 1]))
            .fold(0.0, f64::max);
        let p: Vec<f64> = (0..len)
            .map(|k| {
                stories
                    .iter()
                    .map(|&j| {
                        let below = if j > 1 { vel[j - 2][k] } else { 0.0 };
                        (force[j - 1][k] * (vel[j - 1][k] - below)).abs()
                    })
                    .sum()
            })
            .collect();
        pp = peak(&p);
        pr = rms(&p);
    }
    [
        max_over(&|j| peak(drift[j]) / heights[j]),
        max_over(&|i| peak(acc[i])),
        peak(&shear),
        max_over(&|j| rms(drift[j]) / heights[j]),
        max_over(&|i| rms(acc[i])),
        rms(&shear),
        fw,
        stroke,
        pp,
        pr,
    ]
}

const MEASURES: [&str; 10] = [
    "peak_drift_ratio",
    "peak_acceleration_mps2",
    "peak_base_shear_N",
    "rms_drift_ratio",
    "rms_acceleration_mps2",
    "rms_base_shear_N",
    "peak_force_over_weight",
    "peak_stroke_m",
    "peak_power_W",
    "rms_power_W",
];

const RATIOS: [&str; 6] = [
    "peak_drift_ratio",
    "peak_acceleration",
    "peak_base_shear",
    "normed_drift_ratio",
    "normed_acceleration",
    "normed_base_shear",
];

#[test]
fn criteria_follow_from_the_history_files() {
    let Ran { out, s, .. } = ten_story();
    let runs = s["runs"].as_array().unwrap();
    let mut by_run: HashMap<(String, String), [f64; 10]> = HashMap::new();
    for r in runs {
        let h = read_csv(&out.join(r["history_file"].as_str().unwrap()));
        let m = measures(&h, s);
        for (k, name) in MEASURES.iter().enumerate() {
            let summary = r["benchmark"][name].as_f64().unwrap();
            close(
                &format!("{} {name}", r["history_file"]),
                summary,
                m[k],
                1e-9,
            );
        }
        let key = (
            r["controller"].as_str().unwrap().to_owned(),
            r["excitation"].as_str().unwrap().to_owned(),
        );
        by_run.insert(key, m);
    }
    let excitations: Vec<String> = s["excitations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["name"].as_str().unwrap().to_owned())
        .collect();
    let criteria = s["criteria"].as_array().unwrap();
    assert_eq!(criteria.len(), 4);
    for c in criteria {
        let keys: Vec<&str> = c.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        let mut expected = vec![
            "controller",
            "peak_drift_ratio",
            "peak_acceleration",
            "peak_base_shear",
            "normed_drift_ratio",
            "normed_acceleration",
            "normed_base_shear",
            "peak_force_over_weight",
            "peak_stroke_m",
            "peak_power_W",
            "normed_power_W",
            "devices",
            "sensors",
            "controller_order",
        ];
        let mut got = keys.clone();
        got.sort_unstable();
        expected.sort_unstable();
        assert_eq!(got, expected, "the keys of `criteria`");
        let name = c["controller"].as_str().unwrap();
        let m = |e: &str| by_run[&(name.to_owned(), e.to_owned())];
        let base = |e: &str| by_run[&("uncontrolled".to_owned(), e.to_owned())];
        // Ratio k: measure k (peaks 0-2, rms 3-5) over the uncontrolled one, largest over the
        // excitations.
        for (k, key) in RATIOS.iter().enumerate() {
            let want = excitations
                .iter()
                .map(|e| m(e)[k] / base(e)[k])
                .fold(0.0, f64::max);
            close(
                &format!("{name} {key}"),
                c[key].as_f64().unwrap(),
                want,
                1e-9,
            );
        }
        for (k, key) in [
            (6, "peak_force_over_weight"),
            (7, "peak_stroke_m"),
            (8, "peak_power_W"),
            (9, "normed_power_W"),
        ] {
            let want = excitations.iter().map(|e| m(e)[k]).fold(0.0, f64::max);
            close(
                &format!("{name} {key}"),
                c[key].as_f64().unwrap(),
                want,
                1e-9,
            );
        }
        let (devices, sensors, order) = if name == "uncontrolled" {
            (0, 0, 0)
        } else {
            (3, 3, 20)
        };
        assert_eq!(c["devices"], devices, "{name}");
        assert_eq!(c["sensors"], sensors, "{name}");
        assert_eq!(c["controller_order"], order, "{name}");
    }
}

/// The base shear sum_i m_i a_i (floor masses, absolute accelerations) is the force through
/// the first story: -(k_1 d_1 + 1'C q') + f_1 (the springs of the stories above cancel in the
/// sum, so do the inter-story actuators except the first story's, which pushes on the
/// ground), computed from the config's k_1 and C and the drifts, velocities and forces of
/// the history files.
#[test]
fn base_shear_from_the_floor_masses_equals_the_first_story_forces() {
    let Ran { out, s, done } = paper();
    let exp = config::parse(
        &workspace().join("configs/paper.toml"),
        &shipped("paper", 10.0),
    )
    .unwrap();
    let n = 5;
    let k1 = exp.structure.stiffnesses_n_per_m[0];
    let c = match &exp.structure.damping {
        plumb_structure::Damping::Matrix(c) => c.clone(),
        other => panic!("paper damping {other:?}"),
    };
    let colsum: Vec<f64> = (0..n).map(|j| (0..n).map(|i| c[(i, j)]).sum()).collect();
    let masses = &exp.structure.masses_kg;
    for r in s["runs"].as_array().unwrap() {
        let h = read_csv(&out.join(r["history_file"].as_str().unwrap()));
        let len = h["time_s"].len();
        let inertia: Vec<f64> = (0..len)
            .map(|k| {
                (1..=n)
                    .map(|i| masses[i - 1] * h[&format!("acc_abs_floor{i}_mps2")][k])
                    .sum()
            })
            .collect();
        let first: Vec<f64> = (0..len)
            .map(|k| {
                let damper: f64 = (1..=n)
                    .map(|i| colsum[i - 1] * h[&format!("vel_floor{i}_mps")][k])
                    .sum();
                -(k1 * h["drift_story1_m"][k] + damper) + h["force_story1_N"][k]
            })
            .collect();
        let scale = peak(&inertia);
        let worst = inertia
            .iter()
            .zip(&first)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            worst <= 1e-8 * scale,
            "{}: base shear differs by {worst:e} of {scale:e}",
            r["history_file"]
        );
        close(
            "peak base shear",
            r["benchmark"]["peak_base_shear_N"].as_f64().unwrap(),
            peak(&first),
            1e-8,
        );
    }
    // The report's criteria table is summary.json's.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Evaluation criteria"));
    assert_eq!(done.summary.criteria.len(), done.summary.controllers.len());
}

/// One story of mass m, stiffness k and damping ratio zeta: |drift / a_g|(w) =
/// 1 / |k/m - w^2 + 2 i zeta wn w| at every frequency of the CSV, and the peak (the
/// H-infinity norm) 1 / (2 zeta sqrt(1 - zeta^2) wn^2) at wn sqrt(1 - 2 zeta^2).
#[test]
fn sdof_frequency_response_matches_the_closed_form() {
    let (m, k, zeta): (f64, f64, f64) = (2.0e5, 8.0e7, 0.05);
    let text = format!(
        r#"name = "sdof"
[structure]
masses_kg = [{m}]
stiffnesses_n_per_m = [{k}]
heights_m = [3.0]
[structure.damping]
kind = "modal"
ratios = [{zeta}]
[sensors]
kind = "absolute_acceleration"
floors = [1]
[[controllers]]
name = "uncontrolled"
kind = "none"
[[controllers]]
name = "lqg"
kind = "lqg"
[[excitations]]
name = "sine"
kind = "harmonic"
amplitude_mps2 = 1.0
omega_rad_s = 10.0
duration_s = 2.0
[[figures]]
file = "fr"
kind = "frequency_response"
quantity = "drift"
[[figures]]
file = "design"
kind = "frequency_response"
loop = "design"
"#
    );
    let (out, s, _) = run("sdof", &text);
    let wn = (k / m).sqrt();
    let h = read_csv(&out.join("frequency_responses/fr.csv"));
    let w = &h["frequency_rad_s"];
    let g = &h["uncontrolled_s2"];
    assert!(w.len() > 100 && w.windows(2).all(|p| p[1] > p[0]));
    assert!(
        w.iter().any(|x| (x - wn).abs() < 1e-9 * wn),
        "wn on the grid"
    );
    for (x, y) in w.iter().zip(g) {
        let re = wn * wn - x * x;
        let im = 2.0 * zeta * wn * x;
        close("|G(jw)|", *y, 1.0 / (re * re + im * im).sqrt(), 1e-9);
    }
    let fr = &s["frequency_responses"][0];
    assert_eq!(fr["response"], "drift");
    let curve = &fr["curves"][0];
    assert_eq!(curve["controller"], "uncontrolled");
    let norm = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt() * wn * wn);
    close(
        "H-infinity norm",
        curve["hinf_norm"].as_f64().unwrap(),
        norm,
        1e-7,
    );
    close(
        "peak frequency",
        curve["peak_frequency_rad_s"].as_f64().unwrap(),
        wn * (1.0 - 2.0 * zeta * zeta).sqrt(),
        1e-4,
    );
    // The design loop: its curve never exceeds its norm, which is the achieved norm of the
    // design.
    let d = read_csv(&out.join("frequency_responses/design.csv"));
    let dn = s["frequency_responses"][1]["curves"][0]["hinf_norm"]
        .as_f64()
        .unwrap();
    close(
        "design loop norm",
        dn,
        s["controllers"][1]["achieved_hinf_norm"].as_f64().unwrap(),
        1e-6,
    );
    let top = d["lqg_1"].iter().fold(0.0, |a: f64, b| a.max(*b));
    assert!(
        top <= dn * (1.0 + 1e-9) && top >= dn * (1.0 - 1e-3),
        "{top} {dn}"
    );
    let _ = std::fs::remove_dir_all(out);
}

/// The measurements y written beside the responses are the closed loop's own outputs y:
/// plumb-sim's ClosedLoop records them directly (`record_measurements`), the runner computes
/// them from the recorded state, inputs and forces; with sensor noise and f(t) acting.
#[test]
fn measurements_equal_the_closed_loops_own() {
    let text = shipped("paper", 4.0).replace(
        "unmodelled = true     # f(t) = 0.02 sin(10 t) acts",
        "unmodelled = true\nsensor_noise_rms = 0.5\nnoise_seed = 3",
    );
    let exp = config::parse(&workspace().join("configs/paper.toml"), &text).unwrap();
    let model = xtask::model::nominal_model(&exp).unwrap();
    let c = exp
        .controllers
        .iter()
        .position(|c| c.name == "hinf")
        .unwrap();
    let d = xtask::design::design(&exp, &model, c, &xtask::design::Shaping::of(&exp)).unwrap();
    let e = exp
        .excitations
        .iter()
        .position(|e| e.name == "elcentro-f")
        .unwrap();
    let sig = xtask::excite::signals(&exp, &exp.excitations[e]).unwrap();
    assert!(sig.noise.is_some() && sig.f.is_some());
    let lp = d.run_loop(&exp, &model, &config::Device::Linear).unwrap();
    let h = lp.simulate(&sig).unwrap();
    let ours = lp.measurements(&h, &sig).unwrap();
    // The reference: the same loop, built and simulated by plumb-sim with y recorded.
    let p = d.run_plant(&exp, &model).unwrap();
    let physical = model.physical_outputs().unwrap();
    let cl = plumb_sim::ClosedLoop::new(&p.sys, p.nmeas, p.ncon, &physical, d.controller.as_ref())
        .unwrap();
    let mut ex = plumb_sim::Disturbance::ground(sig.dt, sig.ground.clone());
    for (name, v) in model.names.noise.iter().zip(sig.noise.as_ref().unwrap()) {
        ex = ex.with_channel(plumb_sim::Channel::Name(name.clone()), v.clone());
    }
    ex = ex.with_channel(
        plumb_sim::Channel::Name(xtask::plant::F_INPUT.to_owned()),
        sig.f.clone().unwrap(),
    );
    let mut opts = plumb_sim::ClosedLoopOptions::default();
    opts.record_measurements = true;
    let reference = cl.simulate(&ex, &opts).unwrap();
    assert_eq!(ours.len(), 3);
    // The measurements are the last outputs recorded; their names repeat the physical
    // outputs' (`acc_abs_floor1`), so they are taken by position.
    let first_y = reference.names.len() - ours.len();
    for (j, (y, name)) in ours.iter().zip(p.measurement_names()).enumerate() {
        assert_eq!(y.name, format!("y_{name}"));
        assert_eq!(y.unit, "m/s^2");
        assert_eq!(&reference.names[first_y + j], name);
        let r = &reference.signals[first_y + j];
        // noise acts: the measurement is not the physical acceleration
        let physical = reference.signal(name).unwrap();
        let noise_free = physical
            .iter()
            .zip(r)
            .all(|(a, b)| (a - b).abs() <= 1e-3 * peak(physical));
        assert!(!noise_free, "{name}: the noise does not show");
        let scale = peak(r);
        let worst = y
            .values
            .iter()
            .zip(r)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(worst <= 1e-9 * scale, "{name}: {worst:e} of {scale:e}");
    }
}

/// The issue's 10-story case (shortened): both H-infinity designs raise the peaks above
/// uncontrolled, ask for about the building's weight, and drift more than LQG; each warning
/// says what to change. The seed study's synchronised H-infinity design raises nothing.
#[test]
fn the_ten_story_case_warns_and_says_what_to_change() {
    let Ran { out, s, done } = ten_story();
    let warnings: Vec<String> = done
        .summary
        .warnings
        .iter()
        .map(|w| format!("{} | {}", w.message, w.hint.clone().unwrap_or_default()))
        .collect();
    let find = |needle: &str, who: &str| {
        warnings
            .iter()
            .find(|w| w.contains(needle) && w.contains(who))
            .unwrap_or_else(|| panic!("no warning `{needle}` for {who}: {warnings:#?}"))
    };
    for who in ["`hinf`", "`hinf-sync`"] {
        for w in [
            find("raises the building's peak response", who),
            find("of the building's weight", who),
            find("larger peak drift than LQG design `lqg`", who),
        ] {
            assert!(
                w.contains("regulated.effort_weight") && w.contains("actuators.stories"),
                "{w}"
            );
        }
    }
    let crit = &s["criteria"][2];
    assert_eq!(crit["controller"], "hinf");
    assert!(crit["peak_drift_ratio"].as_f64().unwrap() > 1.0);
    assert!(crit["peak_force_over_weight"].as_f64().unwrap() > 0.1);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Warnings") && md.contains("raises the building's peak response"));

    let Ran { s, .. } = paper();
    for w in s["warnings"].as_array().unwrap() {
        let m = w["message"].as_str().unwrap();
        assert!(
            !(m.contains("raises") && m.contains("`hinf-sync`")),
            "the seed's hinf-sync reduces every peak: {m}"
        );
    }
}

/// Every number of report.md, outside headings, figure links and code spans, is a number of
/// summary.json, to the digits shown (a percentage may be a fraction of summary.json times
/// 100, a length in mm, a force in kN, a power in kW and an energy in kJ a thousandth or a
/// thousand times summary.json's m, N, W and J); small integers (stories, floors, counts) and the years of references are not looked
/// for.
#[test]
fn every_number_of_the_report_is_in_the_summary() {
    let Ran { out, s, .. } = paper();
    let mut numbers = Vec::new();
    collect(s, &mut numbers);
    numbers.sort_by(f64::total_cmp);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let mut missing = Vec::new();
    for line in md.lines() {
        if line.starts_with('#') || line.starts_with("![") || line.starts_with("Configuration") {
            continue;
        }
        let text = strip_code(line);
        for (tok, percent) in tokens(&text) {
            let Ok(v) = tok.parse::<f64>() else { continue };
            if v.fract() == 0.0 && v.abs() < 100.0 && !tok.contains('.') {
                continue;
            }
            // the years of the references cited (Spencer, Dyke & Deoskar 1998)
            if !tok.contains('.') && !tok.contains('e') && (1950.0..=2030.0).contains(&v) {
                continue;
            }
            let tol = half_ulp(&tok);
            // in the unit shown: summary.json's m, N, W, J are mm, kN, kW, kJ in the report
            let found_in = |x: f64, scale: f64| {
                let (x, tol) = (x * scale, tol * scale);
                let i = numbers.partition_point(|y| *y < x - tol);
                numbers.get(i).is_some_and(|y| (y - x).abs() <= tol)
            };
            let found = |x: f64| found_in(x, 1.0) || found_in(x, 1e-3) || found_in(x, 1e3);
            let ok = found(v) || found(-v) || (percent && (found(v / 100.0) || found(-v / 100.0)));
            if !ok {
                missing.push(format!("{tok} in: {line}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "numbers of report.md not in summary.json:\n{}",
        missing.join("\n")
    );
}

fn collect(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Number(n) => out.push(n.as_f64().unwrap()),
        Value::Array(a) => a.iter().for_each(|x| collect(x, out)),
        Value::Object(o) => o.values().for_each(|x| collect(x, out)),
        Value::String(t) => {
            for (tok, _) in tokens(t) {
                if let Ok(x) = tok.parse::<f64>() {
                    out.push(x);
                }
            }
        }
        _ => {}
    }
}

/// The line without `code spans` (names, config fields).
fn strip_code(line: &str) -> String {
    line.split('`')
        .enumerate()
        .filter(|(i, _)| i % 2 == 0)
        .map(|(_, s)| s)
        .collect::<Vec<_>>()
        .join(" ")
}

/// Number tokens (with an exponent) and whether a `%` follows.
fn tokens(text: &str) -> Vec<(String, bool)> {
    let b: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == '-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        let after_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == '_');
        if !starts || after_word {
            i += 1;
            continue;
        }
        let mut j = i + 1;
        while j < b.len()
            && (b[j].is_ascii_digit()
                || (b[j] == '.' && j + 1 < b.len() && b[j + 1].is_ascii_digit())
                || (b[j] == 'e'
                    && j + 1 < b.len()
                    && (b[j + 1].is_ascii_digit() || b[j + 1] == '-')))
        {
            if b[j] == 'e' && b[j + 1] == '-' {
                j += 1;
            }
            j += 1;
        }
        if j < b.len() && (b[j].is_ascii_alphabetic() || b[j] == '_') {
            // Part of a name (w1, J13, fig06, 0.4g).
            while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == '_') {
                j += 1;
            }
            i = j;
            continue;
        }
        let tok: String = b[i..j].iter().collect();
        let rest: String = b[j..].iter().take(2).collect();
        out.push((tok, rest.trim_start().starts_with('%')));
        i = j;
    }
    out
}

/// Half a unit in the last digit shown (plus a relative 1e-12).
fn half_ulp(tok: &str) -> f64 {
    let (mant, exp) = match tok.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (tok, 0),
    };
    let decimals = mant.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    let v: f64 = tok.parse().unwrap_or(0.0);
    0.5 * 10f64.powi(exp - decimals) * (1.0 + 1e-9) + 1e-12 * v.abs()
}

#[test]
fn the_criteria_fields_are_validated() {
    let paper = std::fs::read_to_string(workspace().join("configs/paper.toml")).unwrap();
    let parse = |t: &str| config::parse(&workspace().join("configs/paper.toml"), t);
    let e = parse(&format!(
        "{paper}\n[criteria]\nmax_force_over_weight = 0.0\n"
    ))
    .unwrap_err();
    assert_eq!(e.field, "criteria.max_force_over_weight", "{e}");
    let exp = parse(&format!(
        "{paper}\n[criteria]\nmax_force_over_weight = 10.0\n"
    ))
    .unwrap();
    assert!(exp
        .warnings
        .iter()
        .any(|w| w.field.as_deref() == Some("criteria.max_force_over_weight")));
    // No uncontrolled building: a warning that the ratios stay empty.
    let none = paper.replacen(
        "[[controllers]]\nname = \"uncontrolled\"\nkind = \"none\"\n",
        "",
        1,
    );
    let none = none.replace(
        "{ controller = \"uncontrolled\", excitation = \"elcentro\" }, ",
        "",
    );
    let none = none.replace(
        ", { controller = \"uncontrolled\", excitation = \"elcentro-f\" }",
        "",
    );
    let none = none.replace("controllers = [\"uncontrolled\", ", "controllers = [");
    let exp = parse(&none).unwrap_or_else(|e| panic!("{e}"));
    assert!(exp
        .warnings
        .iter()
        .any(|w| w.message.contains("no controller of kind `none`")));
    let fig = |body: &str| format!("{paper}\n[[figures]]\nfile = \"x\"\n{body}\n");
    for (body, field) in [
        ("kind = \"frequency_response\"\nquantity = \"force\"", "figures[12].quantity"),
        ("kind = \"frequency_response\"", "figures[12].quantity"),
        (
            "kind = \"frequency_response\"\nloop = \"design\"\nquantity = \"drift\"",
            "figures[12].quantity",
        ),
        (
            "kind = \"frequency_response\"\nloop = \"design\"\ncontrollers = [\"uncontrolled\"]",
            "figures[12].controllers",
        ),
        (
            "kind = \"time_history\"\nquantity = \"drift\"\nfloor = 1\nloop = \"design\"\nruns = [{ controller = \"lqg\", excitation = \"elcentro\" }]",
            "figures[12].loop",
        ),
        ("kind = \"criteria\"\nfloor = 2", "figures[12].floor"),
    ] {
        let e = parse(&fig(body)).unwrap_err();
        assert_eq!(e.field, field, "{body}: {e}");
    }
}
