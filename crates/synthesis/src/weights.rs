//! Choosing a weight of the generalised plant by a test on the design it gives.
//!
//! The effort weight w_e of the regulated outputs `z = [...; w_e u]` trades performance for
//! control effort: a larger weight asks for smaller controls, a less aggressive controller
//! (in the limit, none), and so for smaller forces and, as a rule, a loop that tolerates
//! larger plant errors. A design step that must meet such a criterion (the peak actuator
//! force under a design ground motion at most the actuators' capacity; robust stability on
//! an uncertainty box) looks for the smallest weight that meets it, the most performance the
//! criterion allows. [`smallest_passing_weight`] does that for any test `passes(w)` that is
//! false below some weight and true above it:
//!
//! 1. the test at the starting weight, then steps by `step` (default 2) away from it - down
//!    while it passes, up while it fails - until the verdict changes or the range
//!    `[min, max]` ends;
//! 2. bisection in log scale between the last failing and the first passing weight until
//!    their ratio is at most `1 + ratio_tol`.
//!
//! The weight returned always passed its test (it is never interpolated); when no weight of
//! the range passes, the search says so and returns the largest weight tried. A test that is
//! not monotone in the weight is still answered with a passing weight, not necessarily the
//! smallest. Every evaluation is counted against `max_evaluations`, which bounds the work
//! before it starts.

/// Options of [`smallest_passing_weight_with`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct WeightSearchOptions {
    /// Smallest and largest weight tried (default 1e-6 and 1e6 times the start).
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// Factor of the bracketing steps (default 2).
    pub step: f64,
    /// Relative resolution of the bisection (default 0.05).
    pub ratio_tol: f64,
    /// Largest number of tests (default 60).
    pub max_evaluations: usize,
}

impl Default for WeightSearchOptions {
    fn default() -> Self {
        Self {
            min: None,
            max: None,
            step: 2.0,
            ratio_tol: 0.05,
            max_evaluations: 60,
        }
    }
}

/// Builder methods: `Self::default().with_...` sets options in one expression.
impl WeightSearchOptions {
    /// Sets [`min`](Self::min) to `Some(min)`.
    #[must_use]
    pub fn with_min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }

    /// Sets [`max`](Self::max) to `Some(max)`.
    #[must_use]
    pub fn with_max(mut self, max: f64) -> Self {
        self.max = Some(max);
        self
    }

    /// Sets [`ratio_tol`](Self::ratio_tol).
    #[must_use]
    pub fn with_ratio_tol(mut self, ratio_tol: f64) -> Self {
        self.ratio_tol = ratio_tol;
        self
    }
}

/// The result of [`smallest_passing_weight`].
#[derive(Debug, Clone, PartialEq)]
pub struct WeightSearch {
    /// The smallest passing weight found (the largest tried when none passed).
    pub weight: f64,
    /// Whether `weight` passed.
    pub passed: bool,
    /// The largest weight found failing below `weight` (None: none was tried, or the range's
    /// lower end passed).
    pub failing_below: Option<f64>,
    /// Every weight tried with its verdict, in order.
    pub tried: Vec<(f64, bool)>,
}

/// An error of the search itself (its options), or of the test.
#[derive(Debug, Clone, PartialEq)]
pub enum WeightSearchError<E> {
    /// An option or the start is out of range.
    InvalidOption { what: &'static str, value: f64 },
    /// The test failed (not: did not pass; could not be evaluated).
    Test(E),
}

impl<E: std::fmt::Display> std::fmt::Display for WeightSearchError<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::InvalidOption { what, value } => {
                write!(f, "weight search: invalid {what} = {value}")
            }
            Self::Test(e) => write!(f, "{e}"),
        }
    }
}

impl<E: std::fmt::Debug + std::fmt::Display> std::error::Error for WeightSearchError<E> {}

/// [`smallest_passing_weight_with`] with the default [`WeightSearchOptions`]: weights from
/// 1e-6 to 1e6 times `start`, steps of 2, bisection to 5 %, at most 60 tests.
///
/// ```
/// use plumb_synthesis::smallest_passing_weight;
///
/// // the peak force of a design falls as 1 / w: the smallest w with force <= 2.5 is 0.4
/// let r = smallest_passing_weight(1.0, |w| Ok::<_, ()>(1.0 / w <= 2.5)).unwrap();
/// assert!(r.passed && 1.0 / r.weight <= 2.5);
/// assert!(r.weight < 0.4 * 1.05);
/// ```
pub fn smallest_passing_weight<E, F>(
    start: f64,
    passes: F,
) -> Result<WeightSearch, WeightSearchError<E>>
where
    F: FnMut(f64) -> Result<bool, E>,
{
    smallest_passing_weight_with(start, &WeightSearchOptions::default(), passes)
}

/// The smallest weight in `[min, max]` whose design passes `passes` (see the module
/// documentation), starting at `start`.
pub fn smallest_passing_weight_with<E, F>(
    start: f64,
    opts: &WeightSearchOptions,
    mut passes: F,
) -> Result<WeightSearch, WeightSearchError<E>>
where
    F: FnMut(f64) -> Result<bool, E>,
{
    let bad = |what, value| Err(WeightSearchError::InvalidOption { what, value });
    if !(start.is_finite() && start > 0.0) {
        return bad("start", start);
    }
    let min = opts.min.unwrap_or(start * 1e-6);
    let max = opts.max.unwrap_or(start * 1e6);
    if !(min.is_finite() && min > 0.0 && min <= start) {
        return bad("min", min);
    }
    if !(max.is_finite() && max >= start) {
        return bad("max", max);
    }
    if !(opts.step.is_finite() && opts.step > 1.0) {
        return bad("step", opts.step);
    }
    if !(opts.ratio_tol.is_finite() && opts.ratio_tol > 0.0) {
        return bad("ratio_tol", opts.ratio_tol);
    }
    if opts.max_evaluations == 0 {
        return bad("max_evaluations", 0.0);
    }
    let mut tried: Vec<(f64, bool)> = Vec::new();
    let mut test = |w: f64, tried: &mut Vec<(f64, bool)>| -> Result<bool, WeightSearchError<E>> {
        let p = passes(w).map_err(WeightSearchError::Test)?;
        tried.push((w, p));
        Ok(p)
    };
    let budget = |tried: &Vec<(f64, bool)>| tried.len() < opts.max_evaluations;
    // Bracket: (fail, pass).
    let (mut lo, mut hi): (Option<f64>, Option<f64>);
    if test(start, &mut tried)? {
        hi = Some(start);
        lo = None;
        let mut w = start;
        while w > min && budget(&tried) {
            w = (w / opts.step).max(min);
            if test(w, &mut tried)? {
                hi = Some(w);
            } else {
                lo = Some(w);
                break;
            }
        }
    } else {
        lo = Some(start);
        hi = None;
        let mut w = start;
        while w < max && budget(&tried) {
            w = (w * opts.step).min(max);
            if test(w, &mut tried)? {
                hi = Some(w);
                break;
            }
            lo = Some(w);
        }
    }
    let Some(mut pass) = hi else {
        return Ok(WeightSearch {
            weight: lo.unwrap_or(start),
            passed: false,
            failing_below: None,
            tried,
        });
    };
    if let Some(mut fail) = lo {
        while pass / fail > 1.0 + opts.ratio_tol && budget(&tried) {
            let mid = (fail * pass).sqrt();
            if test(mid, &mut tried)? {
                pass = mid;
            } else {
                fail = mid;
            }
        }
        lo = Some(fail);
    }
    Ok(WeightSearch {
        weight: pass,
        passed: true,
        failing_below: lo,
        tried,
    })
}
