//! Band-limited white noise, harmonic and swept-sine inputs.

use super::{Spectrum, TimeGrid};
use crate::error::{check, finite, non_negative, positive, ParameterError};
use crate::record::Record;
use crate::rng::{domain, normal, stream};
use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;

/// Band-limited white noise: two-sided PSD S0 on omega_lo <= |omega| <= omega_hi (rad/s),
/// zero elsewhere; variance 2 S0 (omega_hi - omega_lo).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandLimited {
    /// Two-sided PSD level, (m/s^2)^2 s/rad.
    pub s0: f64,
    /// Lower band edge, rad/s (>= 0).
    pub omega_lo: f64,
    /// Upper band edge, rad/s (<= pi / dt of the grid).
    pub omega_hi: f64,
}

impl BandLimited {
    /// Checks S0 >= 0 and 0 <= omega_lo < omega_hi.
    pub fn validate(&self) -> Result<(), ParameterError> {
        non_negative("S0", self.s0)?;
        non_negative("omega_lo", self.omega_lo)?;
        check(
            "omega_hi",
            self.omega_hi,
            self.omega_hi > self.omega_lo,
            "must exceed omega_lo and be finite",
        )
    }

    /// Variance 2 S0 (omega_hi - omega_lo).
    pub fn variance(&self) -> f64 {
        2.0 * self.s0 * (self.omega_hi - self.omega_lo)
    }
}

impl Spectrum for BandLimited {
    fn psd(&self, omega: f64) -> f64 {
        let w = omega.abs();
        if w >= self.omega_lo && w <= self.omega_hi {
            self.s0
        } else {
            0.0
        }
    }
}

/// Band-limited white noise on `grid`, reproducible from `seed`, by the spectral representation
/// (Shinozuka & Deodatis 1991, *Appl. Mech. Rev.* 44(4), eq. 45 with random Gaussian
/// amplitudes, which makes the process exactly Gaussian):
/// a(t) = sum_k A_k cos(omega_k t) + B_k sin(omega_k t), A_k, B_k ~ N(0, 2 S0 d_omega), on the
/// frequencies omega_k = k d_omega of the band, d_omega = 2 pi / (M dt), M the smallest power
/// of two not below 2 n; summed by an inverse FFT. The band must lie below the Nyquist frequency pi / dt and
/// contain at least one grid frequency.
pub fn band_limited_white_noise(
    band: &BandLimited,
    grid: TimeGrid,
    seed: u64,
) -> Result<Record, ParameterError> {
    band.validate()?;
    grid.validate()?;
    let nyquist = std::f64::consts::PI / grid.dt;
    check(
        "omega_hi",
        band.omega_hi,
        band.omega_hi <= nyquist * (1.0 + 1e-12),
        "must not exceed the Nyquist frequency pi/dt of the grid",
    )?;
    let m = (2 * grid.n).next_power_of_two().max(2);
    let d_omega = std::f64::consts::TAU / (m as f64 * grid.dt);
    let k_lo = (band.omega_lo / d_omega - 1e-9).ceil() as usize;
    let k_hi = ((band.omega_hi / d_omega + 1e-9).floor() as usize).min(m / 2);
    check(
        "band width",
        band.omega_hi - band.omega_lo,
        k_hi >= k_lo,
        "the band holds no frequency of the grid 2 pi / (M dt): lengthen the record",
    )?;
    let mut rng = stream(seed, domain::BAND_LIMITED, 0);
    let mut z = vec![Complex64::default(); m];
    for k in k_lo..=k_hi {
        // end points of the two-sided grid (k = 0 and the Nyquist bin) carry half the width
        let half = k == 0 || k == m / 2;
        let var = if half {
            band.s0 * d_omega
        } else {
            2.0 * band.s0 * d_omega
        };
        let sd = var.sqrt();
        let (a, b) = (sd * normal(&mut rng), sd * normal(&mut rng));
        if half {
            z[k] = Complex64::new(a, 0.0);
        } else {
            // a cos + b sin = Re((a - i b) e^{i w t}) = (Z e^{iwt} + conj(Z) e^{-iwt}), Z = (a - ib)/2
            z[k] = Complex64::new(0.5 * a, -0.5 * b);
            z[m - k] = Complex64::new(0.5 * a, 0.5 * b);
        }
    }
    // the unnormalised inverse DFT: x_t = sum_k Z_k e^{i w_k t}
    FftPlanner::<f64>::new().plan_fft_inverse(m).process(&mut z);
    let accel = z[..grid.n].iter().map(|v| v.re).collect();
    Ok(Record {
        name: format!("band-limited-seed{seed}"),
        dt: grid.dt,
        accel_mps2: accel,
        source: None,
    })
}

