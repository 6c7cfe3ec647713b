//! Modal and batched FOH `lsim` (El Centro, 5372 samples):
//! - `lsim_modal`: one `lsim_with` call by each method (discretisation and decomposition
//!   included) on the seed closed loop at gamma_opt (20 states) and the 50-story building (100
//!   states, 50 outputs), and a run of a reused modal plan;
//! - `lsim_growth_dense`, `lsim_growth_modal`: one call against the number of stories (10 to
//!   400 states), and `lsim_growth_modal_run`: a run of a reused modal plan;
//! - `lsim_batch`: 100 white-noise runs of the 50-story building through one plan on all
//!   cores (the 1,000-run throughput is timed by `lsim-case`).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use plumb_benches::lsim_cases::{
    batch, building, method_tag, noise_runs, plan, simulate_with, system, BENCH_BATCH_RUNS,
    GROWTH_STORIES,
};
use plumb_benches::problems::sizes;
use plumb_benches::record::el_centro;
use plumb_sim::{Divergence, Kernel, LsimMethod};

mod common;

fn bench_lsim_modal(c: &mut Criterion) {
    let Ok(rec) = el_centro() else {
        eprintln!("lsim_modal: no El Centro record; not timed");
        return;
    };
    let u = [&rec.accel_mps2[..]];
    let mut g = c.benchmark_group("lsim_modal");
    for name in ["seed", "building50"] {
        let Ok(sys) = system(name) else {
            eprintln!("lsim_modal/{name}: set-up failed; not timed");
            continue;
        };
        for method in [LsimMethod::Dense, LsimMethod::Modal, LsimMethod::Auto] {
            g.bench_function(format!("{name}/{}", method_tag(method)), |b| {
                b.iter(|| simulate_with(&sys, &rec, method).map(|h| h.t.len()))
            });
        }
        if let Ok(p) = plan(&sys, rec.dt, LsimMethod::Modal) {
            g.bench_function(format!("{name}/modal_run"), |b| {
                b.iter(|| {
                    p.run(&u, None, Divergence::default(), Kernel::Loops)
                        .map(|h| h.t.len())
                })
            });
        }
    }
    g.finish();

    let stories = sizes(&GROWTH_STORIES, 25);
    for (group, method, reuse) in [
        ("lsim_growth_dense", LsimMethod::Dense, false),
        ("lsim_growth_modal", LsimMethod::Modal, false),
        ("lsim_growth_modal_run", LsimMethod::Modal, true),
    ] {
        let mut g = c.benchmark_group(group);
        for &n in &stories {
            let Ok(sys) = building(n) else { continue };
            if reuse {
                let Ok(p) = plan(&sys, rec.dt, method) else {
                    continue;
                };
                g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
                    b.iter(|| {
                        p.run(&u, None, Divergence::default(), Kernel::Loops)
                            .map(|h| h.t.len())
                    })
                });
            } else {
                g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
                    b.iter(|| simulate_with(&sys, &rec, method).map(|h| h.t.len()))
                });
            }
        }
        g.finish();
    }

    let Ok(sys) = building(50) else { return };
    let runs = noise_runs(BENCH_BATCH_RUNS, rec.accel_mps2.len(), 1);
    let mut g = c.benchmark_group("lsim_batch");
    g.sample_size(10);
    for method in [LsimMethod::Modal, LsimMethod::Dense] {
        let Ok(p) = plan(&sys, rec.dt, method) else {
            continue;
        };
        g.bench_function(
            format!("building50_{BENCH_BATCH_RUNS}runs/{}", method_tag(method)),
            |b| b.iter(|| batch(&p, &runs, 0).map(|r| r.len())),
        );
    }
    g.finish();
}

criterion_group! { name = benches; config = common::config(); targets = bench_lsim_modal }
criterion_main!(benches);
