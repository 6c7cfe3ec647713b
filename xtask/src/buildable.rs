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
/// one must be an integer multiple of the other (the sampled-data loop's grid).
pub fn check_sample_times(
    exp: &Experiment,
    designs: &[Designed],
    signals: &[Signals],
) -> Result<(), Error> {
    for key in &exp.runs {
        let d = &designs[key.controller];
        let Some(dc) = &d.digital else { continue };
        let (t, dt) = (dc.sample_time_s, signals[key.excitation].dt);
        let integer = |x: f64| x.round() >= 1.0 && (x - x.round()).abs() <= 1e-9 * x;
        if !(integer(t / dt) || integer(dt / t)) {
            return Err(field_error(
                exp,
                d,
                "sample_time_s",
                format!(
                    "sample_time_s = {t} s and the step {dt} s of excitation `{}` are not integer multiples of one another",
                    exp.excitations[key.excitation].name
                ),
                &format!("e.g. sample_time_s = {dt} or {}", dt / 10.0),
            ));
        }
    }
    Ok(())
}

/// summary.json's view of a digital controller.
pub fn digital_summary(dc: &DigitalController) -> DigitalSummary {
    DigitalSummary {
        sample_time_s: dc.sample_time_s,
        method: dc.method.name().into(),
        delay_samples: dc.delay_samples,
    }
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

fn factors(v: &[f64]) -> String {
    let f: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("[{}]", f.join(", "))
}

/// report.md's section on buildable controllers: the level used, the controller's poles, the
/// reduction, the digital controller, the fragility; a sentence for every fragile design.
pub fn report_section(s: &crate::summary::Summary) -> String {
    use std::fmt::Write;
    let mut m = String::new();
    let cs: Vec<_> = s
        .controllers
        .iter()
        .filter(|c| c.controller_states.is_some())
        .collect();
    if cs.is_empty() {
        return m;
    }
    let _ = writeln!(m, "\n## Buildable controllers\n");
    let _ = writeln!(
        m,
        "level: gamma / gamma_opt of the controller built (gamma_opt stays the verified optimum); fastest pole: max |pole| of the controller (rad/s); stability rate: closed loop stable on the perturbed buildings of `[controller_fragility]`; smallest destabilising perturbation: the largest relative change of a story stiffness or floor mass factor in the smallest destabilising perturbation found (box vertices, random points, bisection on the box size); peak drift: the largest story drift over the stable buildings, 5th to 95th percentile.\n"
    );
    let _ = writeln!(m, "| controller | level | fastest pole (rad/s) | controller stable | states | digital | stability rate | smallest destabilising perturbation | peak drift p5-p95 (m) |");
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|");
    for c in &cs {
        let level = c
            .conditioning
            .as_ref()
            .map_or("-".into(), |r| format!("{:.4}", r.level_over_gamma_opt));
        let digital = c.digital.as_ref().map_or("continuous".into(), |d| {
            format!(
                "{} s, {}, delay {}",
                d.sample_time_s, d.method, d.delay_samples
            )
        });
        let (rate, dp, drift) = match &c.fragility {
            None => ("-".into(), "-".into(), "-".into()),
            Some(f) => (
                format!("{} of {}", pct(f.stability_rate), f.buildings),
                f.destabilising_perturbation
                    .as_ref()
                    .map_or("none found".into(), |d| pct(d.max_relative_change)),
                f.max_peak_drift_m
                    .as_ref()
                    .map_or("-".into(), |p| format!("{:.4e} - {:.4e}", p.p5, p.p95)),
            ),
        };
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            c.name,
            level,
            c.fastest_pole_rad_s
                .map_or("-".into(), |p| format!("{p:.4e}")),
            c.controller_stable.map_or("-".into(), |b| b.to_string()),
            c.controller_states.map_or("-".into(), |k| k.to_string()),
            digital,
            rate,
            dp,
            drift
        );
    }
    let _ = writeln!(m);
    for c in &cs {
        if let Some(r) = &c.conditioning {
            if !r.enabled {
                let _ = writeln!(
                    m,
                    "- `{}`: conditioning off; the central controller at the level asked for.",
                    c.name
                );
            } else if let Some(why) = &r.reason {
                let _ = writeln!(
                    m,
                    "- `{}`: no level up to the cap meets every criterion: {why}",
                    c.name
                );
            } else if r.removed_modes > 0 {
                let _ = writeln!(
                    m,
                    "- `{}`: {} controller mode(s) faster than {} rad/s residualised, the closed loop verified.",
                    c.name,
                    r.removed_modes,
                    r.pole_limit_rad_s.map_or("the limit".into(), |p| format!("{p:.4e}"))
                );
            }
        }
        if let Some(r) = &c.reduction {
            let _ = writeln!(
                m,
                "- `{}`: reduced from {} to {} states ({}); error bound ||K - Kr||_inf <= {:.4e}; achieved closed-loop norm {:.6} (full controller {}).",
                c.name,
                r.full_order,
                r.order,
                r.method,
                r.error_bound,
                r.achieved_hinf_norm,
                r.full_achieved_hinf_norm.map_or("-".into(), |x| format!("{x:.6}"))
            );
        }
        let Some(f) = &c.fragility else { continue };
        if f.stability_rate < 0.99 || f.destabilising_perturbation.is_some() {
            let mut line = format!(
                "- `{}` {}: its closed loop is stable on {} of {} buildings with story stiffness +-{:.0} % and floor mass +-{:.0} %",
                c.name,
                if f.stability_rate < 0.99 {
                    "is fragile"
                } else {
                    "is fragile at the edge of the box"
                },
                pct(f.stability_rate),
                f.buildings,
                100.0 * f.stiffness_spread,
                100.0 * f.mass_spread
            );
            if let Some(d) = &f.destabilising_perturbation {
                let _ = write!(
                    line,
                    "; changes of {} ({:.3} of that box) destabilise it: stiffness factors {}, mass factors {}",
                    pct(d.max_relative_change),
                    d.box_scale,
                    factors(&d.stiffness_factors),
                    factors(&d.mass_factors)
                );
            }
            let _ = writeln!(m, "{line}.");
        }
        if f.sampled_diverged > 0 {
            let _ = writeln!(
                m,
                "- `{}`: the sampled-data loop diverged on {} building(s) whose continuous loop is stable (counted as unstable).",
                c.name, f.sampled_diverged
            );
        }
    }
    m
}
