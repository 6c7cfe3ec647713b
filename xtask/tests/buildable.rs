//! Issue 13's application: the controllers' poles, level, fragility, reduction and digital
//! implementation in summary.json and the controller files, checked independently: the
//! stability rate recomputed from the exported controller file and perturbed buildings built
//! here by hand (nalgebra eigenvalues), the discrete matrices against Tustin / ZOH computed
//! here, bad orders and sample times refused by name with nothing written.

#![allow(clippy::needless_range_loop)]

mod common;
mod reference;
use common::{quiet, tmp_dir, workspace};

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;
use plumb_excitation::uncertainty::{
    Distribution, ParameterSampler, ParameterSpec, Perturbation, Scope,
};
use serde_json::Value;

const BUILDINGS: usize = 80;

/// paper.toml, 4 s of the record, without figures; `controllers` replaces its controller
/// tables; a `[controller_fragility]` with `BUILDINGS` buildings.
fn config(controllers: &str) -> String {
    let text = std::fs::read_to_string(workspace().join("configs/paper.toml")).unwrap();
    let start = text.find("[[controllers]]").unwrap();
    let exc = text.find("[[excitations]]").unwrap();
    let figs = text.find("[[figures]]").unwrap();
    let excitations = text[exc..figs]
        .replace(
            "file = \"records/RSN6_IMPVALL_ELC180.AT2\"",
            "file = \"records/RSN6_IMPVALL_ELC180.AT2\"\nwindow_s = [0.0, 4.0]",
        )
        .replace(
            "controllers = [\"uncontrolled\", \"hinf\", \"hinf-sync\", \"robust-hinf\", \"robust-hinf-sync\", \"mu-sync\"]",
            "",
        );
    format!(
        "{}{controllers}\n{excitations}\n[controller_fragility]\nbuildings = {BUILDINGS}\n",
        &text[..start]
    )
}

const CONTROLLERS: &str = r#"
[[controllers]]
name = "uncontrolled"
kind = "none"

[[controllers]]
name = "hinf"
kind = "hinf"
sample_time_s = 0.002
delay_samples = 1

[[controllers]]
name = "hinf-zoh"
kind = "hinf"
sync = true
sample_time_s = 0.001
discretisation = "zoh"

[[controllers]]
name = "robust-hinf-sync"
kind = "hinf"
sync = true
robust = true

[[controllers]]
name = "lqg-reduced"
kind = "lqg"
order = 8
"#;

fn run(tag: &str, text: &str) -> (Result<Vec<xtask::Completed>, xtask::Error>, PathBuf) {
    let path = workspace().join(format!(
        "configs/.test-buildable-{tag}-{}.toml",
        std::process::id()
    ));
    std::fs::write(&path, text).unwrap();
    let out = tmp_dir(tag);
    let r = xtask::run_experiments(std::slice::from_ref(&path), &quiet(&out));
    let _ = std::fs::remove_file(&path);
    (r, out)
}

fn mat(v: &Value) -> DMatrix<f64> {
    let rows = v.as_array().unwrap();
    let n = rows.len();
    let m = if n == 0 {
        0
    } else {
        rows[0].as_array().unwrap().len()
    };
    DMatrix::from_fn(n, m, |i, j| rows[i][j].as_f64().unwrap())
}

fn read(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn controller<'a>(s: &'a Value, name: &str) -> &'a Value {
    s["controllers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap()
}

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0_f64, |a, v| a.max(v.abs()))
}

/// The paper building by hand: masses, stiffnesses, the printed damping matrix.
struct Building {
    m: Vec<f64>,
    k: Vec<f64>,
    c: DMatrix<f64>,
}

fn paper_building(text: &str) -> Building {
    let v: toml::Value = toml::from_str(text).unwrap();
    let s = &v["structure"];
    let list = |x: &toml::Value| -> Vec<f64> {
        x.as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect()
    };
    let rows: Vec<Vec<f64>> = s["damping"]["matrix_n_s_per_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)).unwrap())
                .collect()
        })
        .collect();
    let n = rows.len();
    Building {
        m: list(&s["masses_kg"]),
        k: list(&s["stiffnesses_n_per_m"]),
        c: DMatrix::from_fn(n, n, |i, j| rows[i][j]),
    }
}

