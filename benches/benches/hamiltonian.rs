//! The eigenvalues of a Hamiltonian of order 2n (`plumb_benches::problems::hamiltonian_problem`,
//! a level Hamiltonian of a lightly damped system), n = 10 .. 800: the structure-preserving
//! solver (`plumb_riccati::hamiltonian::eigvals`, symplectic URV and periodic QR) against the
//! QR path on the full matrix (`plumb_riccati::schur::eigvals`: plumb's unblocked QR below
//! order 128, faer's blocked QR from there), both with plumb's default parallelism.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use plumb_benches::problems::{hamiltonian_problem, sizes, HAMILTONIAN_SIZES};
use plumb_riccati::{hamiltonian, schur};

mod common;

fn bench_hamiltonian(c: &mut Criterion) {
    let mut group = c.benchmark_group("hamiltonian_eigvals");
    for n in sizes(&HAMILTONIAN_SIZES, 200) {
        if n >= 100 {
            group.sampling_mode(SamplingMode::Flat);
        }
        let (a, g, q, h) = hamiltonian_problem(n);
        group.bench_with_input(BenchmarkId::new("structured", n), &n, |b, _| {
            b.iter(|| {
                hamiltonian::eigvals(a.as_ref(), g.as_ref(), q.as_ref()).map(|e| e.half.len())
            })
        });
        group.bench_with_input(BenchmarkId::new("qr", n), &n, |b, _| {
            b.iter(|| schur::eigvals(h.as_ref()).map(|e| e.len()))
        });
    }
    group.finish();
}

criterion_group! { name = benches; config = common::config(); targets = bench_hamiltonian }
criterion_main!(benches);
