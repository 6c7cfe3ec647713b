//! Percentiles of samples (Monte Carlo outcomes, IDA fractiles): linear interpolation between
//! order statistics, position p / 100 (n - 1) in the sorted data (Hyndman & Fan 1996,
//! "Sample quantiles in statistical packages", Am. Stat. 50(4), definition 7: R's and numpy's
//! default).

use serde::{Deserialize, Serialize};

/// The percentile `p` (0 to 100) of `sorted` (ascending), by linear interpolation; 0 for no
/// data.
///
/// ```
/// assert_eq!(plumb_assess::percentile(&[1.0, 2.0, 3.0, 4.0], 50.0), 2.5);
/// ```
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let pos = p / 100.0 * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// The 5th, 50th and 95th percentiles and the largest of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Percentiles {
    pub p5: f64,
    pub p50: f64,
    pub p95: f64,
    pub max: f64,
}

/// The [`Percentiles`] of `v` (any order; sorted by `f64::total_cmp`), None for no data.
///
/// ```
/// let p = plumb_assess::percentiles((0..=100).map(f64::from).collect()).unwrap();
/// assert_eq!((p.p5, p.p50, p.p95, p.max), (5.0, 50.0, 95.0, 100.0));
/// ```
pub fn percentiles(mut v: Vec<f64>) -> Option<Percentiles> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(Percentiles {
        p5: percentile(&v, 5.0),
        p50: percentile(&v, 50.0),
        p95: percentile(&v, 95.0),
        max: *v.last().unwrap_or(&0.0),
    })
}

/// The percentile `p` of outcomes where None is a collapse (an infinite value): None when the
/// percentile falls among the collapsed (or there are no outcomes), else the interpolation of
/// [`percentile`] on the sorted values.
///
/// ```
/// use plumb_assess::stats::fractile_with_collapse;
/// let x = [Some(0.01), None, Some(0.02)];
/// assert_eq!(fractile_with_collapse(&x, 50.0), Some(0.02));
/// assert_eq!(fractile_with_collapse(&x, 84.0), None);
/// ```
pub fn fractile_with_collapse(x: &[Option<f64>], p: f64) -> Option<f64> {
    let mut v: Vec<f64> = x.iter().map(|a| a.unwrap_or(f64::INFINITY)).collect();
    v.sort_by(f64::total_cmp);
    // the interpolation of `percentile` on the finite part: infinite once it reaches a collapse
    let pos = p / 100.0 * (v.len().max(1) - 1) as f64;
    if v.is_empty() || !v[pos.ceil() as usize].is_finite() {
        return None;
    }
    Some(percentile(&v, p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_uniform_order_statistics_are_their_quantiles() {
        // n = 2001 equally spaced points on [0, 1]: definition 7's p-quantile is p / 100 exactly
        let v: Vec<f64> = (0..=2000).map(|i| i as f64 / 2000.0).rev().collect();
        let q = percentiles(v).unwrap();
        for (got, want) in [(q.p5, 0.05), (q.p50, 0.5), (q.p95, 0.95), (q.max, 1.0)] {
            assert!((got - want).abs() < 1e-15, "{got} vs {want}");
        }
        assert!(percentiles(Vec::new()).is_none());
    }

    #[test]
    fn interpolates_between_order_statistics() {
        // numpy.percentile([10, 20, 40], 75) = 30 (position 1.5)
        assert_eq!(percentile(&[10.0, 20.0, 40.0], 75.0), 30.0);
        assert_eq!(percentile(&[3.0], 95.0), 3.0);
    }

    #[test]
    fn a_collapse_above_the_fractile_does_not_change_it() {
        let x = [Some(1.0), Some(2.0), Some(3.0), None];
        // position 0.5 * 3 = 1.5: between 2 and 3
        assert_eq!(fractile_with_collapse(&x, 50.0), Some(2.5));
        // position 0.9 * 3 = 2.7: reaches the collapse
        assert_eq!(fractile_with_collapse(&x, 90.0), None);
        assert_eq!(fractile_with_collapse(&[], 50.0), None);
    }
}
