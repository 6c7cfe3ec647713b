//! The work the integrators of the evaluation loop do as the Bouc-Wen yielding of the seed
//! building sharpens (n = 1 to 20; the first 20 s of El Centro, yield drifts half the linear
//! loop's peaks): time per run, and the accepted and rejected steps printed once per case
//! (moved here from a test that asserted a step budget; a step count is a cost, not a
//! result).

#[path = "../tests/common/mod.rs"]
mod common;

use common::*;
use criterion::{criterion_group, criterion_main, Criterion};
use plumb_sim::{BoucWenShape, Device, Disturbance, EvaluationLoop, EvaluationOptions, Integrator};
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let b = seed_building();
    let (p, phys, k) = (plant(&b), physical(&b), controller(2.0, 0.0));
    let (ag, dt, _) = el_centro();
    let ex = Disturbance::ground(dt, ag[..2001].to_vec());
    let peaks = drift_peaks(&linear_run(&p, &phys, &k, &ex));
    let dy: Vec<f64> = peaks.iter().map(|p| 0.5 * p).collect();
    let mut group = c.benchmark_group("yielding");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5));
    for nexp in [1.0, 2.0, 5.0, 10.0, 20.0] {
        let shape = BoucWenShape {
            n: nexp,
            ..Default::default()
        };
        let lp = EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), vec![Device::ideal(); 5])
            .unwrap()
            .with_stories(maps(&b, stories(&dy, 0.1, shape)))
            .unwrap();
        for integrator in [Integrator::Dopri45, Integrator::Rosenbrock] {
            let opts = EvaluationOptions::default().with_integrator(integrator);
            let run = lp.simulate(&ex, &opts).unwrap();
            println!(
                "n = {nexp:>4}, {:>10}: {:>7} steps ({} rejected) for {} samples, peak drift {:.4e} m",
                integrator.name(),
                run.stats.accepted,
                run.stats.rejected,
                ex.nsamples(),
                run.histories.peak("drift1").unwrap()
            );
            group.bench_function(format!("n{nexp}_{}", integrator.name()), |bch| {
                bch.iter(|| lp.simulate(&ex, &opts).unwrap())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
