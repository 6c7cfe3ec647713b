//! Closed-loop H-infinity norm, computed by plumb (lower LFT + Bruinsma-Steinbuch), of a
//! controller exported by the peer script (e.g. SB10AD's) on the exported seed plant.
//!
//! Usage: `hinf-check PLANT_JSON CONTROLLER_JSON [CLOSED_LOOP_JSON]` with the plant file of
//! `export-problems` (`hinfsyn_seed.json`) and a controller `{a, b, c, d}` (row-major nested
//! arrays); with a third path, plumb's closed loop `{a, b, c, d}` is written there (for
//! `benches/peers/mp_sweep.py --closed-loop`, which evaluates plumb's own realisation).

use plumb_benches::json::mat_from_json;
use plumb_lti::StateSpace;
use serde_json::Value;

fn load(path: &str) -> Result<Value, String> {
    let t = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    serde_json::from_str(&t).map_err(|e| format!("{path}: {e}"))
}

fn ss(v: &Value, what: &str) -> Result<StateSpace, String> {
    let m =
        |k: &str| mat_from_json(&v[k]).ok_or_else(|| format!("{what}: field {k} is not a matrix"));
    StateSpace::new(m("a")?, m("b")?, m("c")?, m("d")?).map_err(|e| format!("{what}: {e}"))
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 3 && args.len() != 4 {
        return Err("usage: hinf-check PLANT_JSON CONTROLLER_JSON [CLOSED_LOOP_JSON]".into());
    }
    let pv = load(&args[1])?;
    let plant = &pv["plant"];
    let p = ss(plant, "plant")?;
    let nmeas = plant["nmeas"].as_u64().ok_or("plant: no nmeas")? as usize;
    let ncon = plant["ncon"].as_u64().ok_or("plant: no ncon")? as usize;
    let k = ss(&load(&args[2])?, "controller")?;
    let cl = p.lft_lower(&k, nmeas, ncon).map_err(|e| e.to_string())?;
    if let Some(path) = args.get(3) {
        let rows = |m: &faer::Mat<f64>| -> Vec<Vec<f64>> {
            (0..m.nrows())
                .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
                .collect()
        };
        let v = serde_json::json!({"a": rows(&cl.a), "b": rows(&cl.b), "c": rows(&cl.c), "d": rows(&cl.d)});
        std::fs::write(path, v.to_string()).map_err(|e| format!("{path}: {e}"))?;
    }
    let stable = cl.is_stable().map_err(|e| e.to_string())?;
    let norm = if stable {
        let h = cl.hinf_norm().map_err(|e| e.to_string())?;
        Some((h.norm, h.peak_frequency, h.upper_bound))
    } else {
        None
    };
    let out = serde_json::json!({"closed_loop_stable": stable,
        "hinf_norm": norm.map(|n| n.0), "peak_frequency_rad_s": norm.map(|n| n.1),
        "hinf_upper_bound": norm.map(|n| n.2)});
    println!("{out}");
    // PLUMB_LEVEL=<gamma>: the structured level test at gamma and the level Hamiltonian's
    // eigenvalues nearest the imaginary axis (for a crossing the test may have missed)
    if let Some(level) = std::env::var("PLUMB_LEVEL")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
    {
        let verdict = cl.hinf_level_test(level).map_err(|e| e.to_string())?;
        let e = plumb_lti::LevelHamiltonian::new(&cl, level)
            .and_then(|h| h.eigenvalues())
            .map_err(|e| e.to_string())?;
        let mut near: Vec<(f64, f64, f64)> = e
            .half
            .iter()
            .filter(|l| l.norm() > 0.0)
            .map(|l| (l.re.abs() / l.norm(), l.re, l.im))
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        near.truncate(8);
        let v = serde_json::json!({"level": level, "verdict": format!("{verdict:?}"),
            "h_norm1": e.norm, "nearest_axis": near});
        println!("{v}");
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("hinf-check: {e}");
        std::process::exit(1);
    }
}
