//! Random plants (seeded ChaCha) against the reference of tests/common/oracle.rs (nalgebra,
//! independent of plumb): every controller's closed loop, built separately, is stable with a
//! swept norm within its level and equal to the reported one; gamma_opt lies between the
//! optimum of the DGKF conditions (computed by the reference) and that optimum times
//! 1 + rel_tol; and hinfsyn rejects the fixed level 0.999 times that optimum.

mod common;

use common::random::{random_plant, Variant};
use plumb_synthesis::{hinfsyn, Conditioning, HinfOptions, SynthesisError};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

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
    let mut worst_rel: f64 = f64::NEG_INFINITY;
    let mut least_rel: f64 = f64::INFINITY;
    for (vi, v) in variants.iter().enumerate() {
        for trial in 0..8 {
            let (p, ny, nu) = random_plant(&mut rng, *v);
            let sol = match hinfsyn(&p, ny, nu, &HinfOptions::default()) {
                Ok(s) => s,
                Err(e) => panic!("variant {vi} trial {trial} {v:?}: {e}"),
            };
            let what = format!("variant {vi} trial {trial} {v:?}");
            let norm = common::check_controller(
                &what,
                &p,
                &sol.controller,
                (ny, nu),
                sol.gamma,
                &sol.achieved,
            );
            max_ratio = max_ratio.max(norm / sol.gamma);
            // the optimum of the DGKF conditions by the reference, to 1e-9
            let g = sol.gamma_opt;
            let (lo, hi) = common::reference_gamma_opt(&p, ny, nu, g / 2.0, 2.0 * g, 1e-9);
            let rel = g / hi - 1.0;
            worst_rel = worst_rel.max(rel);
            least_rel = least_rel.min(rel);
            // gamma_opt is the lowest certified level: not below the optimum (but for the
            // reference's bisection width 1e-9, twice), within rel_tol above it
            if rel > HinfOptions::default().rel_tol {
                for h in &sol.diagnostics.history {
                    println!("{what}: level {:.12} feasible {}", h.0, h.1);
                }
                println!("{what}: last feasible {:?}", sol.diagnostics.last_feasible);
                println!(
                    "{what}: last infeasible {:?}",
                    sol.diagnostics.last_infeasible
                );
            }
            assert!(
                rel >= -2e-9 && rel <= HinfOptions::default().rel_tol,
                "{what}: gamma_opt {g} against the reference's optimum in [{lo}, {hi}] ({rel:+.2e}); hinfsyn's bracket {:?}",
                sol.diagnostics.bracket,
            );
            let below = hinfsyn(&p, ny, nu, &HinfOptions::fixed(lo * (1.0 - 1e-3)));
            assert!(
                matches!(below, Err(SynthesisError::Infeasible { .. })),
                "{what}: 0.999 times the reference's optimum {lo} accepted"
            );
            // back-off rebuilds a valid controller at the larger level
            if trial == 0 {
                let opts = HinfOptions::default()
                    .with_backoff(1.2)
                    .with_conditioning(Conditioning::Off);
                let b = hinfsyn(&p, ny, nu, &opts).unwrap();
                assert!((b.gamma / (1.2 * b.gamma_opt) - 1.0).abs() < 1e-12);
                common::check_controller(
                    &format!("{what}, back-off 1.2"),
                    &p,
                    &b.controller,
                    (ny, nu),
                    b.gamma,
                    &b.achieved,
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
    println!(
        "{count} random plants, max swept norm / gamma = {max_ratio:.9}, gamma_opt / reference optimum - 1 in [{least_rel:.2e}, {worst_rel:.2e}]"
    );
}
