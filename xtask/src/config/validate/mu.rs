//! `[[controllers]]` of kind `mu`: the uncertainty box (relative stiffness and mass radii,
//! uniform or per story) and the D-K options (plumb-robust's `MusynOptions`).

use plumb_robust::MusynOptions;
use plumb_structure::ParametricUncertainty;
use toml::Spanned;

use super::{span, Count, Ctx, R};
use crate::config::error::ConfigErrorKind as K;
use crate::config::experiment::MuDesign;
use crate::config::raw::{NumOrList, RawController};

/// Radii above this are valid but far beyond what a model is uncertain by.
const PLAUSIBLE_RADIUS: f64 = 0.5;
/// Largest D filter order plumb-robust fits.
const MAX_FILTER_ORDER: usize = 8;
/// More K-steps than this never pay: the iteration stops when mu stops improving.
const MAX_DK_ITER: usize = 50;
/// Default number of buildings sampled in the box.
pub const DEFAULT_BOX_SAMPLES: usize = 500;

/// The fields of kind `mu` only.
fn mu_fields(c: &RawController) -> [(Option<std::ops::Range<usize>>, &'static str); 5] {
    [
        (c.stiffness_radius.as_ref().map(span), "stiffness_radius"),
        (c.mass_radius.as_ref().map(span), "mass_radius"),
        (c.dk_max_iter.as_ref().map(span), "dk_max_iter"),
        (c.dk_filter_order.as_ref().map(span), "dk_filter_order"),
        (c.box_samples.as_ref().map(span), "box_samples"),
    ]
}

/// A controller of another kind must not carry the mu fields (they would be ignored).
pub(super) fn reject_mu_fields(cx: &Ctx, c: &RawController, f: &dyn Fn(&str) -> String) -> R<()> {
    for (at, k) in mu_fields(c) {
        if let Some(at) = at {
            return Err(cx.err(
                at,
                f(k),
                K::Invalid,
                format!("`{k}` applies to kind `mu` only"),
                Some("remove it, or set `kind = \"mu\"` for a D-K design against that uncertainty"),
            ));
        }
    }
    Ok(())
}

/// Relative radii, one per story: a number for every story or a list (story / floor 1
/// first), each in [0, 1).
fn radii(
    cx: &mut Ctx,
    v: &Option<Spanned<NumOrList>>,
    count: &Count,
    field: &str,
    what: &str,
) -> R<Vec<f64>> {
    let Some(v) = v else {
        return Ok(vec![0.0; count.n]);
    };
    let vals = v.get_ref().expand(count.n);
    if vals.len() != count.n {
        return Err(cx.err(
            span(v),
            field,
            K::Length,
            format!("{} radii, but {}", vals.len(), count.from),
            Some("give one number for every story, or one per story (story 1 first)"),
        ));
    }
    for (i, &r) in vals.iter().enumerate() {
        if !(r.is_finite() && (0.0..1.0).contains(&r)) {
            return Err(cx.err(
                span(v),
                if matches!(v.get_ref(), NumOrList::List(_)) {
                    format!("{field}[{i}]")
                } else {
                    field.to_owned()
                },
                K::Invalid,
                format!(
                    "{what} radius {r} of story {} is not in [0, 1): the {what} would reach zero",
                    i + 1
                ),
                Some("a relative radius: 0.2 = +-20 %"),
            ));
        }
    }
    if let Some(&r) = vals.iter().find(|r| **r > PLAUSIBLE_RADIUS) {
        cx.warn(
            span(v),
            field,
            format!("a {what} uncertainty of +-{:.0} % is very large", 100.0 * r),
            "radii are relative (0.2 = +-20 %); a mu design for such a box is very conservative",
        );
    }
    Ok(vals)
}

/// The mu design of controller `c` (kind `mu`).
pub(super) fn mu_design(
    cx: &mut Ctx,
    c: &RawController,
    f: &dyn Fn(&str) -> String,
    count: &Count,
) -> R<MuDesign> {
    let why = "does not apply to kind `mu`: each K-step runs the gamma iteration";
    cx.not_here(&c.gamma, &f("gamma"), why)?;
    cx.not_here(&c.gamma_max, &f("gamma_max"), why)?;
    let stiffness = radii(
        cx,
        &c.stiffness_radius,
        count,
        &f("stiffness_radius"),
        "stiffness",
    )?;
    let mass = radii(cx, &c.mass_radius, count, &f("mass_radius"), "mass")?;
    if stiffness.iter().chain(&mass).all(|r| *r == 0.0) {
        let at = c
            .stiffness_radius
            .as_ref()
            .or(c.mass_radius.as_ref())
            .map_or_else(|| span(&c.kind), span);
        return Err(cx.err(
            at,
            f("stiffness_radius"),
            K::MissingField,
            "a `mu` design needs an uncertainty: every stiffness and mass radius is zero",
            Some("e.g. stiffness_radius = 0.2 and mass_radius = 0.1 for +-20 % and +-10 %"),
        ));
    }
    let mut musyn = MusynOptions::default();
    if let Some(v) = &c.dk_max_iter {
        let n = *v.get_ref();
        if n == 0 || n > MAX_DK_ITER {
            return Err(cx.err(
                span(v),
                f("dk_max_iter"),
                K::Invalid,
                format!("{n} D-K iterations: must be 1 to {MAX_DK_ITER}"),
                Some("the iteration stops by itself when the peak mu stops improving (default 10)"),
            ));
        }
        musyn.max_iter = n;
    }
    if let Some(v) = &c.dk_filter_order {
        let n = *v.get_ref();
        if n > MAX_FILTER_ORDER {
            return Err(cx.err(
                span(v),
                f("dk_filter_order"),
                K::Invalid,
                format!("D filter order {n}: must be 0 to {MAX_FILTER_ORDER}"),
                Some("0 keeps constant scalings; the default 2 is enough for a shear building"),
            ));
        }
        musyn.filter_order = n;
    }
    musyn.hinf.rel_tol = cx.opt_pos(&c.gamma_tol, &f("gamma_tol"), musyn.hinf.rel_tol)?;
    musyn.hinf.backoff = super::controllers::backoff(cx, c, f, musyn.hinf.backoff)?;
    let box_samples = match &c.box_samples {
        Some(v) if *v.get_ref() == 0 => {
            return Err(cx.err(
                span(v),
                f("box_samples"),
                K::Invalid,
                "0 buildings: the stability check needs at least one",
                Some("the default is 500"),
            ))
        }
        Some(v) => *v.get_ref(),
        None => DEFAULT_BOX_SAMPLES,
    };
    Ok(MuDesign {
        uncertainty: ParametricUncertainty { stiffness, mass },
        musyn,
        box_samples,
    })
}
