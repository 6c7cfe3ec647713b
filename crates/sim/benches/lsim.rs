//! A 20-state closed loop (seed building, 10 states, + a 10-state controller) with 10 w
//! inputs, over the 5372 samples of El Centro, FOH; 30 recorded signals. Compares the two step
//! kernels and times the whole `ClosedLoop::simulate` (discretisation included).
#![allow(clippy::needless_range_loop)]

#[path = "../tests/common/mod.rs"]
mod common;

use common::*;
use criterion::{criterion_group, criterion_main, Criterion};
use plumb_sim::{
    ClosedLoop, ClosedLoopOptions, Disturbance, Divergence, Hold, Kernel, LsimPlan, Recording,
};
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let b = seed_building();
    let (p, phys, k) = (plant_10w(&b), physical(&b), controller_10(2.0, 0.002));
    let cl = ClosedLoop::new(&p, 5, 5, &phys, Some(&k)).unwrap();
    let sys = cl.system().clone();
    assert_eq!((sys.nstates(), sys.ninputs()), (20, 10));
    let (ag, dt, _) = el_centro();
    let n = ag.len();
    let mut w = vec![vec![0.0; n]; 10];
    w[0].clone_from(&ag);
    for (j, ch) in w.iter_mut().enumerate().skip(1) {
        for (kk, v) in ch.iter_mut().enumerate() {
            *v = 0.02 * ((10.0 + j as f64) * kk as f64 * dt).sin();
        }
    }
    let record = Recording::OutputIndices((0..30).collect());
    let plan = LsimPlan::new(&sys, dt, Hold::Foh, &record).unwrap();
    let mut g = c.benchmark_group("lsim_foh_20x10_5372");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    g.bench_function("step_loop_hand", |bb| {
        bb.iter(|| {
            plan.run(&w, None, Divergence::default(), Kernel::Loops)
                .unwrap()
        })
    });
    g.bench_function("step_loop_faer", |bb| {
        bb.iter(|| {
            plan.run(&w, None, Divergence::default(), Kernel::Faer)
                .unwrap()
        })
    });
    g.bench_function("discretise_only", |bb| {
        bb.iter(|| LsimPlan::new(&sys, dt, Hold::Foh, &record).unwrap())
    });
    let mut ex = Disturbance::ground(dt, ag.clone());
    for (j, ch) in w.iter().enumerate().skip(1) {
        ex = ex.with_channel(plumb_sim::Channel::Index(j), ch.clone());
    }
    g.bench_function("closed_loop_simulate", |bb| {
        bb.iter(|| cl.simulate(&ex, &ClosedLoopOptions::default()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
