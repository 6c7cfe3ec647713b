//! The runner end to end: the paper preset (short window) runs, summary.json has every
//! field other tools rely on (configs/README.md) with finite values, the uncontrolled
//! peaks agree with an independent Newmark integration of M q'' + C q' + K q = -M 1 a_g,
//! and every controlled run and design agrees with the output files closed and simulated
//! again by tests/reference (nalgebra).

#![allow(clippy::needless_range_loop)]

mod common;
mod reference;
use common::{paper_text, quiet, tmp_dir, without_mu, workspace};

use std::path::PathBuf;

use xtask::config;

fn paper_path() -> PathBuf {
    workspace().join("configs/paper.toml")
}

fn all_finite(v: &serde_json::Value, at: &str) {
    match v {
        serde_json::Value::Number(n) => {
            assert!(n.as_f64().is_some_and(f64::is_finite), "{at} is not finite")
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                all_finite(x, &format!("{at}[{i}]"));
            }
        }
        serde_json::Value::Object(o) => {
            for (k, x) in o {
                all_finite(x, &format!("{at}.{k}"));
            }
        }
        _ => {}
    }
}

fn array_len(v: &serde_json::Value, key: &str) -> usize {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("`{key}` is not an array"))
        .len()
}

#[test]
fn paper_preset_runs_and_summary_has_every_field() {
    let exp = config::parse(&paper_path(), &paper_text(10.0)).expect("paper.toml validates");
    let out = tmp_dir("paper");
    let done = xtask::run_experiment(&exp, &out, &quiet(&out)).expect("paper preset runs");
    assert_eq!(done.out_dir, out);
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let s: serde_json::Value = serde_json::from_str(&text).unwrap();
    all_finite(&s, "summary");
    assert_eq!(s["experiment"], "paper");
    let w = s["structure"]["natural_frequencies_rad_s"]
        .as_array()
        .unwrap();
    let expected = [6.3347, 17.7475, 28.2295, 36.4262, 42.5594];
    assert_eq!(w.len(), 5);
    for (a, b) in w.iter().zip(expected) {
        let a = a.as_f64().unwrap();
        assert!(
            (a - b).abs() / b < 1e-4,
            "frequency {a} vs the seed building's {b}"
        );
    }
    let names: Vec<&str> = s["controllers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "uncontrolled",
            "lqg",
            "hinf",
            "hinf-sync",
            "robust-hinf",
            "robust-hinf-sync",
            "mu-sync"
        ]
    );
    for c in s["controllers"].as_array().unwrap() {
        for f in [
            "name",
            "kind",
            "gamma",
            "gamma_opt",
            "achieved_hinf_norm",
            "closed_loop_stable",
            "controller_file",
            "plant_file",
        ] {
            assert!(c.get(f).is_some(), "controller field `{f}` missing");
        }
        let name = c["name"].as_str().unwrap();
        if c["kind"] == "hinf" {
            // gamma is the level the controller was built for; its closed-loop norm is
            // checked against it by the reference in `designs_match_the_reference`
            let g = c["gamma"].as_f64().unwrap();
            let go = c["gamma_opt"].as_f64().unwrap();
            assert!(
                go > 0.0 && g >= go * (1.0 - 1e-9),
                "{name}: gamma {g} < gamma_opt {go}"
            );
            assert_eq!(c["closed_loop_stable"], true, "{name} unstable");
        }
        // robust stability against mu-sync's box: the mu and robust designs, null elsewhere
        let analysed = c["kind"] == "mu" || c["robust"] == true;
        for f in ["mu_peak", "stability_radius"] {
            assert_eq!(c[f].is_f64(), analysed, "{name}: `{f}` is {}", c[f]);
        }
        if c["kind"] == "mu" {
            assert!(c["mu_peak"].as_f64().unwrap() < 1.0, "{name}: mu >= 1");
            assert_eq!(c["mu"]["box_stable"], 500, "{name}: unstable in its box");
            assert!(c["gamma"].is_null());
        }
        if c["kind"] == "none" {
            assert!(c["gamma"].is_null() && c["controller_file"].is_null());
        } else {
            for key in ["controller_file", "plant_file"] {
                let f = c[key].as_str().unwrap();
                let sys: serde_json::Value =
                    serde_json::from_str(&std::fs::read_to_string(out.join(f)).unwrap()).unwrap();
                for m in [
                    "a",
                    "b",
                    "c",
                    "d",
                    "input_names",
                    "output_names",
                    "input_units",
                ] {
                    assert!(sys.get(m).is_some(), "{f}: `{m}` missing");
                }
            }
        }
    }
    let runs = s["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 7 + 6);
    for r in runs {
        for f in [
            "peak_displacement_m",
            "peak_drift_m",
            "peak_abs_acceleration_mps2",
            "peak_force_N",
            "rms_displacement_m",
            "drift_check",
        ] {
            assert_eq!(array_len(r, f), 5, "run field `{f}`");
        }
        assert!(r["controller"].is_string() && r["excitation"].is_string());
    }
    for f in [
        "report.md",
        "fig06_displacement_floor5.svg",
        "fig13_force_story5.svg",
        "histories/uncontrolled__elcentro.csv",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    // The synchronised H-infinity controller reduces the roof displacement (fig. 6).
    let peak = |c: &str, q: &str| -> f64 {
        runs.iter()
            .find(|r| r["controller"] == c && r["excitation"] == "elcentro")
            .unwrap()[q][4]
            .as_f64()
            .unwrap()
    };
    assert!(peak("hinf-sync", "peak_displacement_m") < peak("uncontrolled", "peak_displacement_m"));
    designs_match_the_reference(&s, &out);
    controlled_runs_match_a_separate_simulation(&s, &out, &paper_text(10.0), 10.0);
    let _ = std::fs::remove_dir_all(&out);
}

/// The loop w -> z of every exported controller around its exported plant, closed and
/// swept by the synthesis tests' reference (nalgebra): stable as summary.json says, its
/// norm `achieved_hinf_norm`, and within the level `gamma` of an H-infinity design.
fn designs_match_the_reference(s: &serde_json::Value, out: &std::path::Path) {
    for c in s["controllers"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let (Some(kf), Some(pf)) = (c["controller_file"].as_str(), c["plant_file"].as_str()) else {
            continue;
        };
        let p = reference::read_system(&out.join(pf));
        let k = reference::read_system(&out.join(kf));
        let (nmeas, ncon) = (p.nmeas, p.ncon);
        let (p, k) = (p.state_space(), k.state_space());
        let (stable, peak) = reference::oracle::closed_loop_check(&p, &k, nmeas, ncon);
        assert_eq!(
            c["closed_loop_stable"].as_bool(),
            Some(stable),
            "{name}: stability"
        );
        let achieved = c["achieved_hinf_norm"].as_f64().unwrap();
        let rel = achieved / peak.norm - 1.0;
        println!(
            "{name}: achieved_hinf_norm {achieved:.12}, swept by the reference {:.12} at {:.4} rad/s ({rel:+.1e})",
            peak.norm, peak.frequency
        );
        // the sweep is a lower bound and plumb's norm is within its stated 1e-9 of the peak
        // (seen 1.6e-12 on mu-sync, 7.5e-14 on the others)
        assert!(
            rel.abs() < 1e-9,
            "{name}: {achieved} vs swept {}",
            peak.norm
        );
        if let Some(g) = c["gamma"].as_f64() {
            assert!(
                peak.norm <= g * (1.0 + 1e-6),
                "{name}: swept norm {} above its level {g}",
                peak.norm
            );
        }
    }
}

/// Every controlled run, simulated again from the output files alone (tests/reference:
/// the exported controller closed around the exported plant, the record read here, f(t) =
/// amplitude sin(omega t) from the TOML text, exact first-order hold by nalgebra's matrix
/// exponential): its peak displacements, drifts, absolute accelerations and forces equal
/// summary.json's.
fn controlled_runs_match_a_separate_simulation(
    s: &serde_json::Value,
    out: &std::path::Path,
    toml_text: &str,
    seconds: f64,
) {
    let cfg: toml::Value = toml::from_str(toml_text).unwrap();
    let unmodelled = &cfg["unmodelled"];
    let bf: Vec<f64> = unmodelled["bf"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_float().or(v.as_integer().map(|i| i as f64)).unwrap())
        .collect();
    let (amp, omega) = (
        unmodelled["amplitude"].as_float().unwrap(),
        unmodelled["omega_rad_s"].as_float().unwrap(),
    );
    let unit_n = cfg["actuators"]["unit_n"].as_float().unwrap();
    let with_f: Vec<String> = cfg["excitations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e.get("unmodelled").and_then(|v| v.as_bool()) == Some(true))
        .map(|e| e["name"].as_str().unwrap().to_owned())
        .collect();
    // the record: PEER AT2, in g, at its own step
    let rec = std::fs::read_to_string(workspace().join("records/RSN6_IMPVALL_ELC180.AT2")).unwrap();
    let mut lines = rec.lines().skip(3);
    let header = lines.next().unwrap();
    let dt: f64 = header
        .split("DT=")
        .nth(1)
        .unwrap()
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let samples = (seconds / dt).round() as usize + 1;
    let ag: Vec<f64> = lines
        .flat_map(|l| {
            l.split_whitespace()
                .map(|x| x.parse::<f64>().unwrap() * 9.80665)
                .collect::<Vec<_>>()
        })
        .take(samples)
        .collect();
    assert_eq!(ag.len(), samples);
    let nfloors = 5;
    let controllers = s["controllers"].as_array().unwrap();
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for r in s["runs"].as_array().unwrap() {
        let cname = r["controller"].as_str().unwrap();
        let c = controllers.iter().find(|c| c["name"] == cname).unwrap();
        let (Some(kf), Some(pf)) = (c["controller_file"].as_str(), c["plant_file"].as_str()) else {
            continue;
        };
        let ex = r["excitation"].as_str().unwrap();
        let p = reference::read_system(&out.join(pf));
        let k = reference::read_system(&out.join(kf));
        assert_eq!(p.input_names[0], "ground_acceleration");
        let sys = reference::run_loop(&p, &k, &bf, nfloors);
        let nin = sys.1.ncols();
        let f_row = p
            .input_names
            .iter()
            .position(|n| n == "f_unmodelled")
            .unwrap_or(nin - 1);
        let acts = with_f.iter().any(|e| e == ex);
        let inputs = nalgebra::DMatrix::from_fn(nin, samples, |i, j| {
            if i == 0 {
                ag[j]
            } else if i == f_row && acts {
                amp * (omega * j as f64 * dt).sin()
            } else {
                0.0
            }
        });
        let peaks = reference::simulate(&sys, &inputs, dt, nfloors, unit_n);
        for (field, mine) in [
            ("peak_displacement_m", &peaks.displacement),
            ("peak_drift_m", &peaks.drift),
            ("peak_abs_acceleration_mps2", &peaks.abs_acceleration),
            ("peak_force_N", &peaks.force),
        ] {
            let theirs: Vec<f64> = r[field]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let scale = theirs.iter().copied().fold(0.0, f64::max);
            let rel = mine
                .iter()
                .zip(&theirs)
                .map(|(a, b)| (a - b).abs() / scale)
                .fold(0.0, f64::max);
            worst = worst.max(rel);
            // two exact recursions differ by rounding (seen 2.5e-10 on mu-sync's 46
            // controller states, 3e-12 on the others), 40x that
            assert!(
                rel < 1e-8,
                "{cname} under {ex}: {field} {mine:?} by the reference, {theirs:?} in summary.json ({rel:.1e})"
            );
        }
        checked += 1;
    }
    println!("{checked} controlled runs against the reference simulation: largest relative difference {worst:.1e}");
    assert_eq!(
        checked,
        s["runs"].as_array().unwrap().len() - 2,
        "every controlled run"
    );
}

// ---- independent reference: Newmark average acceleration on the full MDOF system ----

fn solve(a: &[Vec<f64>], b: &[f64]) -> Vec<f64> {
    let n = b.len();
    let mut m: Vec<Vec<f64>> = a.to_vec();
    let mut x = b.to_vec();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| m[i][k].abs().total_cmp(&m[j][k].abs()))
            .unwrap();
        m.swap(k, p);
        x.swap(k, p);
        for i in k + 1..n {
            let f = m[i][k] / m[k][k];
            for j in k..n {
                m[i][j] -= f * m[k][j];
            }
            x[i] -= f * x[k];
        }
    }
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| m[k][j] * x[j]).sum();
        x[k] = (x[k] - s) / m[k][k];
    }
    x
}

