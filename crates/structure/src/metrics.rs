//! Response metrics from time histories.
//!
//! A history is `&[Vec<f64>]` with **one `Vec` per signal** (floor, story or actuator, floor 1
//! first), each holding that signal's samples over time (the layout `plumb-sim` returns and
//! `lsim` takes). All signals of one history must have the same, nonzero number of samples and
//! only finite values; otherwise a typed error names the history, signal and step.
//! RMS values assume uniform sampling: sqrt(mean(x_k^2)) over all samples.

use serde::{Deserialize, Serialize};

use crate::StructureError;

/// Checks a history: nonempty, rectangular, finite. Returns the number of samples.
/// plumb-dense's [`plumb_dense::validate_history`], the one rule (its error as
/// [`StructureError::History`]).
pub fn validate_history(h: &[Vec<f64>], what: &'static str) -> Result<usize, StructureError> {
    Ok(plumb_dense::validate_history(h, what)?)
}

/// Peak absolute value of each signal.
pub fn peaks(h: &[Vec<f64>], what: &'static str) -> Result<Vec<f64>, StructureError> {
    validate_history(h, what)?;
    Ok(h.iter()
        .map(|s| s.iter().fold(0.0f64, |a, v| a.max(v.abs())))
        .collect())
}

/// Root-mean-square of each signal.
pub fn rms(h: &[Vec<f64>], what: &'static str) -> Result<Vec<f64>, StructureError> {
    let len = validate_history(h, what)?;
    Ok(h.iter()
        .map(|s| (s.iter().map(|v| v * v).sum::<f64>() / len as f64).sqrt())
        .collect())
}

/// Drift histories from floor displacement histories: drift_j = q_j - q_{j-1}, q_0 = 0.
pub fn drifts_from_displacements(q: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, StructureError> {
    validate_history(q, "displacement")?;
    Ok((0..q.len())
        .map(|j| {
            if j == 0 {
                q[0].clone()
            } else {
                q[j].iter().zip(&q[j - 1]).map(|(a, b)| a - b).collect()
            }
        })
        .collect())
}

/// Drift ratios drift_j / h_j (dimensionless) of per-story drifts (e.g. peaks).
pub fn drift_ratios(drifts: &[f64], heights: &[f64]) -> Result<Vec<f64>, StructureError> {
    check_values(drifts, "drifts")?;
    check_heights(heights, drifts.len())?;
    Ok(drifts.iter().zip(heights).map(|(d, h)| d / h).collect())
}

fn check_values(v: &[f64], what: &'static str) -> Result<(), StructureError> {
    if v.is_empty() {
        return Err(StructureError::Empty { what });
    }
    crate::la::check_list(v, what)
}

fn check_heights(heights: &[f64], n: usize) -> Result<(), StructureError> {
    if heights.len() != n {
        return Err(StructureError::Length {
            what: "heights",
            expected: n,
            found: heights.len(),
        });
    }
    crate::la::check_positive_list(heights, "heights")
}

/// How the computed drifts of a response history become the design story drifts checked
/// against the allowed drift (ASCE 7-16).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum DriftProcedure {
    /// A linear response history of the unreduced ground motion (ASCE 7-16 §12.9.2, scaled as
    /// the modal responses of §12.9.1.2): the forces and drifts are scaled by Ie / R to the
    /// design level, then the drifts amplified by Cd / Ie (§12.8.6) for the inelastic drift:
    /// in all, `delta = (Cd / R) delta_e`.
    #[default]
    LinearResponseHistory,
    /// A nonlinear response history (ASCE 7-16 chapter 16): the inelastic behaviour is in the
    /// model, so R and Cd are not applied (commentary C16.1.1): `delta = delta_e`.
    NonlinearResponseHistory,
}

impl DriftProcedure {
    /// The keyword in outputs: `linear_response_history`, `nonlinear_response_history`.
    pub fn keyword(self) -> &'static str {
        match self {
            Self::LinearResponseHistory => "linear_response_history",
            Self::NonlinearResponseHistory => "nonlinear_response_history",
        }
    }
}

