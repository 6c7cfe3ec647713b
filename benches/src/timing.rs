//! Timing as Python's `timeit`, for the binaries that time plumb right after its peers
//! (`time-case`, `lsim-case`): calls are batched to about a tenth of the budget and the median
//! over the batches is reported; a call longer than the budget is timed once.

use std::time::{Duration, Instant};

use serde_json::{json, Map, Value};

/// Median seconds per call of `f` within about `budget`, over batches of calls (one batch of
/// one call when a single call exceeds the budget).
pub fn median_time(budget: Duration, mut f: impl FnMut()) -> Timing {
    let t0 = Instant::now();
    f();
    let once = t0.elapsed().max(Duration::from_nanos(100));
    if once > budget {
        return Timing {
            median_s: once.as_secs_f64(),
            batches: 1,
            per_batch: 1,
        };
    }
    let per_batch = budget.as_secs_f64() / 10.0;
    let number = ((per_batch / once.as_secs_f64()) as usize).max(1);
    let repeats =
        ((budget.as_secs_f64() / (number as f64 * once.as_secs_f64())) as usize).clamp(3, 15);
    let mut times: Vec<f64> = (0..repeats)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..number {
                f();
            }
            t.elapsed().as_secs_f64() / number as f64
        })
        .collect();
    times.sort_by(f64::total_cmp);
    Timing {
        median_s: times[times.len() / 2],
        batches: repeats,
        per_batch: number,
    }
}

/// A timing: the median seconds per call over `batches` batches of `per_batch` calls.
pub struct Timing {
    pub median_s: f64,
    pub batches: usize,
    pub per_batch: usize,
}

impl Timing {
    /// `"<variant>": median seconds per call`, `"<variant>_batches"` and
    /// `"<variant>_per_batch"`: the batches the median is over and the calls in each.
    pub fn record(&self, out: &mut Map<String, Value>, variant: &str) {
        out.insert(variant.into(), json!(self.median_s));
        out.insert(format!("{variant}_batches"), json!(self.batches));
        out.insert(format!("{variant}_per_batch"), json!(self.per_batch));
    }
}
