//! The [`Record`] type: a uniformly sampled ground acceleration, and its operations (PGA scaling,
//! linear resampling, time windows, interpolation).

use std::path::PathBuf;

use crate::error::RecordError;
use crate::grid::TimeGrid;

/// Standard gravity, m/s^2 (the conventional value, CGPM 1901), used to convert records in g.
pub const G: f64 = 9.80665;

/// Units of an acceleration record on file. Inside plumb every record is in m/s^2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Units {
    /// Multiples of standard gravity [`G`] = 9.80665 m/s^2.
    G,
    /// m/s^2.
    Mps2,
    /// cm/s^2 (gal).
    Cmps2,
    /// mm/s^2.
    Mmps2,
    /// in/s^2 (the international inch, 0.0254 m).
    Inps2,
    /// ft/s^2 (the international foot, 0.3048 m).
    Ftps2,
}

/// The lengths an acceleration unit can be written in, longest name first (`mm` before `m`),
/// with their size in metres (the inch and foot as defined in 1959: 0.0254 m, 0.3048 m).
const LENGTHS: [(&str, Units); 6] = [
    ("inch", Units::Inps2),
    ("mm", Units::Mmps2),
    ("cm", Units::Cmps2),
    ("in", Units::Inps2),
    ("ft", Units::Ftps2),
    ("m", Units::Mps2),
];

/// "per second squared" as written after a length: `/s2` (from `/s^2`, `/sec^2`, `_s2`),
/// `/s/s`, `ps2` (`mps2`), `s-2` (`m s^-2`, `m.s-2`, `m*s^-2`).
const PER_SECOND_SQUARED: [&str; 6] = ["/s2", "/s/s", "ps2", "s-2", ".s-2", "*s-2"];

impl Units {
    /// The factor that converts a value in these units to m/s^2.
    pub fn to_mps2(self) -> f64 {
        match self {
            Units::G => G,
            Units::Mps2 => 1.0,
            Units::Cmps2 => 0.01,
            Units::Mmps2 => 0.001,
            Units::Inps2 => 0.0254,
            Units::Ftps2 => 0.3048,
        }
    }

    /// Parses a unit name as written in configuration files and column headers: `g`, `gal`,
    /// or a length (`m`, `cm`, `mm`, `in`, `ft`) per second squared written in any of the
    /// common ways: `m/s^2`, `m/s2`, `m/s/s`, `m/sec^2`, `m/s**2`, `m/s²`, `mps2`, `m_s2` (a
    /// column name's `_` for `/`), `m s^-2`, `m.s-2`. Case-insensitive; spaces ignored.
    pub fn parse(text: &str) -> Option<Units> {
        let t: String = text
            .trim()
            .to_lowercase()
            .chars()
            .filter(|c| !c.is_whitespace())
            .map(|c| if c == '_' { '/' } else { c })
            .collect();
        let t = t
            .replace('\u{b2}', "2")
            .replace("**", "")
            .replace('^', "")
            .replace("sec", "s");
        match t.as_str() {
            "g" => return Some(Units::G),
            "gal" => return Some(Units::Cmps2),
            _ => {}
        }
        LENGTHS.iter().find_map(|&(length, units)| {
            let rest = t.strip_prefix(length)?;
            PER_SECOND_SQUARED.contains(&rest).then_some(units)
        })
    }
}

impl std::fmt::Display for Units {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Units::G => "g",
            Units::Mps2 => "m/s^2",
            Units::Cmps2 => "cm/s^2",
            Units::Mmps2 => "mm/s^2",
            Units::Inps2 => "in/s^2",
            Units::Ftps2 => "ft/s^2",
        })
    }
}

/// A ground acceleration sampled at a uniform step, the first sample at t = 0.
///
/// Between samples the record is taken as linear (the hold plumb's exact simulator assumes).
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// A name for reports: the file stem for records read from a file.
    pub name: String,
    /// Time step, s (positive, finite).
    pub dt: f64,
    /// Acceleration samples, m/s^2; sample k at t = k dt.
    pub accel_mps2: Vec<f64>,
    /// The file the record was read from, if any.
    pub source: Option<PathBuf>,
}