fn matvec(a: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
    a.iter()
        .map(|r| r.iter().zip(x).map(|(p, q)| p * q).sum())
        .collect()
}

/// Peaks of displacement, drift and absolute acceleration per floor, sampled every `dt`,
/// Newmark (gamma = 1/2, beta = 1/4) with `sub` sub-steps per sample and the ground
/// acceleration linear between samples (Chopra, Dynamics of Structures, sec. 5.4 / 15.3).
fn newmark_peaks(
    m: &[f64],
    k: &[Vec<f64>],
    c: &[Vec<f64>],
    ag: &[f64],
    dt: f64,
    sub: usize,
) -> [Vec<f64>; 3] {
    let n = m.len();
    let h = dt / sub as f64;
    let (g, b) = (0.5, 0.25);
    let khat: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    k[i][j] + g / (b * h) * c[i][j] + if i == j { m[i] / (b * h * h) } else { 0.0 }
                })
                .collect()
        })
        .collect();
    let mut q = vec![0.0; n];
    let mut v = vec![0.0; n];
    let accel = |q: &[f64], v: &[f64], a_g: f64| -> Vec<f64> {
        let kq = matvec(k, q);
        let cv = matvec(c, v);
        (0..n)
            .map(|i| (-m[i] * a_g - kq[i] - cv[i]) / m[i])
            .collect()
    };
    let mut a = accel(&q, &v, ag[0]);
    let mut peaks = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let record = |q: &[f64], a: &[f64], a_g: f64, peaks: &mut [Vec<f64>; 3]| {
        for i in 0..n {
            let drift = q[i] - if i > 0 { q[i - 1] } else { 0.0 };
            peaks[0][i] = f64::max(peaks[0][i], q[i].abs());
            peaks[1][i] = f64::max(peaks[1][i], drift.abs());
            peaks[2][i] = f64::max(peaks[2][i], (a[i] + a_g).abs());
        }
    };
    record(&q, &a, ag[0], &mut peaks);
    for s in 0..ag.len() - 1 {
        for r in 1..=sub {
            let a_g = ag[s] + (ag[s + 1] - ag[s]) * r as f64 / sub as f64;
            // p_hat = p + M (q/(b h^2) + v/(b h) + (1/(2b) - 1) a) + C (g q/(b h) + (g/b - 1) v + h (g/(2b) - 1) a)
            let mq: Vec<f64> = (0..n)
                .map(|i| m[i] * (q[i] / (b * h * h) + v[i] / (b * h) + (0.5 / b - 1.0) * a[i]))
                .collect();
            let cterm: Vec<f64> = (0..n)
                .map(|i| {
                    g * q[i] / (b * h) + (g / b - 1.0) * v[i] + h * (g / (2.0 * b) - 1.0) * a[i]
                })
                .collect();
            let cq = matvec(c, &cterm);
            let phat: Vec<f64> = (0..n).map(|i| -m[i] * a_g + mq[i] + cq[i]).collect();
            let qn = solve(&khat, &phat);
            let vn: Vec<f64> = (0..n)
                .map(|i| {
                    g / (b * h) * (qn[i] - q[i])
                        + (1.0 - g / b) * v[i]
                        + h * (1.0 - g / (2.0 * b)) * a[i]
                })
                .collect();
            q = qn;
            v = vn;
            a = accel(&q, &v, a_g);
        }
        record(&q, &a, ag[s + 1], &mut peaks);
    }
    peaks
}

