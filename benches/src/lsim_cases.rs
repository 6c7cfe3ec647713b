//! The cases of the modal and batched `lsim` benchmarks (criterion bench `lsim_modal` and the
//! `lsim-case` binary for `benches/peers/lsim_peers.py`), built by the same deterministic
//! generators so that both time identical problems.

use plumb_lti::StateSpace;
use plumb_sim::{
    lsim_with, BatchLsim, BatchOptions, Histories, Hold, LsimMethod, LsimOptions, LsimPlan,
    ModalOptions, Recording,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::cases::seed_closed_loop_backoff;
use crate::record::GroundRecord;
use crate::seed::{seed_plant, uniform_plant};

/// Story counts of the growth table (10 to 400 states).
pub const GROWTH_STORIES: [usize; 6] = [5, 10, 25, 50, 100, 200];
/// Runs of the criterion batch benchmark (the 1,000-run batch is timed by `lsim-case`).
pub const BENCH_BATCH_RUNS: usize = 100;
/// Runs of the throughput case.
pub const THROUGHPUT_RUNS: usize = 1000;

/// The uniform shear building of `stories` stories (plumb-structure, as in the scaling table)
/// without control: ground acceleration in, the `stories` regulated drift outputs
/// `100 (I + T) q` out (2 `stories` states).
pub fn building(stories: usize) -> Result<StateSpace, String> {
    let p = uniform_plant(stories)?.p;
    let rows: Vec<usize> = (0..stories).collect();
    p.select_inputs(&[0])
        .and_then(|s| s.select_outputs(&rows))
        .map_err(|e| e.to_string())
}

/// The seed closed loop with plumb's controller at gamma_opt (ground acceleration to z): 20
/// states, a pole near -3.7e6 rad/s, a badly scaled realisation.
pub fn seed_loop() -> Result<StateSpace, String> {
    seed_closed_loop_backoff(&seed_plant()?, 1.0)
}

/// A benchmark system by name: `seed` or `building<stories>`.
pub fn system(name: &str) -> Result<StateSpace, String> {
    if name == "seed" {
        return seed_loop();
    }
    name.strip_prefix("building")
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| format!("unknown lsim system {name:?}"))
        .and_then(building)
}

/// The method's name in benchmark ids.
pub fn method_tag(m: LsimMethod) -> &'static str {
    match m {
        LsimMethod::Dense => "dense",
        LsimMethod::Modal => "modal",
        _ => "auto",
    }
}

/// One FOH `lsim_with` call (discretisation and, for the modal path, the decomposition
/// included), all outputs recorded.
pub fn simulate_with(
    sys: &StateSpace,
    rec: &GroundRecord,
    method: LsimMethod,
) -> Result<Histories, String> {
    let opts = LsimOptions::default().with_method(method);
    lsim_with(sys, &[&rec.accel_mps2[..]], rec.dt, &opts).map_err(|e| e.to_string())
}

/// The reusable plan of [`simulate_with`].
pub fn plan(sys: &StateSpace, dt: f64, method: LsimMethod) -> Result<LsimPlan, String> {
    LsimPlan::with_method(
        sys,
        dt,
        Hold::Foh,
        &Recording::Outputs,
        method,
        &ModalOptions::default(),
    )
    .map_err(|e| e.to_string())
}

/// `count` white-noise ground accelerations (standard deviation 1 m/s^2, ChaCha8 seeds
/// `seed`, `seed + 1`, ...) of `steps` samples: the Monte Carlo batch.
pub fn noise_runs(count: usize, steps: usize, seed: u64) -> Vec<Vec<Vec<f64>>> {
    (0..count)
        .map(|i| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed + i as u64);
            vec![(0..steps)
                .map(|_| StandardNormal.sample(&mut rng))
                .collect()]
        })
        .collect()
}

/// The batch through `plan` on `threads` threads (0 = all), peaks and RMS only.
pub fn batch(plan: &LsimPlan, runs: &[Vec<Vec<f64>>], threads: usize) -> Result<BatchLsim, String> {
    let mut opts = BatchOptions::default();
    opts.parallelism = plumb_dense::Parallelism::Rayon { threads };
    plan.run_batch(runs, None, &opts).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::el_centro;

    /// The seed loop at gamma_opt (pole near -3.7e6 rad/s): whatever Auto picks agrees with the
    /// dense recursion to 1e-9 of each output's peak, and so does forced Modal.
    #[test]
    fn seed_loop_at_gamma_opt_agrees_with_dense() {
        let sys = seed_loop().unwrap();
        let rec = el_centro().unwrap();
        let dense = simulate_with(&sys, &rec, LsimMethod::Dense).unwrap();
        for method in [LsimMethod::Auto, LsimMethod::Modal] {
            let h = simulate_with(&sys, &rec, method).unwrap();
            let dev = h
                .signals
                .iter()
                .zip(&dense.signals)
                .map(|(a, b)| {
                    let peak = b.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
                    a.iter()
                        .zip(b)
                        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
                        / peak
                })
                .fold(0.0, f64::max);
            assert!(dev < 1e-9, "{method:?}: {dev:e} ({:?})", h.report);
        }
    }

    #[test]
    fn building_sizes() {
        let b = building(5).unwrap();
        assert_eq!((b.nstates(), b.ninputs(), b.noutputs()), (10, 1, 5));
        assert!(system("nope").is_err());
    }
}
