//! The seed's mu computations (stiffness +-20 %, mass +-10 %, 10 real parameters):
//! robust stability analysis of the synchronised H-infinity loop, mu over frequency of the
//! robust-performance structure, and the whole D-K iteration.
//!
//! `cargo bench -p plumb-robust --bench mu`

use criterion::{criterion_group, criterion_main, Criterion};
use plumb_robust::{
    mu_frequency_with, musyn_with, robstab_with, Block, BlockStructure, MuOptions, MusynOptions,
};
use plumb_synthesis::{hinfsyn, HinfOptions};

#[path = "../tests/common/mod.rs"]
mod common;

fn bench(c: &mut Criterion) {
    let (_, _, up) = common::seed_uncertain(0.2, 0.1);
    let k = hinfsyn(
        &up.nominal().unwrap(),
        3,
        5,
        &HinfOptions::default().with_backoff(1.1),
    )
    .unwrap()
    .controller;
    let cl = up.closed_loop(&k).unwrap();
    let m = up.uncertainty_loop(&k).unwrap();
    let rs_structure = BlockStructure::real(10).unwrap();
    let rp_structure = rs_structure
        .with(Block::Full { rows: 4, cols: 10 })
        .unwrap();
    let opts = MuOptions::default();
    let rs = robstab_with(&m, &rs_structure, &opts).unwrap();
    let rp = mu_frequency_with(&cl, &rp_structure, &opts).unwrap();
    eprintln!(
        "seed hinf-sync loop: robstab {} frequencies (mu peak {:.4}); robust performance {} frequencies (mu peak {:.4})",
        rs.analysis.grid_size(),
        rs.mu_peak(),
        rp.grid_size(),
        rp.peak_upper
    );
    c.bench_function("robstab seed hinf-sync (10 real parameters)", |b| {
        b.iter(|| robstab_with(&m, &rs_structure, &opts).unwrap())
    });
    c.bench_function("mu_frequency seed hinf-sync robust performance", |b| {
        b.iter(|| mu_frequency_with(&cl, &rp_structure, &opts).unwrap())
    });
    let dk = MusynOptions::default();
    c.bench_function("musyn seed (stiffness 20 %, mass 10 %)", |b| {
        b.iter(|| musyn_with(&up.plant, &rs_structure, 3, 5, &dk).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
