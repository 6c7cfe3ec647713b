//! A uniform time grid, the samples on which records, stochastic ground motion, f(t) and
//! noise are generated (below both the records and the generators, which use it).

use crate::error::{check, positive, ParameterError};

/// A uniform time grid: `n` samples at t = k dt, k = 0..n.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeGrid {
    /// Step, s.
    pub dt: f64,
    /// Number of samples.
    pub n: usize,
}

impl TimeGrid {
    /// The grid 0, dt, ..., up to `duration` (floor(duration/dt) + 1 samples, to 1e-9 of a step).
    pub fn new(dt: f64, duration: f64) -> Result<TimeGrid, ParameterError> {
        positive("dt", dt)?;
        check(
            "duration",
            duration,
            duration >= 0.0,
            "must be non-negative and finite",
        )?;
        let steps = (duration / dt + 1e-9).floor();
        check(
            "duration / dt",
            steps,
            steps < 1e9,
            "would give more than 1e9 samples",
        )?;
        Ok(TimeGrid {
            dt,
            n: steps as usize + 1,
        })
    }

    /// A grid of `n` samples (n >= 1).
    pub fn with_len(dt: f64, n: usize) -> Result<TimeGrid, ParameterError> {
        positive("dt", dt)?;
        check("number of samples", n as f64, n >= 1, "must be at least 1")?;
        Ok(TimeGrid { dt, n })
    }

    /// Time of the last sample, (n - 1) dt.
    pub fn duration(&self) -> f64 {
        self.n.saturating_sub(1) as f64 * self.dt
    }

    /// The sample times.
    pub fn times(&self) -> Vec<f64> {
        (0..self.n).map(|k| k as f64 * self.dt).collect()
    }

    pub(crate) fn validate(&self) -> Result<(), ParameterError> {
        positive("dt", self.dt)?;
        check(
            "number of samples",
            self.n as f64,
            self.n >= 1,
            "must be at least 1",
        )
    }
}
