//! Real devices and yielding stories from a config (a short devices.toml): the summary.json
//! fields of every run, saturation that bounds the forces, a yielding run's residual drift
//! against an independent integration of the same equations, located config errors, and
//! integration failures recorded with the run, the time and the state, the rest written.

mod common;
use common::{quiet, run_of, tmp_dir, workspace};

use xtask::config::{self, ConfigErrorKind};
use xtask::runner::run_experiment;

/// configs/devices.toml cut short: the first 4 s of El Centro (1x on the linear building,
/// 2x on the yielding one), 3 s of rest, four controllers.
fn small() -> String {
    let full = std::fs::read_to_string(workspace().join("configs/devices.toml")).unwrap();
    let head = &full[..full.find("[[controllers]]").unwrap()];
    let head = head
        .replace("free_vibration_s = 10.0", "free_vibration_s = 3.0")
        .replace("residual_window_s = 2.0", "residual_window_s = 1.0");
    format!(
        r#"{head}
[[controllers]]
name = "uncontrolled"
kind = "none"

[[controllers]]
name = "hinf-sync"
kind = "hinf"
sync = true

[[controllers]]
name = "hinf-sync-sat"
kind = "hinf"
sync = true
actuators = {{ saturate = true }}

[[controllers]]
name = "hinf-sync-first-order"
kind = "hinf"
sync = true
actuators = {{ saturate = true, model = "first_order", bandwidth_hz = 20.0 }}

[[controllers]]
name = "mr-clipped"
kind = "clipped_optimal"
primary = "hinf-sync"
mr_damper = {{ scale = 500.0 }}

[[excitations]]
name = "elcentro"
kind = "record"
file = "records/RSN6_IMPVALL_ELC180.AT2"
window_s = [0.0, 4.0]

[[excitations]]
name = "elcentro-2x-yielding"
kind = "record"
file = "records/RSN6_IMPVALL_ELC180.AT2"
window_s = [0.0, 4.0]
scale = 2.0
building = "yielding"

[[figures]]
file = "hysteresis"
kind = "hysteresis"
floor = 1
runs = [{{ controller = "uncontrolled", excitation = "elcentro-2x-yielding" }}]

[[figures]]
file = "mr_loop"
kind = "mr_damper"
controller = "mr-clipped"
against = "velocity"
"#
    )
}

fn parse(text: &str) -> Result<config::Experiment, config::ConfigError> {
    config::parse(&workspace().join("configs/devices-test.toml"), text)
}

