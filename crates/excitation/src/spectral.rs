//! Power spectral density estimates, in the convention of [`stochastic`](crate::stochastic):
//! the **two-sided** PSD S(omega) in (m/s^2)^2 s/rad (for a signal in m/s^2), omega in rad/s,
//! with variance = integral of S over (-inf, inf) = 2 x integral over (0, inf). The one-sided
//! PSD is G(omega) = 2 S(omega), omega >= 0.
//!
//! Estimator (Welch 1967, *IEEE Trans. Audio Electroacoust.* 15(2); Bendat & Piersol, *Random
//! Data*, 4th ed., sec. 11.5): for a segment x_0..x_{L-1} with window w,
//! S(omega_k) = dt / (2 pi sum w_n^2) |sum_n w_n x_n exp(-i omega_k n dt)|^2, omega_k = 2 pi k /
//! (L dt), averaged over segments. A white sequence of variance s^2 gives S = s^2 dt / (2 pi).

use crate::error::{check, ParameterError};
use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;

/// A PSD estimate on the frequencies 0, d_omega, ..., pi/dt (k = 0..=L/2).
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    /// Frequencies, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// Two-sided PSD at each frequency, (unit)^2 s/rad.
    pub two_sided: Vec<f64>,
    /// Number of segments averaged.
    pub segments: usize,
}

impl Psd {
    /// One-sided PSD G = 2 S (the value at 0 and at the Nyquist frequency is doubled too).
    pub fn one_sided(&self) -> Vec<f64> {
        self.two_sided.iter().map(|s| 2.0 * s).collect()
    }

    /// Frequency spacing, rad/s.
    pub fn d_omega(&self) -> f64 {
        if self.omega_rad_s.len() > 1 {
            self.omega_rad_s[1] - self.omega_rad_s[0]
        } else {
            0.0
        }
    }

    /// Mean of the estimate over omega_lo <= omega <= omega_hi, and the number of bins.
    pub fn band_mean(&self, omega_lo: f64, omega_hi: f64) -> (f64, usize) {
        let mut s = 0.0;
        let mut n = 0;
        for (w, p) in self.omega_rad_s.iter().zip(&self.two_sided) {
            if *w >= omega_lo && *w <= omega_hi {
                s += p;
                n += 1;
            }
        }
        (if n > 0 { s / n as f64 } else { 0.0 }, n)
    }

    /// Element-wise mean of several estimates on the same frequencies.
    pub fn average(estimates: &[Psd]) -> Option<Psd> {
        let first = estimates.first()?;
        let mut acc = vec![0.0; first.two_sided.len()];
        let mut segments = 0;
        for e in estimates {
            if e.two_sided.len() != acc.len() {
                return None;
            }
            for (a, v) in acc.iter_mut().zip(&e.two_sided) {
                *a += v;
            }
            segments += e.segments;
        }
        let n = estimates.len() as f64;
        Some(Psd {
            omega_rad_s: first.omega_rad_s.clone(),
            two_sided: acc.into_iter().map(|a| a / n).collect(),
            segments,
        })
    }
}

/// Data window of a segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Window {
    /// No window (the raw periodogram).
    Rectangular,
    /// Hann window 0.5 - 0.5 cos(2 pi n / L) (periodic form).
    Hann,
}

fn window_values(window: Window, len: usize) -> Vec<f64> {
    match window {
        Window::Rectangular => vec![1.0; len],
        Window::Hann => (0..len)
            .map(|n| 0.5 - 0.5 * (std::f64::consts::TAU * n as f64 / len as f64).cos())
            .collect(),
    }
}

/// Raw periodogram of the whole signal (rectangular window, one segment).
pub fn periodogram(x: &[f64], dt: f64) -> Result<Psd, ParameterError> {
    welch(x, dt, x.len(), 0, Window::Rectangular)
}

/// Welch's averaged, windowed periodogram: segments of `segment` samples overlapping by
/// `overlap` samples (`overlap < segment`); trailing samples that do not fill a segment are
/// dropped. No detrending (the processes here have zero mean).
pub fn welch(
    x: &[f64],
    dt: f64,
    segment: usize,
    overlap: usize,
    window: Window,
) -> Result<Psd, ParameterError> {
    crate::error::positive("dt", dt)?;
    check(
        "segment length",
        segment as f64,
        segment >= 2 && segment <= x.len(),
        "must be at least 2 and at most the signal length",
    )?;
    check(
        "overlap",
        overlap as f64,
        overlap < segment,
        "must be smaller than the segment length",
    )?;
    if let Some(v) = x.iter().find(|v| !v.is_finite()) {
        return Err(ParameterError {
            name: "signal sample",
            value: *v,
            requirement: "every sample must be finite",
        });
    }
    let w = window_values(window, segment);
    let w2: f64 = w.iter().map(|v| v * v).sum();
    let nfreq = segment / 2 + 1;
    let mut acc = vec![0.0; nfreq];
    let step = segment - overlap;
    let mut segments = 0;
    let mut start = 0;
    let fft = FftPlanner::<f64>::new().plan_fft_forward(segment);
    let mut buf = vec![Complex64::default(); segment];
    while start + segment <= x.len() {
        for (k, b) in buf.iter_mut().enumerate() {
            *b = Complex64::new(w[k] * x[start + k], 0.0);
        }
        fft.process(&mut buf);
        for (a, b) in acc.iter_mut().zip(&buf) {
            *a += b.norm_sqr();
        }
        segments += 1;
        start += step;
    }
    let scale = dt / (std::f64::consts::TAU * w2 * segments as f64);
    let d_omega = std::f64::consts::TAU / (segment as f64 * dt);
    Ok(Psd {
        omega_rad_s: (0..nfreq).map(|k| k as f64 * d_omega).collect(),
        two_sided: acc.into_iter().map(|a| a * scale).collect(),
        segments,
    })
}