impl Record {
    /// A record from samples in m/s^2, checked: `dt` positive and finite, at least one sample,
    /// every sample finite.
    pub fn new(
        name: impl Into<String>,
        dt: f64,
        accel_mps2: Vec<f64>,
    ) -> Result<Record, RecordError> {
        let name = name.into();
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(invalid(&name, "dt", dt, "must be positive and finite"));
        }
        if accel_mps2.is_empty() {
            return Err(invalid(
                &name,
                "number of samples",
                0.0,
                "must be at least 1",
            ));
        }
        if let Some(v) = accel_mps2.iter().find(|v| !v.is_finite()) {
            return Err(invalid(&name, "sample", *v, "every sample must be finite"));
        }
        Ok(Record {
            name,
            dt,
            accel_mps2,
            source: None,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.accel_mps2.len()
    }

    /// True if the record has no samples (never the case for a record from [`Record::new`] or a
    /// reader).
    pub fn is_empty(&self) -> bool {
        self.accel_mps2.is_empty()
    }

    /// Sample times k dt, s, from 0.
    pub fn times(&self) -> Vec<f64> {
        (0..self.len()).map(|k| k as f64 * self.dt).collect()
    }

    /// The record's time grid (for generating f(t), noise, ... on the same samples).
    pub fn grid(&self) -> TimeGrid {
        TimeGrid {
            dt: self.dt,
            n: self.len(),
        }
    }

    /// Time of the last sample, (len - 1) dt, s.
    pub fn duration(&self) -> f64 {
        self.len().saturating_sub(1) as f64 * self.dt
    }

    /// Peak ground acceleration max |a|, m/s^2.
    pub fn pga(&self) -> f64 {
        self.accel_mps2.iter().fold(0.0_f64, |m, a| m.max(a.abs()))
    }

    /// Peak ground acceleration in g.
    pub fn pga_g(&self) -> f64 {
        self.pga() / G
    }

    /// Time of the peak |a|, s (the first if several).
    pub fn pga_time(&self) -> f64 {
        let mut best = (0usize, 0.0f64);
        for (k, a) in self.accel_mps2.iter().enumerate() {
            if a.abs() > best.1 {
                best = (k, a.abs());
            }
        }
        best.0 as f64 * self.dt
    }

    /// Root mean square of the samples, m/s^2.
    pub fn rms(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        (self.accel_mps2.iter().map(|a| a * a).sum::<f64>() / self.len() as f64).sqrt()
    }

    /// The record multiplied by `factor` (finite).
    pub fn scaled(&self, factor: f64) -> Result<Record, RecordError> {
        if !factor.is_finite() {
            return Err(invalid(
                &self.name,
                "scale factor",
                factor,
                "must be finite",
            ));
        }
        Ok(Record {
            name: self.name.clone(),
            dt: self.dt,
            accel_mps2: self.accel_mps2.iter().map(|a| a * factor).collect(),
            source: self.source.clone(),
        })
    }

    /// The record scaled so that its PGA equals `pga_mps2` (m/s^2, non-negative and finite).
    /// Errors on a record that is zero everywhere.
    pub fn scaled_to_pga(&self, pga_mps2: f64) -> Result<Record, RecordError> {
        if !(pga_mps2 >= 0.0 && pga_mps2.is_finite()) {
            return Err(invalid(
                &self.name,
                "target PGA",
                pga_mps2,
                "must be non-negative and finite (m/s^2)",
            ));
        }
        let pga = self.pga();
        if pga <= 0.0 {
            return Err(invalid(
                &self.name,
                "PGA",
                pga,
                "a record that is zero everywhere cannot be scaled to a PGA",
            ));
        }
        self.scaled(pga_mps2 / pga)
    }

    /// A record sampled at the uniform step `dt`, `t = 0, dt, ..., t_end`, from the
    /// piecewise-linear interpolant of points `(times[i], values[i])` (m/s^2; times strictly
    /// increasing, not necessarily uniform), zero after the last point and before the first:
    /// how Simulink's From File block (linear interpolation) feeds the ASCE benchmark's
    /// records, which are not all uniformly sampled. At most 1e9 samples.
    ///
    /// ```
    /// use plumb_excitation::Record;
    ///
    /// // a triangle 0 -> 1 -> 0 over irregular points, sampled every 0.25 s to 2 s
    /// let r = Record::from_points("tri", &[0.0, 0.6, 1.0], &[0.0, 1.2, 0.0], 0.25, 2.0)?;
    /// assert_eq!(r.len(), 9);
    /// assert!((r.accel_mps2[1] - 0.5).abs() < 1e-15); // t = 0.25: 1.2 * 0.25 / 0.6
    /// assert!((r.accel_mps2[3] - 0.75).abs() < 1e-15); // t = 0.75: 1.2 * 0.25 / 0.4
    /// assert_eq!(r.accel_mps2[8], 0.0);
    /// # Ok::<(), plumb_excitation::RecordError>(())
    /// ```
    pub fn from_points(
        name: impl Into<String>,
        times: &[f64],
        values: &[f64],
        dt: f64,
        t_end: f64,
    ) -> Result<Record, RecordError> {
        let name = name.into();
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(invalid(&name, "dt", dt, "must be positive and finite"));
        }
        if !(t_end >= 0.0 && t_end.is_finite()) {
            return Err(invalid(
                &name,
                "t_end",
                t_end,
                "must be non-negative and finite",
            ));
        }
        if times.len() != values.len() || times.is_empty() {
            return Err(invalid(
                &name,
                "number of points",
                times.len() as f64,
                "times and values must be non-empty and of the same length",
            ));
        }
        if let Some(v) = times.iter().chain(values).find(|v| !v.is_finite()) {
            return Err(invalid(
                &name,
                "point",
                *v,
                "every time and value must be finite",
            ));
        }
        if let Some(w) = times.windows(2).find(|w| w[1] <= w[0]) {
            return Err(invalid(
                &name,
                "time",
                w[1],
                "times must be strictly increasing",
            ));
        }
        let steps = (t_end / dt * (1.0 + 1e-12) + 1e-9).floor();
        if steps > 1e9 {
            return Err(invalid(&name, "dt", dt, "would give more than 1e9 samples"));
        }
        let n = steps as usize + 1;
        let mut out = Vec::with_capacity(n);
        let mut seg = 0;
        let last = times.len() - 1;
        for k in 0..n {
            let t = k as f64 * dt;
            let v = if t < times[0] || t > times[last] {
                0.0
            } else {
                while seg + 1 < last && times[seg + 1] <= t {
                    seg += 1;
                }
                if seg == last {
                    values[last]
                } else {
                    let (t0, t1) = (times[seg], times[seg + 1]);
                    let f = (t - t0) / (t1 - t0);
                    values[seg] + f.min(1.0) * (values[seg + 1] - values[seg])
                }
            };
            out.push(v);
        }
        Ok(Record {
            name,
            dt,
            accel_mps2: out,
            source: None,
        })
    }

