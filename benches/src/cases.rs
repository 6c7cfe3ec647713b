//! The benchmark cases as callable functions, shared by the criterion benches and the
//! `export-problems` binary (so what is timed is exactly what is exported).

use faer::Mat;
use plumb_lti::StateSpace;
use plumb_riccati::{care_with, Care, CareMethod, CareOptions, RiccatiError};
use plumb_sim::{lsim, Histories, Hold, Recording};
use plumb_synthesis::{hinfsyn, Conditioning, HinfOptions, HinfSolution};

use crate::problems::CareProblem;
use crate::record::GroundRecord;
use crate::seed::Plant;

/// `care_with` with the given method and otherwise default options.
pub fn solve_care(p: &CareProblem, method: CareMethod) -> Result<Care, RiccatiError> {
    let opts = CareOptions::default().with_method(method);
    care_with(p.a.as_ref(), p.g.as_ref(), p.q.as_ref(), &opts)
}

/// `hinfsyn` with gamma iteration (default options: relative tolerance 1e-4, no back-off).
pub fn synthesise(pl: &Plant) -> Result<HinfSolution, String> {
    hinfsyn(&pl.p, pl.nmeas, pl.ncon, &HinfOptions::default()).map_err(|e| e.to_string())
}

/// The seed closed loop for simulation: ground acceleration -> z (the regulated outputs,
/// 100 (I + T) q and u), lower LFT of the plant with the controller.
pub fn seed_closed_loop(pl: &Plant, k: &StateSpace) -> Result<StateSpace, String> {
    let cl =
        pl.p.lft_lower(k, pl.nmeas, pl.ncon)
            .map_err(|e| e.to_string())?;
    cl.select_inputs(&[0]).map_err(|e| e.to_string())
}

/// The seed closed loop (as [`seed_closed_loop`]) with plumb's hinfsyn controller rebuilt at
/// `backoff * gamma_opt` (1.0: the controller at gamma_opt, the lsim benchmark; 1.2: the
/// back-off of configs/robustness.toml, a well-conditioned loop), without the conditioning
/// step so that the level is exactly that.
pub fn seed_closed_loop_backoff(pl: &Plant, backoff: f64) -> Result<StateSpace, String> {
    let opts = HinfOptions::default()
        .with_backoff(backoff)
        .with_conditioning(Conditioning::Off);
    let k = hinfsyn(&pl.p, pl.nmeas, pl.ncon, &opts)
        .map_err(|e| e.to_string())?
        .controller;
    seed_closed_loop(pl, &k)
}

/// FOH simulation of `sys` (one input) under the record, all outputs recorded.
pub fn simulate(sys: &StateSpace, rec: &GroundRecord) -> Result<Histories, String> {
    lsim(
        sys,
        &[&rec.accel_mps2[..]],
        rec.dt,
        None,
        Hold::Foh,
        &Recording::Outputs,
    )
    .map_err(|e| e.to_string())
}

/// Matrix exponential through plumb-lti.
pub fn expm(a: &Mat<f64>) -> Result<Mat<f64>, String> {
    plumb_lti::expm(a.as_ref()).map_err(|e| e.to_string())
}
