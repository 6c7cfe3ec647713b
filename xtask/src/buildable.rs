//! What makes a designed controller buildable (issue 13): the level the H-infinity step chose
//! and why, the reduction to `order = k` states (plumb-synthesis `reduce_controller`, verified
//! closed loop), the controller's own poles, and the digital controller of `sample_time_s`
//! (plumb-lti `DigitalController`), with the numbers summary.json reports.

use plumb_lti::{BalredMethod, DigitalController, ReducedOrder};
use plumb_synthesis::{controller_poles, ConditioningReport, SynthesisError};

use crate::config::Experiment;
use crate::designed::Designed;
use crate::excite::Signals;
pub use crate::summary::{ConditioningSummary, DigitalSummary, ReductionSummary};
use crate::Error;

fn method_name(m: BalredMethod) -> &'static str {
    match m {
        BalredMethod::Truncate => "truncate",
        BalredMethod::MatchDc => "match_dc",
    }
}

/// The design error of controller `d` at `field`.
fn field_error(exp: &Experiment, d: &Designed, field: &str, detail: String, hint: &str) -> Error {
    let c = &exp.controllers[d.index];
    Error::Design {
        origin: Box::new(c.origin.clone()),
        controller: c.name.clone(),
        detail: format!(
            "controller `{}`, field `controllers[{}].{field}`: {detail}",
            c.name, d.index
        ),
        hint: hint.to_owned(),
    }
}

/// The conditioning summary of an H-infinity design.
pub fn conditioning_summary(
    r: &ConditioningReport,
    gamma: f64,
    gamma_opt: f64,
) -> ConditioningSummary {
    ConditioningSummary {
        enabled: r.enabled,
        level_over_gamma_opt: gamma / gamma_opt,
        level_raised: r.level_raised,
        pole_limit_rad_s: r.pole_limit.is_finite().then_some(r.pole_limit),
        output_margin_required: r.output_margin_required,
        output_margin: r.output_margin,
        removed_modes: r.removed_modes,
        reason: r.reason.clone(),
    }
}

/// After the synthesis of `d`: the reduction (`order`), the controller's poles, the digital
/// controller (`sample_time_s`). Errors name the controller and the field.
pub fn finish(exp: &Experiment, d: &mut Designed) -> Result<(), Error> {
    let c = &exp.controllers[d.index];
    let (Some(p), Some(k)) = (d.plant.clone(), d.controller.clone()) else {
        return Ok(());
    };
    let mut k = k;
    if let Some(r) = &c.reduction {
        let red = plumb_synthesis::reduce_controller(
            &p.sys,
            p.nmeas,
            p.ncon,
            &k,
            ReducedOrder::Order(r.order),
            r.method,
        )
        .map_err(|e| match e {
            SynthesisError::ReductionOrder {
                order,
                full,
                unstable,
            } => field_error(
                exp,
                d,
                "order",
                format!(
                    "order = {order} is not below the controller's {full} states, or below its {unstable} unstable poles (kept as they are)"
                ),
                &format!("choose an order from {} to {}", unstable.max(1), full.saturating_sub(1)),
            ),
            SynthesisError::ReducedUnstable {
                order,
                max_real_pole,
            } => field_error(
                exp,
                d,
                "order",
                format!(
                    "the controller reduced to order = {order} destabilises the closed loop (a closed-loop pole at real part {max_real_pole:.3e})"
                ),
                "raise `order`, or try `reduction = \"truncate\"` / `\"match_dc\"`",
            ),
            e => field_error(exp, d, "order", e.to_string(), "report this as a bug"),
        })?;
        d.reduction = Some(ReductionSummary {
            method: method_name(r.method).into(),
            order: red.controller.nstates(),
            full_order: red.full_order,
            hankel_singular_values: red.hsv.clone(),
            error_bound: red.bound,
            achieved_hinf_norm: red.achieved_norm,
            full_achieved_hinf_norm: d.achieved_hinf_norm,
        });
        d.achieved_hinf_norm = Some(red.achieved_norm);
        k = red.controller;
        d.controller = Some(k.clone());
    }
    let poles = controller_poles(&k).map_err(|e| {
        field_error(
            exp,
            d,
            "kind",
            format!("controller poles: {e}"),
            "report this as a bug",
        )
    })?;
    d.fastest_pole = Some(poles.fastest_pole);
    d.controller_stable = Some(poles.stable);
    if let Some(g) = &c.digital {
        let dc = DigitalController::new(&k, g.sample_time_s, g.method, g.delay_samples).map_err(
            |e| {
                field_error(
                    exp,
                    d,
                    "sample_time_s",
                    format!("discretisation ({}): {e}", g.method.name()),
                    "choose another sample time or `discretisation = \"zoh\"`",
                )
            },
        )?;
        d.digital = Some(dc);
    }
    Ok(())
}

/// The digital controllers' sample times against the steps of the excitations they run under:
/// one must be an integer multiple of the other (the sampled-data loop's grid). Judged from
/// the config before any design, so a failed design cannot hide it.
pub fn check_sample_times(exp: &Experiment, signals: &[Signals]) -> Result<(), Error> {
    for key in &exp.runs {
        let c = &exp.controllers[key.controller];
        let Some(digital) = &c.digital else { continue };
        let (t, dt) = (digital.sample_time_s, signals[key.excitation].dt);
        let integer = |x: f64| x.round() >= 1.0 && (x - x.round()).abs() <= 1e-9 * x;
        if !(integer(t / dt) || integer(dt / t)) {
            return Err(Error::Design {
                origin: Box::new(c.origin.clone()),
                controller: c.name.clone(),
                detail: format!(
                    "controller `{}`, field `controllers[{}].sample_time_s`: sample_time_s = {t} s and the step {dt} s of excitation `{}` are not integer multiples of one another",
                    c.name, key.controller, exp.excitations[key.excitation].name
                ),
                hint: format!("e.g. sample_time_s = {dt} or {}", dt / 10.0),
            });
        }
    }
    Ok(())
}

/// summary.json's view of a digital controller.
pub fn digital_summary(dc: &DigitalController, spectral_radius: Option<f64>) -> DigitalSummary {
    DigitalSummary {
        sample_time_s: dc.sample_time_s,
        method: dc.method.name().into(),
        delay_samples: dc.delay_samples,
        closed_loop_spectral_radius: spectral_radius,
    }
}
