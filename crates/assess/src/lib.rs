//! plumb-assess: the evaluation of structural-control designs, on plumb's own types.
//!
//! - [`criteria`]: the ASCE structural-control benchmark criteria (J1-J3, J7-J9, J11-J17) of a
//!   run from its histories, and their ratios to the uncontrolled run's;
//! - [`stats`]: percentiles of Monte Carlo outcomes (linear interpolation between order
//!   statistics);
//! - [`perturbed`]: a controller designed on the nominal building, closed on a perturbed one:
//!   its stability and the peak story drifts of its run (every input, or the ground motion
//!   alone), the one rule of the Monte Carlo and the fragility check;
//! - [`monte_carlo`]: the stable fraction and drift percentiles of a controller's runs on
//!   sampled perturbed buildings;
//! - [`ida`]: incremental dynamic analysis: intensity measures of a record, the exact linear
//!   scaling of a linear loop's peak drift ratio, fractiles over motions with collapses;
//! - [`confirm`]: the confirmation of a robust design: the guaranteed real-mu test on the
//!   uncertain plant's box, then the loop on sampled buildings;
//! - [`fragility_check`]: the controller fragility check: the stability rate over seeded
//!   perturbed buildings, box vertices and the bisection to the smallest destabilising
//!   perturbation;
//! - [`freq`]: frequency-response data of closed loops: sigma_max on a shared log grid and
//!   the H-infinity norm of each stable loop;
//! - [`fragility`]: the maximum-likelihood lognormal fragility function of exceedance counts
//!   (Baker 2015), and the closed-form fit of known capacities.
//!
//! Drift ratios, reductions and ratios to a baseline use plumb-structure's
//! [`plumb_structure::metrics`] rules, so there is one rule for each.
//!
//! The benchmark criteria of a one-story building under a sine-shaped drift:
//!
//! ```
//! use plumb_assess::criteria::{measures, Building, Histories};
//!
//! let drift = vec![vec![0.0, 0.02, 0.0, -0.03]]; // m
//! let acc = vec![vec![0.0, -1.0, 0.5, 2.0]]; // m/s^2
//! let b = Building { masses_kg: &[1.0e5], heights_m: &[4.0] };
//! let h = Histories { drift_m: &drift, abs_acceleration_mps2: &acc, force_n: &[], drift_rate_mps: &[] };
//! let m = measures(&b, &h, &[]).unwrap();
//! assert_eq!(m.peak_drift_ratio, 0.03 / 4.0);
//! assert_eq!(m.peak_base_shear_n, 2.0e5);
//! ```

pub mod confirm;
pub mod criteria;
mod error;
pub mod fragility;
pub mod fragility_check;
pub mod freq;
pub mod ida;
pub mod monte_carlo;
pub mod perturbed;
pub mod stats;

pub use error::AssessError;
/// The threads of the loops over buildings (plumb-dense's choice, re-exported).
pub use plumb_dense::Parallelism;
pub use stats::{percentile, percentiles, Percentiles};
