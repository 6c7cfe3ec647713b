//! `care` on random LQR-type and H-infinity-type (indefinite G) problems, n = 10 .. 400, both
//! methods. The problems are `plumb_benches::problems`, identical to the exported ones.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use plumb_benches::cases::solve_care;
use plumb_benches::problems::{care_problem, sizes, CareKind, CARE_SIZES};
use plumb_riccati::CareMethod;

mod common;

fn bench_care(c: &mut Criterion) {
    for kind in [CareKind::Stabilisable, CareKind::HinfIndefinite] {
        let mut group = c.benchmark_group(kind.tag());
        for n in sizes(&CARE_SIZES, 100) {
            if n >= 100 {
                group.sampling_mode(SamplingMode::Flat);
            }
            let p = care_problem(kind, n);
            for (tag, m) in [("schur", CareMethod::Schur), ("sign", CareMethod::Sign)] {
                if let Err(e) = solve_care(&p, m) {
                    eprintln!("{}/{tag}/{n}: care failed ({e}); not timed", kind.tag());
                    continue;
                }
                group.bench_with_input(BenchmarkId::new(tag, n), &p, |b, p| {
                    b.iter(|| solve_care(p, m).map(|c| c.residual))
                });
            }
        }
        group.finish();
    }
}

criterion_group! { name = benches; config = common::config(); targets = bench_care }
criterion_main!(benches);
