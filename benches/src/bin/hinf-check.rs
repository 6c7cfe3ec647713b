//! Closed-loop H-infinity norm, computed by plumb (lower LFT + Bruinsma-Steinbuch), of a
//! controller exported by the peer script (e.g. SB10AD's) on the exported seed plant.
//!
//! Usage: `hinf-check PLANT_JSON CONTROLLER_JSON` with the plant file of `export-problems`
//! (`hinfsyn_seed.json`) and a controller `{a, b, c, d}` (row-major nested arrays).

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
    if args.len() != 3 {
        return Err("usage: hinf-check PLANT_JSON CONTROLLER_JSON".into());
    }
    let pv = load(&args[1])?;
    let plant = &pv["plant"];
    let p = ss(plant, "plant")?;
    let nmeas = plant["nmeas"].as_u64().ok_or("plant: no nmeas")? as usize;
    let ncon = plant["ncon"].as_u64().ok_or("plant: no ncon")? as usize;
    let k = ss(&load(&args[2])?, "controller")?;
    let cl = p.lft_lower(&k, nmeas, ncon).map_err(|e| e.to_string())?;
    let stable = cl.is_stable().map_err(|e| e.to_string())?;
    let norm = if stable {
        let h = cl.hinf_norm().map_err(|e| e.to_string())?;
        Some((h.norm, h.peak_frequency))
    } else {
        None
    };
    let out = serde_json::json!({"closed_loop_stable": stable,
        "hinf_norm": norm.map(|n| n.0), "peak_frequency_rad_s": norm.map(|n| n.1)});
    println!("{out}");
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("hinf-check: {e}");
        std::process::exit(1);
    }
}
