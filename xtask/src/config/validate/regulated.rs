//! `[regulated]` and `[unmodelled]`: the weights and alpha of the regulated outputs, checked
//! by plumb-sync's own rules (I + alpha T by its condition number, D12 by its rank), and the
//! robust designs' f.

use faer::Mat;
use plumb_excitation::uncertainty::UnmodelledInput;
use plumb_sync::{Alpha, RegulatedOutputs};
use toml::Spanned;

use super::{span, Count, Ctx, R};
use crate::config::error::{ConfigError, ConfigErrorKind as K};
use crate::config::experiment::{Regulated, Unmodelled};
use crate::config::raw::{AlphaRaw, RawRegulated, RawUnmodelled};

/// plumb-sync's test of I + alpha T (invertible, condition number at most
/// `plumb_sync::MAX_COUPLING_CONDITION`), as a located error.
pub(super) fn check_alpha(
    cx: &Ctx,
    alpha: &Alpha,
    n: usize,
    at: std::ops::Range<usize>,
    field: &str,
) -> R<()> {
    plumb_sync::coupling_matrix(n, alpha).map(|_| ()).map_err(|e| {
        cx.err(
            at,
            field,
            K::RankDeficientWeights,
            format!(
                "I + alpha T is singular or too badly conditioned to invert ({e}): the coupled error would not determine the displacements"
            ),
            Some("avoid alpha = -1 and values near it (per story: 1 + alpha_i = 0)"),
        )
    })
}

/// plumb-sync's test of the effort rows: D12 must have full column rank.
pub(super) fn check_effort_weight(
    cx: &Ctx,
    w: &Spanned<f64>,
    n: usize,
    nu: usize,
    field: &str,
) -> R<f64> {
    let x = *w.get_ref();
    let rank_err = |detail: String| -> ConfigError {
        cx.err(
            span(w),
            field,
            K::RankDeficientWeights,
            format!(
                "effort weight {x} leaves D12 (the control-to-regulated-output map) without full column rank{detail}"
            ),
            Some("H-infinity, H2 and LQR designs need a positive effort weight (e.g. 1.0 per MN)"),
        )
    };
    match RegulatedOutputs::new(n, nu).effort(x).build() {
        Ok(r) if r.d12_full_column_rank() && x.is_finite() => Ok(x),
        Ok(_) => Err(rank_err(String::new())),
        Err(e) => Err(rank_err(format!(" ({e})"))),
    }
}

pub(super) fn regulated(cx: &Ctx, rg: &RawRegulated, count: &Count, nu: usize) -> R<Regulated> {
    let n = count.n;
    let alpha = match &rg.alpha {
        None => Alpha::Scalar(1.0),
        Some(sp) => {
            let field = "regulated.alpha";
            let al = match sp.get_ref() {
                AlphaRaw::Scalar(x) => Alpha::Scalar(*x),
                AlphaRaw::PerStory(v) => {
                    if v.len() != n {
                        return Err(cx.err(
                            span(sp),
                            field,
                            K::Length,
                            format!("{} values, but {}", v.len(), count.from),
                            Some("a scalar, one value per story, or an n x n matrix"),
                        ));
                    }
                    Alpha::PerStory(v.clone())
                }
                AlphaRaw::Matrix(m) => {
                    if m.len() != n || m.iter().any(|r| r.len() != n) {
                        return Err(cx.err(
                            span(sp),
                            field,
                            K::Length,
                            format!("an alpha matrix must be {n} x {n} ({})", count.from),
                            None,
                        ));
                    }
                    Alpha::Matrix(Mat::from_fn(n, n, |i, j| m[i][j]))
                }
            };
            check_alpha(cx, &al, n, span(sp), field)?;
            al
        }
    };
    let effort_weight = match &rg.effort_weight {
        None => 1.0,
        Some(w) => check_effort_weight(cx, w, n, nu, "regulated.effort_weight")?,
    };
    let regulated = Regulated {
        displacement_weight: cx.opt_nonneg(
            &rg.displacement_weight,
            "regulated.displacement_weight",
            100.0,
        )?,
        drift_weight: cx.opt_nonneg(&rg.drift_weight, "regulated.drift_weight", 0.0)?,
        alpha,
        effort_weight,
        effort_weight_given: rg.effort_weight.is_some(),
    };
    if regulated.displacement_weight == 0.0 && regulated.drift_weight == 0.0 {
        let sp = rg.displacement_weight.as_ref().map_or(0..0, span);
        return Err(cx.err(
            sp,
            "regulated.displacement_weight",
            K::Invalid,
            "both the displacement and drift weights are 0: nothing of the structure is regulated",
            None,
        ));
    }
    Ok(regulated)
}

pub(super) fn unmodelled(cx: &Ctx, um: &RawUnmodelled, count: &Count) -> R<Unmodelled> {
    let n = count.n;
    let bf: Vec<f64> = match &um.bf {
        None => (0..2 * n)
            .map(|i| if i + 1 < n { 1.0 } else { 0.0 })
            .collect(),
        Some(b) => {
            let v = b.get_ref();
            if v.len() != 2 * n {
                return Err(cx.err(
                    span(b),
                    "unmodelled.bf",
                    K::Length,
                    format!(
                        "{} entries, but {}: Bf needs {} (the state is [q; q'] of {n} floors)",
                        v.len(),
                        count.from,
                        2 * n
                    ),
                    None,
                ));
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(cx.err(
                    span(b),
                    format!("unmodelled.bf[{i}]"),
                    K::Invalid,
                    "every entry of Bf must be finite",
                    None,
                ));
            }
            v.clone()
        }
    };
    let input = UnmodelledInput::Sine {
        amplitude: cx.opt_nonneg(&um.amplitude, "unmodelled.amplitude", 0.02)?,
        omega: cx.opt_nonneg(&um.omega_rad_s, "unmodelled.omega_rad_s", 10.0)?,
        phase: 0.0,
    };
    input.validate().map_err(|e| {
        cx.err(
            um.amplitude.as_ref().map_or(0..0, span),
            "unmodelled",
            K::Invalid,
            e.to_string(),
            None,
        )
    })?;
    Ok(Unmodelled {
        bf: Mat::from_fn(2 * n, 1, |i, _| bf[i]),
        input,
    })
}
