//! The kernels under the CARE at the orders of a tall building's design (moved here from
//! tests/timing.rs, two ignored tests that printed timings): the real Schur form of a
//! Hamiltonian of order 400 and its reordering, faer's eigenvalues of the same matrix, a
//! Lyapunov equation of order 200 and the sign-method CARE of order 200 without refinement;
//! and, printed once, the residual the refinement steps reach by method and balancing (the
//! study of the second ignored test).

#[path = "../tests/common/mod.rs"]
mod common;

use common::*;
use criterion::{criterion_group, criterion_main, Criterion};
use faer::Mat;
use plumb_riccati::{care_with, lyap, schur, CareMethod, CareOptions};
use std::time::Duration;

fn hamiltonian(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) -> Mat<f64> {
    let n = a.nrows();
    Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)],
        (true, false) => -g[(i, j - n)],
        (false, true) => -q[(i - n, j)],
        (false, false) => -a[(j - n, i - n)],
    })
}

fn refine_study(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) {
    for method in [CareMethod::Sign, CareMethod::Schur] {
        for balance in [true, false] {
            for steps in [0usize, 1, 2, 4] {
                let mut o = CareOptions::default().with_method(method);
                o.balance = balance;
                o.refine_steps = steps;
                o.residual_tol = 1.0;
                let s = care_with(a.as_ref(), g.as_ref(), q.as_ref(), &o).unwrap();
                println!(
                    "{method:?} balance={balance} steps<={steps}: taken {} residual {:.2e} ||X|| {:.2e}",
                    s.refine_steps,
                    s.residual,
                    fro(&s.x)
                );
            }
        }
    }
}

fn bench(c: &mut Criterion) {
    let (a, g, q) = random_care(300, 200);
    refine_study(&a, &g, &q);
    let h = hamiltonian(&a, &g, &q);
    let mut group = c.benchmark_group("kernels");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(3));
    group.bench_function("schur_400", |b| {
        b.iter(|| schur::real_schur(h.as_ref()).unwrap())
    });
    let s = schur::real_schur(h.as_ref()).unwrap();
    group.bench_function("reorder_400", |b| {
        b.iter(|| {
            let mut t = s.clone();
            schur::reorder_stable_first(&mut t)
        })
    });
    group.bench_function("faer_eigenvalues_400", |b| {
        b.iter(|| h.eigenvalues().unwrap())
    });
    let shifted = &a - Mat::<f64>::identity(200, 200) * faer::Scale(3.0);
    group.bench_function("lyap_200", |b| {
        b.iter(|| lyap(shifted.as_ref(), q.as_ref()).unwrap())
    });
    let mut o = CareOptions::default();
    o.refine_steps = 0;
    o.residual_tol = 1.0;
    group.bench_function("care_sign_200_no_refine", |b| {
        b.iter(|| care_with(a.as_ref(), g.as_ref(), q.as_ref(), &o).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
