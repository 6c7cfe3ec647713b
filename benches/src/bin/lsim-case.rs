//! The modal and batched `lsim` cases for `benches/peers/lsim_peers.py`.
//!
//! - `lsim-case export DIR`: writes `DIR/lsim_modal_<system>.json` for the systems `seed` (the
//!   seed closed loop at gamma_opt, 20 states) and `building50` (50 stories, 100 states, 50
//!   outputs): the system, the El Centro record, plumb's FOH matrices (for the
//!   extended-precision reference recursion) and plumb's outputs by the dense, the modal and
//!   the Auto path, with their reports.
//! - `lsim-case time NAME [BUDGET_SECONDS]`: times plumb on a case right after the peers (same
//!   minute); NAME is `lsim_modal_<system>` (one `lsim_with` call by each method, and a run of
//!   a reused modal plan) or `lsim_batch_building50` (1,000 noise runs through one plan on all
//!   cores, by the modal and the dense path, timed once each). Prints one JSON object of
//!   median seconds (see `plumb_benches::timing`).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use plumb_benches::json::mat_json;
use plumb_benches::lsim_cases::{
    batch, method_tag, noise_runs, plan, simulate_with, system, THROUGHPUT_RUNS,
};
use plumb_benches::record::el_centro;
use plumb_benches::timing::median_time;
use plumb_sim::{Divergence, Kernel, LsimMethod};
use serde_json::{json, Map, Value};

const SYSTEMS: [&str; 2] = ["seed", "building50"];

fn export(dir: &PathBuf) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let rec = el_centro()?;
    for name in SYSTEMS {
        let sys = system(name)?;
        let foh = sys.c2d_foh(rec.dt).map_err(|e| e.to_string())?;
        let mut plumb = Map::new();
        for method in [LsimMethod::Dense, LsimMethod::Modal, LsimMethod::Auto] {
            let h = simulate_with(&sys, &rec, method)?;
            // y[k][i]: sample k, output i (as scipy returns it)
            let y: Vec<Vec<f64>> = (0..h.t.len())
                .map(|k| h.signals.iter().map(|s| s[k]).collect())
                .collect();
            let report = format!("{:?}", h.report);
            let path = h.report.map(|r| format!("{:?}", r.path));
            plumb.insert(
                method_tag(method).into(),
                json!({"y": y, "path": path, "report": report}),
            );
        }
        let v = json!({
            "kind": "lsim_modal", "name": format!("lsim_modal_{name}"), "system_name": name,
            "system": {"a": mat_json(&sys.a), "b": mat_json(&sys.b), "c": mat_json(&sys.c),
                       "d": mat_json(&sys.d)},
            "foh": {"phi": mat_json(&foh.phi), "gamma0": mat_json(&foh.gamma0),
                    "gamma1": mat_json(&foh.gamma1)},
            "dt": rec.dt, "u": rec.accel_mps2, "plumb": plumb,
        });
        let path = dir.join(format!("lsim_modal_{name}.json"));
        let text = serde_json::to_string(&v).map_err(|e| e.to_string())?;
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
        eprintln!("lsim-case: wrote {}", path.display());
    }
    Ok(())
}

fn time(name: &str, budget: Duration) -> Result<Value, String> {
    let mut out = Map::new();
    out.insert("case".into(), json!(name));
    let rec = el_centro()?;
    if let Some(sys_name) = name.strip_prefix("lsim_modal_") {
        let sys = system(sys_name)?;
        for method in [LsimMethod::Dense, LsimMethod::Modal, LsimMethod::Auto] {
            simulate_with(&sys, &rec, method)?;
            let t = median_time(budget, || {
                std::hint::black_box(simulate_with(&sys, &rec, method).ok());
            });
            t.record(&mut out, method_tag(method));
        }
        let p = plan(&sys, rec.dt, LsimMethod::Modal)?;
        let u = [&rec.accel_mps2[..]];
        let t = median_time(budget, || {
            std::hint::black_box(p.run(&u, None, Divergence::default(), Kernel::Loops).ok());
        });
        t.record(&mut out, "modal_run");
    } else if name == "lsim_batch_building50" {
        let sys = system("building50")?;
        let runs = noise_runs(THROUGHPUT_RUNS, rec.accel_mps2.len(), 1);
        for method in [LsimMethod::Modal, LsimMethod::Dense] {
            let t0 = Instant::now();
            let p = plan(&sys, rec.dt, method)?;
            let b = batch(&p, &runs, 0)?;
            let s = t0.elapsed().as_secs_f64();
            let tag = method_tag(method);
            out.insert(format!("{tag}_batch"), json!(s));
            out.insert(format!("{tag}_runs_per_s"), json!(runs.len() as f64 / s));
            out.insert(format!("{tag}_path"), json!(format!("{:?}", b.report.path)));
            out.insert(format!("{tag}_dense_runs"), json!(b.dense_runs.len()));
        }
        out.insert("runs".into(), json!(runs.len()));
        out.insert(
            "threads".into(),
            json!(std::thread::available_parallelism().map_or(1, |t| t.get())),
        );
    } else {
        return Err(format!("unknown case {name:?}"));
    }
    Ok(Value::Object(out))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("export") => export(
            &args
                .get(1)
                .map_or_else(|| PathBuf::from("target/bench/problems"), PathBuf::from),
        )
        .map(|_| None),
        Some("time") if args.len() >= 2 => {
            let budget = args
                .get(2)
                .and_then(|s| s.parse::<f64>().ok())
                .filter(|b| b.is_finite() && *b > 0.0)
                .unwrap_or(1.0);
            time(&args[1], Duration::from_secs_f64(budget)).map(Some)
        }
        _ => {
            eprintln!("usage: lsim-case export DIR | lsim-case time NAME [BUDGET_SECONDS]");
            std::process::exit(2);
        }
    };
    match result {
        Ok(Some(v)) => println!("{v}"),
        Ok(None) => {}
        Err(e) => {
            eprintln!("lsim-case: {e}");
            std::process::exit(1);
        }
    }
}
