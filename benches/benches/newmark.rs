//! The ASCE 20-story benchmark frame's elastic 100-s run (291 DOFs, 10,001 steps): plumb's
//! Newmark average acceleration (the benchmark's integrator) and its exact integration, each one
//! call from the matrices to the floor responses (modal analysis included), and the run of a
//! modal plan built beforehand. The numpy peer is
//! `peers/newmark_peer.py`, which times `newmark-case` in the same minute.

use criterion::{criterion_group, criterion_main, Criterion};
use plumb_benches::newmark_case::{case, plan, run, run_plan};
use plumb_sim::SecondOrderMethod;

fn bench(c: &mut Criterion) {
    let cs = case().expect("the benchmark case builds");
    let mut g = c.benchmark_group("newmark_benchmark20");
    g.sample_size(20);
    g.bench_function("newmark_291dof_10001steps", |b| {
        b.iter(|| run(&cs, SecondOrderMethod::AVERAGE_ACCELERATION).unwrap())
    });
    g.bench_function("exact_291dof_10001steps", |b| {
        b.iter(|| run(&cs, SecondOrderMethod::ExactFoh).unwrap())
    });
    // a plan's run: the stepping and the outputs, the modal analysis done beforehand
    for (id, m) in [
        (
            "newmark_plan_run_291dof_10001steps",
            SecondOrderMethod::AVERAGE_ACCELERATION,
        ),
        (
            "exact_plan_run_291dof_10001steps",
            SecondOrderMethod::ExactFoh,
        ),
    ] {
        let p = plan(&cs, m).expect("the plan builds");
        g.bench_function(id, |b| b.iter(|| run_plan(&cs, &p).unwrap()));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
