//! A study survives what fails in it: a run that diverges (the issue's case: LQG on the
//! yielding 8-story building) or fails to integrate, and a design that fails, are recorded
//! (summary.json `runs[].status`, `time`, `state`, `message`; `controllers[].status`;
//! `failures`; the top of report.md and of the terminal summary) while every other result is
//! written; the exit status says "completed with failed runs" (3), not "nothing written"
//! (1); shards and their merge carry the status.

mod common;
use common::{quiet, replace_once, run_of as run, tmp_dir, workspace};

use std::path::{Path, PathBuf};

use xtask::config;
use xtask::shard::{self, ShardSpec};
use xtask::summary::RunStatus;

/// The 8-story steel frame of the issue (floor masses 4.5e5 kg, roof 3.5e5 kg, story stiffness
/// 6.0e8 falling linearly to 3.0e8 N/m, heights 5 m then 4 m, 2 % Rayleigh damping in modes 1
/// and 2, actuators of 1.5 MN in stories 1-4, acceleration sensors on floors 2, 4, 6, 8), its
/// LQG design with the seed's weights (given, not left to defaults), El Centro at 0.4 g for
/// 6 s on the linear building and on a yielding one (yield drift 1 cm, 10 % post-yield).
fn eight_story() -> String {
    r#"name = "eight"
description = "the 8-story frame of issue 26, LQG on the yielding building"

[structure]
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
# the actuators and the LQG design of the issue as first tried: linear, not made robust
saturate = false

[sensors]
kind = "absolute_acceleration"
floors = [2, 4, 6, 8]

[regulated]
displacement_weight = 100.0
effort_weight = 1.0

[yielding]
yield_drift_m = 0.01
post_yield_ratio = 0.1
free_vibration_s = 2.0
residual_window_s = 1.0

[controller_fragility]
buildings = 0

[[controllers]]
name = "uncontrolled"
kind = "none"

[[controllers]]
name = "lqg"
kind = "lqg"
robustness = "off"

[[excitations]]
name = "elcentro"
kind = "record"
file = "records/RSN6_IMPVALL_ELC180.AT2"
window_s = [0.0, 6.0]
pga_g = 0.4

[[excitations]]
name = "elcentro-yielding"
kind = "record"
file = "records/RSN6_IMPVALL_ELC180.AT2"
window_s = [0.0, 6.0]
pga_g = 0.4
building = "yielding"

[[figures]]
file = "drift1"
kind = "time_history"
quantity = "drift"
floor = 1
runs = [{ controller = "uncontrolled", excitation = "elcentro-yielding" }, { controller = "lqg", excitation = "elcentro-yielding" }]
"#
    .to_owned()
}