#[test]
fn device_runs_carry_their_fields_and_saturation_bounds_the_force() {
    let exp = parse(&small()).unwrap();
    let out = tmp_dir("fields");
    let done = run_experiment(&exp, &out, &quiet(&out)).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let runs = json["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 10);
    let run = |c: &str, e: &str| run_of(&json, c, e);
    for r in runs {
        for k in [
            "actuator_capacity_N",
            "actuator_model",
            "building",
            "integrator",
            "residual_drift_m",
            "hysteretic_energy_J",
        ] {
            assert!(r.get(k).is_some(), "run {} lacks {k}", r["controller"]);
        }
    }
    // Linear runs: exact, no residual drift, no capacity limiting them.
    let lin = run("hinf-sync", "elcentro");
    assert_eq!(lin["integrator"], "exact_foh");
    assert!(lin["residual_drift_m"].is_null());
    assert!(lin["hysteretic_energy_J"].is_null());
    assert!(lin["actuator_capacity_N"].is_null());
    // The linear design asks for more than 1 MN somewhere ...
    let peak = |r: &serde_json::Value| {
        r["peak_force_N"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .fold(0.0_f64, f64::max)
    };
    assert!(peak(lin) > 1.2e6, "{}", peak(lin));
    // ... and the saturated runs never exceed the capacity, which they reach.
    for e in ["elcentro", "elcentro-2x-yielding"] {
        let sat = run("hinf-sync-sat", e);
        assert_eq!(sat["actuator_model"], "ideal");
        let cap = sat["actuator_capacity_N"].as_array().unwrap();
        assert_eq!(cap.len(), 5);
        assert!(cap.iter().all(|c| c.as_f64() == Some(1e6)));
        let p = peak(sat);
        assert!(p <= 1e6 * (1.0 + 1e-12) && p > 0.999e6, "{e}: peak {p}");
    }
    // The saturated run's force history, sample by sample.
    let csv = std::fs::read_to_string(out.join("histories/hinf-sync-sat__elcentro.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cols: Vec<usize> = (0..header.len())
        .filter(|&i| header[i].starts_with("force_story"))
        .collect();
    assert_eq!(cols.len(), 5, "{header:?}");
    let unit = if header[cols[0]].contains("MN") {
        1e6
    } else {
        1.0
    };
    let mut worst = 0.0_f64;
    for l in lines {
        let v: Vec<&str> = l.split(',').collect();
        for &c in &cols {
            worst = worst.max(v[c].parse::<f64>().unwrap().abs() * unit);
        }
    }
    assert!(worst <= 1e6 * (1.0 + 1e-12), "{worst}");
    // Device models and buildings as configured.
    assert_eq!(
        run("hinf-sync-first-order", "elcentro")["actuator_model"],
        "first_order"
    );
    let mr = run("mr-clipped", "elcentro");
    assert_eq!(mr["actuator_model"], "mr_damper");
    assert!(mr["actuator_capacity_N"].is_null());
    let y = run("uncontrolled", "elcentro-2x-yielding");
    assert_eq!(y["building"], "yielding");
    assert_eq!(y["residual_drift_m"].as_array().unwrap().len(), 5);
    let energy: f64 = y["hysteretic_energy_J"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .sum();
    assert!(energy > 0.0);
    // The yielding run's measured accelerations carry the story forces: y is the floor's
    // absolute acceleration, the central difference of its recorded velocity plus the
    // ground's, to the differences' error at the record step (RMS 4-5 % of y's here, 2-3 % on
    // the full record; y rebuilt from the elastic plant, without the stories' yielding, was off
    // by 53-88 %).
    let csv = std::fs::read_to_string(out.join("histories/uncontrolled__elcentro-2x-yielding.csv"))
        .unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let col = |name: &str| {
        let i = header.iter().position(|h| *h == name).unwrap();
        rows.iter().map(|r| r[i]).collect::<Vec<f64>>()
    };
    let (t, ground) = (col("time_s"), col("ground_acceleration_mps2"));
    let dt = t[1] - t[0];
    for floor in [1, 3, 5] {
        let v = col(&format!("vel_floor{floor}_mps"));
        let y = col(&format!("y_acc_abs_floor{floor}_mps2"));
        let rms = |e: &dyn Fn(usize) -> f64| {
            ((1..v.len() - 1).map(|k| e(k).powi(2)).sum::<f64>() / (v.len() - 2) as f64).sqrt()
        };
        let err = rms(&|k| (v[k + 1] - v[k - 1]) / (2.0 * dt) + ground[k] - y[k]);
        let size = rms(&|k| y[k]);
        eprintln!(
            "floor {floor}: y against the velocity's differences, RMS {err:.3e} of {size:.3e}"
        );
        assert!(err <= 0.1 * size, "floor {floor}: RMS {err} of {size}");
    }
    for f in ["hysteresis.svg", "mr_loop.svg", "report.md"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Devices and yielding stories"));
    assert_eq!(done.summary.runs.len(), 10);
    let _ = std::fs::remove_dir_all(&out);
}

/// The uncontrolled yielding building, integrated here without plumb-sim: M q'' + C q' +
/// (story forces) = -M 1 a_g with Bouc-Wen stories, classical RK4 at a twentieth of the record
/// step, the ground acceleration linear between samples, then the same rest; the residual
/// drift is the trapezoidal mean of the drift over the last window.
#[test]
fn yielding_residual_drift_matches_an_independent_integration() {
    let text = small();
    let exp = parse(&text).unwrap();
    let out = tmp_dir("residual");
    let done = run_experiment(&exp, &out, &quiet(&out)).unwrap();
    let run = done
        .summary
        .runs
        .iter()
        .find(|r| r.controller == "uncontrolled" && r.excitation == "elcentro-2x-yielding")
        .unwrap();
    let got = run.residual_drift_m.clone().unwrap();
    let got_energy = run.hysteretic_energy_j.clone().unwrap();

    let e = exp
        .excitations
        .iter()
        .position(|e| e.name == "elcentro-2x-yielding")
        .unwrap();
    let sig = xtask::excite::signals(&exp, &exp.excitations[e]).unwrap();
    let y = exp.yielding.as_ref().unwrap();
    let st = &exp.structure;
    let n = st.nfloors();
    let m = &st.masses_kg;
    let c = st.building.damping();
    let k = &st.stiffnesses_n_per_m;
    let (dy, alpha) = (0.015, 0.1);
    let (a, beta, gamma, nexp) = (1.0, 0.5, 0.5, 2.0);
    let dt = sig.dt;
    let rest = (y.free_vibration_s / dt).ceil() as usize;
    let mut ag = sig.ground.clone();
    ag.resize(ag.len() + rest, 0.0);
    // state: q (n), q' (n), z (n), hysteretic energy (n)
    let rhs = |t: f64, s: &[f64]| -> Vec<f64> {
        let i = ((t / dt).floor() as usize).min(ag.len() - 2);
        let frac = t / dt - i as f64;
        let g = ag[i] + frac * (ag[i + 1] - ag[i]);
        let (q, v, z) = (&s[..n], &s[n..2 * n], &s[2 * n..3 * n]);
        let drift = |x: &[f64], j: usize| if j == 0 { x[0] } else { x[j] - x[j - 1] };
        let f: Vec<f64> = (0..n)
            .map(|j| alpha * k[j] * drift(q, j) + (1.0 - alpha) * k[j] * dy * z[j])
            .collect();
        let mut ds = vec![0.0; 4 * n];
        for i in 0..n {
            let mut force = -f[i] + if i + 1 < n { f[i + 1] } else { 0.0 };
            for j in 0..n {
                force -= c[(i, j)] * v[j];
            }
            ds[i] = v[i];
            ds[n + i] = force / m[i] - g;
        }
        for j in 0..n {
            let dd = drift(v, j);
            let zr = (a - (beta * (dd * z[j]).signum() + gamma) * z[j].abs().powf(nexp)) * dd / dy;
            ds[2 * n + j] = zr;
            ds[3 * n + j] = (1.0 - alpha) * k[j] * dy * (z[j] * dd - dy * z[j] * zr / a);
        }
        ds
    };
    let sub = 20;
    let h = dt / sub as f64;
    let mut s = vec![0.0; 4 * n];
    let mut drifts: Vec<Vec<f64>> = vec![vec![0.0]; n];
    for step in 0..ag.len() - 1 {
        for r in 0..sub {
            let t = step as f64 * dt + r as f64 * h;
            let k1 = rhs(t, &s);
            let s2: Vec<f64> = s.iter().zip(&k1).map(|(x, d)| x + 0.5 * h * d).collect();
            let k2 = rhs(t + 0.5 * h, &s2);
            let s3: Vec<f64> = s.iter().zip(&k2).map(|(x, d)| x + 0.5 * h * d).collect();
            let k3 = rhs(t + 0.5 * h, &s3);
            let s4: Vec<f64> = s.iter().zip(&k3).map(|(x, d)| x + h * d).collect();
            let k4 = rhs(t + h, &s4);
            for i in 0..s.len() {
                s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        for j in 0..n {
            drifts[j].push(if j == 0 { s[0] } else { s[j] - s[j - 1] });
        }
    }
    let window = (y.residual_window_s / dt).round() as usize;
    let peak_drift = run.peak_drift_m.iter().fold(0.0_f64, |a, b| a.max(*b));
    for j in 0..n {
        let d = &drifts[j];
        let tail = &d[d.len() - 1 - window..];
        let mean = tail.windows(2).map(|w| 0.5 * (w[0] + w[1])).sum::<f64>() / window as f64;
        // Stated tolerances (DP45 at rtol 1e-6 against RK4 at dt/20, measured agreement
        // 1e-6 to 2e-5): residual drift to 5e-5 of the peak drift, hysteretic energy to 5e-4.
        assert!(
            (got[j] - mean).abs() <= 5e-5 * peak_drift,
            "story {}: residual drift {:e} vs independent {:e} (peak drift {peak_drift:e})",
            j + 1,
            got[j],
            mean
        );
        let e_ref = s[3 * n + j];
        assert!(
            (got_energy[j] - e_ref).abs() <= 5e-4 * e_ref.abs(),
            "story {}: hysteretic energy {} vs independent {e_ref}",
            j + 1,
            got_energy[j]
        );
    }
    // The building did yield: the residual drift is not a rounding error.
    assert!(got.iter().any(|r| r.abs() > 1e-4), "{got:?}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_device_fields_give_named_errors() {
    let text = small();
    let cases: Vec<(String, &str, ConfigErrorKind)> = vec![
        (
            text.replace("capacity_n = 1.0e6", ""),
            "controllers[2].actuators.saturate",
            ConfigErrorKind::MissingField,
        ),
        (
            text.replace("bandwidth_hz = 20.0", "bandwidth_hz = -20.0"),
            "controllers[3].actuators.bandwidth_hz",
            ConfigErrorKind::NonPositive,
        ),
        (
            text.replace("primary = \"hinf-sync\"", "primary = \"hinf-snyc\""),
            "controllers[4].primary",
            ConfigErrorKind::Reference,
        ),
        (
            text.replace("primary = \"hinf-sync\"", "primary = \"uncontrolled\""),
            "controllers[4].primary",
            ConfigErrorKind::Reference,
        ),
        (
            text.replace(
                "mr_damper = { scale = 500.0 }",
                "mr_damper = { scale = 0.0 }",
            ),
            "controllers[4].mr_damper.scale",
            ConfigErrorKind::NonPositive,
        ),
        (
            text.replace("yield_drift_m = 0.015", "yield_drift_m = [0.015, 0.015]"),
            "yielding.yield_drift_m",
            ConfigErrorKind::Length,
        ),
        (
            text.replace("post_yield_ratio = 0.1", "post_yield_ratio = 1.5"),
            "yielding.post_yield_ratio[0]",
            ConfigErrorKind::Invalid,
        ),
        (
            {
                let a = text.find("[yielding]").unwrap();
                let b = text[a..].find("[[controllers]]").unwrap() + a;
                format!("{}{}", &text[..a], &text[b..])
            },
            "excitations[1].building",
            ConfigErrorKind::Reference,
        ),
        (
            text.replacen(
                "sync = true\n",
                "sync = true\nmr_damper = { scale = 2.0 }\n",
                1,
            ),
            "controllers[1].mr_damper",
            ConfigErrorKind::Invalid,
        ),
    ];
    for (t, field, kind) in cases {
        let e = parse(&t)
            .err()
            .unwrap_or_else(|| panic!("{field}: accepted"));
        assert_eq!(e.field, field, "{e}");
        assert_eq!(e.kind, kind, "{e}");
        assert!(e.file.ends_with("devices-test.toml"), "{e}");
        assert!(e.line > 0, "{e}");
    }
}

#[test]
fn a_failed_integration_is_recorded_with_run_time_and_state_and_the_rest_written() {
    let text = format!("{}\n[evaluation]\nmax_steps = 40\n", small());
    let exp = parse(&text).unwrap();
    let out = tmp_dir("failure");
    let done = run_experiment(&exp, &out, &quiet(&out)).unwrap();
    let s = &done.summary;
    // every run through the evaluation loop ran out of steps; the exact linear runs did not
    let mut failed = 0;
    for r in &s.runs {
        let exact = r.excitation == "elcentro"
            && (r.controller == "hinf-sync" || r.controller == "uncontrolled");
        if exact {
            assert!(
                r.is_ok(),
                "{}@{}: {:?}",
                r.controller,
                r.excitation,
                r.message
            );
            continue;
        }
        failed += 1;
        assert_eq!(
            r.status,
            xtask::summary::RunStatus::Failed,
            "{}",
            r.controller
        );
        let m = r.message.as_deref().unwrap();
        assert!(m.contains("run '") && m.contains('@'), "{m}");
        assert!(m.contains("at t = ") && m.contains("step budget"), "{m}");
        let t = r.time.unwrap();
        assert!((0.0..8.0).contains(&t), "{t}");
        assert!(r.state.is_some(), "{m}");
    }
    assert_eq!(failed, 8);
    assert_eq!(s.failures.len(), 8);
    // written, with the failures at the top
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Failed runs and designs"));
    assert!(
        report.contains("**8 of 10 runs did not finish**"),
        "{report}"
    );
    assert!(out.join("histories/hinf-sync__elcentro.csv").is_file());
    let _ = std::fs::remove_dir_all(&out);
}

/// A building with an LQG design and two clipped-optimal controllers on it: `mr` with the
/// default damper (sized to the building), `mr-lab` with the laboratory damper of Spencer et
/// al. (1997) as published (`scale = 1`).
fn mr_text(name: &str, structure: &str) -> String {
    format!(
        r#"name = "{name}"
{structure}
[controller_fragility]
buildings = 0
[[controllers]]
name = "uncontrolled"
kind = "none"
[[controllers]]
name = "lqg"
kind = "lqg"
[[controllers]]
name = "mr"
kind = "clipped_optimal"
primary = "lqg"
[[controllers]]
name = "mr-lab"
kind = "clipped_optimal"
primary = "lqg"
mr_damper = {{ scale = 1.0 }}
[[excitations]]
name = "elcentro"
kind = "record"
file = "records/RSN6_IMPVALL_ELC180.AT2"
window_s = [0.0, 10.0]
"#
    )
}

const SEED: &str = r#"[structure]
masses_kg = [215.2e3, 209.2e3, 207.0e3, 204.8e3, 266.1e3]
stiffnesses_n_per_m = [147e6, 113e6, 99e6, 89e6, 84e6]
heights_m = [4.2, 3.6, 3.6, 3.6, 3.6]
[structure.damping]
kind = "rayleigh"
ratios = [0.02, 0.02]
modes = [1, 2]
[actuators]
stories = [1, 2, 3, 4, 5]
[sensors]
kind = "absolute_acceleration"
floors = [1, 3, 5]"#;

/// The 8-story frame of issue 26 (1.5 MN actuators in stories 1-4).
const EIGHT: &str = r#"[structure]
masses_kg = [4.5e5, 4.5e5, 4.5e5, 4.5e5, 4.5e5, 4.5e5, 4.5e5, 3.5e5]
stiffnesses_n_per_m = [6.0e8, 5.571e8, 5.143e8, 4.714e8, 4.286e8, 3.857e8, 3.429e8, 3.0e8]
heights_m = [5.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0]
[structure.damping]
kind = "rayleigh"
ratios = [0.02, 0.02]
modes = [1, 2]
[actuators]
stories = [1, 2, 3, 4]
capacity_n = 1.5e6
[sensors]
kind = "absolute_acceleration"
floors = [2, 4, 6, 8]"#;

/// The peak force over the last of 3 cycles of the Spencer et al. (1997) test (2.5 Hz,
/// 1.5 cm) at v_max, by plumb-sim directly.
fn test_peak(d: &plumb_sim::MrDamper) -> f64 {
    let h = d.sinusoid_response(2.5, 0.015, d.v_max, 3, 400).unwrap();
    let f = h.get("force").unwrap();
    f[800..].iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

fn damper(exp: &config::Experiment, name: &str) -> plumb_sim::MrDamper {
    let c = exp.controllers.iter().find(|c| c.name == name).unwrap();
    match &c.device {
        config::Device::Evaluation(d) => match &d.devices[0] {
            plumb_sim::Device::MrDamper(m) => m.clone(),
            _ => panic!(),
        },
        _ => panic!(),
    }
}

#[test]
fn mr_dampers_are_sized_to_the_building_and_a_lab_damper_is_flagged() {
    // (text, the rule's reference force: 75 % of the 1.5 MN capacity; 10 % of the smallest
    // story shear at 1 % drift, story 5 of the seed building: 84e6 N/m x 0.036 m)
    for (structure, rule, reference) in [
        (SEED, "story_shear", 0.1 * 84e6 * 0.01 * 3.6),
        (EIGHT, "capacity", 0.75 * 1.5e6),
    ] {
        let exp = parse(&mr_text("mr", structure)).unwrap();
        let d = damper(&exp, "mr");
        // the scaled damper's own test: the reference force, to the test's rtol 1e-9
        // (measured 1e-9 relative on both buildings)
        let got = test_peak(&d);
        assert!(
            (got / reference - 1.0).abs() < 1e-7,
            "{rule}: {got} vs {reference}"
        );
        let out = tmp_dir(rule);
        let done = run_experiment(&exp, &out, &quiet(&out)).unwrap();
        let s = &done.summary;
        let row = s.controllers.iter().find(|c| c.name == "mr").unwrap();
        let sizing = row.mr_damper.as_ref().unwrap();
        assert_eq!(sizing.rule, rule);
        assert!((sizing.peak_force_at_v_max_n / reference - 1.0).abs() < 1e-7);
        assert_eq!(
            s.controllers
                .iter()
                .find(|c| c.name == "mr-lab")
                .unwrap()
                .mr_damper
                .as_ref()
                .unwrap()
                .rule,
            "given"
        );
        let peak = |c: &str| {
            let r = s.runs.iter().find(|r| r.controller == c).unwrap();
            r.peak_drift_m.iter().copied().fold(0.0_f64, f64::max)
        };
        let none = peak("uncontrolled");
        // measured: 38.7 % (seed) and 20.7 % (8 stories) off the largest peak drift with the
        // default damper; 0.3 % and 0.04 % with the laboratory one
        assert!(peak("mr") < 0.9 * none, "{rule}: {} vs {none}", peak("mr"));
        assert!(peak("mr-lab") > 0.99 * none, "{rule}");
        let small: Vec<&str> = s
            .warnings
            .iter()
            .filter(|w| w.message.contains("MR dampers' peak force"))
            .map(|w| w.message.as_str())
            .collect();
        assert_eq!(small.len(), 1, "{small:?}");
        assert!(small[0].contains("`mr-lab@elcentro`"), "{small:?}");
        let _ = std::fs::remove_dir_all(&out);
    }
    // a damper of given force coefficients keeps them (scale 1)
    let t = mr_text("mr", SEED).replace(
        "[[controllers]]\nname = \"mr\"\nkind = \"clipped_optimal\"\nprimary = \"lqg\"\n",
        "[[controllers]]\nname = \"mr\"\nkind = \"clipped_optimal\"\nprimary = \"lqg\"\nmr_damper = { c0a = 4200.0 }\n",
    );
    let d = damper(&parse(&t).unwrap(), "mr");
    assert_eq!((d.c0a, d.alpha_a), (4200.0, 14000.0));
}

#[test]
fn a_clipped_optimal_loop_is_stable_with_the_building_whatever_its_primary() {
    // LQR as primary, then its gain replaced by an anti-damper: each actuator pushes along
    // its story's drift velocity with 20 MN s/m, far more than the building's damping. The
    // linear loop is unstable; the MR dampers only dissipate, so their loop is stable, on
    // the nominal building and on every perturbed one, and a run of it stays bounded.
    let text = format!(
        "{}\n[[controllers]]\nname = \"lqr\"\nkind = \"lqr\"\n[[controllers]]\nname = \"mr\"\nkind = \"clipped_optimal\"\nprimary = \"lqr\"\n",
        mr_text("anti", SEED)
            .replace("[controller_fragility]\nbuildings = 0\n", "[controller_fragility]\nbuildings = 12\nrandom_points = 4\nmax_vertices = 4\nbisection_steps = 3\n")
            .replace("window_s = [0.0, 10.0]", "window_s = [0.0, 5.0]")
            .replace("name = \"mr\"\nkind = \"clipped_optimal\"\nprimary = \"lqg\"\n", "name = \"mr-lqg\"\nkind = \"clipped_optimal\"\nprimary = \"lqg\"\n")
    );
    let exp = parse(&text).unwrap();
    let prep = xtask::units::prepare(&exp, false).unwrap();
    let idx = |n: &str| exp.controllers.iter().position(|c| c.name == n).unwrap();
    let (lqr, mr) = (idx("lqr"), idx("mr"));
    let n = exp.structure.nfloors();
    // u_j (MN) = 20 (q'_j - q'_(j-1)) (m/s), y = x = [q; q']
    let mut g = faer::Mat::<f64>::zeros(n, 2 * n);
    for j in 0..n {
        g[(j, n + j)] = 20.0;
        if j > 0 {
            g[(j, n + j - 1)] = -20.0;
        }
    }
    let bad = plumb_lti::StateSpace::gain(g).unwrap();
    let mut designs: Vec<_> = [lqr, mr].iter().map(|&i| prep.designs[i].clone()).collect();
    for d in &mut designs {
        d.controller = Some(bad.clone());
    }
    let device = &exp.controllers[mr].device;
    let linear = designs[1]
        .run_loop(&exp, &prep.model, &config::Device::Linear)
        .unwrap();
    assert!(
        !linear.is_stable().unwrap(),
        "the anti-damper is not destabilising"
    );
    let semi = designs[1].run_loop(&exp, &prep.model, device).unwrap();
    assert!(semi.is_stable().unwrap());
    let sig = &prep.signals[0];
    let h = semi.simulate(sig).unwrap();
    let drift = (1..=n)
        .map(|j| h.peak(&format!("drift_story{j}")).unwrap())
        .fold(0.0_f64, f64::max);
    // El Centro moves the uncontrolled building 4.8 cm in a story: bounded, of that size
    assert!(drift.is_finite() && drift < 0.1, "{drift}");
    println!("peak drift through the MR dampers with the anti-damping primary: {drift} m");
    // fragility: the linear loop of that gain is stable on no building, the MR loop on all
    let buildings = xtask::perturbed::BoxBuildings::new(&exp).unwrap();
    let fragility =
        xtask::perturbed::assess(&exp, &prep.model, &designs, &prep.signals, &buildings).unwrap();
    let (fl, fm) = (
        fragility[0].as_ref().unwrap(),
        fragility[1].as_ref().unwrap(),
    );
    assert_eq!((fl.stable, fm.stable), (0, 12), "{fl:?} / {fm:?}");
    assert!(fm.destabilising_perturbation.is_none());
    assert!(fm.max_peak_drift_m.is_some());

    // the clipped-optimal rows of a whole run: their own quantities, not the primary's
    let exp = parse(&small()).unwrap();
    let out = tmp_dir("mr-row");
    let done = run_experiment(&exp, &out, &quiet(&out)).unwrap();
    let row = done
        .summary
        .controllers
        .iter()
        .find(|c| c.name == "mr-clipped")
        .unwrap();
    let primary = done
        .summary
        .controllers
        .iter()
        .find(|c| c.name == "hinf-sync")
        .unwrap();
    assert!(primary.gamma.is_some());
    assert_eq!(row.primary.as_deref(), Some("hinf-sync"));
    assert!(row.gamma.is_none() && row.gamma_opt.is_none() && row.achieved_hinf_norm.is_none());
    assert!(row.conditioning.is_none());
    assert_eq!(row.closed_loop_stable, Some(true));
    assert_eq!(row.mr_damper.as_ref().unwrap().rule, "given");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_drift_check_follows_asce_7_for_linear_and_nonlinear_histories() {
    // configs/devices.toml's building under El Centro at 0.4 g: the linear building's runs
    // are linear response histories (drifts x Cd / R = 5.5 / 8), the yielding building's
    // nonlinear ones (the drifts themselves)
    let text = small()
        .replace(
            "window_s = [0.0, 4.0]\n\n[[excitations]]",
            "window_s = [0.0, 4.0]\npga_g = 0.4\n\n[[excitations]]",
        )
        .replace(
            "window_s = [0.0, 4.0]\nscale = 2.0",
            "window_s = [0.0, 4.0]\npga_g = 0.4",
        );
    let exp = parse(&text).unwrap();
    let out = tmp_dir("drift-check");
    let done = run_experiment(&exp, &out, &quiet(&out)).unwrap();
    for r in &done.summary.runs {
        let yielding = r.excitation.ends_with("yielding");
        let (proc, amp) = if yielding {
            ("nonlinear_response_history", 1.0)
        } else {
            ("linear_response_history", 5.5 / 8.0)
        };
        assert_eq!(
            r.drift_check_procedure.as_deref(),
            Some(proc),
            "{}",
            r.controller
        );
        assert_eq!(r.drift_amplification, Some(amp));
        for (c, d) in r.drift_check.iter().zip(&r.peak_drift_m) {
            assert!((c.inelastic_drift_m - amp * d).abs() <= 1e-15 * d);
            assert!((c.allowed_m - 0.015 * c.height_m).abs() <= 1e-15);
        }
    }
    // the uncontrolled linear building at 0.4 g passes now: 68 % of the allowed drift at
    // most; the check of Cd times the unreduced drift (r = 1) failed it
    let none = done
        .summary
        .runs
        .iter()
        .find(|r| r.controller == "uncontrolled" && r.excitation == "elcentro")
        .unwrap();
    let worst = none.drift_check.iter().map(|c| c.ratio).fold(0.0, f64::max);
    assert!(worst < 1.0 && worst * 8.0 > 1.0, "{worst}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("**Drift check** of a linear response history (ASCE 7-16 §12.9.2"));
    assert!(
        report.contains("**Drift check** of a nonlinear response history (ASCE 7-16 chapter 16)")
    );
    // `r = 1` is the seed's eq. 16-17, Cd times the drift
    let seed = parse(
        &format!("{text}\n[drift_check]\nr = 1.0\nprocedure = \"linear_response_history\"\n")
            .replace("[drift_check]\ncd = 5.5\nlimit_ratio = 0.015\n", ""),
    )
    .unwrap();
    assert_eq!(seed.drift_check.amplification(), 5.5);
    let _ = std::fs::remove_dir_all(&out);
}

/// configs/devices.toml as shipped, every record cut to its first 5 s and the rest after the
/// yielding runs to 2 s, with `hinf-sync-hydraulic`'s actuator also run linearised
/// (`model = "hydraulic_linear"`, Dyke et al. 1995) as `hinf-sync-hydraulic-linear`.
fn devices_short() -> String {
    let full = std::fs::read_to_string(workspace().join("configs/devices.toml")).unwrap();
    let linear = r#"
[[controllers]]
name = "hinf-sync-hydraulic-linear"
kind = "hinf"
sync = true
actuators = { saturate = true, model = "hydraulic_linear", hydraulic = { stroke_m = 0.5 } }
"#;
    let at = full.find("# MR dampers of Spencer").unwrap();
    format!("{}{linear}\n{}", &full[..at], &full[at..])
        .replace(
            "file = \"records/RSN6_IMPVALL_ELC180.AT2\"",
            "file = \"records/RSN6_IMPVALL_ELC180.AT2\"\nwindow_s = [0.0, 5.0]",
        )
        .replace("free_vibration_s = 10.0", "free_vibration_s = 2.0")
        .replace("residual_window_s = 2.0", "residual_window_s = 1.0")
}

/// Issue 32: the servo-hydraulic actuator's force is bounded by its supply pressure, so no
/// run of configs/devices.toml delivers more than its actuator's capacity; the bound is the
/// closed form `(p_s - p_r) A` with the sizing rule's `A = capacity / p_s`. The linearised
/// model stays available and, without that bound, exceeds the capacity with a warning.
#[test]
fn no_devices_toml_run_exceeds_its_actuator_capacity_and_hydraulic_linear_still_runs() {
    let exp = parse(&devices_short()).unwrap();
    let out = tmp_dir("hydraulic-bound");
    run_experiment(&exp, &out, &quiet(&out)).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let runs = json["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 9 * 4);
    let nums = |v: &serde_json::Value| -> Vec<Option<f64>> {
        v.as_array()
            .unwrap()
            .iter()
            .map(serde_json::Value::as_f64)
            .collect()
    };
    let bound = 1.0 - plumb_sim::RETURN_PRESSURE / plumb_sim::SUPPLY_PRESSURE;
    let (mut hydraulic, mut linear) = (0, 0);
    for r in runs {
        let name = format!("{}@{}", r["controller"], r["excitation"]);
        assert_eq!(r["status"], "ok", "{name}: {}", r["message"]);
        let cap = &r["actuator_capacity_N"];
        if cap.is_null() {
            continue;
        }
        let (cap, force) = (nums(cap), nums(&r["peak_force_N"]));
        let ratio = force
            .iter()
            .zip(&cap)
            .filter_map(|(f, c)| Some(f.unwrap() / (*c)?))
            .fold(0.0_f64, f64::max);
        match r["actuator_model"].as_str().unwrap() {
            "hydraulic_linear" => {
                linear += 1;
                // Dyke et al.'s linearisation carries the force past the capacity
                assert!(ratio > 1.05, "{name}: {ratio}");
            }
            model => {
                assert!(ratio <= 1.0 + 1e-12, "{name} ({model}): {ratio} x capacity");
                if model == "hydraulic" {
                    hydraulic += 1;
                    // at most the stall force, and it gets there (the command asks 2.6x)
                    assert!(ratio <= bound * (1.0 + 1e-9), "{name}: {ratio} > {bound}");
                    assert!(ratio > 0.95 * bound, "{name}: {ratio}");
                }
            }
        }
    }
    assert_eq!((hydraulic, linear), (4, 4));
    let warned = json["warnings"].as_array().unwrap().iter().any(|w| {
        let m = w["message"].as_str().unwrap_or("");
        m.contains("hinf-sync-hydraulic-linear@") && m.contains("times its capacity")
    });
    assert!(warned, "{}", json["warnings"]);
    let _ = std::fs::remove_dir_all(&out);
}
