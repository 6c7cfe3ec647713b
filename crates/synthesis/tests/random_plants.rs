//! Random plants (seeded ChaCha): every controller stabilises, its independently computed
//! closed-loop norm is <= gamma (1 + 1e-6), and 0.999 gamma_opt is infeasible.

mod common;

use common::plant;
use faer::Mat;
use plumb_synthesis::{hinfsyn, Conditioning, HinfOptions, SynthesisError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn randn(rng: &mut ChaCha8Rng, r: usize, c: usize, s: f64) -> Mat<f64> {
    // sum of uniforms: cheap approximately normal entries
    Mat::from_fn(r, c, |_, _| {
        s * ((0..4).map(|_| rng.random::<f64>() - 0.5).sum::<f64>())
    })
}

#[derive(Clone, Copy, Debug)]
struct Variant {
    d11: bool,
    d22: bool,
    cross: bool,
}

fn random_plant(rng: &mut ChaCha8Rng, v: Variant) -> (plumb_lti::StateSpace, usize, usize) {
    let n = rng.random_range(2..=6);
    let nu = rng.random_range(1..=2);
    let ny = rng.random_range(1..=2);
    let nw1 = rng.random_range(1..=2);
    let nz1 = rng.random_range(1..=2);
    let (nw, nz) = (nw1 + ny, nz1 + nu);
    let a = randn(rng, n, n, 1.5);
    let mut b1 = randn(rng, n, nw, 1.0);
    let b2 = randn(rng, n, nu, 1.0);
    let mut c1 = randn(rng, nz, n, 1.0);
    let c2 = randn(rng, ny, n, 1.0);
    let (d12, d21) = if v.cross {
        let mut d12 = randn(rng, nz, nu, 1.0);
        let mut d21 = randn(rng, ny, nw, 1.0);
        for i in 0..nu {
            d12[(nz1 + i, i)] += 1.5;
        }
        for i in 0..ny {
            d21[(i, nw1 + i)] += 1.5;
        }
        (d12, d21)
    } else {
        // normalised-orthogonal: D12 = [0; R], D21 = [0 R~], C1 rows of u zero, B1 cols of noise zero
        let d12 = Mat::from_fn(
            nz,
            nu,
            |i, j| if i == nz1 + j { 1.0 + j as f64 } else { 0.0 },
        );
        let d21 = Mat::from_fn(
            ny,
            nw,
            |i, j| if j == nw1 + i { 0.5 + i as f64 } else { 0.0 },
        );
        for i in nz1..nz {
            for j in 0..n {
                c1[(i, j)] = 0.0;
            }
        }
        for j in nw1..nw {
            for i in 0..n {
                b1[(i, j)] = 0.0;
            }
        }
        (d12, d21)
    };
    let d11 = if v.d11 {
        randn(rng, nz, nw, 0.8)
    } else {
        Mat::zeros(nz, nw)
    };
    let d22 = if v.d22 {
        randn(rng, ny, nu, 1.0)
    } else {
        Mat::zeros(ny, nu)
    };
    (plant(a, b1, b2, c1, c2, d11, d12, d21, d22), ny, nu)
}

#[test]
fn random_plants_verified() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261213);
    let variants = [
        Variant {
            d11: false,
            d22: false,
            cross: false,
        },
        Variant {
            d11: false,
            d22: false,
            cross: true,
        },
        Variant {
            d11: true,
            d22: false,
            cross: false,
        },
        Variant {
            d11: false,
            d22: true,
            cross: false,
        },
        Variant {
            d11: true,
            d22: true,
            cross: true,
        },
    ];
    let mut count = 0;
    let mut max_ratio: f64 = 0.0;
    for (vi, v) in variants.iter().enumerate() {
        for trial in 0..8 {
            let (p, ny, nu) = random_plant(&mut rng, *v);
            let sol = match hinfsyn(&p, ny, nu, &HinfOptions::default()) {
                Ok(s) => s,
                Err(e) => panic!("variant {vi} trial {trial} {v:?}: {e}"),
            };
            let (stable, norm) = common::closed_loop_norm(&p, &sol.controller, ny, nu);
            assert!(stable, "variant {vi} trial {trial}: unstable");
            // the returned controller's closed loop is certified below its level
            assert!(
                norm <= sol.achieved.upper_bound && sol.achieved.upper_bound <= sol.gamma,
                "variant {vi} trial {trial}: {norm} (certified {}) > {}",
                sol.achieved.upper_bound,
                sol.gamma
            );
            max_ratio = max_ratio.max(norm / sol.gamma);
            let below = hinfsyn(
                &p,
                ny,
                nu,
                &HinfOptions::fixed(sol.gamma_opt * (1.0 - 1e-3)),
            );
            assert!(
                matches!(below, Err(SynthesisError::Infeasible { .. })),
                "variant {vi} trial {trial}: 0.999 gamma_opt accepted (gamma_opt {})",
                sol.gamma_opt
            );
            // the same optimum as a plain bisection over fixed levels by the theorem's
            // conditions, within the tolerance (half a tolerance more for the bisection's own
            // end points)
            let reference = common::bisection_gamma_opt(
                &p,
                ny,
                nu,
                sol.gamma_opt * (1.0 - 1e-3),
                sol.gamma_opt * (1.0 + 1e-3),
                1e-7,
            );
            assert!(
                (sol.gamma_opt / reference - 1.0).abs() <= 1.5 * HinfOptions::default().rel_tol,
                "variant {vi} trial {trial}: gamma_opt {} against bisection {reference}; bracket {:?}, last infeasible {:?}; {:?}",
                sol.gamma_opt,
                sol.diagnostics.bracket,
                sol.diagnostics.last_infeasible.as_ref().map(|d| d.failure_text()),
                sol.diagnostics.history
            );
            // back-off rebuilds a valid controller at the larger level
            if trial == 0 {
                let opts = HinfOptions::default()
                    .with_backoff(1.2)
                    .with_conditioning(Conditioning::Off);
                let b = hinfsyn(&p, ny, nu, &opts).unwrap();
                assert!((b.gamma / (1.2 * b.gamma_opt) - 1.0).abs() < 1e-12);
                let (stable, norm) = common::closed_loop_norm(&p, &b.controller, ny, nu);
                assert!(
                    stable && norm <= b.achieved.upper_bound && b.achieved.upper_bound <= b.gamma
                );
            }
            count += 1;
            println!(
                "variant {vi} {v:?} n={} gamma_opt={:.6} achieved={:.6} levels={}",
                p.nstates(),
                sol.gamma_opt,
                sol.achieved_norm,
                sol.diagnostics.iterations
            );
        }
    }
    println!("{count} random plants, max achieved/gamma = {max_ratio:.9}");
}
