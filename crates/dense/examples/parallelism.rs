//! Times plumb's dense kernels sequentially and on rayon (all threads), same run, and prints
//! a markdown table of medians and ratios: the measurement behind `AUTO_RAYON_MIN_ORDER`.
//!
//! `cargo run --release -p plumb-dense --example parallelism [reps]`

use std::time::Instant;

use faer::{Mat, Par};
use plumb_dense::{mul, singular_values, Lu};

/// A named kernel, run with a given parallelism.
type Kernel<'a> = (&'static str, Box<dyn Fn(Par) + 'a>);

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A deterministic, well-conditioned test matrix (no random-number dependency).
fn matrix(n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| {
        let x = ((i * 7919 + j * 104_729 + 13) % 1009) as f64 / 1009.0 - 0.5;
        x + if i == j { 2.0 } else { 0.0 }
    })
}

fn time(reps: usize, mut f: impl FnMut()) -> f64 {
    f();
    median(
        (0..reps)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64()
            })
            .collect(),
    )
}

fn main() {
    let reps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(21);
    let rayon = Par::rayon(0);
    println!("rayon threads: {}", rayon.degree());
    println!("| kernel | n | sequential | rayon | rayon / sequential |");
    println!("|---|---|---|---|---|");
    for n in [32usize, 64, 128, 256, 384, 512, 768, 1024] {
        let a = matrix(n);
        let b = matrix(n).transpose().to_owned();
        let kernels: [Kernel; 4] = [
            (
                "matmul",
                Box::new(|p| drop(std::hint::black_box(mul(&a, &b, p)))),
            ),
            (
                "LU inverse",
                Box::new(|p| drop(std::hint::black_box(Lu::new(&a, p).inverse()))),
            ),
            (
                "eigenvalues (QR)",
                // faer's blocked QR, the kernel plumb-riccati's `eigvals` runs from order 128;
                // faer's `Mat::eigenvalues` takes the global parallelism, set here per call
                Box::new(|p| {
                    faer::set_global_parallelism(p);
                    drop(std::hint::black_box(a.eigenvalues().unwrap()))
                }),
            ),
            (
                "singular values",
                Box::new(|p| drop(std::hint::black_box(singular_values(&a, p).unwrap()))),
            ),
        ];
        for (name, k) in &kernels {
            // interleave the two so that load changes hit both alike
            let mut seq = Vec::new();
            let mut par = Vec::new();
            for _ in 0..reps {
                seq.push(time(1, || k(Par::Seq)));
                par.push(time(1, || k(rayon)));
            }
            let (s, r) = (median(seq), median(par));
            println!(
                "| {name} | {n} | {:.3} ms | {:.3} ms | {:.2} |",
                s * 1e3,
                r * 1e3,
                r / s
            );
        }
    }
}
