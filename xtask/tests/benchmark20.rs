//! configs/benchmark20.toml, shortened: the ASCE 20-story benchmark building as a
//! general-building experiment, checked against facts from outside plumb: the benchmark's
//! natural frequencies (Ohtori et al. 2004: 0.2613, 0.7527, 1.2990 Hz) and its own
//! uncontrolled responses (configs/benchmark20/uncontrolled.json, from its unctrl20.mat), which
//! are the normalisers of J1-J6 and J12-J14.

mod common;

use std::path::Path;

use serde_json::Value;

/// configs/benchmark20.toml with only the cases in `keep` and the controllers in `controllers`
/// (in a scratch folder, its paths made absolute), the controller fragility check off (the
/// test of the check replaces `buildings = 0`).
fn shortened(tag: &str, keep: &[&str], controllers: &[&str]) -> std::path::PathBuf {
    let root = common::workspace();
    let text = std::fs::read_to_string(root.join("configs/benchmark20.toml")).unwrap();
    let mut out = String::new();
    for block in text.split("\n[[") {
        let header = block.lines().next().unwrap_or("");
        let name = block
            .lines()
            .find_map(|l| l.strip_prefix("name = \""))
            .map(|n| n.trim_end_matches('"'));
        let keep_it = match header {
            "excitations]]" => name.is_some_and(|n| keep.contains(&n)),
            "controllers]]" => name.is_some_and(|n| controllers.contains(&n)),
            _ => true,
        };
        if keep_it {
            if !out.is_empty() {
                out.push_str("\n[[");
            }
            out.push_str(block);
        }
    }
    let configs = root.join("configs").display().to_string();
    let records = root.join("records").display().to_string();
    let out = out
        .replace(
            "name = \"benchmark20\"",
            &format!("name = \"benchmark20-{tag}\""),
        )
        .replace("= \"benchmark20/", &format!("= \"{configs}/benchmark20/"))
        .replace("= \"records/", &format!("= \"{records}/"));
    let out = format!("{out}\n[controller_fragility]\nbuildings = 0\n");
    let dir = common::empty_dir(&format!("{tag}-config"));
    let p = dir.join("benchmark20.toml");
    std::fs::write(&p, out).unwrap();
    p
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn reference() -> Value {
    let text =
        std::fs::read_to_string(common::workspace().join("configs/benchmark20/uncontrolled.json"))
            .unwrap();
    serde_json::from_str(&text).unwrap()
}

fn run(cfg: &Path, tag: &str) -> Value {
    let out = common::tmp_dir(tag);
    let done = xtask::run_general(cfg, &common::quiet(&out));
    let _ = std::fs::remove_file(cfg);
    let done = done.unwrap();
    assert!(!done.failed, "{}", done.screen_summary);
    let s = summary(&out);
    let _ = std::fs::remove_dir_all(&out);
    s
}

/// The filled circles of an SVG (plotters writes each as one `<circle .../>`): (cx, cy).
fn circles(svg: &str) -> Vec<(f64, f64)> {
    let attr = |tag: &str, name: &str| -> f64 {
        let at = tag.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
        tag[at..].split('"').next().unwrap().parse().unwrap()
    };
    svg.split("<circle")
        .skip(1)
        .map(|t| {
            let tag = &t[..t.find("/>").unwrap()];
            (attr(tag, "cx"), attr(tag, "cy"))
        })
        .collect()
}

/// The hinge map figures on 20 s of El Centro 1.5 (yielding) and 0.5 (elastic): a figure for
/// the yielding case only, embedded in report.md, one panel per controller, and in each panel
/// as many marks as summary.json counts plastic connections for that run.
#[test]
fn hinge_maps_mark_each_runs_plastic_connections() {
    let controllers = ["uncontrolled", "sample-lqg", "hinf-sync"];
    let cfg = shortened("hinges", &["elcentro-0.5", "elcentro-1.5"], &controllers);
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("duration_s = 100.0", "duration_s = 20.0");
    std::fs::write(&cfg, text).unwrap();
    let out = common::tmp_dir("hinges");
    let done = xtask::run_general(&cfg, &common::quiet(&out));
    let _ = std::fs::remove_file(&cfg);
    assert!(!done.unwrap().failed);
    let s = summary(&out);
    let svg = std::fs::read_to_string(out.join("hinge_map_elcentro-1.5.svg")).unwrap();
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let elastic_figure = out.join("hinge_map_elcentro-0.5.svg").exists();
    let _ = std::fs::remove_dir_all(&out);
    assert!(!elastic_figure, "a hinge map of the elastic case");
    assert!(
        report.contains("![Hinge map: elcentro-1.5](hinge_map_elcentro-1.5.svg)"),
        "{report}"
    );
    assert!(!report.contains("hinge_map_elcentro-0.5"));
    let width: f64 = svg
        .split("width=\"")
        .nth(1)
        .and_then(|w| w.split('"').next())
        .unwrap()
        .parse()
        .unwrap();
    let panel = width / controllers.len() as f64;
    let marks = circles(&svg);
    let mut total = 0;
    for (k, name) in controllers.iter().enumerate() {
        let run = s["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["controller"] == *name && r["excitation"] == "elcentro-1.5")
            .unwrap();
        let want = run["benchmark"]["plastic_connections"].as_u64().unwrap() as usize;
        let got = marks
            .iter()
            .filter(|(x, _)| (*x / panel).floor() as usize == k)
            .count();
        assert_eq!(got, want, "{name}: marks in its panel");
        // the uncontrolled frame yields in these 20 s (El Centro 1.5 does in the benchmark)
        assert!(k > 0 || want > 0, "the uncontrolled frame does not yield");
        // the panel's title names its controller
        assert!(
            svg.contains(&format!("\n{name}: {want} plastic, peak")),
            "{name}"
        );
        total += want;
    }
    assert_eq!(marks.len(), total, "marks outside the panels");
}

/// The uncontrolled El Centro 0.5 run: the benchmark's frequencies, its uncontrolled
/// responses to 1e-6 (the same Newmark integration), and J = 1 for the uncontrolled run.
#[test]
fn uncontrolled_elcentro_matches_the_benchmark() {
    let cfg = shortened("unc", &["elcentro-0.5"], &["uncontrolled"]);
    let s = run(&cfg, "unc");
    let hz: Vec<f64> = s["structure"]["natural_frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for (f, want) in hz.iter().zip([0.2613, 0.7527, 1.2990]) {
        assert!(
            (f - want).abs() < 1e-4,
            "frequency {f} Hz vs the benchmark's {want}"
        );
    }
    let r = reference();
    let run = &s["runs"][0];
    assert_eq!(run["excitation"], "elcentro-0.5");
    // isim 1 is El Centro at 0.5
    let b = &run["benchmark"];
    for (ours, theirs, tol) in [
        ("d_max", "d_max", 1e-6),
        ("xdd_max_mps2", "xdd_max", 1e-6),
        ("F_max_N", "F_max", 1e-6),
        ("d_max_norm", "d_max_norm", 1e-6),
        ("xdd_max_norm_mps2", "xdd_max_norm", 1e-6),
        ("F_max_norm_N", "F_max_norm", 1e-6),
    ] {
        let (x, y) = (b[ours].as_f64().unwrap(), r[theirs][0].as_f64().unwrap());
        assert!(
            (x - y).abs() <= tol * y,
            "{ours}: {x} vs the benchmark's {y}"
        );
    }
    // x_max and xd_max: at the control samples (all but the last), peak over the floors
    let d = &run["devices"];
    for (ours, theirs) in [("x_max", "x_max"), ("xd_max", "xd_max")] {
        let (x, y) = (d[ours].as_f64().unwrap(), r[theirs][0].as_f64().unwrap());
        assert!(
            (x - y).abs() <= 1e-6 * y,
            "{ours}: {x} vs the benchmark's {y}"
        );
    }
    let j = &s["criteria"][0]["by_excitation"][0];
    for k in [1, 2, 3, 4, 5, 6, 7, 10] {
        let v = j[format!("J{k}")].as_f64().unwrap();
        assert!((v - 1.0).abs() < 1e-12, "uncontrolled J{k} = {v}");
    }
    // elastic: the uncontrolled frame has no plastic connection, J8 and J9 undefined
    assert!(j["J8"].is_null() && j["J9"].is_null());
    for k in 11..=17 {
        assert_eq!(j[format!("J{k}")].as_f64(), Some(0.0), "uncontrolled J{k}");
    }
}

/// The sample controller on a 20-s El Centro 0.5: its counts (J15-J17 of ctrlr_20.m: 25
/// devices, 5 sensors, 20 states), a stable design loop, a force within the capacity and a
/// response below the uncontrolled one. Beside it plumb's H-infinity design on the floor
/// accelerations with a Kanai-Tajimi ground (`hinf-acc`): its loops on the full frame stable,
/// two filter states more, and a peak drift and acceleration reduced about as much as the
/// sample controller's (within 10 %), where the displacement-weighted designs barely act.
#[test]
fn sample_controller_short_run() {
    let root = common::workspace();
    let cfg = shortened(
        "lqg",
        &["elcentro-0.5"],
        &["uncontrolled", "sample-lqg", "hinf-acc"],
    );
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("duration_s = 100.0", "duration_s = 20.0");
    std::fs::write(&cfg, text).unwrap();
    let s = run(&cfg, "lqg");
    let _ = root;
    let c = &s["controllers"][1];
    assert_eq!(c["name"], "sample-lqg");
    assert_eq!(c["design_loop_stable"], true);
    assert!(c["discrete_controller_spectral_radius"].as_f64().unwrap() < 1.0);
    let j = &s["criteria"][1]["by_excitation"][0];
    assert_eq!(j["J15"].as_f64(), Some(25.0));
    assert_eq!(j["J16"].as_f64(), Some(5.0));
    assert_eq!(j["J17"].as_f64(), Some(20.0));
    let j11 = j["J11"].as_f64().unwrap();
    let w = s["structure"]["weight_N"].as_f64().unwrap();
    assert!(j11 > 0.0 && j11 * w <= 1e6 * (1.0 + 1e-12), "J11 = {j11}");
    for k in [1, 4] {
        let v = j[format!("J{k}")].as_f64().unwrap();
        assert!(v > 0.0 && v < 1.0, "J{k} = {v}");
    }
    let h = &s["controllers"][2];
    assert_eq!(h["name"], "hinf-acc");
    assert_eq!(h["controller_states"].as_u64(), Some(22));
    for key in [
        "design_loop_stable",
        "full_loop_stable",
        "integrator_loop_stable",
    ] {
        assert_eq!(h[key], true, "{key}: {h}");
    }
    let jh = &s["criteria"][2]["by_excitation"][0];
    for k in [1, 2] {
        let (v, lqg) = (
            jh[format!("J{k}")].as_f64().unwrap(),
            j[format!("J{k}")].as_f64().unwrap(),
        );
        eprintln!("J{k}: hinf-acc {v}, sample-lqg {lqg}");
        assert!(
            v > 0.0 && v < 1.1 * lqg,
            "J{k}: hinf-acc {v}, sample-lqg {lqg}"
        );
    }
}

/// Mistakes in a `[building]` experiment are typed errors naming the file and the field.
#[test]
fn bad_general_configs_name_the_field() {
    use xtask::config::ConfigErrorKind as K;
    let root = common::workspace();
    let text = std::fs::read_to_string(root.join("configs/benchmark20.toml")).unwrap();
    let at = root.join("configs/benchmark20.toml");
    for (from, to, field, kind) in [
        (
            "frame = \"benchmark20/frame.json\"",
            "frame = \"benchmark20/nothing.json\"",
            "building.frame",
            K::MissingRecord,
        ),
        (
            "devices_per_story = [4, 2, 2,",
            "devices_per_story = [4, 2,",
            "actuators.devices_per_story",
            K::Length,
        ),
        (
            "floors = [4, 8, 12, 16, 20]",
            "floors = [4, 8, 12, 16, 21]",
            "sensors.floors",
            K::FloorOutOfRange,
        ),
        (
            "design_modes = 10",
            "design_modes = 0",
            "building.design_modes",
            K::Invalid,
        ),
        (
            "design_modes = 10",
            "design_modes = 10\nstiffness = \"k.mtx\"",
            "building.stiffness",
            K::Invalid,
        ),
        (
            "sample_time_s = 0.01\n\n[[controllers]]\nname = \"hinf-sync\"",
            "sample_time_s = 0.015\n\n[[controllers]]\nname = \"hinf-sync\"",
            "controllers[1].sample_time_s",
            K::Invalid,
        ),
        (
            "scale = 0.5",
            "scale = -0.5",
            "excitations[0].scale",
            K::Invalid,
        ),
        (
            "design_modes = 10",
            "design_mode = 10",
            "building.design_mode",
            K::UnknownField,
        ),
        // the fragility check: the shear building's rules for the table, and a million
        // buildings of the 291-DOF frame refused by the time estimate before any work
        (
            "kind = \"none\"",
            "kind = \"none\"\n\n[controller_fragility]\nstiffness = 1.5",
            "controller_fragility.stiffness",
            K::Invalid,
        ),
        (
            "kind = \"none\"",
            "kind = \"none\"\n\n[controller_fragility]\nbuildings = 1000000",
            "controller_fragility.buildings",
            K::Invalid,
        ),
        // names become file names (controllers/<name>.json, hinge_map_<case>.svg): none
        // may lead out of the output folder
        (
            "name = \"uncontrolled\"",
            "name = \"../uncontrolled\"",
            "controllers[0].name",
            K::Invalid,
        ),
        (
            "name = \"elcentro-0.5\"",
            "name = \"el centro/0.5\"",
            "excitations[0].name",
            K::Invalid,
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let e = match xtask::general::config::parse(&at, &bad) {
            Ok(_) => panic!("{to}: accepted"),
            Err(e) => e,
        };
        assert_eq!(e.file, at);
        assert_eq!(e.field, field, "{to}: {e}");
        assert_eq!(e.kind, kind, "{to}: {e}");
    }
}

/// `--shard` and `plumb slurm` on a `[building]` experiment: a typed error naming the file and
/// saying that sharding is not available for it (not the shear-building loader's "unknown
/// field `building`"), and nothing written.
#[test]
fn sharding_a_general_building_is_refused_by_name() {
    let at = common::workspace().join("configs/benchmark20.toml");
    let dir = common::tmp_dir("b20-shards");
    let check = |e: xtask::Error, what: &str| {
        match &e {
            xtask::Error::GeneralNotShardable { file } => assert_eq!(file, &at, "{what}"),
            other => panic!("{what}: {other}"),
        }
        let msg = e.to_string();
        assert!(
            msg.contains("configs/benchmark20.toml") && msg.contains("cannot be sharded"),
            "{what}: {msg}"
        );
        assert!(!msg.contains("unknown field"), "{what}: {msg}");
    };
    let spec = xtask::shard::ShardSpec::parse("1/2").unwrap();
    let e = xtask::shard::run_shard(&at, spec, &dir, &common::quiet(&dir)).unwrap_err();
    check(e, "--shard 1/2");
    let o = xtask::slurm::SlurmOptions {
        tasks: 2,
        out: Some(dir.join("out")),
        ..Default::default()
    };
    let e = xtask::slurm::write_scripts(&at, std::path::Path::new("plumb"), &o).unwrap_err();
    check(e, "plumb slurm");
    assert!(!dir.join("shard-1-of-2.json").exists() && !dir.join("out-slurm").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The controller fragility check on the frame (stiffness and mass of the whole building
/// scaled), confirmed by the sampled loop's spectral radius computed directly on the buildings
/// it names: the sampled buildings' (drawn again from the sampler) give its stability count;
/// with no destabilising change found, all four vertices of the box are stable; with one, the
/// building it names is unstable and the same direction at the bisection's lower end stable.
/// The nominal peak drift ratio of the spread's linear run equals the case's run in the frame
/// loop (elastic at El Centro 0.5: another integrator, to rounding); `none` has no check.
#[test]
fn frame_fragility_check_confirmed_by_direct_spectral_radii() {
    let cfg = shortened(
        "frag",
        &["elcentro-0.5"],
        &["uncontrolled", "sample-lqg", "hinf-sync"],
    );
    let steps = 8;
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("duration_s = 100.0", "duration_s = 5.0")
        .replace(
            "buildings = 0",
            &format!("buildings = 2\nrandom_points = 1\nbisection_steps = {steps}\nstiffness = 0.3\nmass = 0.1"),
        )
        // a lighter H-infinity design, stable on the nominal building (spectral radius
        // 0.99882) and not at the box's vertices (0.7, 1.1) and (1.3, 0.9)
        + "\n[[controllers]]\nname = \"hinf-fragile\"\nkind = \"hinf\"\nsync = true\neffort_weight = 3.0\nnoise_gain = 19.0\n";
    std::fs::write(&cfg, &text).unwrap();
    let exp = xtask::general::config::load(&cfg).unwrap();
    let spec = exp.fragility.clone().unwrap();
    let out = common::tmp_dir("frag");
    let done = xtask::run_general(&cfg, &common::quiet(&out)).unwrap();
    // the fragile design is a verdict on the terminal and at the top of report.md
    let verdict = "**FRAGILE**: `hinf-fragile`";
    assert!(
        done.screen_summary.contains(verdict),
        "{}",
        done.screen_summary
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.find(verdict).unwrap() < report.find("## Controllers").unwrap());
    assert_eq!(report.matches("**FRAGILE**").count(), 1);
    let s = summary(&out);
    let _ = std::fs::remove_dir_all(&out);
    let cs = s["controllers"].as_array().unwrap();
    assert!(cs[0]["fragility"].is_null() && cs[0]["stability_rate"].is_null());
    for (i, c) in cs.iter().enumerate().skip(1) {
        let f = &c["fragility"];
        assert_eq!(f["buildings"], 2);
        assert_eq!(f["scope"], "building");
        assert_eq!(f["vertices_checked"], 4);
        assert_eq!(c["stability_rate"], f["stability_rate"]);
        let (law, _) = xtask::general::design::design(&exp, &exp.controllers[i]).unwrap();
        let radius = |k: f64, m: f64| {
            let b = exp.building.scaled(m, k, 1.0).unwrap();
            let full = b
                .model(&exp.actuators(law.unit_n), &exp.sensors(1.0))
                .unwrap();
            xtask::general::design::sampled_loop(&full, &law)
                .unwrap()
                .spectral_radius()
                .unwrap()
        };
        let stable = (0..2)
            .filter(|&b| {
                let p = spec.sampler.sample_at(1, b);
                radius(p.stiffness_factors[0], p.mass_factors[0]) < 1.0
            })
            .count() as u64;
        let counted = f["stable"].as_u64().unwrap() + f["sampled_diverged"].as_u64().unwrap();
        assert_eq!(counted, stable, "{}", c["name"]);
        let found = f["destabilising_perturbation"].as_object();
        assert_eq!(
            found.is_some(),
            c["name"] == "hinf-fragile",
            "{}",
            c["name"]
        );
        match found {
            None => {
                for (k, m) in [(0.7, 0.9), (0.7, 1.1), (1.3, 0.9), (1.3, 1.1)] {
                    assert!(radius(k, m) < 1.0, "{}: vertex ({k}, {m})", c["name"]);
                }
            }
            Some(d) => {
                let (k, m) = (
                    d["stiffness_factors"][0].as_f64().unwrap(),
                    d["mass_factors"][0].as_f64().unwrap(),
                );
                assert!(radius(k, m) > 1.0, "{}: radius at ({k}, {m})", c["name"]);
                let hi = d["box_scale"].as_f64().unwrap();
                let lo = hi - 0.5f64.powi(steps);
                let back = |x: f64| 1.0 + (x - 1.0) * lo / hi;
                assert!(
                    radius(back(k), back(m)) < 1.0,
                    "{}: at the lower end",
                    c["name"]
                );
            }
        }
        let run = s["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["controller"] == c["name"])
            .unwrap();
        let frame_peak = run["peak_drift_ratio"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .fold(0.0, f64::max);
        let nominal = f["nominal_max_peak_drift_ratio"].as_f64().unwrap();
        assert!(
            (nominal - frame_peak).abs() <= 1e-9 * frame_peak,
            "{}: {nominal} against the frame loop's {frame_peak}",
            c["name"]
        );
    }
}

/// The `mu` controller on the frame (a 6-mode design model, two K-steps, a 20-s run): it
/// designs, its guaranteed robust-stability peak is below 1, the design models sampled in the
/// box (built directly, not through the LFT the peak is computed on) are all stable, and its
/// summary keys are those of the shear building's `mu` controller, finite.
#[test]
fn mu_design_on_the_frame_is_robustly_stable() {
    let cfg = shortened("mu", &["elcentro-0.5"], &["uncontrolled", "mu-sync"]);
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("duration_s = 100.0", "duration_s = 20.0")
        .replace("design_modes = 10", "design_modes = 6")
        .replace(
            "stiffness_radius = 0.1",
            "stiffness_radius = 0.1\ndk_max_iter = 2\nbox_samples = 100",
        );
    std::fs::write(&cfg, text).unwrap();
    let s = run(&cfg, "mu");
    let c = &s["controllers"][1];
    assert_eq!(c["name"], "mu-sync");
    assert_eq!(c["kind"], "mu-sync");
    assert_eq!(c["status"], "ok");
    assert_eq!(c["design_loop_stable"], true);
    let finite = |v: &Value, k: &str| {
        let x = v[k].as_f64();
        assert!(x.is_some_and(f64::is_finite), "{k} = {}", v[k]);
        x.unwrap()
    };
    let peak = finite(c, "mu_peak");
    assert!(peak < 1.0, "mu peak {peak}");
    assert!((finite(c, "stability_radius") - 1.0 / peak).abs() <= 1e-9 / peak);
    finite(c, "achieved_hinf_norm");
    let mu = &c["mu"];
    assert_eq!(mu["box_of"], "mu-sync");
    assert_eq!(mu["stiffness_radius"].as_array().unwrap().len(), 6);
    for k in [
        "mu_peak",
        "mu_lower_peak",
        "critical_frequency_rad_s",
        "stability_radius",
        "stability_radius_upper",
    ] {
        finite(mu, k);
    }
    assert!(finite(mu, "mu_lower_peak") <= peak * (1.0 + 1e-9));
    assert_eq!(mu["box_samples"].as_u64(), Some(100));
    assert_eq!(mu["box_stable"].as_u64(), Some(100));
    let dk = &mu["dk"];
    let its = dk["iterations"].as_array().unwrap();
    assert!(!its.is_empty() && its.len() <= 2, "{} K-steps", its.len());
    for it in its {
        for k in ["gamma", "gamma_opt", "mu_peak", "complex_mu_peak"] {
            finite(it, k);
        }
    }
    for k in [
        "performance_mu_peak",
        "performance_level",
        "nominal_norm",
        "performance_mu",
    ] {
        finite(dk, k);
    }
    assert!(dk["best"].as_u64().unwrap() < its.len() as u64);
    let j = &s["criteria"][1]["by_excitation"][0];
    finite(j, "J1");
}
