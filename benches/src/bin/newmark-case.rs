//! The benchmark frame's elastic run for `benches/peers/newmark_peer.py`.
//!
//! - `newmark-case export FILE`: writes the model (M, C, K as row-major nested arrays, r, the
//!   floor map), the ground acceleration at 0.01 s and plumb's outputs (floor displacements and
//!   absolute accelerations, by Newmark's average acceleration and by the exact integration).
//! - `newmark-case time [BUDGET_SECONDS]`: times one call of each method (model in, outputs
//!   out, the modal analysis included: `newmark`, `exact`), the run of a plan built beforehand
//!   (the stepping and the outputs only: `newmark_run`, `exact_run`) and the plan alone
//!   (`newmark_plan`, `exact_plan`), and of the plan's modal analysis plumb-dense's
//!   `generalized_eigen` alone (`eigen`), and prints the medians as JSON (see
//!   `plumb_benches::timing`).
//! - `newmark-case once WHAT`: one call of `newmark` (one call, plan included), `newmark_plan`,
//!   `newmark_run` (a plan's run, the plan built first) or `eigen`, for
//!   `valgrind --tool=callgrind` (instruction counts, stable under load).

use std::time::Duration;

use faer::Par;
use plumb_benches::json::mat_json;
use plumb_benches::newmark_case::{case, plan, run, run_plan, DT};
use plumb_benches::timing::median_time;
use plumb_dense::generalized_eigen;
use plumb_sim::SecondOrderMethod;
use serde_json::{json, Map, Value};

const USAGE: &str = "usage: newmark-case export FILE | time [BUDGET_SECONDS] | once newmark|newmark_plan|newmark_run|eigen";

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = (|| -> Result<Value, String> {
        let c = case()?;
        match args.first().map(String::as_str) {
            Some("export") => {
                let path = args.get(1).ok_or("usage: newmark-case export FILE")?;
                let nm = run(&c, SecondOrderMethod::AVERAGE_ACCELERATION)?;
                let ex = run(&c, SecondOrderMethod::ExactFoh)?;
                let v = json!({
                    "m": mat_json(&c.m), "c": mat_json(&c.c), "k": mat_json(&c.k), "r": c.r,
                    "floor_map": mat_json(&c.floor_map), "dt": DT, "ground": c.ground,
                    "plumb_newmark": nm.y, "plumb_exact": ex.y,
                });
                std::fs::write(path, v.to_string()).map_err(|e| format!("{path}: {e}"))?;
                Ok(json!({"wrote": path}))
            }
            Some("time") => {
                let budget = args
                    .get(1)
                    .and_then(|s| s.parse::<f64>().ok())
                    .unwrap_or(2.0);
                let budget = Duration::from_secs_f64(budget);
                let mut out = Map::new();
                let t = median_time(budget, || {
                    std::hint::black_box(generalized_eigen(&c.m, &c.k, Par::Seq).ok());
                });
                t.record(&mut out, "eigen");
                for (tag, m) in [
                    ("newmark", SecondOrderMethod::AVERAGE_ACCELERATION),
                    ("exact", SecondOrderMethod::ExactFoh),
                ] {
                    let t = median_time(budget, || {
                        std::hint::black_box(run(&c, m).ok());
                    });
                    t.record(&mut out, tag);
                    let t = median_time(budget, || {
                        std::hint::black_box(plan(&c, m).ok());
                    });
                    t.record(&mut out, &format!("{tag}_plan"));
                    let pl = plan(&c, m)?;
                    let t = median_time(budget, || {
                        std::hint::black_box(run_plan(&c, &pl).ok());
                    });
                    t.record(&mut out, &format!("{tag}_run"));
                }
                Ok(Value::Object(out))
            }
            Some("once") => {
                let m = SecondOrderMethod::AVERAGE_ACCELERATION;
                match args.get(1).map(String::as_str) {
                    Some("newmark") => drop(std::hint::black_box(run(&c, m)?)),
                    Some("newmark_plan") => drop(std::hint::black_box(plan(&c, m)?)),
                    Some("newmark_run") => {
                        let pl = plan(&c, m)?;
                        drop(std::hint::black_box(run_plan(&c, &pl)?))
                    }
                    Some("eigen") => drop(std::hint::black_box(
                        generalized_eigen(&c.m, &c.k, Par::Seq).map_err(|e| e.to_string())?,
                    )),
                    _ => return Err(USAGE.into()),
                }
                Ok(json!({"once": args[1]}))
            }
            _ => Err(USAGE.into()),
        }
    })();
    match result {
        Ok(v) => println!("{v}"),
        Err(e) => {
            eprintln!("newmark-case: {e}");
            std::process::exit(1);
        }
    }
}
