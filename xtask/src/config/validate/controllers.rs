//! `[[controllers]]`: names, kinds and the H-infinity options (plumb-synthesis's
//! `HinfOptions`).

use std::collections::HashSet;

use plumb_synthesis::HinfOptions;

use super::{mu, span, Count, Ctx, R};
use crate::config::error::ConfigErrorKind as K;
use crate::config::experiment::{Controller, Design, Device, Robustness};
use crate::config::raw::{ControllerKeyword, RawController, RobustnessKeyword};

pub(super) fn controllers(
    cx: &mut Ctx,
    raw: &[RawController],
    count: &Count,
) -> R<Vec<Controller>> {
    let mut names = HashSet::new();
    let mut out = Vec::new();
    for (i, c) in raw.iter().enumerate() {
        let f = |k: &str| format!("controllers[{i}].{k}");
        let name = cx.unique_name(&mut names, &c.name, &f("name"), "controller")?;
        let kind = *c.kind.get_ref();
        super::devices::kind_fields(cx, c, &f)?;
        if kind != ControllerKeyword::Mu {
            mu::reject_mu_fields(cx, c, &f)?;
        }
        let design = if kind == ControllerKeyword::ClippedOptimal {
            Design::ClippedOptimal {
                primary: super::devices::primary(cx, raw, i)?,
            }
        } else if kind == ControllerKeyword::Hinf {
            Design::Hinf(hinf_options(cx, c, &f)?)
        } else if kind == ControllerKeyword::Mu {
            super::buildable::not_hinf(cx, c, &f)?;
            Design::Mu(Box::new(mu::mu_design(cx, c, &f, count)?))
        } else {
            let why = "applies to kind `hinf` only";
            cx.not_here(&c.gamma, &f("gamma"), why)?;
            cx.not_here(&c.gamma_max, &f("gamma_max"), why)?;
            let why = "applies to kinds `hinf` and `mu` only";
            cx.not_here(&c.gamma_tol, &f("gamma_tol"), why)?;
            cx.not_here(&c.backoff, &f("backoff"), why)?;
            super::buildable::not_hinf(cx, c, &f)?;
            match kind {
                ControllerKeyword::None => Design::None,
                ControllerKeyword::Lqr => Design::Lqr,
                ControllerKeyword::Lqg => Design::Lqg,
                _ => unreachable!("hinf and clipped_optimal are handled above"),
            }
        };
        let set = |b: &Option<toml::Spanned<bool>>| b.clone().filter(|b| *b.get_ref());
        if kind == ControllerKeyword::None {
            let why = "has no effect on the uncontrolled building (kind `none`)";
            cx.not_here(&set(&c.sync), &f("sync"), why)?;
            cx.not_here(&set(&c.robust), &f("robust"), why)?;
        }
        if kind == ControllerKeyword::Lqr {
            let why =
                "has no effect on an LQR design (state feedback does not see the disturbances)";
            cx.not_here(&set(&c.robust), &f("robust"), why)?;
        }
        let origin = cx.origin(span(&c.name), format!("[[controllers]] name = \"{name}\""));
        out.push(Controller {
            name,
            design,
            device: Device::Linear,
            sync: c.sync.as_ref().is_some_and(|b| *b.get_ref()),
            robust: c.robust.as_ref().is_some_and(|b| *b.get_ref()),
            reduction: super::buildable::reduction(cx, c, &f)?,
            digital: super::buildable::digital(cx, c, &f)?,
            robustness: robustness(cx, c, &f)?,
            origin,
        });
    }
    if out.is_empty() {
        return Err(cx.err(
            0..0,
            "controllers",
            K::MissingField,
            "no controllers: add at least one [[controllers]] table",
            Some("kind = \"none\" gives the uncontrolled building"),
        ));
    }
    Ok(out)
}

fn hinf_options(cx: &Ctx, c: &RawController, f: &dyn Fn(&str) -> String) -> R<HinfOptions> {
    let mut opts = HinfOptions::default();
    if let Some(g) = &c.gamma {
        opts.gamma = Some(cx.positive(g, &f("gamma"))?);
        let why = "has no effect with a fixed `gamma` (there is no gamma iteration)";
        cx.not_here(&c.gamma_tol, &f("gamma_tol"), why)?;
        cx.not_here(&c.gamma_max, &f("gamma_max"), why)?;
        cx.not_here(&c.backoff, &f("backoff"), why)?;
    }
    opts.rel_tol = cx.opt_pos(&c.gamma_tol, &f("gamma_tol"), opts.rel_tol)?;
    if let Some(g) = &c.gamma_max {
        opts.gamma_max = Some(cx.positive(g, &f("gamma_max"))?);
    }
    opts.backoff = backoff(cx, c, f, opts.backoff)?;
    super::buildable::conditioning(cx, c, f, &mut opts)?;
    Ok(opts)
}

/// `robustness` (default on): for the designs it applies to (`lqg`, `hinf`, `mu`).
fn robustness(cx: &Ctx, c: &RawController, f: &dyn Fn(&str) -> String) -> R<Robustness> {
    let kind = *c.kind.get_ref();
    let applies = matches!(
        kind,
        ControllerKeyword::Lqg | ControllerKeyword::Hinf | ControllerKeyword::Mu
    );
    if !applies {
        let why = match kind {
            ControllerKeyword::ClippedOptimal => {
                "comes from the primary controller of a `clipped_optimal` controller"
            }
            ControllerKeyword::Lqr => {
                "applies to kinds `lqg`, `hinf` and `mu` (output feedback through the sensors) only"
            }
            _ => "has no effect on the uncontrolled building (kind `none`)",
        };
        cx.not_here(&c.robustness, &f("robustness"), why)?;
    }
    Ok(match c.robustness.as_ref().map(|v| *v.get_ref()) {
        Some(RobustnessKeyword::Off) => Robustness::Off,
        _ => Robustness::On,
    })
}

/// `backoff` (default `default`): at least 1, a level below the optimum is infeasible.
pub(super) fn backoff(
    cx: &Ctx,
    c: &RawController,
    f: &dyn Fn(&str) -> String,
    default: f64,
) -> R<f64> {
    let b = cx.opt_pos(&c.backoff, &f("backoff"), default)?;
    if b < 1.0 {
        let sp = c.backoff.as_ref().map_or(0..0, span);
        return Err(cx.err(
            sp,
            f("backoff"),
            K::Invalid,
            format!("back-off factor {b} < 1 would ask for a level below the optimum"),
            Some("1.0 = no back-off; 1.05 = 5 % above gamma_opt"),
        ));
    }
    Ok(b)
}
