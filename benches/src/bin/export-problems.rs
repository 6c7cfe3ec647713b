//! Writes the benchmark problems and plumb's solutions to `<out>/*.json` for
//! `benches/peers/compare.py`: the identical matrices the criterion benches time.
//!
//! Usage: `export-problems [OUT_DIR]` (default `target/bench/problems`).

use std::path::PathBuf;

use plumb_benches::cases::{expm, seed_closed_loop_backoff, simulate, solve_care, synthesise};
use plumb_benches::json::mat_json;
use plumb_benches::problems::{care_problem, expm_matrix, CareKind, CARE_SIZES, EXPM_SIZES};
use plumb_benches::record::el_centro;
use plumb_benches::seed::seed_plant;
use plumb_lti::StateSpace;
use plumb_riccati::CareMethod;
use serde_json::{json, Value};

fn ss_json(s: &StateSpace) -> Value {
    json!({"a": mat_json(&s.a), "b": mat_json(&s.b), "c": mat_json(&s.c), "d": mat_json(&s.d)})
}

fn write(dir: &std::path::Path, name: &str, v: &Value) -> Result<(), String> {
    let path = dir.join(format!("{name}.json"));
    let text = serde_json::to_string(v).map_err(|e| e.to_string())?;
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    eprintln!("export-problems: wrote {}", path.display());
    Ok(())
}

fn run() -> Result<(), String> {
    // export-problems [DIR] [--only SUBSTRING]
    let args: Vec<String> = std::env::args().skip(1).collect();
    let only = args
        .iter()
        .position(|a| a == "--only")
        .map(|i| args.get(i + 1).cloned().ok_or("--only needs a value"))
        .transpose()?;
    let out = args
        .iter()
        .take_while(|a| *a != "--only")
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/bench/problems"));
    let wanted = |name: &str| only.as_deref().is_none_or(|o| name.contains(o));
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;

    for kind in [CareKind::Stabilisable, CareKind::HinfIndefinite] {
        for &n in &CARE_SIZES {
            let p = care_problem(kind, n);
            if !wanted(&p.name()) {
                continue;
            }
            let mut plumb = serde_json::Map::new();
            for (tag, m) in [("schur", CareMethod::Schur), ("sign", CareMethod::Sign)] {
                let v = match solve_care(&p, m) {
                    Ok(c) => {
                        json!({"x": mat_json(&c.x), "residual": c.residual, "refine_steps": c.refine_steps})
                    }
                    Err(e) => json!({"x": null, "error": e.to_string()}),
                };
                plumb.insert(tag.into(), v);
            }
            let v = json!({
                "kind": kind.tag(), "name": p.name(), "n": n, "gamma": p.gamma,
                "a": mat_json(&p.a), "b": mat_json(&p.b), "r": p.r, "g": mat_json(&p.g), "q": mat_json(&p.q),
                "plumb": plumb,
            });
            write(&out, &p.name(), &v)?;
        }
    }

    if !(wanted("hinfsyn_seed") || wanted("lsim_seed") || wanted("lsim_seed_backoff")) {
        return export_expm(&out, &wanted);
    }
    let pl = seed_plant()?;
    let plant = json!({"a": mat_json(&pl.p.a), "b": mat_json(&pl.p.b), "c": mat_json(&pl.p.c),
                       "d": mat_json(&pl.p.d), "nmeas": pl.nmeas, "ncon": pl.ncon});
    let sol = synthesise(&pl);
    let plumb = match &sol {
        Ok(s) => {
            json!({"gamma": s.gamma, "gamma_opt": s.gamma_opt, "achieved_norm": s.achieved_norm,
                        "closed_loop_stable": s.closed_loop_stable, "controller": ss_json(&s.controller)})
        }
        Err(e) => json!({"error": e}),
    };
    if wanted("hinfsyn_seed") {
        write(
            &out,
            "hinfsyn_seed",
            &json!({"kind": "hinfsyn", "name": "hinfsyn_seed", "plant": plant, "plumb": plumb}),
        )?;
    }

    // The seed closed loop at gamma_opt (the benchmark), and with the controller rebuilt at
    // 1.2 gamma_opt (the back-off of configs/robustness.toml): the optimal controller has a
    // pole near -3.7e6 rad/s and a badly scaled realisation, which makes the discretisation
    // ill-conditioned; the back-off case shows the agreement on a well-conditioned loop.
    let cases = [
        ("lsim_seed", "lsim_foh/seed_el_centro", 1.0),
        ("lsim_seed_backoff", "lsim_foh/seed_backoff_el_centro", 1.2),
    ];
    for (name, bench_id, backoff) in cases {
        if !wanted(name) {
            continue;
        }
        if backoff == 1.0 && sol.is_err() {
            eprintln!("export-problems: no seed controller, so no {name} case");
            continue;
        }
        let rec = el_centro()?;
        let cl = seed_closed_loop_backoff(&pl, backoff)?;
        let h = simulate(&cl, &rec)?;
        // y[k][i]: sample k, output i (row per time step, as scipy returns it).
        let y: Vec<Vec<f64>> = (0..h.t.len())
            .map(|k| h.signals.iter().map(|sig| sig[k]).collect())
            .collect();
        write(
            &out,
            name,
            &json!({"kind": "lsim", "name": name, "bench_id": bench_id, "system": ss_json(&cl),
               "dt": rec.dt, "u": rec.accel_mps2, "plumb": {"y": y}}),
        )?;
    }

    export_expm(&out, &wanted)
}

fn export_expm(out: &std::path::Path, wanted: &dyn Fn(&str) -> bool) -> Result<(), String> {
    for &n in &EXPM_SIZES {
        if !wanted(&format!("expm_n{n}")) {
            continue;
        }
        let a = expm_matrix(n, 5.0);
        let e = expm(&a).ok().map(|e| mat_json(&e));
        write(
            out,
            &format!("expm_n{n}"),
            &json!({"kind": "expm", "name": format!("expm_n{n}"), "a": mat_json(&a), "plumb": {"expm": e}}),
        )?;
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("export-problems: {e}");
        std::process::exit(1);
    }
}
