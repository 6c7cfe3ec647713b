//! The `mu` controller kind end to end on a small building: it runs, summary.json has
//! `mu_peak`, `stability_radius` and the D-K history (null for the other kinds, present for
//! the robust H-infinity design analysed against the same box); mu_peak < 1 is checked
//! independently: the exported controller file closed around 500 buildings sampled in the box,
//! each built here by hand (M, C, K, actuators, acceleration sensors) with nalgebra's
//! eigenvalues; and bad `mu` fields give errors naming the field.

mod common;
use common::{quiet, tmp_dir, workspace};

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use xtask::config::{self, ConfigErrorKind as K};

const MASSES: [f64; 3] = [215.2e3, 209.2e3, 207.0e3];
const STIFFNESSES: [f64; 3] = [147e6, 113e6, 99e6];
const DAMPING: [[f64; 3]; 3] = [
    [650.4e3, -231.1e3, 0.0],
    [-231.1e3, 548.9e3, -202.5e3],
    [0.0, -202.5e3, 498.6e3],
];
const RK: f64 = 0.2;
const RM: f64 = 0.1;

/// A 3-story building (the seed's lower stories), an actuator per story (MN), acceleration
/// sensors on every floor, an LQG, a robust H-infinity and a synchronised mu design.
fn config() -> String {
    format!(
        r#"name = "mu-small"

[structure]
masses_kg = {MASSES:?}
stiffnesses_n_per_m = {STIFFNESSES:?}
heights_m = [4.2, 3.6, 3.6]

[structure.damping]
kind = "matrix"
matrix_n_s_per_m = {DAMPING:?}

[actuators]
unit_n = 1e6

[sensors]
kind = "absolute_acceleration"
floors = [1, 2, 3]

[unmodelled]
bf = [1, 1, 0, 0, 0, 0]

[[controllers]]
name = "lqg"
kind = "lqg"

[[controllers]]
name = "robust-hinf-sync"
kind = "hinf"
sync = true
robust = true

[[controllers]]
name = "mu-sync"
kind = "mu"
sync = true
stiffness_radius = {RK}
mass_radius = {RM}
dk_max_iter = 4
dk_filter_order = 1
box_samples = 100

[[excitations]]
name = "sine"
kind = "harmonic"
amplitude_mps2 = 1.0
omega_rad_s = 10.0
duration_s = 2.0
dt_s = 0.01
"#
    )
}

fn matrix(v: &serde_json::Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).unwrap();
    let (r, c) = (rows.len(), rows.first().map_or(0, |x| x.len()));
    DMatrix::from_fn(r, c, |i, j| rows[i][j])
}

/// The largest real part of the poles of the loop of controller (ak, bk, ck, dk)
/// (u = K y, positive feedback, u in MN) with the building of masses `m` and stiffnesses
/// `k`: x = [q; q'], M q'' + C q' + K q = S u 1e6, y = M^-1 (-C q' - K q + S u 1e6).
fn abscissa(m: &[f64], k: &[f64], kf: &[DMatrix<f64>; 4]) -> f64 {
    let n = m.len();
    let mut kmat = DMatrix::zeros(n, n);
    for j in 0..n {
        kmat[(j, j)] += k[j];
        if j > 0 {
            kmat[(j - 1, j - 1)] += k[j];
            kmat[(j - 1, j)] -= k[j];
            kmat[(j, j - 1)] -= k[j];
        }
    }
    let c = DMatrix::from_fn(n, n, |i, j| DAMPING[i][j]);
    // story actuator j pushes floor j and pulls floor j-1
    let s = DMatrix::from_fn(n, n, |i, j| {
        1e6 * if i == j {
            1.0
        } else if i + 1 == j {
            -1.0
        } else {
            0.0
        }
    });
    let minv = DMatrix::from_fn(n, n, |i, j| if i == j { 1.0 / m[i] } else { 0.0 });
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n))
        .copy_from(&DMatrix::identity(n, n));
    a.view_mut((n, 0), (n, n)).copy_from(&(-&minv * &kmat));
    a.view_mut((n, n), (n, n)).copy_from(&(-&minv * &c));
    let mut b = DMatrix::zeros(2 * n, n);
    b.view_mut((n, 0), (n, n)).copy_from(&(&minv * &s));
    let cy = a.rows(n, n).into_owned();
    let dy = &minv * &s;
    let [ak, bk, ck, dk] = kf;
    let nk = ak.nrows();
    // u = (I - Dk Dy)^-1 (Ck xk + Dk Cy x)
    let l = (DMatrix::identity(n, n) - dk * &dy).try_inverse().unwrap();
    let ux = &l * dk * &cy;
    let uk = &l * ck;
    let yx = &cy + &dy * &ux;
    let yk = &dy * &uk;
    let mut acl = DMatrix::zeros(2 * n + nk, 2 * n + nk);
    acl.view_mut((0, 0), (2 * n, 2 * n))
        .copy_from(&(&a + &b * &ux));
    acl.view_mut((0, 2 * n), (2 * n, nk)).copy_from(&(&b * &uk));
    acl.view_mut((2 * n, 0), (nk, 2 * n)).copy_from(&(bk * &yx));
    acl.view_mut((2 * n, 2 * n), (nk, nk))
        .copy_from(&(ak + bk * &yk));
    acl.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Every file under `a` and `b` (the same relative paths) byte for byte, but timings.json.
