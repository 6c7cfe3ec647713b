//! Stochastic ground motion and deterministic test inputs, each returned as a [`Record`](crate::Record).
//!
//! # PSD convention
//!
//! Every spectral density in this crate is **two-sided**, in (m/s^2)^2 s/rad, a function of the
//! circular frequency omega (rad/s) on (-inf, inf):
//!
//! variance = integral_{-inf}^{inf} S(omega) d omega,    R(tau) = integral S(omega) e^{i omega tau} d omega.
//!
//! White noise of (two-sided) intensity S0 has autocorrelation 2 pi S0 delta(tau); sampled at
//! step dt (held over the step) its samples have variance 2 pi S0 / dt. The one-sided PSD on
//! omega >= 0 is G(omega) = 2 S(omega); in Hz, G_f(f) = 4 pi S(2 pi f). [`crate::spectral`]
//! estimates spectra in this convention, and the tests compare the generators against their
//! target S(omega) with it.
//!
//! # Models
//!
//! - [`KanaiTajimi`] (Kanai 1957; Tajimi 1960): white noise through a soil filter,
//!   S(omega) = S0 (wg^4 + 4 zg^2 wg^2 omega^2) / ((wg^2 - omega^2)^2 + 4 zg^2 wg^2 omega^2).
//! - [`CloughPenzien`] (Clough & Penzien, *Dynamics of Structures*, 1975, eq. 25-49): the
//!   Kanai-Tajimi spectrum times the high-pass omega^4 / ((wf^2 - omega^2)^2 + 4 zf^2 wf^2
//!   omega^2), which removes the unbounded ground velocity and displacement variance at omega -> 0.
//! - [`BandLimited`]: S0 on omega_lo <= |omega| <= omega_hi, zero elsewhere.
//! - [`Envelope`]: uniformly modulated non-stationary motion a(t) = e(t) a_s(t) (Jennings,
//!   Housner & Tsai 1968; Saragoni & Hart 1974, in Boore's 2003 parameterisation).
//! - [`harmonic`] and [`SweptSine`] (linear and logarithmic chirps).

mod envelope;
mod filters;
mod signals;

pub use envelope::Envelope;
pub use filters::{
    clough_penzien, kanai_tajimi, CloughPenzien, FilteredNoiseOptions, InitialState, Integration,
    KanaiTajimi,
};
pub use signals::{band_limited_white_noise, harmonic, BandLimited, Sweep, SweptSine};

use crate::error::{check, positive, ParameterError};

/// A target power spectral density (two-sided, (m/s^2)^2 s/rad; see the module docs).
pub trait Spectrum {
    /// S(omega), omega in rad/s (even in omega).
    fn psd(&self, omega: f64) -> f64;
    /// One-sided G(omega) = 2 S(omega) for omega >= 0.
    fn psd_one_sided(&self, omega: f64) -> f64 {
        2.0 * self.psd(omega)
    }
}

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
