//! Scaling with the number of stories of a uniform shear building (plumb-structure):
//! `care` of the state-feedback Riccati equation (state 2n) and `hinfsyn` with gamma iteration.
//! `cargo xtask bench` fits the log-log growth exponent from these medians.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use plumb_benches::cases::synthesise;
use plumb_benches::problems::{sizes, SCALING_CARE_STORIES, SCALING_HINF_STORIES};
use plumb_benches::seed::{lqr_care, uniform_plant};
use plumb_riccati::care;

mod common;

fn bench_scaling(c: &mut Criterion) {
    let mut group = c.benchmark_group("scaling_care");
    group.sampling_mode(SamplingMode::Flat);
    for n in sizes(&SCALING_CARE_STORIES, 50) {
        let (a, g, q) = match uniform_plant(n) {
            Ok(p) => lqr_care(&p),
            Err(e) => {
                eprintln!("scaling_care/{n}: no plant ({e})");
                continue;
            }
        };
        if let Err(e) = care(a.as_ref(), g.as_ref(), q.as_ref()) {
            eprintln!("scaling_care/{n}: care failed ({e}); not timed");
            continue;
        }
        group.bench_with_input(
            BenchmarkId::from_parameter(n),
            &(a, g, q),
            |b, (a, g, q)| b.iter(|| care(a.as_ref(), g.as_ref(), q.as_ref()).map(|c| c.residual)),
        );
    }
    group.finish();

    let mut group = c.benchmark_group("scaling_hinfsyn");
    group.sampling_mode(SamplingMode::Flat);
    for n in sizes(&SCALING_HINF_STORIES, 20) {
        let pl = match uniform_plant(n) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("scaling_hinfsyn/{n}: no plant ({e})");
                continue;
            }
        };
        if let Err(e) = synthesise(&pl) {
            eprintln!("scaling_hinfsyn/{n}: synthesis failed ({e}); not timed");
            continue;
        }
        group.bench_with_input(BenchmarkId::from_parameter(n), &pl, |b, pl| {
            b.iter(|| synthesise(pl).map(|s| s.gamma))
        });
    }
    group.finish();
}

criterion_group! { name = benches; config = common::config(); targets = bench_scaling }
criterion_main!(benches);