fn assert_same_files(a: &std::path::Path, b: &std::path::Path) {
    fn files(root: &std::path::Path, dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                files(root, &p, out);
            } else {
                out.push(p.strip_prefix(root).unwrap().to_path_buf());
            }
        }
    }
    let (mut fa, mut fb) = (Vec::new(), Vec::new());
    files(a, a, &mut fa);
    files(b, b, &mut fb);
    fa.sort();
    fb.sort();
    assert_eq!(fa, fb, "the two runs wrote different files");
    assert!(fa.iter().any(|f| f.ends_with("timings.json")));
    assert!(fa.len() > 5, "{fa:?}");
    for f in fa.iter().filter(|f| !f.ends_with("timings.json")) {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(x == y, "{} differs between two runs", f.display());
    }
}

#[test]
fn mu_kind_runs_reports_and_holds_over_its_box() {
    let path = workspace().join("configs/mu-small.toml");
    let exp = config::parse(&path, &config()).expect("the mu config validates");
    let out = tmp_dir("run");
    let opts = quiet(&out);
    xtask::run_experiment(&exp, &out, &opts).expect("the mu config runs");
    // reproducible: a second run writes the same bytes in every file but timings.json
    let again = tmp_dir("run-again");
    xtask::run_experiment(&exp, &again, &quiet(&again)).expect("the mu config runs again");
    assert_same_files(&out, &again);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let ctrl = |name: &str| {
        s["controllers"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == name)
            .unwrap_or_else(|| panic!("no controller {name}"))
            .clone()
    };
    let lqg = ctrl("lqg");
    assert!(lqg["mu_peak"].is_null() && lqg["stability_radius"].is_null());
    assert!(lqg.get("mu").is_none());

    let mu = ctrl("mu-sync");
    assert_eq!(mu["kind"], "mu");
    assert_eq!(mu["closed_loop_stable"], true);
    let peak = mu["mu_peak"].as_f64().expect("mu_peak");
    let radius = mu["stability_radius"].as_f64().expect("stability_radius");
    assert!(
        peak > 0.0 && (peak * radius - 1.0).abs() < 1e-6,
        "{peak} {radius}"
    );
    let a = &mu["mu"];
    assert_eq!(a["box_of"], "mu-sync");
    assert_eq!(a["stiffness_radius"], serde_json::json!([RK, RK, RK]));
    assert!(a["mu_lower_peak"].as_f64().unwrap() <= peak * (1.0 + 1e-9));
    assert!(a["frequencies"].as_u64().unwrap() > 10);
    // the analysis was timed: a positive, finite duration (0 would be the default of a
    // field never set), in timings.json; summary.json has no wall-clock time
    assert!(a.get("analysis_seconds").is_none());
    let timings: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("timings.json")).unwrap()).unwrap();
    let tc = timings["controllers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["controller"] == "mu-sync")
        .expect("mu-sync's timings");
    let t = tc["mu_analysis_seconds"].as_f64().unwrap();
    assert!(t.is_finite() && t > 0.0, "mu_analysis_seconds {t}");
    assert!(tc["dk"]["seconds"].as_f64().unwrap() > 0.0);
    assert!(timings["seconds"].as_f64().unwrap() > 0.0);
    assert_eq!(a["box_samples"], 100);
    let dk = &a["dk"];
    let its = dk["iterations"].as_array().unwrap();
    assert!(!its.is_empty() && its.len() <= 4);
    for it in its {
        assert!(it["gamma"].as_f64().unwrap() > 0.0);
        assert!(it["mu_peak"].as_f64().unwrap() > 0.0);
    }
    let best = dk["best"].as_u64().unwrap() as usize;
    let rp = dk["performance_mu_peak"].as_f64().unwrap();
    assert_eq!(its[best]["mu_peak"].as_f64().unwrap(), rp);
    // robust performance includes robust stability: its peak bounds the stability peak
    assert!(peak <= rp * (1.0 + 1e-3), "RS {peak} > RP {rp}");
    assert!(dk.get("seconds").is_none());
    // Robust performance at a stated level: 1.25 times the nominal w -> z norm, which is the
    // design's achieved norm computed on the directly built plant (the analysis' comes from
    // the LFT at delta = 0)
    let level = dk["performance_level"].as_f64().unwrap();
    let nominal = dk["nominal_norm"].as_f64().unwrap();
    let achieved = mu["achieved_hinf_norm"].as_f64().unwrap();
    assert!(
        (nominal / achieved - 1.0).abs() < 1e-6,
        "{nominal} vs {achieved}"
    );
    assert!((level - 1.25 * nominal).abs() < 1e-12 * level);
    let rp_level = dk["performance_mu"].as_f64().unwrap();
    let holds = dk["robust_performance"].as_bool().unwrap();
    assert_eq!(holds, rp_level < 1.0);
    // ... against the norms of buildings sampled in the box (and its vertices), closed with
    // the controller: a building above the level contradicts `holds` (with it, Delta_p of
    // norm level / norm < 1 closes the scaled loop: mu >= 1).
    let prep = xtask::units::prepare(&exp, false).unwrap();
    let c = exp
        .controllers
        .iter()
        .position(|c| c.name == "mu-sync")
        .unwrap();
    let d = &prep.designs[c];
    let norm_on = |k: Vec<f64>, m: Vec<f64>| {
        let model = xtask::perturbed::building_model(&exp, &k, &m).unwrap();
        let p = xtask::plant::plant(&exp, &model, d.z.as_ref(), false, d.measured).unwrap();
        let lp = xtask::closed_loop::RunLoop::new(
            &model,
            &p,
            d.controller.as_ref(),
            &config::Device::Linear,
            "MN",
        )
        .unwrap();
        lp.regulated().unwrap().hinf_norm().unwrap().norm
    };
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut sampled = Vec::new();
    for v in 0..64u32 {
        let sign = |b: u32| if v >> b & 1 == 1 { 1.0 } else { -1.0 };
        sampled.push(norm_on(
            (0..3).map(|i| 1.0 + RK * sign(i as u32)).collect(),
            (0..3).map(|i| 1.0 + RM * sign(3 + i as u32)).collect(),
        ));
    }
    for _ in 0..40 {
        sampled.push(norm_on(
            (0..3)
                .map(|_| 1.0 + RK * rng.random_range(-1.0..=1.0))
                .collect(),
            (0..3)
                .map(|_| 1.0 + RM * rng.random_range(-1.0..=1.0))
                .collect(),
        ));
    }
    let worst = sampled.iter().copied().fold(0.0_f64, f64::max);
    println!(
        "robust performance: level {level} (nominal {nominal}), mu {rp_level}, holds {holds}; worst sampled norm {worst} ({} of level)",
        worst / level
    );
    assert!(worst >= nominal * (1.0 - 1e-9));
    if worst > level {
        assert!(
            !holds && rp_level >= 1.0,
            "mu {rp_level}: a building exceeds the level"
        );
    }
    if holds {
        assert!(worst < level);
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Robust performance at level"), "{report}");

    // the robust H-infinity design is analysed against the same box
    let rh = ctrl("robust-hinf-sync");
    assert!(rh["mu_peak"].as_f64().is_some());
    assert_eq!(rh["mu"]["box_of"], "mu-sync");
    assert!(rh["mu"].get("dk").is_none());

    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Robustness to stiffness and mass (mu)"));
    assert!(report.contains("D-K iteration of `mu-sync`"));

    // Independent check of the claim mu_peak < 1: the exported controller around buildings
    // sampled in the box, built by hand.
    assert!(
        peak < 1.0,
        "the small design should be robustly stable: mu = {peak}"
    );
    let kfile: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("controllers/mu-sync.json")).unwrap(),
    )
    .unwrap();
    let kf = [
        matrix(&kfile["a"]),
        matrix(&kfile["b"]),
        matrix(&kfile["c"]),
        matrix(&kfile["d"]),
    ];
    assert_eq!(kf[1].ncols(), 3, "three acceleration measurements");
    assert!(abscissa(&MASSES, &STIFFNESSES, &kf) < 0.0, "nominal loop");
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut worst = f64::NEG_INFINITY;
    for _ in 0..500 {
        let m: Vec<f64> = MASSES
            .iter()
            .map(|m| m * (1.0 + RM * rng.random_range(-1.0..=1.0)))
            .collect();
        let k: Vec<f64> = STIFFNESSES
            .iter()
            .map(|k| k * (1.0 + RK * rng.random_range(-1.0..=1.0)))
            .collect();
        worst = worst.max(abscissa(&m, &k, &kf));
    }
    assert!(worst < 0.0, "a building in the box is unstable: {worst}");
    // the box's vertices too (mu bounds the whole box, not only the samples)
    for v in 0..64u32 {
        let sign = |b: u32| if v >> b & 1 == 1 { 1.0 } else { -1.0 };
        let k: Vec<f64> = (0..3)
            .map(|i| STIFFNESSES[i] * (1.0 + RK * sign(i as u32)))
            .collect();
        let m: Vec<f64> = (0..3)
            .map(|i| MASSES[i] * (1.0 + RM * sign(3 + i as u32)))
            .collect();
        assert!(abscissa(&m, &k, &kf) < 0.0, "vertex {v} unstable");
    }
    // The hand-built loop is the one xtask simulated: flipping the controller's sign (u = -K y)
    // changes the poles, so the check sees the controller.
    let flipped = [kf[0].clone(), kf[1].clone(), -&kf[2], -&kf[3]];
    assert!(
        (abscissa(&MASSES, &STIFFNESSES, &flipped) - abscissa(&MASSES, &STIFFNESSES, &kf)).abs()
            > 1e-6
    );
    let _ = std::fs::remove_dir_all(&out);
}

