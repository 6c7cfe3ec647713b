//! Elastic response spectra: the peak response of damped single-degree-of-freedom oscillators
//! to a ground-motion record,
//!
//! ```text
//!   u'' + 2 zeta omega u' + omega^2 u = -a_g(t),     omega = 2 pi / T,
//! ```
//!
//! computed by the exact recursion of Nigam & Jennings (1969), "Calculation of response spectra
//! from strong-motion earthquake records", *Bull. Seism. Soc. Am.* 59(2), 909-922 (in the
//! notation of Chopra, *Dynamics of Structures*, 4th ed., 2012, sec. 5.2 and table 5.2.1): the
//! record is linear between samples (the reading plumb's simulator uses too), and over each
//! step the oscillator's state advances by the closed-form solution for a linear load, so the
//! response at the samples is exact whatever the step. Peaks are read at the samples; with
//! [`SpectrumOptions::max_step_over_period`] each step is divided into equal sub-steps (the
//! record interpolated linearly, so still exact) for a finer reading of short periods.
//!
//! The closed-form coefficients lose about `eps / (omega dt)^2` to cancellation when the step
//! is short against the period (1e-11 relative at T = 8 s, dt = 0.005 s); below omega dt = 0.5
//! they are summed instead from the Taylor series of the same exact map (the phi-functions of
//! exponential integrators, phi_k(Z) = sum_j Z^j / (j + k)!), which has no cancellation there.
//!
//! ```
//! use plumb_excitation::spectrum::{pseudo_spectral_acceleration, response_spectrum};
//! use plumb_excitation::default_record;
//!
//! let elc = default_record()?;
//! // Sa(1 s, 5 %) of El Centro 1940 N-S, m/s^2
//! let sa = pseudo_spectral_acceleration(&elc, 1.0, 0.05)?;
//! let spec = response_spectrum(&elc, &[0.5, 1.0, 2.0])?;
//! assert_eq!(spec[1].psa_mps2, sa);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::error::{check, positive, ParameterError};
use crate::Record;

/// The exact one-step map of a damped oscillator under a load linear over the step (Chopra,
/// table 5.2.1, with unit mass, k = omega^2 and the load p = -a_g):
///
/// ```text
///   u[i+1] = A u[i] + B v[i] + C p[i] + D p[i+1]
///   v[i+1] = A' u[i] + B' v[i] + C' p[i] + D' p[i+1]
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NigamJennings {
    /// Natural circular frequency, rad/s.
    pub omega: f64,
    /// Damping ratio.
    pub zeta: f64,
    /// Step, s.
    pub dt: f64,
    a: f64,
    b: f64,
    c: f64,
    d: f64,
    ap: f64,
    bp: f64,
    cp: f64,
    dp: f64,
}

impl NigamJennings {
    /// The recursion of an oscillator of period `period_s` and damping ratio `zeta` (0 <= zeta
    /// < 1) at step `dt`.
    pub fn new(period_s: f64, zeta: f64, dt: f64) -> Result<Self, ParameterError> {
        positive("period", period_s)?;
        positive("dt", dt)?;
        check(
            "damping ratio",
            zeta,
            (0.0..1.0).contains(&zeta),
            "must be at least 0 and below 1 (an underdamped oscillator)",
        )?;
        let w = std::f64::consts::TAU / period_s;
        let [a, b, c, d, ap, bp, cp, dp] = if w * dt < TAYLOR_BELOW {
            taylor_coefficients(w, zeta, dt)
        } else {
            closed_form_coefficients(w, zeta, dt)
        };
        Ok(Self {
            omega: w,
            zeta,
            dt,
            a,
            b,
            c,
            d,
            ap,
            bp,
            cp,
            dp,
        })
    }

    /// The coefficients [A, B, C, D, A', B', C', D'].
    pub fn coefficients(&self) -> [f64; 8] {
        [
            self.a, self.b, self.c, self.d, self.ap, self.bp, self.cp, self.dp,
        ]
    }

    /// One step from (u, v) under the ground acceleration going linearly from `a0` to `a1`.
    #[inline]
    pub fn step(&self, u: f64, v: f64, a0: f64, a1: f64) -> (f64, f64) {
        let (p0, p1) = (-a0, -a1);
        (
            self.a * u + self.b * v + self.c * p0 + self.d * p1,
            self.ap * u + self.bp * v + self.cp * p0 + self.dp * p1,
        )
    }

    /// The oscillator's absolute (total) acceleration u'' + a_g = -2 zeta omega v - omega^2 u.
    #[inline]
    pub fn total_acceleration(&self, u: f64, v: f64) -> f64 {
        -2.0 * self.zeta * self.omega * v - self.omega * self.omega * u
    }
}

/// Below this omega dt the coefficients come from the Taylor series (see the module docs).
const TAYLOR_BELOW: f64 = 0.5;

