//! plumb-robust: structured singular values (mu) for robust stability and performance under
//! structured uncertainty, and mu-synthesis.
//!
//! - [`mu_bounds`] / [`mu_bounds_with`]: upper (D and, for real parameters, D-G scalings)
//!   and lower (power iteration) bounds on mu of one complex matrix for a [`BlockStructure`]
//!   of real scalars, complex scalars and full complex blocks, with the structured
//!   perturbation of the lower bound;
//! - [`mu_frequency`]: the bounds over frequency for a stable system (grid from its poles,
//!   refined at the peaks), and [`robstab`] (MATLAB's `robstab`): the guaranteed robust
//!   stability margin `1 / peak mu`, its frequency and a destabilising perturbation (for real
//!   parameters found in the state space); [`robustly_stable`]: the
//!   pass/fail test of a box (mu below `1 / scale` everywhere, stopping at the first bound
//!   that settles each frequency), for design steps that only need the verdict;
//!   [`robust_hinfsyn`]: hinfsyn whose controller's level is raised until the
//!   loop holds the box (robust stability as a design criterion);
//! - [`musyn`]: mu-synthesis by D-K iteration (hinfsyn K-steps on D-scaled plants, D filters
//!   fitted by [`fit_dscaling`]).
//!
//! Every public item has one path, at the crate root (python-control's and MATLAB's names:
//! `robstab`, `musyn`, `mu_bounds`); the modules are private, and the notes on each algorithm
//! and its references are in the item's documentation and its source module.
//!
//! The uncertainty channel comes first: a system analysed has the inputs driven by Delta
//! (`w = Delta z`) and the outputs Delta reads, in block order; a plant for [`musyn`] has
//! inputs `[w_delta; w; u]` and outputs `[z_delta; z; y]` (plumb-structure's
//! `UncertainPlant` for a building with uncertain story stiffness and mass).
//!
//! A scalar real parameter: `s^3 + 2 s^2 + 3 s + 4 (1 + delta)` is stable for
//! `-1 < delta < 0.5` (Routh-Hurwitz), a pole pair crossing at `+-j sqrt(3)`:
//!
//! ```
//! use faer::mat;
//! use plumb_lti::StateSpace;
//! use plumb_robust::{robstab, BlockStructure, MuOptions};
//!
//! // M(s) = -4 / (s^3 + 2 s^2 + 3 s + 4), the loop w = delta z, z = M w
//! let m = StateSpace::new(
//!     mat![[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-4.0, -3.0, -2.0]],
//!     mat![[0.0], [0.0], [1.0]],
//!     mat![[-4.0, 0.0, 0.0]],
//!     mat![[0.0]],
//! )?;
//! let rs = robstab(&m, &BlockStructure::real(1)?)?;
//! assert!((rs.margin_lower - 0.5).abs() < 1e-6); // guaranteed
//! let d = rs.destabilising.unwrap();
//! assert!((d.parameters()[0] - 0.5).abs() < 1e-6); // and attained
//! assert!((d.frequency - 3f64.sqrt()).abs() < 1e-4);
//! # Ok::<(), plumb_robust::RobustError>(())
//! ```

// `!(x < y)` is used on purpose: it is true for NaN, so a NaN never passes a test; the small
// dense kernels index several arrays in one loop.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

mod analysis;
mod blocks;
mod bounds;
mod check;
mod cla;
mod dfit;
mod error;
mod level;
mod musyn;
mod optim;
mod options;

pub use analysis::{
    mu_frequency, mu_frequency_with, robstab, robstab_with, Destabilising, MuAnalysis,
    RobustStability,
};
pub use blocks::{Block, BlockStructure};
pub use bounds::{mu_bounds, mu_bounds_with, MuBounds, Scaling};
pub use check::{
    robustly_stable, robustly_stable_with, RobustStabilityTest, Verdict, SCREEN_VERTICES,
};
pub use dfit::{fit_dscaling, DFilter, Section};
pub use error::RobustError;
pub use level::{
    nominal_plant, robust_hinfsyn, robust_hinfsyn_with, robustly_stabilises,
    robustly_stabilises_with, uncertainty_loop, LevelTried, RobustLevel, RobustLevelOptions,
};
pub use musyn::{musyn, musyn_with, MusynIteration, MusynOptions, MusynSolution, StopReason};
pub use options::MuOptions;
/// How faer's kernels run: plumb-dense's choice, shared by every plumb crate.
pub use plumb_dense::Parallelism;
