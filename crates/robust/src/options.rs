//! Options of the mu computations.

use crate::{Parallelism, RobustError};

/// Options of [`crate::mu_bounds_with`], [`crate::mu_frequency_with`] and [`crate::robstab_with`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MuOptions {
    /// Use the D-G bound for real blocks (default true); false gives the complex bound.
    pub real_bound: bool,
    /// Iteration limit of each BFGS search of the upper bound (default 200).
    pub max_iter: usize,
    /// Relative decrease of lambda_max(H) over five iterations below which a search stops
    /// (default 1e-6).
    pub rel_tol: f64,
    /// Steps of each power iteration (default 200).
    pub power_iter: usize,
    /// The frequencies (rad/s, >= 0) to analyse instead of the automatic grid (default none).
    pub frequencies: Option<Vec<f64>>,
    /// Points per decade of the automatic grid's logarithmic part (default 12).
    pub points_per_decade: usize,
    /// Rounds of refinement around the peaks of the upper bound (default 3).
    pub refine: usize,
    /// How many local peaks are refined (default 3).
    pub refine_peaks: usize,
    /// Compute the precise upper bound (the complex search to its sharpest stage, then the
    /// D-G search for real blocks) at every frequency. Default false: the sweep runs a quicker
    /// complex search everywhere and the precise one only where the quick bound exceeds the
    /// largest precise bound found, which gives the same peak; elsewhere the reported upper
    /// bound is the quick complex one (valid, a little looser).
    pub tighten_all: bool,
    /// How faer's kernels run (default [`Parallelism::Auto`]).
    pub parallelism: Parallelism,
}

impl Default for MuOptions {
    fn default() -> Self {
        Self {
            real_bound: true,
            max_iter: 200,
            rel_tol: 1e-6,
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

/// Builder methods: `Self::default().with_...` sets options in one expression.
impl MuOptions {
    /// Sets [`parallelism`](Self::parallelism).
    #[must_use]
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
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
