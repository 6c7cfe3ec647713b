//! FOH simulation of the seed closed loop (plant + plumb's hinfsyn controller, ground
//! acceleration -> z) over the El Centro record (5372 samples at 0.01 s), discretisation
//! included: with the controller at gamma_opt (the benchmark of the peer comparison) and
//! rebuilt at 1.2 gamma_opt (a well-conditioned loop, same sizes).

use criterion::{criterion_group, criterion_main, Criterion};
use plumb_benches::cases::{seed_closed_loop_backoff, simulate};
use plumb_benches::record::el_centro;
use plumb_benches::seed::seed_plant;

mod common;

fn bench_lsim(c: &mut Criterion) {
    let mut group = c.benchmark_group("lsim_foh");
    for (id, backoff) in [("seed_el_centro", 1.0), ("seed_backoff_el_centro", 1.2)] {
        let setup = || -> Result<_, String> {
            let cl = seed_closed_loop_backoff(&seed_plant()?, backoff)?;
            let rec = el_centro()?;
            simulate(&cl, &rec)?;
            Ok((cl, rec))
        };
        let (cl, rec) = match setup() {
            Ok(v) => v,
            Err(e) => {
                eprintln!("lsim_foh/{id}: setup failed ({e}); not timed");
                continue;
            }
        };
        group.bench_function(id, |b| b.iter(|| simulate(&cl, &rec).map(|h| h.t.len())));
    }
    group.finish();
}

criterion_group! { name = benches; config = common::config(); targets = bench_lsim }
criterion_main!(benches);