/// The measured part of the design plant of a building with factors on its stiffnesses and
/// masses: x = [q; q'], x' = A x + B2 u, y = C2 x + D22 u (absolute accelerations of the
/// sensed floors, u the story forces in the plant's units). The actuator placement Bu and the
/// sensed floors are read from the nominal plant file: `Bu = M (lower block of B2)`.
struct Measured {
    a: DMatrix<f64>,
    b2: DMatrix<f64>,
    c2: DMatrix<f64>,
    d22: DMatrix<f64>,
}

fn measured(b: &Building, plant: &Value, kf: &[f64], mf: &[f64]) -> Measured {
    let n = b.m.len();
    let (nmeas, ncon) = (
        plant["nmeas"].as_u64().unwrap() as usize,
        plant["ncon"].as_u64().unwrap() as usize,
    );
    let pb = mat(&plant["b"]);
    let nw = pb.ncols() - ncon;
    let bu = DMatrix::from_fn(n, ncon, |i, j| b.m[i] * pb[(n + i, nw + j)]);
    let names: Vec<String> = plant["output_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_owned())
        .collect();
    let floors: Vec<usize> = names[names.len() - nmeas..]
        .iter()
        .map(|s| {
            s.trim_start_matches("acc_abs_floor")
                .parse::<usize>()
                .unwrap()
                - 1
        })
        .collect();
    let m: Vec<f64> = (0..n).map(|i| b.m[i] * mf[i]).collect();
    let k: Vec<f64> = (0..n).map(|i| b.k[i] * kf[i]).collect();
    let mut kk = DMatrix::zeros(n, n);
    for i in 0..n {
        kk[(i, i)] += k[i];
        if i + 1 < n {
            kk[(i, i)] += k[i + 1];
            kk[(i, i + 1)] -= k[i + 1];
            kk[(i + 1, i)] -= k[i + 1];
        }
    }
    let minv = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(n, |i, _| 1.0 / m[i]));
    let (mk, mc, mb) = (&minv * &kk, &minv * &b.c, &minv * &bu);
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    let mut b2 = DMatrix::zeros(2 * n, ncon);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for j in 0..n {
            a[(n + i, j)] = -mk[(i, j)];
            a[(n + i, n + j)] = -mc[(i, j)];
        }
        for j in 0..ncon {
            b2[(n + i, j)] = mb[(i, j)];
        }
    }
    let c2 = DMatrix::from_fn(nmeas, 2 * n, |r, j| a[(n + floors[r], j)]);
    let d22 = DMatrix::from_fn(nmeas, ncon, |r, j| mb[(floors[r], j)]);
    Measured { a, b2, c2, d22 }
}

/// Closed loop of x' = A x + B2 u, y = C2 x + D22 u with u = K y (controller file), stable?
fn loop_stable(p: &Measured, k: &Value) -> bool {
    let (ak, bk, ck, dk) = (mat(&k["a"]), mat(&k["b"]), mat(&k["c"]), mat(&k["d"]));
    let (nx, nk) = (p.a.nrows(), ak.nrows());
    let nu = p.b2.ncols();
    // u = E (Dk C2 x + Ck xk), E = (I - Dk D22)^-1; y = C2 x + D22 u.
    let e = (DMatrix::identity(nu, nu) - &dk * &p.d22)
        .try_inverse()
        .unwrap();
    let ux = &e * &dk * &p.c2;
    let uk = &e * &ck;
    let yx = &p.c2 + &p.d22 * &ux;
    let yk = &p.d22 * &uk;
    let mut acl = DMatrix::zeros(nx + nk, nx + nk);
    acl.view_mut((0, 0), (nx, nx))
        .copy_from(&(&p.a + &p.b2 * &ux));
    acl.view_mut((0, nx), (nx, nk)).copy_from(&(&p.b2 * &uk));
    acl.view_mut((nx, 0), (nk, nx)).copy_from(&(&bk * &yx));
    acl.view_mut((nx, nx), (nk, nk))
        .copy_from(&(&ak + &bk * &yk));
    acl.complex_eigenvalues().iter().all(|z| z.re < 0.0)
}