fn expect_error(text: &str, kind: K, field: &str) -> String {
    let path = workspace().join("configs/mu-bad.toml");
    let err = match config::parse(&path, text) {
        Err(e) => e,
        Ok(_) => panic!("expected an error naming `{field}`"),
    };
    assert_eq!(err.kind, kind, "{err}");
    assert_eq!(err.field, field, "{err}");
    assert!(err.line > 1, "{err}");
    err.to_string()
}

fn with_mu(from: &str, to: &str) -> String {
    let t = config();
    assert!(t.contains(from), "test setup: `{from}`");
    t.replacen(from, to, 1)
}

#[test]
fn bad_mu_fields_give_named_errors() {
    let mu = "controllers[2]";
    let msg = expect_error(
        &with_mu("stiffness_radius = 0.2", "stiffness_radius = 1.2"),
        K::Invalid,
        &format!("{mu}.stiffness_radius"),
    );
    assert!(msg.contains("[0, 1)"), "{msg}");
    expect_error(
        &with_mu("mass_radius = 0.1", "mass_radius = [0.1, 0.1]"),
        K::Length,
        &format!("{mu}.mass_radius"),
    );
    expect_error(
        &with_mu("mass_radius = 0.1", "mass_radius = [0.1, -0.1, 0.1]"),
        K::Invalid,
        &format!("{mu}.mass_radius[1]"),
    );
    expect_error(
        &with_mu(
            "stiffness_radius = 0.2\nmass_radius = 0.1",
            "stiffness_radius = 0.0",
        ),
        K::MissingField,
        &format!("{mu}.stiffness_radius"),
    );
    expect_error(
        &with_mu("dk_filter_order = 1", "dk_filter_order = 9"),
        K::Invalid,
        &format!("{mu}.dk_filter_order"),
    );
    expect_error(
        &with_mu("dk_max_iter = 4", "dk_max_iter = 0"),
        K::Invalid,
        &format!("{mu}.dk_max_iter"),
    );
    expect_error(
        &with_mu("box_samples = 100", "box_samples = 0"),
        K::Invalid,
        &format!("{mu}.box_samples"),
    );
    expect_error(
        &with_mu("dk_max_iter = 4", "dk_max_iter = 4\ngamma = 2.0"),
        K::Invalid,
        &format!("{mu}.gamma"),
    );
    expect_error(
        &with_mu("dk_max_iter = 4", "dk_max_iter = 4\nbackoff = 0.9"),
        K::Invalid,
        &format!("{mu}.backoff"),
    );
    // a mu field on another kind would be ignored: an error
    expect_error(
        &with_mu("kind = \"lqg\"", "kind = \"lqg\"\nmass_radius = 0.1"),
        K::Invalid,
        "controllers[0].mass_radius",
    );
    // a misspelt field gets the nearest one
    let msg = expect_error(
        &with_mu("stiffness_radius = 0.2", "stifness_radius = 0.2"),
        K::UnknownField,
        &format!("{mu}.stifness_radius"),
    );
    assert!(msg.contains("did you mean `stiffness_radius`"), "{msg}");
    let msg = expect_error(
        &with_mu("kind = \"mu\"", "kind = \"muu\""),
        K::UnknownKeyword,
        &format!("{mu}.kind"),
    );
    assert!(msg.contains("`mu`"), "{msg}");
}

#[test]
fn implausible_radius_warns() {
    let path = workspace().join("configs/mu-warn.toml");
    let exp = config::parse(
        &path,
        &with_mu("stiffness_radius = 0.2", "stiffness_radius = 0.6"),
    )
    .expect("valid");
    assert!(
        exp.warnings
            .iter()
            .any(|w| w.field.as_deref() == Some("controllers[2].stiffness_radius")),
        "{:?}",
        exp.warnings
    );
}
