//! CARE: Schur method vs sign-function method on random stabilisable problems
//! (A uniform(-1,1)/sqrt(n), G = B B', Q = C'C with n/3 inputs and outputs).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::Mat;
use plumb_riccati::{care_with, CareMethod, CareOptions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn problem(n: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let mut r = ChaCha8Rng::seed_from_u64(n as u64);
    let sc = 1.0 / (n as f64).sqrt();
    let m = (n / 3).max(1);
    let mut rand = |rows, cols| Mat::from_fn(rows, cols, |_, _| r.random_range(-1.0..1.0) * sc);
    let a = rand(n, n);
    let b = rand(n, m);
    let c = rand(m, n);
    let g = &b * b.transpose();
    let q = c.transpose() * &c;
    (a, g, q)
}

fn bench(c: &mut Criterion) {
    let sizes: Vec<usize> = std::env::var("RICCATI_BENCH_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![10, 50, 100, 200, 400]);
    let mut group = c.benchmark_group("care");
    group.sample_size(10);
    group.warm_up_time(std::time::Duration::from_millis(500));
    group.measurement_time(std::time::Duration::from_secs(3));
    for &n in &sizes {
        let (a, g, q) = problem(n);
        for method in [CareMethod::Schur, CareMethod::Sign] {
            let opts = CareOptions::default().with_method(method);
            group.bench_with_input(BenchmarkId::new(format!("{method:?}"), n), &n, |bch, _| {
                bch.iter(|| care_with(a.as_ref(), g.as_ref(), q.as_ref(), &opts).unwrap())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