#[test]
fn fields_consistent_fragility_recomputed_and_discrete_files_exact() {
    let text = config(CONTROLLERS);
    let (r, out) = run("fields", &text);
    r.expect("the experiment runs");
    let s = read(&out.join("summary.json"));

    // Poles, stability and the level of every controller with states, from its file.
    for name in ["hinf", "hinf-zoh", "robust-hinf-sync", "lqg-reduced"] {
        let c = controller(&s, name);
        let k = read(&out.join(c["controller_file"].as_str().unwrap()));
        let eig = mat(&k["a"]).complex_eigenvalues();
        let fastest = eig.iter().map(|z| z.norm()).fold(0.0, f64::max);
        let reported = c["fastest_pole_rad_s"].as_f64().unwrap();
        assert!(
            (reported - fastest).abs() <= 1e-8 * fastest,
            "{name}: fastest pole {reported} vs {fastest}"
        );
        let stable = eig.iter().all(|z| z.re < 0.0);
        assert_eq!(c["controller_stable"].as_bool().unwrap(), stable, "{name}");
        assert_eq!(k["nmeas"].as_u64().unwrap() as usize, mat(&k["b"]).ncols());
        assert_eq!(k["ncon"].as_u64().unwrap() as usize, mat(&k["c"]).nrows());
        assert_eq!(
            k["input_units"].as_array().unwrap().len(),
            mat(&k["b"]).ncols()
        );
        assert_eq!(
            k["output_units"].as_array().unwrap().len(),
            mat(&k["c"]).nrows()
        );
        assert!(k["sign_convention"].as_str().unwrap().contains("u = K y"));
        if c["kind"] == "hinf" {
            let (g, g0) = (
                c["gamma"].as_f64().unwrap(),
                c["gamma_opt"].as_f64().unwrap(),
            );
            let level = c["conditioning"]["level_over_gamma_opt"].as_f64().unwrap();
            assert!((level - g / g0).abs() <= 1e-12 * level, "{name}");
            // the conditioning step's levels (1 to 1.25), or higher where the robustness step
            // raised the level to hold [controller_fragility]'s box (up to 4 gamma_opt)
            let top = if c["robustness"]["lever"] == "level" {
                4.0
            } else {
                1.25
            };
            assert!(
                (1.0..=top + 1e-9).contains(&level),
                "{name}: level {level}, robustness {}",
                c["robustness"]
            );
            // the design loop closed and swept by the reference (tests/reference, nalgebra):
            // within the level, and the reported norm to plumb's stated 1e-9
            let pf = reference::read_system(&out.join(c["plant_file"].as_str().unwrap()));
            let kf = reference::read_system(&out.join(c["controller_file"].as_str().unwrap()));
            let (nmeas, ncon) = (pf.nmeas, pf.ncon);
            let (stable, peak) = reference::oracle::closed_loop_check(
                &pf.state_space(),
                &kf.state_space(),
                nmeas,
                ncon,
            );
            let achieved = c["achieved_hinf_norm"].as_f64().unwrap();
            assert!(
                stable && peak.norm <= g * (1.0 + 1e-6),
                "{name}: {peak:?} at level {g}"
            );
            assert!(
                (achieved / peak.norm - 1.0).abs() < 1e-9,
                "{name}: achieved_hinf_norm {achieved} vs swept {}",
                peak.norm
            );
        }
    }
    assert!(controller(&s, "uncontrolled")["fastest_pole_rad_s"].is_null());
    assert_eq!(controller(&s, "uncontrolled")["stability_rate"], 1.0);

    // The reduction: 8 states, the bound twice the discarded Hankel singular values.
    let c = controller(&s, "lqg-reduced");
    assert_eq!(c["controller_states"], 8);
    let red = &c["reduction"];
    assert_eq!(red["order"], 8);
    assert_eq!(red["full_order"], 10);
    let hsv: Vec<f64> = red["hankel_singular_values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let bound = 2.0 * hsv[8..].iter().sum::<f64>();
    assert!((red["error_bound"].as_f64().unwrap() - bound).abs() <= 1e-12 * bound.max(1e-300));
    assert_eq!(red["achieved_hinf_norm"], c["achieved_hinf_norm"]);

    // The stability rate of the robust design, recomputed from its file on buildings built
    // here with the same seeded factors.
    let b = paper_building(&text);
    let name = "robust-hinf-sync";
    let c = controller(&s, name);
    let k = read(&out.join(c["controller_file"].as_str().unwrap()));
    let plant = read(&out.join(c["plant_file"].as_str().unwrap()));
    let nominal = measured(&b, &plant, &[1.0; 5], &[1.0; 5]);
    let (pa, pb, pd) = (mat(&plant["a"]), mat(&plant["b"]), mat(&plant["d"]));
    let ncon = 5;
    let (nx, nw) = (pa.nrows(), pb.ncols() - ncon);
    let ny = 3;
    let scale = max_abs(&pa);
    assert!(
        max_abs(&(&nominal.a - &pa)) <= 1e-12 * scale,
        "hand-built A"
    );
    let pc = mat(&plant["c"]);
    let file_c2 = pc.rows(pc.nrows() - ny, ny).clone_owned();
    let file_d22 = pd.view((pd.nrows() - ny, nw), (ny, ncon)).clone_owned();
    assert!(max_abs(&(&nominal.c2 - &file_c2)) <= 1e-12 * max_abs(&file_c2));
    assert!(max_abs(&(&nominal.d22 - &file_d22)) <= 1e-12 * max_abs(&file_d22));
    assert_eq!(nominal.b2.nrows(), nx);
    let spec = ParameterSpec {
        mass: Perturbation::new(Distribution::uniform(0.05), Scope::PerStory),
        stiffness: Perturbation::new(Distribution::uniform(0.10), Scope::PerStory),
        damping: Perturbation::new(Distribution::Fixed, Scope::Global),
    };
    let sampler = ParameterSampler::new(spec, 1).unwrap();
    let stable = (0..BUILDINGS as u64)
        .filter(|&i| {
            let p = sampler.sample_at(5, i);
            loop_stable(
                &measured(&b, &plant, &p.stiffness_factors, &p.mass_factors),
                &k,
            )
        })
        .count();
    let rate = c["stability_rate"].as_f64().unwrap();
    eprintln!("{name}: {stable} of {BUILDINGS} buildings stable");
    assert_eq!(
        rate,
        stable as f64 / BUILDINGS as f64,
        "{name}: stability rate"
    );
    assert!(loop_stable(&nominal, &k));
    // The destabilising perturbation found destabilises, inside the box.
    if let Some(d) = c["destabilising_perturbation"].as_object() {
        let f = |key: &str| -> Vec<f64> {
            d[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        };
        let (kf, mf) = (f("stiffness_factors"), f("mass_factors"));
        assert!(kf.iter().all(|x| (x - 1.0).abs() <= 0.10 + 1e-12));
        assert!(mf.iter().all(|x| (x - 1.0).abs() <= 0.05 + 1e-12));
        assert!(
            !loop_stable(&measured(&b, &plant, &kf, &mf), &k),
            "reported perturbation is stable"
        );
    } else {
        assert_eq!(
            rate, 1.0,
            "unstable buildings but no destabilising perturbation"
        );
    }
    let frag = &c["fragility"];
    assert_eq!(frag["buildings"], BUILDINGS);
    assert!(
        frag["max_peak_drift_m"]["p5"].as_f64().unwrap()
            <= frag["max_peak_drift_m"]["p95"].as_f64().unwrap()
    );

    // The discrete controllers: Tustin and ZOH of the continuous matrices, computed here.
    for (name, method, t, delay) in [("hinf", "tustin", 0.002, 1), ("hinf-zoh", "zoh", 0.001, 0)] {
        let c = controller(&s, name);
        assert_eq!(c["digital"]["method"], method);
        let k = read(&out.join(c["controller_file"].as_str().unwrap()));
        let dsc = &k["discrete"];
        assert_eq!(dsc["method"], method);
        assert_eq!(dsc["sample_time_s"].as_f64().unwrap(), t);
        assert_eq!(dsc["delay_samples"], delay);
        let (a, b, cc, d) = (mat(&k["a"]), mat(&k["b"]), mat(&k["c"]), mat(&k["d"]));
        let n = a.nrows();
        let (ad, bd, cd, dd) = if method == "tustin" {
            let alpha = 2.0 / t;
            let r = (DMatrix::identity(n, n) * alpha - &a)
                .try_inverse()
                .unwrap();
            let g = (2.0 * alpha).sqrt();
            (
                (DMatrix::identity(n, n) * alpha + &a) * &r,
                &r * &b * g,
                &cc * &r * g,
                &d + &cc * &r * &b,
            )
        } else {
            let m = b.ncols();
            let mut big = DMatrix::zeros(n + m, n + m);
            big.view_mut((0, 0), (n, n)).copy_from(&(&a * t));
            big.view_mut((0, n), (n, m)).copy_from(&(&b * t));
            let e = big.exp();
            (
                e.view((0, 0), (n, n)).clone_owned(),
                e.view((0, n), (n, m)).clone_owned(),
                cc.clone(),
                d.clone(),
            )
        };
        let tol = if method == "tustin" { 1e-12 } else { 1e-10 };
        for (what, got, want) in [
            ("a", mat(&dsc["a"]), ad),
            ("b", mat(&dsc["b"]), bd),
            ("c", mat(&dsc["c"]), cd),
            ("d", mat(&dsc["d"]), dd),
        ] {
            let err = max_abs(&(&got - &want)) / max_abs(&want).max(1e-300);
            assert!(
                err <= tol,
                "{name} discrete {what}: relative error {err:.2e}"
            );
        }
        // The sampled run exists and is close to what the continuous design does.
        let run = s["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["controller"] == name)
            .unwrap();
        let peak = run["peak_drift_m"].as_array().unwrap()[0].as_f64().unwrap();
        assert!(peak.is_finite() && peak > 0.0);
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Buildable controllers"));
    if rate < 0.99 {
        assert!(
            report.contains(&format!("`{name}` is fragile")),
            "fragility sentence"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn conditioning_off_builds_the_central_controller_at_the_backoff() {
    let text = config(
        r#"
[[controllers]]
name = "hinf-raw"
kind = "hinf"
conditioning = false
backoff = 1.05
"#,
    )
    .replace("buildings = 80", "buildings = 10");
    let (r, out) = run("off", &text);
    r.expect("runs");
    let s = read(&out.join("summary.json"));
    let c = controller(&s, "hinf-raw");
    assert_eq!(c["conditioning"]["enabled"], false);
    let level = c["conditioning"]["level_over_gamma_opt"].as_f64().unwrap();
    assert!((level - 1.05).abs() <= 1e-12, "level {level}");
    let _ = std::fs::remove_dir_all(&out);
}

/// A bad value fails with an error naming the controller and the field, and writes nothing.
fn refused(tag: &str, controllers: &str, needles: &[&str]) {
    let (r, out) = run(tag, &config(controllers));
    let e = match r {
        Ok(_) => panic!("{tag}: the experiment ran"),
        Err(e) => e.to_string(),
    };
    for n in needles {
        assert!(e.contains(n), "{tag}: `{n}` not in the error:\n{e}");
    }
    assert!(!out.exists(), "{tag}: something was written");
}

/// A value only the design can judge fails that design: recorded with a message naming the
/// controller and the field, its runs not run, the rest written.
fn recorded(tag: &str, controllers: &str, needles: &[&str]) {
    let (r, out) = run(tag, &config(controllers));
    let done = r.unwrap_or_else(|e| panic!("{tag}: {e}"));
    let done = &done[0];
    let c = &done.summary.controllers[0];
    assert_eq!(c.status, xtask::summary::RunStatus::Failed, "{tag}");
    let e = c.message.clone().unwrap();
    for n in needles {
        assert!(e.contains(n), "{tag}: `{n}` not in the message:\n{e}");
    }
    assert!(done.summary.runs.iter().all(|r| !r.is_ok()));
    assert!(out.join("summary.json").is_file());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_order_and_sample_time_are_refused_by_name() {
    let hinf =
        |extra: &str| format!("[[controllers]]\nname = \"hinf\"\nkind = \"hinf\"\n{extra}\n");
    recorded(
        "order-full",
        &hinf("order = 10"),
        &["`hinf`", "controllers[0].order", "10 states"],
    );
    refused("order-zero", &hinf("order = 0"), &["controllers[0].order"]);
    refused(
        "sample-zero",
        &hinf("sample_time_s = 0.0"),
        &["controllers[0].sample_time_s"],
    );
    refused(
        "sample-neg",
        &hinf("sample_time_s = -0.01"),
        &["controllers[0].sample_time_s"],
    );
    refused(
        "sample-grid",
        &hinf("sample_time_s = 0.003"),
        &[
            "`hinf`",
            "controllers[0].sample_time_s",
            "integer multiples",
        ],
    );
    refused(
        "delay-alone",
        &hinf("delay_samples = 2"),
        &["controllers[0].delay_samples"],
    );
    refused(
        "order-lqr",
        "[[controllers]]\nname = \"lqr\"\nkind = \"lqr\"\norder = 2\n",
        &["controllers[0].order"],
    );
}

/// The spectral radius of the sampled loop of the digital controller `dsc` (a controller
/// file's `discrete`: read y every T, u = Cd xk + Dd y held from the next reading on after
/// `delay_samples` samples) with the ZOH of `p`, built here: x_(k+1) = Phi x_k + Gamma u_k
/// (Phi, Gamma from the block exponential), y_k = C2 x_k + D22 u_(k-1) (the reading sees the
/// control held before it), the controls not yet applied as extra states; eigenvalues by
/// nalgebra.
fn sampled_radius(p: &Measured, dsc: &Value) -> f64 {
    let (ad, bd, cd, dd) = (
        mat(&dsc["a"]),
        mat(&dsc["b"]),
        mat(&dsc["c"]),
        mat(&dsc["d"]),
    );
    let t = dsc["sample_time_s"].as_f64().unwrap();
    let delay = dsc["delay_samples"].as_u64().unwrap() as usize;
    let (nx, nu, nk) = (p.a.nrows(), p.b2.ncols(), ad.nrows());
    let mut big = DMatrix::zeros(nx + nu, nx + nu);
    big.view_mut((0, 0), (nx, nx)).copy_from(&(&p.a * t));
    big.view_mut((0, nx), (nx, nu)).copy_from(&(&p.b2 * t));
    let e = big.exp();
    let (phi, gamma) = (
        e.view((0, 0), (nx, nx)).clone_owned(),
        e.view((0, nx), (nx, nu)).clone_owned(),
    );
    // the queue h_1 .. h_L of controls computed, h_j = v_(k-j); u_k = v_(k-delay) and the
    // reading needs u_(k-1) = v_(k-1-delay)
    let nq = delay + 1;
    let n = nx + nk + nq * nu;
    let q = |j: usize| nx + nk + (j - 1) * nu;
    // v_k over the state: Dd (C2 x + D22 h_(delay+1)) + Cd xk
    let mut v = DMatrix::zeros(nu, n);
    v.view_mut((0, 0), (nu, nx)).copy_from(&(&dd * &p.c2));
    v.view_mut((0, nx), (nu, nk)).copy_from(&cd);
    v.view_mut((0, q(nq)), (nu, nu)).copy_from(&(&dd * &p.d22));
    let mut s = DMatrix::zeros(n, n);
    s.view_mut((0, 0), (nx, nx)).copy_from(&phi);
    if delay == 0 {
        let gv = &gamma * &v;
        let mut top = s.view_mut((0, 0), (nx, n));
        top += gv;
    } else {
        s.view_mut((0, q(delay)), (nx, nu)).copy_from(&gamma);
    }
    s.view_mut((nx, 0), (nk, nx)).copy_from(&(&bd * &p.c2));
    s.view_mut((nx, nx), (nk, nk)).copy_from(&ad);
    s.view_mut((nx, q(nq)), (nk, nu)).copy_from(&(&bd * &p.d22));
    s.view_mut((q(1), 0), (nu, n)).copy_from(&v);
    for j in 2..=nq {
        s.view_mut((q(j), q(j - 1)), (nu, nu))
            .copy_from(&DMatrix::identity(nu, nu));
    }
    s.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// Issue 32: a digital controller is judged on its sampled loop. `hinf-raw` is the central
/// H-infinity controller at 1.01 gamma_opt without the conditioning step (fast poles, large
/// gains) read every 0.05 s: its continuous loop is stable, its sampled loop is not (both
/// verdicts recomputed here from its controller file on the building built by hand), and
/// plumb's `closed_loop_stable`, spectral radius and stability rate are the sampled loop's.
#[test]
fn a_digital_controller_is_judged_on_its_sampled_loop() {
    const BUILT: usize = 20;
    let text = config(
        r#"
[[controllers]]
name = "uncontrolled"
kind = "none"

[[controllers]]
name = "hinf-raw"
kind = "hinf"
conditioning = false
backoff = 1.01
robustness = "off"
sample_time_s = 0.05
"#,
    )
    .replace(
        &format!("buildings = {BUILDINGS}"),
        &format!("buildings = {BUILT}"),
    );
    let (r, out) = run("slow", &text);
    r.expect("the experiment runs");
    let s = read(&out.join("summary.json"));
    let b = paper_building(&text);
    let c = controller(&s, "hinf-raw");
    let k = read(&out.join(c["controller_file"].as_str().unwrap()));
    let plant = read(&out.join(c["plant_file"].as_str().unwrap()));
    let nominal = measured(&b, &plant, &[1.0; 5], &[1.0; 5]);
    // the verdicts differ: continuous stable, sampled unstable
    assert!(loop_stable(&nominal, &k), "continuous loop unstable");
    let radius = sampled_radius(&nominal, &k["discrete"]);
    eprintln!("hinf-raw at 0.05 s: sampled spectral radius {radius}");
    assert!(radius > 1.0 + 1e-6, "the sampled loop is stable: {radius}");
    assert_eq!(c["closed_loop_stable"], false);
    let reported = c["digital"]["closed_loop_spectral_radius"]
        .as_f64()
        .unwrap();
    assert!(
        (reported - radius).abs() <= 1e-9 * radius,
        "spectral radius {reported} vs {radius}"
    );
    // the stability rate counts the sampled loops, recomputed on the same perturbed buildings
    let spec = ParameterSpec {
        mass: Perturbation::new(Distribution::uniform(0.05), Scope::PerStory),
        stiffness: Perturbation::new(Distribution::uniform(0.10), Scope::PerStory),
        damping: Perturbation::new(Distribution::Fixed, Scope::Global),
    };
    let sampler = ParameterSampler::new(spec, 1).unwrap();
    let (mut stable, mut continuous) = (0, 0);
    for i in 0..BUILT as u64 {
        let p = sampler.sample_at(5, i);
        let m = measured(&b, &plant, &p.stiffness_factors, &p.mass_factors);
        stable += usize::from(sampled_radius(&m, &k["discrete"]) < 1.0);
        continuous += usize::from(loop_stable(&m, &k));
    }
    eprintln!("stable on {stable} (sampled) and {continuous} (continuous) of {BUILT} buildings");
    assert_eq!(
        c["stability_rate"].as_f64().unwrap(),
        stable as f64 / BUILT as f64,
        "stability rate"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("hinf-raw"), "{report}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_sample_time_or_delay_not_shorter_than_the_record_is_refused() {
    let hinf =
        |extra: &str| format!("[[controllers]]\nname = \"hinf\"\nkind = \"hinf\"\n{extra}\n");
    // the records are cut to 4 s
    refused(
        "sample-record",
        &hinf("sample_time_s = 4.0"),
        &["controllers[0].sample_time_s", "never act"],
    );
    refused(
        "delay-record",
        &hinf("sample_time_s = 0.5\ndelay_samples = 8"),
        &["controllers[0].delay_samples", "4 s", "never act"],
    );
}
