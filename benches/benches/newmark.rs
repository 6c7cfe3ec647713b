//! The ASCE 20-story benchmark frame's elastic 100-s run (291 DOFs, 10,001 steps): plumb's
//! Newmark average acceleration (the benchmark's integrator) and its exact integration, each one
//! call from the matrices to the floor responses (modal analysis included). The numpy peer is
//! `peers/newmark_peer.py`, which times `newmark-case` in the same minute.

use criterion::{criterion_group, criterion_main, Criterion};
use plumb_benches::newmark_case::{case, run};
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
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