/// Options of the drift-code check. Deserialises with missing fields taking the defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct DriftCheckOptions {
    /// Deflection amplification factor Cd. Default 5.5, the ASCE 7-16 Table 12.2-1 value for
    /// a steel special moment frame (the seed does not give Cd; this is a documented choice,
    /// set it for other lateral systems).
    pub cd: f64,
    /// Response modification coefficient R. Default 8, the same table's steel special moment
    /// frame (with Cd = 5.5). `r = 1` gives the seed's eq. 16-17, `delta = Cd delta_e`.
    pub r: f64,
    /// Importance factor Ie. Default 1 (risk category I or II); it scales the forces by
    /// Ie / R and the drifts back by 1 / Ie, so the drift check does not depend on it.
    pub ie: f64,
    /// How the history's drifts become design drifts. Default: a linear response history.
    pub procedure: DriftProcedure,
    /// Allowed design story drift as a fraction of story height. Default 0.015 (the seed's
    /// eq. 17: delta <= 0.015 h_j; ASCE 7-16 Table 12.12-1, risk category III, "all other
    /// structures").
    pub limit_ratio: f64,
}

impl Default for DriftCheckOptions {
    fn default() -> Self {
        Self {
            cd: 5.5,
            r: 8.0,
            ie: 1.0,
            procedure: DriftProcedure::LinearResponseHistory,
            limit_ratio: 0.015,
        }
    }
}

impl DriftCheckOptions {
    /// The factor from a computed drift to the design drift: `(Ie / R) (Cd / Ie)` for a
    /// linear response history, 1 for a nonlinear one.
    pub fn amplification(&self) -> f64 {
        match self.procedure {
            DriftProcedure::LinearResponseHistory => (self.ie / self.r) * (self.cd / self.ie),
            DriftProcedure::NonlinearResponseHistory => 1.0,
        }
    }

    /// The same options for a response history of `procedure`.
    pub fn with_procedure(mut self, procedure: DriftProcedure) -> Self {
        self.procedure = procedure;
        self
    }
}

/// The drift check of one story.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DriftCheck {
    /// Story number, 1-based.
    pub story: usize,
    /// Peak drift of the response history |delta_e| (m).
    pub elastic_drift: f64,
    /// Design story drift delta = amplification |delta_e| (m): `(Cd / R) |delta_e|` for a
    /// linear response history, `|delta_e|` for a nonlinear one.
    pub inelastic_drift: f64,
    /// Allowed drift limit_ratio * h_j (m).
    pub allowed: f64,
    /// delta / allowed (passes when <= 1).
    pub ratio: f64,
    /// delta <= allowed.
    pub passes: bool,
}

/// [`drift_check_with`] with the default [`DriftCheckOptions`]: a linear response history of
/// a steel special moment frame (Cd = 5.5, R = 8, Ie = 1), limit 0.015 h.
pub fn drift_check(
    peak_elastic_drifts: &[f64],
    heights: &[f64],
) -> Result<Vec<DriftCheck>, StructureError> {
    drift_check_with(peak_elastic_drifts, heights, &DriftCheckOptions::default())
}

/// The drift-code check of ASCE 7-16 for a response history (the seed's eq. 16-17 with
/// `r = 1`): delta = amplification |delta_e| <= limit_ratio h_j for each story j, delta_e the
/// peak drift of the history, the amplification of [`DriftCheckOptions::amplification`].
pub fn drift_check_with(
    peak_elastic_drifts: &[f64],
    heights: &[f64],
    opts: &DriftCheckOptions,
) -> Result<Vec<DriftCheck>, StructureError> {
    check_values(peak_elastic_drifts, "peak elastic drifts")?;
    check_heights(heights, peak_elastic_drifts.len())?;
    crate::la::check_positive_list(&[opts.cd], "drift check cd")?;
    crate::la::check_positive_list(&[opts.r], "drift check r")?;
    crate::la::check_positive_list(&[opts.ie], "drift check ie")?;
    crate::la::check_positive_list(&[opts.limit_ratio], "drift check limit_ratio")?;
    let amplification = opts.amplification();
    Ok(peak_elastic_drifts
        .iter()
        .zip(heights)
        .enumerate()
        .map(|(j, (d, h))| {
            let elastic = d.abs();
            let inelastic = amplification * elastic;
            let allowed = opts.limit_ratio * h;
            DriftCheck {
                story: j + 1,
                elastic_drift: elastic,
                inelastic_drift: inelastic,
                allowed,
                ratio: inelastic / allowed,
                passes: inelastic <= allowed,
            }
        })
        .collect())
}