fn write_config(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// `plumb experiment` as a user runs it (the binary), from `dir`.
fn plumb(dir: &Path, args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_plumb"))
        .args(args)
        .current_dir(dir)
        .env_remove("CARGO")
        .output()
        .unwrap()
}

#[test]
fn a_diverging_run_is_recorded_and_every_other_result_written() {
    let dir = tmp_dir("diverged");
    write_config(&dir, "eight.toml", &eight_story());
    let out = plumb(&dir, &["experiment", "eight.toml", "--out", "results"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // completed with failed runs: results written, exit status 3 (not 1, nothing written)
    assert_eq!(out.status.code(), Some(3), "{stdout}\n{stderr}");
    let res = dir.join("results");
    let s = summary(&res);
    let lqg = run(&s, "lqg", "elcentro-yielding");
    assert_eq!(lqg["status"], "diverged", "{lqg}");
    let t = lqg["time"].as_f64().unwrap();
    assert!(t > 0.0 && t < 6.0, "{t}");
    assert!(
        lqg["state"].as_str().unwrap().starts_with("controller"),
        "{lqg}"
    );
    assert!(lqg["state_value"].as_f64().unwrap().abs() > 1e6, "{lqg}");
    assert!(lqg["message"].as_str().unwrap().contains("diverged"));
    for k in ["peak_drift_m", "peak_force_N", "drift_check", "benchmark"] {
        assert!(lqg[k].is_null(), "{k}: {}", lqg[k]);
    }
    // every other run finished, with its results
    for (c, e) in [
        ("uncontrolled", "elcentro"),
        ("lqg", "elcentro"),
        ("uncontrolled", "elcentro-yielding"),
    ] {
        let r = run(&s, c, e);
        assert_eq!(r["status"], "ok", "{c}@{e}");
        assert!(r["time"].is_null() && r["message"].is_null());
        assert_eq!(r["peak_drift_m"].as_array().unwrap().len(), 8);
        assert!(res.join(format!("histories/{c}__{e}.csv")).is_file());
    }
    assert!(!res.join("histories/lqg__elcentro-yielding.csv").exists());
    assert_eq!(s["failures"].as_array().unwrap().len(), 1);
    assert_eq!(s["failures"][0]["name"], "lqg@elcentro-yielding");
    // the figure draws the run that finished
    assert!(res.join("drift1.svg").is_file());
    // the verdict stands first: in report.md before anything else, on the terminal on top
    let report = std::fs::read_to_string(res.join("report.md")).unwrap();
    let first = report.find("## ").unwrap();
    assert!(
        report[first..].starts_with("## Failed runs and designs"),
        "{}",
        &report[..first + 40]
    );
    assert!(
        report.contains("`lqg@elcentro-yielding` | **diverged**"),
        "{report}"
    );
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines[1].contains("COMPLETED WITH FAILURES"), "{stdout}");
    assert!(
        lines[2].contains("DIVERGED run `lqg@elcentro-yielding`"),
        "{stdout}"
    );
    // the linear building's LQG run is the reduction the report still gives
    assert!(report.contains("### Excitation `elcentro`"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn exit_status_one_is_nothing_written() {
    let dir = tmp_dir("exit1");
    write_config(
        &dir,
        "bad.toml",
        &eight_story().replace("floors = [2, 4, 6, 8]", "floors = [2, 4, 6, 9]"),
    );
    let out = plumb(&dir, &["experiment", "bad.toml", "--out", "results"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!dir.join("results").exists());
    let help = plumb(&dir, &["--help"]);
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(
        text.contains("Exit status") && text.contains("3 every experiment written"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_design_is_recorded_and_its_runs_not_run() {
    let text = replace_once(
        &common::without_mu(&common::paper_text(3.0)),
        "name = \"hinf\"\nkind = \"hinf\"\n",
        "name = \"hinf\"\nkind = \"hinf\"\ngamma = 1e-3\n",
    );
    // the designs' fragility check is not what this test is about
    let text = if text.contains("[controller_fragility]") {
        text
    } else {
        format!("{text}\n[controller_fragility]\nbuildings = 0\n")
    };
    let text = format!(
        "{text}\n[monte_carlo]\nsamples = 2\nstiffness = 0.1\nexcitation = \"elcentro\"\ncontrollers = [\"hinf\", \"hinf-sync\"]\n"
    );
    let exp = config::parse(&workspace().join("configs/gamma-fails.toml"), &text).unwrap();
    let out = tmp_dir("design");
    let done = xtask::run_experiment(&exp, &out, &quiet(&out)).unwrap();
    let s = &done.summary;
    let hinf = s.controllers.iter().find(|c| c.name == "hinf").unwrap();
    assert_eq!(hinf.status, RunStatus::Failed);
    let why = hinf.message.as_deref().unwrap();
    // the message of the old error: the table and the optimum the iteration finds
    assert!(why.contains("fixed gamma = 0.001 is infeasible"), "{why}");
    assert!(
        why.contains("[[controllers]] name = \"hinf\"") && why.contains("gamma_opt ="),
        "{why}"
    );
    assert!(hinf.gamma.is_none() && hinf.controller_file.is_none());
    assert!(!out.join("controllers/hinf.json").exists());
    for r in s.runs.iter().filter(|r| r.controller == "hinf") {
        assert_eq!(r.status, RunStatus::Failed);
        assert!(r
            .message
            .as_deref()
            .unwrap()
            .starts_with("not run: the design of controller `hinf` failed"));
        assert!(r.peak_drift_m.is_empty());
    }
    // the others designed and ran
    for c in ["lqg", "hinf-sync", "robust-hinf-sync"] {
        let k = s.controllers.iter().find(|x| x.name == c).unwrap();
        assert_eq!(k.status, RunStatus::Ok, "{c}");
        assert!(
            s.runs
                .iter()
                .filter(|r| r.controller == c)
                .all(|r| r.is_ok()),
            "{c}"
        );
        assert!(out.join(format!("controllers/{c}.json")).is_file());
    }
    // the Monte Carlo of the failed design has no stable samples and says why
    let mc = s.monte_carlo.as_ref().unwrap();
    let m = mc
        .controllers
        .iter()
        .find(|c| c.controller == "hinf")
        .unwrap();
    assert_eq!((m.stable, m.failed), (0, 2));
    let m = mc
        .controllers
        .iter()
        .find(|c| c.controller == "hinf-sync")
        .unwrap();
    assert_eq!((m.stable, m.failed), (2, 0));
    assert!(s
        .failures
        .iter()
        .any(|f| f.kind == "design" && f.name == "hinf"));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("| design | `hinf` | **failed**"),
        "{report}"
    );
    assert!(
        done.screen_summary.contains("FAILED design `hinf`"),
        "{}",
        done.screen_summary
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn shards_and_their_merge_carry_the_status() {
    let dir = tmp_dir("shards");
    let cfg = write_config(&dir, "eight.toml", &eight_story());
    let (exp, _) = shard::load(&cfg).unwrap();
    let whole = dir.join("whole");
    xtask::run_experiment(&exp, &whole, &quiet(&whole)).unwrap();
    let shards = dir.join("shards");
    let mut failed = 0;
    for k in 1..=2 {
        failed += shard::run_shard(&cfg, ShardSpec { k, n: 2 }, &shards, &quiet(&shards))
            .unwrap()
            .failed;
    }
    assert_eq!(failed, 1);
    let merged = dir.join("merged");
    let done = shard::merge(
        std::slice::from_ref(&shards),
        Some(&merged),
        &quiet(&merged),
    )
    .unwrap();
    assert_eq!(done.summary.failures.len(), 1);
    let a = std::fs::read(whole.join("summary.json")).unwrap();
    let b = std::fs::read(merged.join("summary.json")).unwrap();
    assert!(a == b, "merged summary.json differs from the unsharded one");
    assert_eq!(
        run(&summary(&merged), "lqg", "elcentro-yielding")["status"],
        "diverged"
    );
    // the binary: a shard exits 0 once written (its file carries the status), the merge 3
    let out = plumb(&dir, &["merge", "shards", "--out", "merged2"]);
    assert_eq!(out.status.code(), Some(3));
    let _ = std::fs::remove_dir_all(&dir);
}
