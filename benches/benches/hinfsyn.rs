//! `hinfsyn` with gamma iteration (default options) on the seed preset's synchronised plant.

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use plumb_benches::cases::synthesise;
use plumb_benches::seed::seed_plant;

mod common;

fn bench_hinfsyn(c: &mut Criterion) {
    let pl = match seed_plant() {
        Ok(p) => p,
        Err(e) => return eprintln!("hinfsyn/seed: no seed plant ({e}); not timed"),
    };
    if let Err(e) = synthesise(&pl) {
        return eprintln!("hinfsyn/seed: synthesis failed ({e}); not timed");
    }
    let mut group = c.benchmark_group("hinfsyn");
    group.sampling_mode(SamplingMode::Flat);
    group.bench_function("seed", |b| b.iter(|| synthesise(&pl).map(|s| s.gamma)));
    group.finish();
}

criterion_group! { name = benches; config = common::config(); targets = bench_hinfsyn }
criterion_main!(benches);