/// Chopra's table 5.2.1 with m = 1, k = omega^2.
fn closed_form_coefficients(w: f64, zeta: f64, dt: f64) -> [f64; 8] {
    let s = (1.0 - zeta * zeta).sqrt();
    let wd = w * s;
    let e = (-zeta * w * dt).exp();
    let (sn, cs) = (wd * dt).sin_cos();
    let k = w * w;
    let zs = zeta / s;
    let wdt = w * dt;
    let a = e * (zs * sn + cs);
    let b = e * sn / wd;
    let c = (2.0 * zeta / wdt
        + e * (((1.0 - 2.0 * zeta * zeta) / (wd * dt) - zs) * sn - (1.0 + 2.0 * zeta / wdt) * cs))
        / k;
    let d = (1.0 - 2.0 * zeta / wdt
        + e * ((2.0 * zeta * zeta - 1.0) / (wd * dt) * sn + 2.0 * zeta / wdt * cs))
        / k;
    let ap = -e * w / s * sn;
    let bp = e * (cs - zs * sn);
    let cp = (-1.0 / dt + e * ((w / s + zeta / (dt * s)) * sn + cs / dt)) / k;
    let dp = (1.0 - e * (zs * sn + cs)) / (k * dt);
    [a, b, c, d, ap, bp, cp, dp]
}

/// The same map from the phi-functions' Taylor series. In y = (u, v / omega) the oscillator is
/// y' = omega F y + (0, p / omega) with F = [0 1; -1 -2 zeta], so over a step with Z = omega dt F
/// y1 = e^Z y0 + dt phi_1(Z) (0, p0 / omega) + dt phi_2(Z) (0, (p1 - p0) / omega).
fn taylor_coefficients(w: f64, zeta: f64, dt: f64) -> [f64; 8] {
    type M = [[f64; 2]; 2];
    let tau = w * dt;
    let z: M = [[0.0, tau], [-tau, -2.0 * zeta * tau]];
    let mul = |x: &M, y: &M| -> M {
        [
            [
                x[0][0] * y[0][0] + x[0][1] * y[1][0],
                x[0][0] * y[0][1] + x[0][1] * y[1][1],
            ],
            [
                x[1][0] * y[0][0] + x[1][1] * y[1][0],
                x[1][0] * y[0][1] + x[1][1] * y[1][1],
            ],
        ]
    };
    // phi_k(Z) = sum_j Z^j / (j + k)!, k = 0, 1, 2; |Z| <= 1.5 tau < 0.75, so 30 terms leave
    // less than 1e-40.
    let mut phi = [[[0.0; 2]; 2]; 3];
    let mut power: M = [[1.0, 0.0], [0.0, 1.0]];
    let mut fact = [1.0, 1.0, 0.5]; // 1 / (j + k)! at j = 0
    for j in 0..30 {
        for k in 0..3 {
            for r in 0..2 {
                for c in 0..2 {
                    phi[k][r][c] += power[r][c] * fact[k];
                }
            }
            fact[k] /= (j + k + 1) as f64;
        }
        power = mul(&power, &z);
    }
    let [e, p1, p2] = phi;
    [
        e[0][0],
        e[0][1] / w,
        dt / w * (p1[0][1] - p2[0][1]),
        dt / w * p2[0][1],
        w * e[1][0],
        e[1][1],
        dt * (p1[1][1] - p2[1][1]),
        dt * p2[1][1],
    ]
}

/// The response history of one oscillator from rest: displacement `u` (m) and velocity `v`
/// (m/s) relative to the ground at every sample (and sub-sample) of the reading.
#[derive(Debug, Clone, PartialEq)]
pub struct SdofResponse {
    /// Step of the histories, s (the record's, or a sub-step of it).
    pub dt: f64,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
}

/// Options of [`response_spectrum_with`] and [`sdof_response_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct SpectrumOptions {
    /// Damping ratio of the oscillators (default 0.05, the usual spectral damping).
    pub damping_ratio: f64,
    /// Divide each step of the record into equal sub-steps no longer than this fraction of
    /// the period (e.g. 0.01: at least 100 readings per period); `None` (default) reads the
    /// response at the record's own samples, as Nigam & Jennings do.
    pub max_step_over_period: Option<f64>,
}

impl Default for SpectrumOptions {
    fn default() -> Self {
        Self {
            damping_ratio: 0.05,
            max_step_over_period: None,
        }
    }
}

/// The peaks of one oscillator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectralPeaks {
    /// Period T, s.
    pub period_s: f64,
    /// Spectral displacement SD = max |u|, m.
    pub sd_m: f64,
    /// Peak relative velocity max |u'|, m/s.
    pub sv_mps: f64,
    /// Pseudo-spectral velocity omega SD, m/s.
    pub psv_mps: f64,
    /// Pseudo-spectral acceleration omega^2 SD, m/s^2 (the `Sa` of intensity measures).
    pub psa_mps2: f64,
    /// Peak absolute acceleration max |u'' + a_g|, m/s^2.
    pub sa_total_mps2: f64,
}

