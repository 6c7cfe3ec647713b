//! The matrix exponential (plumb-lti, Al-Mohy & Higham 2009 scaling and squaring) of random
//! matrices of 1-norm 5.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use plumb_benches::cases::expm;
use plumb_benches::problems::{expm_matrix, EXPM_SIZES};

mod common;

fn bench_expm(c: &mut Criterion) {
    let mut group = c.benchmark_group("expm");
    for n in EXPM_SIZES {
        let a = expm_matrix(n, 5.0);
        group.bench_with_input(BenchmarkId::from_parameter(n), &a, |b, a| {
            b.iter(|| expm(a).map(|e| e[(0, 0)]))
        });
    }
    group.finish();
}

criterion_group! { name = benches; config = common::config(); targets = bench_expm }
criterion_main!(benches);