/// Ratios response / baseline, element by element (0 where both are zero).
pub fn ratios_to_baseline(response: &[f64], baseline: &[f64]) -> Result<Vec<f64>, StructureError> {
    check_values(response, "response")?;
    check_values(baseline, "baseline")?;
    if response.len() != baseline.len() {
        return Err(StructureError::Length {
            what: "baseline",
            expected: response.len(),
            found: baseline.len(),
        });
    }
    response
        .iter()
        .zip(baseline)
        .enumerate()
        .map(|(i, (&r, &b))| {
            if b == 0.0 {
                if r == 0.0 {
                    Ok(0.0)
                } else {
                    Err(StructureError::ZeroBaseline {
                        what: "ratio to baseline",
                        index: i + 1,
                        value: r,
                    })
                }
            } else {
                Ok(r / b)
            }
        })
        .collect()
}

/// Reductions relative to a baseline, in %: 100 (1 - response / baseline) (positive = the
/// response is smaller).
pub fn reductions_percent(response: &[f64], baseline: &[f64]) -> Result<Vec<f64>, StructureError> {
    Ok(ratios_to_baseline(response, baseline)?
        .into_iter()
        .map(|r| 100.0 * (1.0 - r))
        .collect())
}

/// Actuator utilisation |peak force| / capacity per actuator (both in N; > 1 exceeds the
/// capacity).
pub fn capacity_ratios(
    peak_force_n: &[f64],
    capacity_n: &[f64],
) -> Result<Vec<f64>, StructureError> {
    check_values(peak_force_n, "peak forces")?;
    if capacity_n.len() != peak_force_n.len() {
        return Err(StructureError::Length {
            what: "actuator capacity",
            expected: peak_force_n.len(),
            found: capacity_n.len(),
        });
    }
    crate::la::check_positive_list(capacity_n, "actuator capacity")?;
    Ok(peak_force_n
        .iter()
        .zip(capacity_n)
        .map(|(f, c)| f.abs() / c)
        .collect())
}

/// Peak and RMS of every physical response of a run (per floor, story or actuator).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResponseSummary {
    pub peak_displacement_m: Vec<f64>,
    pub rms_displacement_m: Vec<f64>,
    pub peak_drift_m: Vec<f64>,
    pub rms_drift_m: Vec<f64>,
    /// Peak drift / story height.
    pub peak_drift_ratio: Vec<f64>,
    pub peak_abs_acceleration_mps2: Vec<f64>,
    pub rms_abs_acceleration_mps2: Vec<f64>,
    pub peak_force_n: Vec<f64>,
    pub rms_force_n: Vec<f64>,
}

impl ResponseSummary {
    /// Summarises per-signal histories of floor displacement (m), absolute acceleration
    /// (m/s^2) and actuator force (N; may be empty for an uncontrolled run, giving empty force
    /// vectors); drifts are computed from the displacements.
    pub fn from_histories(
        displacement: &[Vec<f64>],
        abs_acceleration: &[Vec<f64>],
        force: &[Vec<f64>],
        heights: &[f64],
    ) -> Result<Self, StructureError> {
        let drift = drifts_from_displacements(displacement)?;
        let peak_drift = peaks(&drift, "drift")?;
        let (peak_force_n, rms_force_n) = if force.is_empty() {
            (Vec::new(), Vec::new())
        } else {
            (peaks(force, "force")?, rms(force, "force")?)
        };
        Ok(Self {
            peak_displacement_m: peaks(displacement, "displacement")?,
            rms_displacement_m: rms(displacement, "displacement")?,
            peak_drift_ratio: drift_ratios(&peak_drift, heights)?,
            rms_drift_m: rms(&drift, "drift")?,
            peak_drift_m: peak_drift,
            peak_abs_acceleration_mps2: peaks(abs_acceleration, "absolute acceleration")?,
            rms_abs_acceleration_mps2: rms(abs_acceleration, "absolute acceleration")?,
            peak_force_n,
            rms_force_n,
        })
    }

    /// [`Self::drift_check_with`] with the default [`DriftCheckOptions`] (those of
    /// [`drift_check`]).
    pub fn drift_check(&self, heights: &[f64]) -> Result<Vec<DriftCheck>, StructureError> {
        drift_check(&self.peak_drift_m, heights)
    }

    /// The drift check of this run's peak drifts.
    pub fn drift_check_with(
        &self,
        heights: &[f64],
        opts: &DriftCheckOptions,
    ) -> Result<Vec<DriftCheck>, StructureError> {
        drift_check_with(&self.peak_drift_m, heights, opts)
    }
}