/// Number of sub-steps per record step for a period.
fn substeps(dt: f64, period_s: f64, opts: &SpectrumOptions) -> Result<usize, ParameterError> {
    let Some(f) = opts.max_step_over_period else {
        return Ok(1);
    };
    positive("max_step_over_period", f)?;
    let m = (dt / (f * period_s)).ceil().max(1.0);
    check(
        "sub-steps per record step",
        m,
        m <= 1e6,
        "would exceed 1e6 (raise max_step_over_period)",
    )?;
    Ok(m as usize)
}

/// Walks the oscillator over the record (from rest), calling `visit(u, v)` at every reading.
fn walk(
    record: &Record,
    period_s: f64,
    opts: &SpectrumOptions,
    mut visit: impl FnMut(&NigamJennings, f64, f64),
) -> Result<NigamJennings, ParameterError> {
    let m = substeps(record.dt, period_s, opts)?;
    let h = record.dt / m as f64;
    let nj = NigamJennings::new(period_s, opts.damping_ratio, h)?;
    let (mut u, mut v) = (0.0, 0.0);
    visit(&nj, u, v);
    let a = &record.accel_mps2;
    for k in 1..a.len() {
        let (a0, a1) = (a[k - 1], a[k]);
        let mut prev = a0;
        for j in 1..=m {
            // The record is linear between samples: its value at sub-step j of m.
            let next = if j == m {
                a1
            } else {
                a0 + (a1 - a0) * (j as f64 / m as f64)
            };
            (u, v) = nj.step(u, v, prev, next);
            prev = next;
            visit(&nj, u, v);
        }
    }
    Ok(nj)
}

/// [`sdof_response_with`] with the default [`SpectrumOptions`]: 5 % damping, read at the
/// record's own samples.
pub fn sdof_response(record: &Record, period_s: f64) -> Result<SdofResponse, ParameterError> {
    sdof_response_with(record, period_s, &SpectrumOptions::default())
}

/// The displacement and velocity history of the oscillator (period `period_s`, options
/// `opts`) from rest under `record`.
pub fn sdof_response_with(
    record: &Record,
    period_s: f64,
    opts: &SpectrumOptions,
) -> Result<SdofResponse, ParameterError> {
    let (mut us, mut vs) = (Vec::new(), Vec::new());
    let nj = walk(record, period_s, opts, |_, u, v| {
        us.push(u);
        vs.push(v);
    })?;
    Ok(SdofResponse {
        dt: nj.dt,
        u: us,
        v: vs,
    })
}

/// [`response_spectrum_with`] with the default [`SpectrumOptions`]: 5 % damping, read at the
/// record's own samples.
pub fn response_spectrum(
    record: &Record,
    periods: &[f64],
) -> Result<Vec<SpectralPeaks>, ParameterError> {
    response_spectrum_with(record, periods, &SpectrumOptions::default())
}

/// The elastic response spectrum of `record` at `periods` (s): SD, peak relative velocity,
/// PSV, PSA and peak absolute acceleration of each oscillator, from rest.
pub fn response_spectrum_with(
    record: &Record,
    periods: &[f64],
    opts: &SpectrumOptions,
) -> Result<Vec<SpectralPeaks>, ParameterError> {
    periods
        .iter()
        .map(|&t| {
            let (mut sd, mut sv, mut sa) = (0.0_f64, 0.0_f64, 0.0_f64);
            let nj = walk(record, t, opts, |nj, u, v| {
                sd = sd.max(u.abs());
                sv = sv.max(v.abs());
                sa = sa.max(nj.total_acceleration(u, v).abs());
            })?;
            Ok(SpectralPeaks {
                period_s: t,
                sd_m: sd,
                sv_mps: sv,
                psv_mps: nj.omega * sd,
                psa_mps2: nj.omega * nj.omega * sd,
                sa_total_mps2: sa,
            })
        })
        .collect()
}

/// The pseudo-spectral acceleration Sa(T, zeta) = omega^2 max |u| of `record`, m/s^2, read at
/// the record's samples.
pub fn pseudo_spectral_acceleration(
    record: &Record,
    period_s: f64,
    damping_ratio: f64,
) -> Result<f64, ParameterError> {
    let opts = SpectrumOptions {
        damping_ratio,
        max_step_over_period: None,
    };
    Ok(response_spectrum_with(record, &[period_s], &opts)?[0].psa_mps2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taylor_and_closed_form_agree_where_both_are_accurate() {
        for zeta in [0.0, 0.02, 0.05, 0.3, 0.9] {
            for tau in [0.3, 0.45, 0.5, 0.6, 0.7] {
                let (w, dt) = (3.7, tau / 3.7);
                let t = taylor_coefficients(w, zeta, dt);
                let c = closed_form_coefficients(w, zeta, dt);
                for (i, (x, y)) in t.iter().zip(&c).enumerate() {
                    assert!(
                        (x - y).abs() <= 1e-13 * x.abs().max(y.abs()),
                        "zeta {zeta}, omega dt {tau}, coefficient {i}: {x} vs {y}"
                    );
                }
            }
        }
    }
}
