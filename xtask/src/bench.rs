//! `cargo xtask bench [--quick] [--compare]`: runs the criterion benchmarks of plumb-benches
//! (`benches/`, its own workspace: plumb built as a user's crate builds it, with faer's
//! default features),
//! prints the medians, writes the scaling table and, with `--compare`, exports the identical
//! problems and runs the peer comparison (`benches/peers/compare.py`: SciPy, SLICOT through
//! slycot, python-control).
//!
//! Outputs, under the cargo target directory (`$CARGO_TARGET_DIR` or `<workspace>/target`):
//! - `bench/medians.json` (`{criterion id: median ns}`) and `bench/medians.md`;
//! - `bench/scaling.md`: `care` and `hinfsyn` time against the number of stories, with the
//!   log-log least-squares growth exponent;
//! - with `--compare`: `bench/problems/*.json`, `bench/compare.md`, `bench/compare.json`,
//!   `bench/study.json` (the seed study of `benches/peers/study.toml` end to end against
//!   python-control + slycot); the
//!   ratios there use plumb times measured by the `time-case` binary right after the peers on
//!   each case (the criterion medians stay in `medians.md`); and `bench/lsim_compare.md`,
//!   `bench/lsim_compare.json` from `benches/peers/lsim_peers.py` (modal and batched lsim
//!   against scipy, plumb timed by the `lsim-case` binary).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

use serde_json::Value;

/// The benchmark groups plumb-benches defines.
const GROUPS: [&str; 12] = [
    "care_random",
    "care_hinf",
    "hinfsyn",
    "lsim_foh",
    "expm",
    "scaling_care",
    "scaling_hinfsyn",
    "lsim_modal",
    "lsim_growth_dense",
    "lsim_growth_modal",
    "lsim_growth_modal_run",
    "lsim_batch",
];

/// The growth tables of `scaling.md`: (criterion group, label).
const SCALING_TABLES: [(&str, &str); 5] = [
    ("scaling_care", "care"),
    ("scaling_hinfsyn", "hinfsyn"),
    (
        "lsim_growth_dense",
        "lsim, dense path (one call, El Centro)",
    ),
    (
        "lsim_growth_modal",
        "lsim, modal path (one call, El Centro)",
    ),
    (
        "lsim_growth_modal_run",
        "lsim, modal path (a run of a reused plan)",
    ),
];

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .map(|p| if p.is_absolute() { p } else { root.join(p) })
        .unwrap_or_else(|| root.join("target"))
}

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

/// A cargo command on the benches workspace (`benches/Cargo.toml`), building into `target`
/// (the target directory this run reads its results from).
fn bench_cargo(root: &Path, target: &Path, subcommand: &str) -> Command {
    let mut cmd = Command::new(cargo());
    cmd.current_dir(root)
        .env("CARGO_TARGET_DIR", target)
        .arg(subcommand)
        .arg("--manifest-path")
        .arg(root.join("benches").join("Cargo.toml"));
    cmd
}

fn run_cmd(cmd: &mut Command, what: &str) -> Result<(), String> {
    eprintln!("xtask bench: {what}: {cmd:?}");
    let status = cmd
        .status()
        .map_err(|e| format!("{what}: cannot start: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({status})"))
    }
}

/// Story counts of the `hinfsyn` scaling table beyond criterion's sizes (plumb-benches'
/// `SCALING_HINF_STORIES`): one call takes tens of seconds to minutes there, and criterion's
/// ten samples at least would take most of an hour, so the `time-case` binary times them
/// (the median of three calls within [`SINGLE_CALL_BUDGET_S`], or one call when a call is
/// longer). Full runs only.
const SINGLE_CALL_HINF_STORIES: [usize; 2] = [100, 200];
/// Time budget of each `time-case` call for [`SINGLE_CALL_HINF_STORIES`], in seconds.
const SINGLE_CALL_BUDGET_S: f64 = 60.0;

/// One timing: a criterion median, or a `time-case` timing (`calls` set).
#[derive(Debug, Clone)]
struct Median {
    id: String,
    group: String,
    param: Option<f64>,
    median_ns: f64,
    /// `time-case`'s (batches, calls per batch); None for criterion.
    calls: Option<(usize, usize)>,
}

