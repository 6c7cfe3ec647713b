//! Robust stability as a design criterion of H-infinity synthesis: the lowest level whose
//! controller keeps the loop stable on the whole uncertainty box.
//!
//! hinfsyn's conditioning step (plumb-synthesis `conditioning`) picks a level for the
//! controller's poles and output margin on the nominal plant; it knows nothing of the
//! building being other than modelled. On a plant with its uncertainty channel (inputs
//! `[w_delta; w; u]`, outputs `[z_delta; z; y]`, as [`crate::musyn`] takes it) this step
//! follows it:
//!
//! 1. `hinfsyn` on the nominal plant (the channel removed) with the given options;
//! 2. [`robustly_stable`] on the loop the uncertainty sees with its controller, for the box
//!    scaled by `scale`; a controller that passes is returned as it is;
//! 3. otherwise the lowest level of the returned controller is raised: `hinfsyn` again with
//!    `backoff` = b (the conditioning step then works from `b gamma_opt` up, residualising
//!    fast modes where it must), with the first synthesis' final bracket as `bracket_hint` so
//!    that the gamma iteration re-certifies the same gamma_opt in two levels; `max_level`
//!    first (a box no level up to it holds ends the search: the first controller is
//!    returned, failing), then bisection on log b between the first level and the lowest
//!    passing one, to `level_tol` relative. Higher levels give less aggressive central
//!    controllers (the H2 controller in the limit), which usually - not always - tolerate
//!    larger plant errors: the bisection assumes the verdict changes once over the range and
//!    returns a level that passes, the lowest found (with `bisect = false`, the `max_level`
//!    controller itself: whether some level holds the box, in two syntheses).
//!
//! A fixed level (`HinfOptions::gamma`) is never changed; its controller is only tested.

use plumb_lti::StateSpace;
use plumb_synthesis::{hinfsyn, HinfOptions, HinfSolution};

use crate::{robustly_stable_with, BlockStructure, MuOptions, RobustError, RobustStabilityTest};

/// Options of [`robust_hinfsyn_with`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RobustLevelOptions {
    /// The box scale the controller must hold (default 1: the uncertainty as modelled).
    pub scale: f64,
    /// Highest lowest-level tried, as a multiple of gamma_opt (default 4).
    pub max_level: f64,
    /// Relative resolution of the bisection on the level (default 0.02).
    pub level_tol: f64,
    /// Options of the robust stability tests (default [`MuOptions::default`]).
    pub mu: MuOptions,
    /// Bisect for the lowest passing level (default true); false returns the `max_level`
    /// controller as soon as it passes: a quick answer to whether some level holds the box.
    pub bisect: bool,
}

impl Default for RobustLevelOptions {
    fn default() -> Self {
        Self {
            scale: 1.0,
            max_level: 4.0,
            level_tol: 0.02,
            mu: MuOptions::default(),
            bisect: true,
        }
    }
}

impl RobustLevelOptions {
    fn validate(&self) -> Result<(), RobustError> {
        let bad = |what, value, why| Err(RobustError::InvalidOption { what, value, why });
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return bad("scale", self.scale, "must be positive and finite");
        }
        if !(self.max_level.is_finite() && self.max_level >= 1.0) {
            return bad("max_level", self.max_level, "must be >= 1");
        }
        if !(self.level_tol.is_finite() && self.level_tol > 0.0) {
            return bad("level_tol", self.level_tol, "must be > 0");
        }
        Ok(())
    }
}

/// One controller examined by [`robust_hinfsyn`].
#[derive(Debug, Clone, PartialEq)]
pub struct LevelTried {
    /// The lowest level asked for, as a multiple of gamma_opt (`backoff`).
    pub backoff: f64,
    /// The level the controller was built for (the conditioning step may raise it).
    pub gamma: f64,
    /// Whether its loop holds the box.
    pub passed: bool,
}

/// The result of [`robust_hinfsyn`].
#[derive(Debug, Clone)]
pub struct RobustLevel {
    /// The controller returned: the lowest passing level found, or the first synthesis when
    /// none passes.
    pub solution: HinfSolution,
    /// Its robust stability test.
    pub test: RobustStabilityTest,
    /// The level was raised above the first synthesis' to hold the box.
    pub raised: bool,
    /// Every controller examined, in order (the first synthesis first).
    pub levels: Vec<LevelTried>,
}

impl RobustLevel {
    /// Whether the returned controller holds the box.
    pub fn passed(&self) -> bool {
        self.test.passed()
    }
}

/// The nominal plant of an uncertain plant: the first `ndelta` inputs and outputs removed.
pub fn nominal_plant(plant: &StateSpace, ndelta: usize) -> Result<StateSpace, RobustError> {
    check_channel(plant, ndelta)?;
    let cols: Vec<usize> = (ndelta..plant.ninputs()).collect();
    let rows: Vec<usize> = (ndelta..plant.noutputs()).collect();
    Ok(plant.select_inputs(&cols)?.select_outputs(&rows)?)
}

/// The loop the uncertainty sees: the uncertain plant closed with `k` (u = K y, positive
/// feedback, the last `nmeas` outputs and `ncon` inputs), from w_delta to z_delta.
pub fn uncertainty_loop(
    plant: &StateSpace,
    ndelta: usize,
    nmeas: usize,
    ncon: usize,
    k: &StateSpace,
) -> Result<StateSpace, RobustError> {
    check_channel(plant, ndelta)?;
    let channel: Vec<usize> = (0..ndelta).collect();
    Ok(plant
        .lft_lower(k, nmeas, ncon)?
        .select_inputs(&channel)?
        .select_outputs(&channel)?)
}

