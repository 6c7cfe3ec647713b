//! Options of the mu computations.

use crate::{Parallelism, RobustError};

/// Options of [`crate::mu_bounds`], [`crate::mu_frequency`] and [`crate::robstab`].
#[derive(Debug, Clone, PartialEq)]
pub struct MuOptions {
    /// Use the D-G bound for real blocks (default true); false gives the complex bound.
    pub real_bound: bool,
    /// Iteration limit of each BFGS search of the upper bound (default 60).
    pub max_iter: usize,
    /// Relative decrease of lambda_max(H) below which a search stops (default 1e-5).
    pub rel_tol: f64,
    /// Steps of each power iteration (default 200).
    pub power_iter: usize,
    /// The frequencies (rad/s, >= 0) to analyse instead of the automatic grid.
    pub frequencies: Option<Vec<f64>>,
    /// Points per decade of the automatic grid's logarithmic part (default 12).
    pub points_per_decade: usize,
    /// Rounds of refinement around the peaks of the upper bound (default 3).
    pub refine: usize,
    /// How many local peaks are refined (default 3).
    pub refine_peaks: usize,
    /// Compute the D-G bound at every frequency (default false: only where the complex bound
    /// exceeds the largest D-G bound found, which gives the same peak; elsewhere the reported
    /// upper bound is the complex one).
    pub tighten_all: bool,
    /// How faer's kernels run (default [`Parallelism::Auto`]).
    pub parallelism: Parallelism,
}

impl Default for MuOptions {
    fn default() -> Self {
        Self {
            real_bound: true,
            max_iter: 60,
            rel_tol: 1e-5,
            power_iter: 200,
            frequencies: None,
            points_per_decade: 12,
            refine: 3,
            refine_peaks: 3,
            tighten_all: false,
            parallelism: Parallelism::Auto,
        }
    }
}

impl MuOptions {
    pub(crate) fn validate(&self) -> Result<(), RobustError> {
        let bad = |what, value, why| Err(RobustError::InvalidOption { what, value, why });
        if self.max_iter == 0 {
            return bad("max_iter", 0.0, "must be >= 1");
        }
        if !(self.rel_tol.is_finite() && self.rel_tol >= 0.0) {
            return bad("rel_tol", self.rel_tol, "must be >= 0");
        }
        if self.points_per_decade == 0 {
            return bad("points_per_decade", 0.0, "must be >= 1");
        }
        if let Some(f) = &self.frequencies {
            if f.is_empty() {
                return bad("frequencies", 0.0, "must not be empty");
            }
            if let Some(&w) = f.iter().find(|w| !(w.is_finite() && **w >= 0.0)) {
                return bad("frequencies", w, "must be finite and >= 0");
            }
        }
        Ok(())
    }
}