/// Collects `median.point_estimate` of every `<target>/criterion/**/new/estimates.json`
/// written since `since` (so stale results of an earlier, larger run are not mixed in).
fn read_medians(criterion_dir: &Path, since: SystemTime) -> Vec<Median> {
    let mut out = Vec::new();
    let mut stack = vec![criterion_dir.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n == "new") {
                    if let Some(m) = read_one(&p, since) {
                        out.push(m);
                    }
                } else {
                    stack.push(p);
                }
            }
        }
    }
    // Order by group, then by the function within it (the id without its last, numeric
    // component), then numerically by the size, so 5 comes before 10.
    let function = |m: &Median| {
        m.id.rsplit_once('/')
            .map_or("", |(head, _)| head)
            .to_string()
    };
    out.sort_by(|a, b| {
        (function(a), a.param.unwrap_or(0.0))
            .partial_cmp(&(function(b), b.param.unwrap_or(0.0)))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    out
}

fn read_one(new_dir: &Path, since: SystemTime) -> Option<Median> {
    let est_path = new_dir.join("estimates.json");
    let modified = std::fs::metadata(&est_path)
        .and_then(|m| m.modified())
        .ok()?;
    if modified < since {
        return None;
    }
    let est: Value = serde_json::from_str(&std::fs::read_to_string(&est_path).ok()?).ok()?;
    let bench: Value =
        serde_json::from_str(&std::fs::read_to_string(new_dir.join("benchmark.json")).ok()?)
            .ok()?;
    let id = bench.get("full_id")?.as_str()?.to_string();
    let group = bench.get("group_id")?.as_str()?.to_string();
    if !GROUPS.contains(&group.as_str()) {
        return None;
    }
    let param = bench
        .get("value_str")
        .and_then(Value::as_str)
        .and_then(|s| s.parse().ok());
    let median_ns = est.get("median")?.get("point_estimate")?.as_f64()?;
    Some(Median {
        id,
        group,
        param,
        median_ns,
        calls: None,
    })
}

fn fmt_ns(ns: f64) -> String {
    if ns >= 1e9 {
        format!("{:.3} s", ns * 1e-9)
    } else if ns >= 1e6 {
        format!("{:.3} ms", ns * 1e-6)
    } else if ns >= 1e3 {
        format!("{:.3} us", ns * 1e-3)
    } else {
        format!("{ns:.0} ns")
    }
}

/// Least-squares slope of log t against log n: t ~ n^slope.
fn growth_exponent(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(n, t)| *n > 0.0 && *t > 0.0)
        .map(|(n, t)| (n.ln(), t.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let k = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / k;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / k;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

fn scaling_table(medians: &[Median], command: &str) -> String {
    let mut s = String::from("# Scaling with the number of stories\n\n");
    s.push_str(
        "Uniform shear building (plumb-structure: 2.2e5 kg and 1.06e8 N/m per story, Rayleigh 5 % \
         in modes 1 and min(5, n)), actuators in every story, accelerometers on every other floor \
         and the roof, z = [100 (I + T) q; u]. `care`: the state-feedback Riccati equation \
         A'X + XA - X B2 B2' X + C1'C1 = 0 (state 2n), default method. `hinfsyn`: gamma iteration \
         to relative tolerance 1e-4, default options. Medians of criterion, except where the \
         last column gives the calls timed by benches' `time-case` (sizes too slow for \
         criterion's ten samples). `lsim`: FOH simulation of the uncontrolled building under \
         El Centro (5372 samples), ground acceleration to the story drifts 100 (I + T) q, by the \
         dense and the modal recursion (plumb-benches `lsim_cases`).\n\n",
    );
    for (group, label) in SCALING_TABLES {
        let rows: Vec<&Median> = medians
            .iter()
            .filter(|m| m.group == group && m.param.is_some())
            .collect();
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter_map(|m| m.param.map(|p| (p, m.median_ns)))
            .collect();
        if pts.is_empty() {
            s.push_str(&format!("`{label}`: no results.\n\n"));
            continue;
        }
        s.push_str(&format!(
            "## `{label}`\n\n| stories | states | median | timed by |\n|---|---|---|---|\n"
        ));
        for m in &rows {
            let (n, t) = (m.param.unwrap_or(0.0), m.median_ns);
            let by = match m.calls {
                None => "criterion".to_string(),
                Some((1, 1)) => "time-case, 1 call".to_string(),
                Some((b, 1)) => format!("time-case, median of {b} calls"),
                Some((b, k)) => format!("time-case, median of {b} batches of {k} calls"),
            };
            s.push_str(&format!("| {n} | {} | {} | {by} |\n", 2.0 * n, fmt_ns(t)));
        }
        match growth_exponent(&pts) {
            Some(e) => s.push_str(&format!(
                "\nFitted growth (log-log least squares over all points): time ~ stories^{e:.2}\n"
            )),
            None => s.push_str("\nToo few points to fit a growth exponent.\n"),
        }
        // The tail exponent (largest three sizes) shows the asymptotic cost without the
        // fixed overhead of the small sizes.
        if pts.len() >= 4 {
            if let Some(e) = growth_exponent(&pts[pts.len() - 3..]) {
                s.push_str(&format!(
                    "Largest three sizes only: time ~ stories^{e:.2}\n"
                ));
            }
        }
        s.push('\n');
    }
    s.push_str(&format!("Made by `{command}`.\n"));
    s
}

/// Times `hinfsyn` on the uniform building of `stories` stories with `time-case`.
fn time_large_hinfsyn(timer: &Path, stories: usize) -> Result<Median, String> {
    let case = format!("hinfsyn_stories{stories}");
    eprintln!(
        "xtask bench: {case}: hinfsyn at {stories} stories, timed by time-case \
         (up to three calls; about 20 s each at 100 stories and 2 min at 200 on 2 cores)"
    );
    let out = Command::new(timer)
        .arg(&case)
        .arg(SINGLE_CALL_BUDGET_S.to_string())
        .output()
        .map_err(|e| format!("{}: cannot start: {e}", timer.display()))?;
    if !out.status.success() {
        return Err(format!(
            "time-case {case} failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let v: Value = serde_json::from_str(text.trim())
        .map_err(|e| format!("time-case {case}: output {text:?} is not JSON: {e}"))?;
    let field = |k: &str| {
        v.get(k)
            .and_then(Value::as_f64)
            .ok_or_else(|| format!("time-case {case}: no number {k:?} in {text:?}"))
    };
    let median_s = field("hinfsyn")?;
    let batches = field("hinfsyn_batches")? as usize;
    let per_batch = field("hinfsyn_per_batch")? as usize;
    eprintln!("xtask bench: {case}: {}", fmt_ns(median_s * 1e9));
    Ok(Median {
        id: format!("scaling_hinfsyn/{stories}"),
        group: "scaling_hinfsyn".into(),
        param: Some(stories as f64),
        median_ns: median_s * 1e9,
        calls: Some((batches, per_batch)),
    })
}

/// Runs the benchmarks (and, with `compare`, the peer comparison).
pub fn run(quick: bool, compare: bool) -> Result<(), String> {
    let root = workspace_root();
    let target = target_dir(&root);
    let out = target.join("bench");
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let command = format!(
        "cargo xtask bench{}{}",
        if quick { " --quick" } else { "" },
        if compare { " --compare" } else { "" }
    );

    // Timestamps of criterion files have a coarse resolution on some file systems.
    let since = SystemTime::now() - std::time::Duration::from_secs(2);
    let mut cmd = bench_cargo(&root, &target, "bench");
    cmd.args(["--benches", "--"]).arg("--noplot");
    if quick {
        cmd.args([
            "--warm-up-time",
            "0.1",
            "--measurement-time",
            "0.3",
            "--sample-size",
            "10",
        ]);
        cmd.env("PLUMB_BENCH_QUICK", "1");
    } else {
        cmd.env_remove("PLUMB_BENCH_QUICK");
    }
    run_cmd(&mut cmd, "criterion benchmarks")?;

    let mut medians = read_medians(&target.join("criterion"), since);
    if medians.is_empty() {
        return Err(format!(
            "no criterion results under {}",
            target.join("criterion").display()
        ));
    }
    // time-case times the large hinfsyn sizes (full runs) and plumb's side of the peer
    // comparison (--compare); a plain quick run needs neither
    if !quick || compare {
        let mut cmd = bench_cargo(&root, &target, "build");
        cmd.args(["--profile", "bench", "--bin", "time-case"]);
        run_cmd(&mut cmd, "build time-case")?;
    }
    // the bench profile builds into the release directory
    let timer = target
        .join("release")
        .join(format!("time-case{}", std::env::consts::EXE_SUFFIX));
    if !quick {
        for n in SINGLE_CALL_HINF_STORIES {
            medians.push(time_large_hinfsyn(&timer, n)?);
        }
    }
    let mut table = String::from("| benchmark | median |\n|---|---|\n");
    for m in &medians {
        let by = if m.calls.is_some() {
            " (time-case)"
        } else {
            ""
        };
        table.push_str(&format!("| {} | {}{by} |\n", m.id, fmt_ns(m.median_ns)));
    }
    println!("\n{table}");
    let json: serde_json::Map<String, Value> = medians
        .iter()
        .map(|m| (m.id.clone(), Value::from(m.median_ns)))
        .collect();
    let write = |name: &str, text: String| -> Result<(), String> {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))?;
        eprintln!("xtask bench: wrote {}", p.display());
        Ok(())
    };
    write(
        "medians.json",
        serde_json::to_string_pretty(&Value::Object(json)).map_err(|e| e.to_string())?,
    )?;
    write(
        "medians.md",
        format!(
            "# plumb criterion medians\n\nRows marked (time-case) are timed by benches' \
             time-case binary instead (see scaling.md).\n\n{table}\nMade by `{command}`.\n"
        ),
    )?;
    let scaling = scaling_table(&medians, &command);
    println!("{scaling}");
    write("scaling.md", scaling)?;

    if compare {
        let problems = out.join("problems");
        let mut cmd = bench_cargo(&root, &target, "run");
        cmd.args(["--profile", "bench", "--bin", "export-problems", "--"])
            .arg(&problems);
        run_cmd(&mut cmd, "export problems")?;
        // plumb is timed again on each case right after its peers (same minute), so that the
        // ratios do not depend on how the machine's speed drifts between the two runs.
        let script = root.join("benches/peers/compare.py");
        let mut cmd = Command::new("python3");
        cmd.current_dir(&root)
            .arg(script)
            .arg("--problems")
            .arg(&problems)
            .arg("--plumb-medians")
            .arg(out.join("medians.json"))
            .arg("--out")
            .arg(&out)
            .arg("--plumb-timer")
            .arg(&timer);
        if quick {
            cmd.arg("--quick");
        }
        run_cmd(&mut cmd, "peer comparison (benches/peers/compare.py)")?;
        if let Ok(md) = std::fs::read_to_string(out.join("compare.md")) {
            println!("{md}");
        }
        // the seed study end to end: python-control + slycot + SciPy against this very
        // binary's `experiment benches/peers/study.toml` (the same designs and runs),
        // interleaved, same clock
        let me = std::env::current_exe().map_err(|e| format!("xtask's own path: {e}"))?;
        let mut cmd = Command::new("python3");
        cmd.current_dir(&root)
            .arg(root.join("benches/peers/study.py"))
            .arg("--problems")
            .arg(&problems)
            .arg("--xtask")
            .arg(me)
            .arg("--repo")
            .arg(&root)
            .args(["--config", "benches/peers/study.toml"])
            .arg("--out")
            .arg(out.join("study.json"))
            .args(["--repeats", if quick { "1" } else { "5" }]);
        run_cmd(&mut cmd, "seed study (benches/peers/study.py)")?;
        compare_lsim(&root, &target, &out, &problems, quick)?;
    }
    Ok(())
}

/// The modal and batched lsim comparison: `lsim-case export`, then
/// `benches/peers/lsim_peers.py` (which times plumb with `lsim-case` right after scipy).
fn compare_lsim(
    root: &Path,
    target: &Path,
    out: &Path,
    problems: &Path,
    quick: bool,
) -> Result<(), String> {
    let mut cmd = bench_cargo(root, target, "run");
    cmd.args(["--profile", "bench", "--bin", "lsim-case", "--", "export"])
        .arg(problems);
    run_cmd(&mut cmd, "export lsim problems")?;
    let timer = target
        .join("release")
        .join(format!("lsim-case{}", std::env::consts::EXE_SUFFIX));
    let mut cmd = Command::new("python3");
    cmd.current_dir(root)
        .arg(root.join("benches/peers/lsim_peers.py"))
        .arg("--problems")
        .arg(problems)
        .arg("--out")
        .arg(out)
        .arg("--plumb-timer")
        .arg(&timer);
    if quick {
        cmd.arg("--quick");
    }
    run_cmd(
        &mut cmd,
        "lsim peer comparison (benches/peers/lsim_peers.py)",
    )?;
    if let Ok(md) = std::fs::read_to_string(out.join("lsim_compare.md")) {
        println!("{md}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{growth_exponent, scaling_table, Median};

    /// time-case rows join criterion's in the table and in the fit, each labelled.
    #[test]
    fn scaling_table_labels_and_fits_every_row() {
        let row = |n: f64, calls| Median {
            id: format!("scaling_hinfsyn/{n}"),
            group: "scaling_hinfsyn".into(),
            param: Some(n),
            median_ns: 1e6 * n.powi(2),
            calls,
        };
        let medians = vec![
            row(5.0, None),
            row(50.0, None),
            row(100.0, Some((3, 1))),
            row(200.0, Some((1, 1))),
        ];
        let t = scaling_table(&medians, "cargo xtask bench");
        assert!(t.contains("| 5 | 10 | 25.000 ms | criterion |"), "{t}");
        assert!(
            t.contains("| 100 | 200 | 10.000 s | time-case, median of 3 calls |"),
            "{t}"
        );
        assert!(
            t.contains("| 200 | 400 | 40.000 s | time-case, 1 call |"),
            "{t}"
        );
        assert!(t.contains("time ~ stories^2.00"), "{t}");
        assert!(t.contains("`care`: no results."), "{t}");
    }

    #[test]
    fn exponent_of_a_power_law() {
        let pts: Vec<(f64, f64)> = [5.0, 10.0, 20.0, 50.0]
            .iter()
            .map(|&n: &f64| (n, 3.0 * n.powf(2.7)))
            .collect();
        assert!((growth_exponent(&pts).unwrap() - 2.7).abs() < 1e-12);
        assert!(growth_exponent(&pts[..1]).is_none());
    }
}