fn check_channel(plant: &StateSpace, ndelta: usize) -> Result<(), RobustError> {
    if ndelta == 0 || ndelta > plant.ninputs().min(plant.noutputs()) {
        return Err(RobustError::Dimension {
            what: "uncertainty channels of the plant",
            expected: format!("1 to {} channels", plant.ninputs().min(plant.noutputs())),
            found: ndelta.to_string(),
        });
    }
    Ok(())
}

/// [`robustly_stabilises_with`] with the default [`MuOptions`].
pub fn robustly_stabilises(
    plant: &StateSpace,
    ndelta: usize,
    nmeas: usize,
    ncon: usize,
    k: &StateSpace,
    scale: f64,
) -> Result<RobustStabilityTest, RobustError> {
    robustly_stabilises_with(plant, ndelta, nmeas, ncon, k, scale, &MuOptions::default())
}

/// [`robustly_stable`] of controller `k` on the uncertain plant (`ndelta` real parameters
/// first, as plumb-structure's `UncertainPlant`): the loop the parameters see, tested for the
/// box scaled by `scale`. A controller whose nominal closed loop is unstable is an error
/// ([`RobustError::Unstable`]).
pub fn robustly_stabilises_with(
    plant: &StateSpace,
    ndelta: usize,
    nmeas: usize,
    ncon: usize,
    k: &StateSpace,
    scale: f64,
    opts: &MuOptions,
) -> Result<RobustStabilityTest, RobustError> {
    let m = uncertainty_loop(plant, ndelta, nmeas, ncon, k)?;
    robustly_stable_with(&m, &BlockStructure::real(ndelta)?, scale, opts)
}

fn synthesis(what: &str, e: plumb_synthesis::SynthesisError) -> RobustError {
    RobustError::Synthesis {
        what: what.to_owned(),
        source: e,
    }
}

/// [`robust_hinfsyn_with`] with the default [`HinfOptions`] and [`RobustLevelOptions`]: hinfsyn's
/// defaults, the box as modelled (scale 1), levels up to 4 gamma_opt bisected to 2 %.
pub fn robust_hinfsyn(
    plant: &StateSpace,
    ndelta: usize,
    nmeas: usize,
    ncon: usize,
) -> Result<RobustLevel, RobustError> {
    robust_hinfsyn_with(
        plant,
        ndelta,
        nmeas,
        ncon,
        &HinfOptions::default(),
        &RobustLevelOptions::default(),
    )
}

/// H-infinity synthesis on the nominal plant with robust stability of the box as a criterion
/// of the controller's level; see the module documentation. `plant` has `ndelta` real
/// uncertain parameters first (inputs `[w_delta; w; u]`, outputs `[z_delta; z; y]`), the last
/// `nmeas` outputs measured and the last `ncon` inputs controlled.
pub fn robust_hinfsyn_with(
    plant: &StateSpace,
    ndelta: usize,
    nmeas: usize,
    ncon: usize,
    hinf: &HinfOptions,
    opts: &RobustLevelOptions,
) -> Result<RobustLevel, RobustError> {
    opts.validate()?;
    let nominal = nominal_plant(plant, ndelta)?;
    let first = hinfsyn(&nominal, nmeas, ncon, hinf).map_err(|e| synthesis("hinfsyn", e))?;
    let test_of = |sol: &HinfSolution| {
        robustly_stabilises_with(
            plant,
            ndelta,
            nmeas,
            ncon,
            &sol.controller,
            opts.scale,
            &opts.mu,
        )
    };
    let first_test = test_of(&first)?;
    let gamma_opt = first.gamma_opt;
    let b0 = first.gamma / gamma_opt;
    let mut levels = vec![LevelTried {
        backoff: hinf.backoff,
        gamma: first.gamma,
        passed: first_test.passed(),
    }];
    if first_test.passed() || hinf.gamma.is_some() || b0 >= opts.max_level {
        return Ok(RobustLevel {
            solution: first,
            test: first_test,
            raised: false,
            levels,
        });
    }
    let bracket = first.diagnostics.bracket;
    let at = |b: f64| -> Result<(HinfSolution, RobustStabilityTest), RobustError> {
        let o = hinf.clone().with_backoff(b).with_bracket_hint(bracket);
        let sol = hinfsyn(&nominal, nmeas, ncon, &o).map_err(|e| synthesis("hinfsyn", e))?;
        let t = test_of(&sol)?;
        Ok((sol, t))
    };
    let (top_sol, top_test) = at(opts.max_level)?;
    levels.push(LevelTried {
        backoff: opts.max_level,
        gamma: top_sol.gamma,
        passed: top_test.passed(),
    });
    if !top_test.passed() {
        return Ok(RobustLevel {
            solution: first,
            test: first_test,
            raised: false,
            levels,
        });
    }
    let (mut lo, mut hi) = (b0, opts.max_level);
    let mut best = (top_sol, top_test);
    while opts.bisect && hi / lo > 1.0 + opts.level_tol {
        let mid = (lo * hi).sqrt();
        let (sol, t) = at(mid)?;
        levels.push(LevelTried {
            backoff: mid,
            gamma: sol.gamma,
            passed: t.passed(),
        });
        if t.passed() {
            hi = mid;
            best = (sol, t);
        } else {
            lo = mid;
        }
    }
    Ok(RobustLevel {
        solution: best.0,
        test: best.1,
        raised: true,
        levels,
    })
}
