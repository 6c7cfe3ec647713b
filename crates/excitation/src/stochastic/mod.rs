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
    clough_penzien, clough_penzien_with, kanai_tajimi, kanai_tajimi_with, CloughPenzien,
    FilteredNoiseOptions, InitialState, Integration, KanaiTajimi,
};
pub use signals::{band_limited_white_noise, harmonic, BandLimited, Sweep, SweptSine};

/// The time grid of a generated signal (defined below the records, whose own grid it is).
pub use crate::grid::TimeGrid;

/// A target power spectral density (two-sided, (m/s^2)^2 s/rad; see the module docs).
pub trait Spectrum {
    /// S(omega), omega in rad/s (even in omega).
    fn psd(&self, omega: f64) -> f64;
    /// One-sided G(omega) = 2 S(omega) for omega >= 0.
    fn psd_one_sided(&self, omega: f64) -> f64 {
        2.0 * self.psd(omega)
    }
}
