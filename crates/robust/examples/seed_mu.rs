//! The seed's mu design: the 5-story building of the seed preset with its synchronised
//! regulated outputs, story stiffness +-20 % and floor mass +-10 %, designed by D-K iteration
//! and compared with the seed's robust-hinf-sync design (unmodelled input f through Bf):
//! mu peak, guaranteed stability radius, closed-loop stability of 500 buildings sampled in the
//! box (built directly, not through the LFT), nominal peak drift under El Centro 1940, and the
//! time of the analysis and of the D-K iteration.
//!
//! ```sh
//! cargo run --release -p plumb-robust --example seed_mu [stiffness_radius mass_radius]
//! ```
//!
//! With `--dk-only` it stops after the D-K iteration (to time it alone, e.g. under
//! `perf stat`).

use std::time::Instant;

use faer::Mat;
use plumb_excitation::Record;
use plumb_lti::StateSpace;
use plumb_robust::{musyn, robstab, BlockStructure};
use plumb_sim::{lsim, Hold, Recording};
use plumb_structure::UncertainModel;
use plumb_synthesis::{hinfsyn, HinfOptions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[path = "../tests/common/mod.rs"]
mod common;

fn bf() -> Mat<f64> {
    Mat::from_fn(10, 1, |i, _| if i < 4 { 1.0 } else { 0.0 })
}

/// Fraction of `n` buildings sampled uniformly in the box (delta in [-1, 1]^10, built
/// directly) whose closed loop with `k` is stable.
fn monte_carlo(
    um: &UncertainModel,
    reg: &plumb_sync::Regulated,
    k: &StateSpace,
    n: usize,
    seed: u64,
) -> usize {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .filter(|_| {
            let d: Vec<f64> = (0..um.ndelta())
                .map(|_| rng.random_range(-1.0..=1.0))
                .collect();
            let p = um
                .perturbed_model(&d)
                .and_then(|m| m.generalised_plant(&[], &reg.c1, &reg.d12, &reg.names))
                .expect("a building inside the box");
            p.lft_lower(k, 3, 5)
                .and_then(|cl| cl.is_stable())
                .unwrap_or(false)
        })
        .count()
}

/// Largest peak story drift (m) of the nominal building under El Centro (and f(t) when
/// `with_f`).
fn peak_drift(um: &UncertainModel, k: &StateSpace, record: &Record, with_f: bool) -> f64 {
    let extra = vec![("f".to_string(), bf())];
    let plant = um.nominal.physical_plant(&extra).unwrap();
    let cl = plant.lft_lower(k, 3, 5).unwrap();
    let nt = record.accel_mps2.len();
    let f: Vec<f64> = (0..nt)
        .map(|i| {
            if with_f {
                0.02 * (10.0 * i as f64 * record.dt).sin()
            } else {
                0.0
            }
        })
        .collect();
    let zero = vec![0.0; nt];
    let u = vec![
        record.accel_mps2.clone(),
        zero.clone(),
        zero.clone(),
        zero,
        f,
    ];
    let drift_rows: Vec<usize> = (15..20).collect();
    let h = lsim(
        &cl,
        &u,
        record.dt,
        None,
        Hold::Foh,
        &Recording::OutputIndices(drift_rows),
    )
    .unwrap();
    h.signals
        .iter()
        .flat_map(|s| s.iter().map(|v| v.abs()))
        .fold(0.0, f64::max)
}

fn fastest_pole(k: &StateSpace) -> f64 {
    k.poles()
        .unwrap()
        .iter()
        .map(|p| p.norm())
        .fold(0.0, f64::max)
}

fn main() {
    let dk_only = std::env::args().any(|a| a == "--dk-only");
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter(|a| a != "--dk-only")
        .map(|a| a.parse().expect("a number"))
        .collect();
    let (rk, rm) = (
        args.first().copied().unwrap_or(0.2),
        args.get(1).copied().unwrap_or(0.1),
    );
    let samples = 500;
    let (um, reg, up) = common::seed_uncertain(rk, rm);
    let (half_box, _, _) = common::seed_uncertain(0.5 * rk, 0.5 * rm);
    let nd = up.ndelta();
    let structure = BlockStructure::real(nd).unwrap();
    // El Centro, as plumb-excitation compiles it in
    let record = plumb_excitation::default_record().unwrap();

    println!(
        "seed building, stiffness +-{:.0} %, mass +-{:.0} %",
        100.0 * rk,
        100.0 * rm
    );
    let t = Instant::now();
    let sol = musyn(&up.plant, &structure, 3, 5).unwrap();
    let dk_time = t.elapsed();
    println!(
        "D-K iteration: {:.2} s wall, best iteration {}, stopped: {:?}",
        dk_time.as_secs_f64(),
        sol.best,
        sol.stop
    );
    println!("  it | gamma    | mu (RP) | complex | order | filter orders        | K-step s | analysis s");
    for (i, h) in sol.history.iter().enumerate() {
        println!(
            "  {i:2} | {:8.4} | {:7.4} | {:7.4} | {:5} | {:20} | {:8.3} | {:.3}",
            h.gamma,
            h.mu_peak,
            h.complex_mu_peak,
            h.order,
            format!("{:?}", h.filter_orders),
            h.synthesis_seconds,
            h.analysis_seconds
        );
    }

    if dk_only {
        return;
    }
    let seed_sol = hinfsyn(
        &um.nominal
            .generalised_plant(&[("f".into(), bf())], &reg.c1, &reg.d12, &reg.names)
            .unwrap(),
        3,
        5,
        &HinfOptions::default(),
    )
    .unwrap();
    for (name, k) in [
        ("mu", &sol.controller),
        ("robust-hinf-sync", &seed_sol.controller),
    ] {
        let m = up.uncertainty_loop(k).unwrap();
        let t = Instant::now();
        let rs = robstab(&m, &structure).unwrap();
        let rs_time = t.elapsed();
        let nominal = up.nominal().unwrap().lft_lower(k, 3, 5).unwrap();
        let hinf = nominal.hinf_norm().unwrap().norm;
        let stable = monte_carlo(&um, &reg, k, samples, 2016);
        let half = monte_carlo(&half_box, &reg, k, samples, 2016);
        println!("{name}:");
        println!(
            "  RS mu peak {:.4} at {:.2} rad/s (complex bound {:.4}); stability radius in [{:.4}, {:.4}] of the box",
            rs.mu_peak(),
            rs.critical_frequency,
            rs.analysis.peak_complex_upper,
            rs.margin_lower,
            rs.margin_upper
        );
        if let Some(d) = &rs.destabilising {
            let p: Vec<String> = d.parameters().iter().map(|v| format!("{v:+.3}")).collect();
            println!(
                "  destabilising delta (pole at {:.2} rad/s): [{}]",
                d.frequency,
                p.join(", ")
            );
            // Applied to the directly built building, just inside and just beyond.
            let at = |f: f64| -> f64 {
                let delta: Vec<f64> = d.parameters().iter().map(|v| v * f).collect();
                um.perturbed_model(&delta)
                    .and_then(|m| m.generalised_plant(&[], &reg.c1, &reg.d12, &reg.names))
                    .and_then(|p| Ok(p.lft_lower(k, 3, 5)?.spectral_abscissa()?))
                    .unwrap_or(f64::INFINITY)
            };
            println!(
                "  directly built building: largest pole real part {:+.3e} at 0.999 delta, {:+.3e} at 1.001 delta",
                at(0.999),
                at(1.001)
            );
        }
        println!(
            "  robstab: {} frequencies in {:.3} s wall",
            rs.analysis.grid_size(),
            rs_time.as_secs_f64()
        );
        println!(
            "  nominal H-inf norm w -> z {hinf:.4}; controller order {}, fastest pole {:.3e} rad/s",
            k.nstates(),
            fastest_pole(k)
        );
        println!("  stable on {stable}/{samples} sampled buildings in the box, {half}/{samples} in the half box");
        println!(
            "  El Centro peak drift {:.3e} m (with f(t): {:.3e} m)",
            peak_drift(&um, k, &record, false),
            peak_drift(&um, k, &record, true)
        );
    }
}
