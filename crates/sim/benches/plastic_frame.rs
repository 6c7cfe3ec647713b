//! A yielding 100-s run of the ASCE 20-story benchmark frame with plastic hinges (El Centro at
//! 1.5, 291 dofs, 474 hinges, h = 0.01 s: Newmark + Newton, `simulate_plastic_frame`), and the
//! elastic case El Centro 0.5 for the per-step cost without yielding.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use plumb_sim::{simulate_plastic_frame_with, PlasticFrameOptions};
use plumb_structure::presets::benchmark20_plastic_frame;

// the tests' benchmark-record loader (one reader of records/benchmark20)
#[path = "../tests/common/records.rs"]
mod records;
use records::record;

/// CPU time of this thread (ns; Linux `/proc/thread-self/schedstat`), to read a run's cost on
/// a loaded machine beside criterion's wall time.
fn cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

fn bench(c: &mut Criterion) {
    let (mut pf, b) = benchmark20_plastic_frame().unwrap();
    let opts = PlasticFrameOptions::default();
    let mut group = c.benchmark_group("plastic_frame");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(20));
    for (name, intensity) in [("elcentro", 1.5), ("elcentro", 0.5)] {
        let ag = record(name, intensity, 100.0);
        let (c0, w0) = (cpu_ns(), std::time::Instant::now());
        let run = simulate_plastic_frame_with(&mut pf, &b, &ag, 0.01, &opts, None).unwrap();
        let (c1, wall) = (cpu_ns(), w0.elapsed());
        println!(
            "{name} x{intensity}: one run {wall:.2?} wall, {:.3} s thread CPU; {:?}, {} plastic connections",
            c0.zip(c1).map_or(f64::NAN, |(a, b)| (b - a) as f64 * 1e-9),
            run.stats,
            run.connections.iter().filter(|c| c.1.plastic()).count()
        );
        group.bench_function(format!("{name}_{intensity}_100s"), |bch| {
            bch.iter(|| simulate_plastic_frame_with(&mut pf, &b, &ag, 0.01, &opts, None).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
