//! The gamma search of plumb's `hinfsyn` on one case, level by level: for the default options
//! and with the conditioning step off, the number of levels of the iteration and of the
//! conditioning step, each level tried (gamma, verdict), gamma_opt, the returned level, the
//! achieved closed-loop norm and the wall time of one call. For profiling the search (what a
//! level costs is found with `perf` / callgrind on this binary).
//!
//! Usage: `hinf-levels NAME [REPEATS] [--probe] [--options default|conditioning_off]`, NAME as for `time-case` (`hinfsyn_seed`,
//! `hinfsyn_design_<design>`, `hinfsyn_sync<N>`); the time is the minimum over REPEATS calls
//! (default 1). Prints one JSON object per options variant; with `--probe`, one more per
//! level of the default search, that level's verdict and margin at a fixed gamma.

use std::time::Instant;

use plumb_benches::seed::hinf_case_plant;
use plumb_synthesis::{hinfsyn, Conditioning, HinfOptions, SynthesisError};
use serde_json::json;

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().ok_or("usage: hinf-levels NAME [REPEATS]")?;
    let repeats: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1).max(1);
    let pl = hinf_case_plant(name)?.ok_or_else(|| format!("unknown hinfsyn case {name:?}"))?;
    let off = HinfOptions::default().with_conditioning(Conditioning::Off);
    let only = args
        .iter()
        .position(|a| a == "--options")
        .and_then(|i| args.get(i + 1));
    for (tag, opts) in [
        ("default", HinfOptions::default()),
        ("conditioning_off", off),
    ] {
        if only.is_some_and(|o| o != tag) {
            continue;
        }
        let mut best = f64::INFINITY;
        let mut sol = None;
        for _ in 0..repeats {
            let t0 = Instant::now();
            let s = hinfsyn(&pl.p, pl.nmeas, pl.ncon, &opts).map_err(|e| e.to_string())?;
            best = best.min(t0.elapsed().as_secs_f64());
            sol = Some(s);
        }
        let s = sol.ok_or("no run")?;
        let d = &s.diagnostics;
        let v = json!({
            "case": name, "options": tag, "states": pl.p.nstates(), "seconds": best,
            "levels": d.iterations, "conditioning_levels": s.conditioning.levels.len(),
            "gamma_opt": s.gamma_opt, "gamma": s.gamma, "achieved_norm": s.achieved_norm,
            "achieved_upper_bound": s.achieved.upper_bound, "achieved_rel_gap": s.achieved.rel_gap,
            "achieved_gap_limit": s.achieved.gap_limit.map(|g| g.to_string()),
            "achieved_peak_frequency": s.achieved.peak_frequency,
            "achieved_iterations": s.achieved.iterations,
            "bracket": [d.bracket.0, d.bracket.1], "d11_bound": d.d11_bound,
            "frequency_bound": d.frequency_bound,
            "history": d.history.iter().map(|(g, f)| json!([g, f])).collect::<Vec<_>>(),
            "conditioning": s.conditioning.levels.iter().map(|l| format!("{l:?}")).collect::<Vec<_>>(),
        });
        println!("{v}");
        if args.iter().any(|a| a == "--probe") && tag == "default" {
            probe(&pl, &d.history)?;
        }
    }
    Ok(())
}

/// Each level of the history again, at that fixed level, with its verdict and margin.
fn probe(pl: &plumb_benches::seed::Plant, history: &[(f64, bool)]) -> Result<(), String> {
    for &(g, _) in history {
        let opts = HinfOptions::fixed(g);
        let v = match hinfsyn(&pl.p, pl.nmeas, pl.ncon, &opts) {
            Ok(s) => json!({"gamma": g, "verdict": "feasible", "rho_over_gamma2":
                s.diagnostics.last_feasible.and_then(|d| d.rho_xy_over_gamma2)}),
            Err(SynthesisError::Infeasible { diagnostics: d, .. }) => json!({"gamma": g,
                "verdict": d.failure_text(), "rho_over_gamma2": d.rho_xy_over_gamma2}),
            Err(e) => json!({"gamma": g, "verdict": e.to_string()}),
        };
        println!("{v}");
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("hinf-levels: {e}");
        std::process::exit(1);
    }
}