    /// Acceleration at time `t` by linear interpolation between samples; 0 outside
    /// [0, duration] (the ground is at rest before and after the record).
    pub fn value_at(&self, t: f64) -> f64 {
        if !t.is_finite() || t < 0.0 || self.is_empty() {
            return 0.0;
        }
        let s = t / self.dt;
        let k = s.floor();
        let last = self.len() - 1;
        if k as usize >= last {
            // at (or within rounding of) the last sample, else after the record
            return if (s - last as f64).abs() <= 1e-9 * (1.0 + s) {
                self.accel_mps2[last]
            } else {
                0.0
            };
        }
        let i = k as usize;
        let frac = s - k;
        self.accel_mps2[i] + frac * (self.accel_mps2[i + 1] - self.accel_mps2[i])
    }

    /// The record resampled at step `dt` by linear interpolation (samples at k dt for
    /// k dt <= duration). Reproduces a signal linear between the original samples exactly.
    ///
    /// Downsampling by linear interpolation does not low-pass filter: content above the new
    /// Nyquist frequency pi/dt aliases. Downsample only records whose content is below it.
    pub fn resampled(&self, dt: f64) -> Result<Record, RecordError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(invalid(&self.name, "dt", dt, "must be positive and finite"));
        }
        let dur = self.duration();
        // number of new steps, tolerant to rounding of dur/dt
        let steps = (dur / dt * (1.0 + 1e-12) + 1e-9).floor();
        if steps > 1e9 {
            return Err(invalid(
                &self.name,
                "dt",
                dt,
                "would give more than 1e9 samples",
            ));
        }
        let n = steps as usize + 1;
        let accel = (0..n).map(|k| self.value_at(k as f64 * dt)).collect();
        Ok(Record {
            name: self.name.clone(),
            dt,
            accel_mps2: accel,
            source: self.source.clone(),
        })
    }

    /// The samples with t0 <= t <= t1 (to 1e-9 of a step), re-timed to start at 0. `t1` beyond
    /// the end of the record (also `f64::INFINITY`) means "to the end". Errors if t0 is negative
    /// or beyond the last sample, or t1 < t0.
    pub fn window(&self, t0: f64, t1: f64) -> Result<Record, RecordError> {
        if !(t0 >= 0.0 && t0.is_finite()) {
            return Err(invalid(
                &self.name,
                "window start",
                t0,
                "must be >= 0 and finite",
            ));
        }
        if t1.is_nan() || t1 < t0 {
            return Err(invalid(
                &self.name,
                "window end",
                t1,
                "must not be before the window start",
            ));
        }
        let eps = 1e-9;
        let i0 = (t0 / self.dt - eps).ceil().max(0.0) as usize;
        let last = self.len() - 1;
        if i0 > last {
            return Err(invalid(
                &self.name,
                "window start",
                t0,
                "is after the last sample of the record",
            ));
        }
        let i1 = if t1 / self.dt + eps >= last as f64 {
            last
        } else {
            (t1 / self.dt + eps).floor() as usize
        };
        if i1 < i0 {
            return Err(invalid(
                &self.name,
                "window end",
                t1,
                "the window holds no sample",
            ));
        }
        Ok(Record {
            name: self.name.clone(),
            dt: self.dt,
            accel_mps2: self.accel_mps2[i0..=i1].to_vec(),
            source: self.source.clone(),
        })
    }

    /// The record followed by zeros up to time `t_end` (free vibration after the shaking).
    /// A `t_end` at or before the last sample returns the record unchanged.
    pub fn padded_to(&self, t_end: f64) -> Result<Record, RecordError> {
        if !(t_end >= 0.0 && t_end.is_finite()) {
            return Err(invalid(
                &self.name,
                "t_end",
                t_end,
                "must be >= 0 and finite",
            ));
        }
        let steps = (t_end / self.dt + 1e-9).floor();
        if steps > 1e9 {
            return Err(invalid(
                &self.name,
                "t_end",
                t_end,
                "would give more than 1e9 samples",
            ));
        }
        let mut out = self.clone();
        let n = steps as usize + 1;
        if n > out.accel_mps2.len() {
            out.accel_mps2.resize(n, 0.0);
        }
        Ok(out)
    }

    /// The record in units `units` (for writing or plotting).
    pub fn in_units(&self, units: Units) -> Vec<f64> {
        let f = 1.0 / units.to_mps2();
        self.accel_mps2.iter().map(|a| a * f).collect()
    }
}

pub(crate) fn invalid(
    record: &str,
    name: &'static str,
    value: f64,
    requirement: &'static str,
) -> RecordError {
    RecordError::InvalidParameter {
        record: record.to_string(),
        name,
        value,
        requirement,
    }
}
