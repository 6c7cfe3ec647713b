//! hinfsyn with gamma iteration to 1e-6 on the seed preset (hinf-sync).

use criterion::{criterion_group, criterion_main, Criterion};
use plumb_synthesis::{hinfsyn, HinfOptions};

#[path = "../tests/common/seed.rs"]
mod seed;

fn bench(c: &mut Criterion) {
    let p = seed::seed_plant(1.0, false);
    let opts = HinfOptions::default();
    c.bench_function("hinfsyn seed hinf-sync (rel_tol 1e-6)", |b| {
        b.iter(|| hinfsyn(&p, 3, 5, &opts).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
