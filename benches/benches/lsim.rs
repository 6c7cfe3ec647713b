//! FOH simulation of the seed closed loop (plant + plumb's hinfsyn controller, ground
//! acceleration -> z) over the El Centro record (5372 samples at 0.01 s), discretisation included.

use criterion::{criterion_group, criterion_main, Criterion};
use plumb_benches::cases::{seed_closed_loop, simulate, synthesise};
use plumb_benches::record::el_centro;
use plumb_benches::seed::seed_plant;

mod common;

fn bench_lsim(c: &mut Criterion) {
    let setup = || -> Result<_, String> {
        let pl = seed_plant()?;
        let k = synthesise(&pl)?.controller;
        let cl = seed_closed_loop(&pl, &k)?;
        let rec = el_centro()?;
        simulate(&cl, &rec)?;
        Ok((cl, rec))
    };
    let (cl, rec) = match setup() {
        Ok(v) => v,
        Err(e) => return eprintln!("lsim_foh/seed_el_centro: setup failed ({e}); not timed"),
    };
    let mut group = c.benchmark_group("lsim_foh");
    group.bench_function("seed_el_centro", |b| {
        b.iter(|| simulate(&cl, &rec).map(|h| h.t.len()))
    });
    group.finish();
}

criterion_group! { name = benches; config = common::config(); targets = bench_lsim }
criterion_main!(benches);
