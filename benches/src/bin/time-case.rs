//! Times one plumb benchmark case in this process, for `benches/peers/compare.py`: the peer
//! script calls it right after timing the peers on the same case, so that both sides are
//! measured within the same minute (on a shared machine whose speed drifts between the
//! criterion run and the peer run, only adjacent timings give a fair ratio). The case is rebuilt
//! from its name by the same deterministic generators as the criterion benches and
//! `export-problems`, so the matrices are the identical ones.
//!
//! Usage: `time-case NAME [BUDGET_SECONDS]`, NAME one of `care_random_n<N>`, `care_hinf_n<N>`,
//! `hinfsyn_seed`, `hinfsyn_design_<design>` (the seed study's `hinf`, `hinf-sync`,
//! `robust-hinf`, `robust-hinf-sync`), `hinfsyn_sync<N>` (the synchronised building of N
//! stories, sensors on every third floor), `hinfsyn_stories<N>` (the uniform building of the
//! scaling table),
//! `lsim_seed`, `lsim_seed_backoff`, `expm_n<N>`, `hamiltonian_n<N>` (the eigenvalues of the
//! Hamiltonian of order 2N of the `hamiltonian` bench: `structured` and `qr`). Prints one JSON
//! object:
//! `{"case": NAME, "<variant>": median seconds per call (hinfsyn cases: `hinfsyn`, default
//! options, and `hinfsyn_conditioning_off`), "<variant>_batches": B,
//! "<variant>_per_batch": K, ...}` (the median over B batches of K calls each).
//! Timing as Python's `timeit`: calls are batched to about a tenth of the budget, the median
//! over the batches is reported; a call longer than the budget is timed once.
//! `cargo xtask bench` also uses it for the hinfsyn scaling sizes too slow for criterion.

use std::time::Duration;

use plumb_benches::cases::{expm, seed_closed_loop_backoff, simulate, solve_care};
use plumb_benches::problems::{care_problem, expm_matrix, hamiltonian_problem, CareKind};
use plumb_benches::record::el_centro;
use plumb_benches::seed::{hinf_case_plant, seed_plant, uniform_plant};
use plumb_benches::timing::median_time;
use plumb_riccati::{hamiltonian, schur, CareMethod};
use plumb_synthesis::{hinfsyn, Conditioning, HinfOptions};
use serde_json::{json, Map, Value};

fn size(name: &str, prefix: &str) -> Option<usize> {
    name.strip_prefix(prefix)?.parse().ok()
}

fn run(name: &str, budget: Duration) -> Result<Value, String> {
    let mut out = Map::new();
    out.insert("case".into(), json!(name));
    let kinds = [
        ("care_random_n", CareKind::Stabilisable),
        ("care_hinf_n", CareKind::HinfIndefinite),
    ];
    if let Some((kind, n)) = kinds
        .iter()
        .find_map(|(p, k)| size(name, p).map(|n| (*k, n)))
    {
        let p = care_problem(kind, n);
        for (tag, m) in [("schur", CareMethod::Schur), ("sign", CareMethod::Sign)] {
            solve_care(&p, m).map_err(|e| format!("{name} {tag}: {e}"))?;
            let t = median_time(budget, || {
                std::hint::black_box(solve_care(&p, m).ok());
            });
            t.record(&mut out, tag);
        }
    } else if let Some(n) = size(name, "expm_n") {
        let a = expm_matrix(n, 5.0);
        let t = median_time(budget, || {
            std::hint::black_box(expm(&a).ok());
        });
        t.record(&mut out, "expm");
    } else if let Some(n) = size(name, "hamiltonian_n") {
        let (a, g, q, h) = hamiltonian_problem(n);
        let t = median_time(budget, || {
            std::hint::black_box(hamiltonian::eigvals(a.as_ref(), g.as_ref(), q.as_ref()).ok());
        });
        t.record(&mut out, "structured");
        let t = median_time(budget, || {
            std::hint::black_box(schur::eigvals(h.as_ref()).ok());
        });
        t.record(&mut out, "qr");
    } else if let Some(pl) = hinf_case_plant(name)? {
        // the default options, then the conditioning step off (SB10AD has none: the
        // like-for-like time)
        let off = HinfOptions::default().with_conditioning(Conditioning::Off);
        for (tag, opts) in [
            ("hinfsyn", HinfOptions::default()),
            ("hinfsyn_conditioning_off", off),
        ] {
            let t = median_time(budget, || {
                std::hint::black_box(hinfsyn(&pl.p, pl.nmeas, pl.ncon, &opts).ok());
            });
            t.record(&mut out, tag);
        }
    } else if let Some(n) = size(name, "hinfsyn_stories") {
        let pl = uniform_plant(n)?;
        let opts = HinfOptions::default();
        let t = median_time(budget, || {
            std::hint::black_box(hinfsyn(&pl.p, pl.nmeas, pl.ncon, &opts).ok());
        });
        t.record(&mut out, "hinfsyn");
    } else if name == "lsim_seed" || name == "lsim_seed_backoff" {
        let backoff = if name == "lsim_seed" { 1.0 } else { 1.2 };
        let cl = seed_closed_loop_backoff(&seed_plant()?, backoff)?;
        let rec = el_centro()?;
        simulate(&cl, &rec)?;
        let t = median_time(budget, || {
            std::hint::black_box(simulate(&cl, &rec).ok());
        });
        t.record(&mut out, "lsim_foh");
    } else {
        return Err(format!("unknown case {name:?}"));
    }
    Ok(Value::Object(out))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(name) = args.first() else {
        eprintln!("usage: time-case NAME [BUDGET_SECONDS]");
        std::process::exit(2);
    };
    let budget = args
        .get(1)
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|b| b.is_finite() && *b > 0.0)
        .unwrap_or(1.0);
    match run(name, Duration::from_secs_f64(budget)) {
        Ok(v) => println!("{v}"),
        Err(e) => {
            eprintln!("time-case: {e}");
            std::process::exit(1);
        }
    }
}
