//! Monte Carlo over perturbed buildings: a controller designed on the nominal building, run
//! on each sampled building, summarised by its stable fraction and the percentiles of its peak
//! story drifts ([`crate::stats::percentiles`]).
//!
//! The samples themselves are the caller's (a seeded `ParameterSampler` of plumb-excitation,
//! one closed loop and run per sample); [`summarise`] turns their [`SampleOutcome`]s into
//! [`MonteCarloStats`]. Failed runs count as not stable and are reported apart.
//!
//! ```
//! use plumb_assess::monte_carlo::{summarise, SampleOutcome};
//!
//! let outcomes = [
//!     SampleOutcome::Peaks(vec![0.010, 0.020]),
//!     SampleOutcome::Unstable,
//!     SampleOutcome::Peaks(vec![0.030, 0.010]),
//!     SampleOutcome::Failed("diverged".into()),
//! ];
//! let s = summarise(&outcomes, &[4.0, 4.0]);
//! assert_eq!((s.samples, s.stable, s.failed), (4, 2, 1));
//! assert_eq!(s.fraction_stable, 0.5);
//! assert_eq!(s.max_peak_drift_m.unwrap().max, 0.030);
//! assert_eq!(s.max_peak_drift_percent.unwrap().p50, 0.625); // 100 x (0.020 + 0.030) / 2 / 4
//! ```

use serde::{Deserialize, Serialize};

use crate::ida::peak_drift_ratio;
use crate::stats::{percentiles, Percentiles};

/// The outcome of one sample for one controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SampleOutcome {
    /// The closed loop is unstable on the sample.
    Unstable,
    /// The peak drift per story (m).
    Peaks(Vec<f64>),
    /// The run diverged or failed to integrate (a nonlinear loop), or the controller's design
    /// failed: the message.
    Failed(String),
}

impl SampleOutcome {
    /// The peak drifts of a stable sample.
    pub fn peaks(&self) -> Option<&Vec<f64>> {
        match self {
            Self::Peaks(p) => Some(p),
            _ => None,
        }
    }
}

/// One controller's Monte Carlo statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarloStats {
    pub samples: usize,
    pub stable: usize,
    /// `stable / samples`.
    pub fraction_stable: f64,
    /// Samples whose run failed (counted as not stable), and the first one's message.
    pub failed: usize,
    pub first_failure: Option<String>,
    /// Percentiles over the stable samples of the largest peak drift of any story (m); None
    /// when no sample is stable.
    pub max_peak_drift_m: Option<Percentiles>,
    /// Per story, percentiles of the peak drift over the stable samples (empty when none is).
    pub peak_drift_m_per_story: Vec<Percentiles>,
    /// Percentiles of the largest peak drift ratio of any story, in % of the story height (0
    /// for a sample whose drifts do not match the heights).
    pub max_peak_drift_percent: Option<Percentiles>,
    /// The largest peak drift of each stable sample, in sample order (for a histogram).
    pub max_peak_drifts_m: Vec<f64>,
}

/// The largest peak drift ratio of any story, in % of the story height (0 for lists that do
/// not match).
pub fn max_drift_percent(peak_drift_m: &[f64], heights_m: &[f64]) -> f64 {
    100.0 * peak_drift_ratio(peak_drift_m, heights_m).unwrap_or(0.0)
}

/// The statistics of one controller's sample outcomes on a building of story heights
/// `heights_m`.
pub fn summarise(outcomes: &[SampleOutcome], heights_m: &[f64]) -> MonteCarloStats {
    let stable: Vec<&Vec<f64>> = outcomes.iter().filter_map(SampleOutcome::peaks).collect();
    let failed: Vec<&str> = outcomes
        .iter()
        .filter_map(|o| match o {
            SampleOutcome::Failed(m) => Some(m.as_str()),
            _ => None,
        })
        .collect();
    let maxes: Vec<f64> = stable
        .iter()
        .map(|v| v.iter().copied().fold(0.0, f64::max))
        .collect();
    let per_story = (0..heights_m.len())
        .filter_map(|s| percentiles(stable.iter().filter_map(|v| v.get(s).copied()).collect()))
        .collect();
    MonteCarloStats {
        samples: outcomes.len(),
        stable: stable.len(),
        fraction_stable: stable.len() as f64 / outcomes.len() as f64,
        failed: failed.len(),
        first_failure: failed.first().map(|m| (*m).to_owned()),
        max_peak_drift_m: percentiles(maxes.clone()),
        peak_drift_m_per_story: per_story,
        max_peak_drift_percent: percentiles(
            stable
                .iter()
                .map(|v| max_drift_percent(v, heights_m))
                .collect(),
        ),
        max_peak_drifts_m: maxes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Drifts d_i = i / 100 m (i = 1..=101) on story 1, 2 d_i on story 2 of a 2-story
    /// building of 4 m stories: percentiles of order statistics at exact ranks (p5 = d_6,
    /// p50 = d_51, p95 = d_96), the maximum on story 2.
    #[test]
    fn percentiles_of_known_samples() {
        let mut o: Vec<SampleOutcome> = (1..=101)
            .map(|i| SampleOutcome::Peaks(vec![i as f64 / 100.0, 2.0 * i as f64 / 100.0]))
            .collect();
        o.push(SampleOutcome::Unstable);
        o.push(SampleOutcome::Failed("first".into()));
        o.push(SampleOutcome::Failed("second".into()));
        let s = summarise(&o, &[4.0, 4.0]);
        assert_eq!((s.samples, s.stable, s.failed), (104, 101, 2));
        assert_eq!(s.first_failure.as_deref(), Some("first"));
        assert_eq!(s.fraction_stable, 101.0 / 104.0);
        let m = s.max_peak_drift_m.unwrap();
        approx::assert_relative_eq!(m.p5, 0.12, max_relative = 1e-12);
        approx::assert_relative_eq!(m.p50, 1.02, max_relative = 1e-12);
        approx::assert_relative_eq!(m.p95, 1.92, max_relative = 1e-12);
        assert_eq!(m.max, 2.02);
        approx::assert_relative_eq!(s.peak_drift_m_per_story[0].p50, 0.51, max_relative = 1e-12);
        // 100 x 1.02 m / 4 m
        approx::assert_relative_eq!(
            s.max_peak_drift_percent.unwrap().p50,
            25.5,
            max_relative = 1e-12
        );
        assert_eq!(s.max_peak_drifts_m.len(), 101);
    }

    #[test]
    fn no_stable_sample_gives_no_percentiles() {
        let s = summarise(&vec![SampleOutcome::Unstable; 3], &[3.0]);
        assert_eq!((s.stable, s.fraction_stable), (0, 0.0));
        assert_eq!(s.max_peak_drift_m, None);
        assert!(s.peak_drift_m_per_story.is_empty());
    }
}