#[test]
fn uncontrolled_peaks_match_an_independent_newmark_integration() {
    let text = without_mu(&paper_text(10.0));
    let exp = config::parse(&paper_path(), &text).unwrap();
    let out = tmp_dir("newmark");
    let done = xtask::run_experiment(&exp, &out, &quiet(&out)).unwrap();
    let run = done
        .summary
        .runs
        .iter()
        .find(|r| r.controller == "uncontrolled" && r.excitation == "elcentro")
        .unwrap();
    // The reference reads the record itself and builds K and C from the config's numbers.
    let s = &exp.structure;
    let n = s.masses_kg.len();
    let kk = &s.stiffnesses_n_per_m;
    let k: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    if i == j {
                        kk[i] + if i + 1 < n { kk[i + 1] } else { 0.0 }
                    } else if j == i + 1 {
                        -kk[j]
                    } else if i == j + 1 {
                        -kk[i]
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let c: Vec<Vec<f64>> = match &s.damping {
        plumb_structure::Damping::Matrix(c) => (0..n)
            .map(|i| (0..n).map(|j| c[(i, j)]).collect())
            .collect(),
        other => panic!("paper.toml damping is {other:?}"),
    };
    let rec = std::fs::read_to_string(workspace().join("records/RSN6_IMPVALL_ELC180.AT2")).unwrap();
    let mut lines = rec.lines().skip(3);
    let header = lines.next().unwrap();
    assert!(header.contains("DT="));
    let ag: Vec<f64> = lines
        .flat_map(|l| {
            l.split_whitespace()
                .map(|x| x.parse::<f64>().unwrap() * 9.80665)
                .collect::<Vec<_>>()
        })
        .take(1001)
        .collect();
    let [pd, pr, pa] = newmark_peaks(&s.masses_kg, &k, &c, &ag, 0.01, 40);
    let close = |what: &str, ours: &[f64], reference: &[f64]| {
        let scale = reference.iter().copied().fold(0.0, f64::max);
        let worst = ours
            .iter()
            .zip(reference)
            .map(|(a, b)| (a - b).abs() / scale)
            .fold(0.0, f64::max);
        eprintln!("{what}: largest relative difference to Newmark {worst:.2e}");
        for (i, (a, b)) in ours.iter().zip(reference).enumerate() {
            let rel = (a - b).abs() / scale;
            assert!(
                rel < 1e-3,
                "{what} floor {}: runner {a:.6e}, Newmark {b:.6e}, rel {rel:.2e}",
                i + 1
            );
        }
    };
    close("peak displacement", &run.peak_displacement_m, &pd);
    close("peak drift", &run.peak_drift_m, &pr);
    close(
        "peak absolute acceleration",
        &run.peak_abs_acceleration_mps2,
        &pa,
    );
    let _ = std::fs::remove_dir_all(&out);
}