/// A harmonic ground acceleration a(t) = amplitude sin(omega t + phase) on `grid`.
pub fn harmonic(
    amplitude: f64,
    omega: f64,
    phase: f64,
    grid: TimeGrid,
) -> Result<Record, ParameterError> {
    finite("amplitude", amplitude)?;
    non_negative("omega", omega)?;
    finite("phase", phase)?;
    grid.validate()?;
    Ok(Record {
        name: format!("harmonic-{omega}rad_s"),
        dt: grid.dt,
        accel_mps2: (0..grid.n)
            .map(|k| amplitude * (omega * k as f64 * grid.dt + phase).sin())
            .collect(),
        source: None,
    })
}

/// Frequency law of a swept sine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sweep {
    /// omega(t) = omega_start + (omega_end - omega_start) t / T.
    Linear,
    /// omega(t) = omega_start (omega_end / omega_start)^(t / T) (exponential / logarithmic chirp).
    Log,
}

/// A swept sine a(t) = amplitude sin(theta(t)), theta' = omega(t), theta(0) = 0, sweeping from
/// omega_start at t = 0 to omega_end at t = T, T the duration of the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweptSine {
    /// Amplitude, m/s^2.
    pub amplitude: f64,
    /// Start frequency, rad/s.
    pub omega_start: f64,
    /// End frequency, rad/s.
    pub omega_end: f64,
    /// Frequency law.
    pub sweep: Sweep,
}

impl SweptSine {
    /// Checks the parameters (log sweeps need positive frequencies).
    pub fn validate(&self) -> Result<(), ParameterError> {
        finite("amplitude", self.amplitude)?;
        match self.sweep {
            Sweep::Linear => {
                non_negative("omega_start", self.omega_start)?;
                non_negative("omega_end", self.omega_end)
            }
            Sweep::Log => {
                positive("omega_start", self.omega_start)?;
                positive("omega_end", self.omega_end)
            }
        }
    }

    /// Instantaneous frequency omega(t), rad/s, for a sweep of duration `t_total`.
    pub fn omega_at(&self, t: f64, t_total: f64) -> f64 {
        let s = if t_total > 0.0 { t / t_total } else { 0.0 };
        match self.sweep {
            Sweep::Linear => self.omega_start + (self.omega_end - self.omega_start) * s,
            Sweep::Log => self.omega_start * (self.omega_end / self.omega_start).powf(s),
        }
    }

    /// Phase theta(t) for a sweep of duration `t_total`.
    pub fn phase_at(&self, t: f64, t_total: f64) -> f64 {
        let (w0, w1) = (self.omega_start, self.omega_end);
        if t_total <= 0.0 {
            return w0 * t;
        }
        match self.sweep {
            Sweep::Linear => w0 * t + (w1 - w0) * t * t / (2.0 * t_total),
            Sweep::Log => {
                let lr = (w1 / w0).ln();
                if lr.abs() < 1e-12 {
                    w0 * t
                } else {
                    w0 * t_total / lr * ((lr * t / t_total).exp() - 1.0)
                }
            }
        }
    }

    /// The sweep on `grid`.
    pub fn generate(&self, grid: TimeGrid) -> Result<Record, ParameterError> {
        self.validate()?;
        grid.validate()?;
        let t_total = grid.duration();
        Ok(Record {
            name: format!("sweep-{}-{}rad_s", self.omega_start, self.omega_end),
            dt: grid.dt,
            accel_mps2: (0..grid.n)
                .map(|k| self.amplitude * self.phase_at(k as f64 * grid.dt, t_total).sin())
                .collect(),
            source: None,
        })
    }
}
