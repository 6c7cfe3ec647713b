//! Issue 13's controller fields (the conditioning switches of H-infinity designs, `order`,
//! the digital implementation) and `[controller_fragility]`.

use plumb_excitation::uncertainty::{
    Distribution as LibDistribution, ParameterSampler, ParameterSpec, Perturbation, Scope,
};
use plumb_lti::{BalredMethod, Discretisation};
use plumb_synthesis::{Conditioning, ConditioningOptions, HinfOptions};
use toml::Spanned;

use super::{span, Ctx, Names, R};
use crate::config::error::ConfigErrorKind as K;
use crate::config::experiment::{ControllerFragility, Digital, Reduction};
use crate::config::raw::{
    ControllerKeyword, DiscretisationKeyword, Distribution, RawController, RawControllerFragility,
    ReductionKeyword,
};

/// The defaults of `[controller_fragility]`'s counts.
#[derive(Debug, Clone, Copy)]
pub struct FragilityDefaults {
    /// Perturbed buildings sampled.
    pub buildings: usize,
    /// Random points of the box tried by the search.
    pub random_points: usize,
}

/// The shear building's defaults.
pub const DEFAULT_FRAGILITY: FragilityDefaults = FragilityDefaults {
    buildings: 200,
    random_points: 200,
};

/// The conditioning switches of an H-infinity design (`conditioning = false` turns the
/// well-conditioned level off: the central controller at `backoff * gamma_opt`).
pub(super) fn conditioning(
    cx: &Ctx,
    c: &RawController,
    f: &dyn Fn(&str) -> String,
    opts: &mut HinfOptions,
) -> R<()> {
    let off = c.conditioning.as_ref().is_some_and(|b| !*b.get_ref());
    if off || opts.gamma.is_some() {
        let why = if off {
            "has no effect with `conditioning = false`"
        } else {
            "has no effect with a fixed `gamma` (its controller is built at that level)"
        };
        cx.not_here(&c.level_cap, &f("level_cap"), why)?;
        cx.not_here(
            &c.max_controller_pole_rad_s,
            &f("max_controller_pole_rad_s"),
            why,
        )?;
        cx.not_here(&c.output_margin, &f("output_margin"), why)?;
        cx.not_here(&c.stable_controller, &f("stable_controller"), why)?;
        cx.not_here(&c.remove_fast_modes, &f("remove_fast_modes"), why)?;
    }
    if off {
        opts.conditioning = Conditioning::Off;
        return Ok(());
    }
    let mut o = ConditioningOptions::default();
    if let Some(v) = &c.level_cap {
        let x = cx.positive(v, &f("level_cap"))?;
        if x < 1.0 {
            return Err(cx.err(
                span(v),
                f("level_cap"),
                K::Invalid,
                format!("a level cap of {x} gamma_opt is below the optimum"),
                Some("1.25 = levels up to 25 % above gamma_opt"),
            ));
        }
        o.level_cap = x;
    }
    if let Some(v) = &c.max_controller_pole_rad_s {
        opts.max_controller_pole = Some(cx.positive(v, &f("max_controller_pole_rad_s"))?);
    }
    if let Some(v) = &c.output_margin {
        let x = cx.nonneg(v, &f("output_margin"))?;
        o.output_margin = (x > 0.0).then_some(x);
    }
    if let Some(b) = &c.stable_controller {
        o.stable_controller = *b.get_ref();
    }
    if let Some(b) = &c.remove_fast_modes {
        o.remove_fast_modes = *b.get_ref();
    }
    opts.conditioning = Conditioning::On(o);
    Ok(())
}

/// The conditioning fields on a controller that is not H-infinity are errors.
pub(super) fn not_hinf(cx: &Ctx, c: &RawController, f: &dyn Fn(&str) -> String) -> R<()> {
    let why = "applies to kind `hinf` only";
    cx.not_here(&c.conditioning, &f("conditioning"), why)?;
    cx.not_here(&c.level_cap, &f("level_cap"), why)?;
    cx.not_here(
        &c.max_controller_pole_rad_s,
        &f("max_controller_pole_rad_s"),
        why,
    )?;
    cx.not_here(&c.output_margin, &f("output_margin"), why)?;
    cx.not_here(&c.stable_controller, &f("stable_controller"), why)?;
    cx.not_here(&c.remove_fast_modes, &f("remove_fast_modes"), why)
}

/// `order` and `reduction` (dynamic controllers only: `hinf`, `lqg`). Whether the order is
/// below the designed controller's is checked after the design (its order is known then).
pub(super) fn reduction(
    cx: &Ctx,
    c: &RawController,
    f: &dyn Fn(&str) -> String,
) -> R<Option<Reduction>> {
    let kind = *c.kind.get_ref();
    if !matches!(
        kind,
        ControllerKeyword::Hinf | ControllerKeyword::Lqg | ControllerKeyword::Mu
    ) {
        let why = "applies to controllers with states (kinds `hinf`, `lqg` and `mu`) only";
        cx.not_here(&c.order, &f("order"), why)?;
        cx.not_here(&c.reduction, &f("reduction"), why)?;
        return Ok(None);
    }
    let Some(order) = &c.order else {
        cx.not_here(
            &c.reduction,
            &f("reduction"),
            "has no effect without `order`",
        )?;
        return Ok(None);
    };
    if *order.get_ref() == 0 {
        return Err(cx.err(
            span(order),
            f("order"),
            K::NonPositive,
            "a reduced controller needs at least one state",
            Some("remove `order` to keep the full controller"),
        ));
    }
    let method = match c.reduction.as_ref().map(|r| *r.get_ref()) {
        Some(ReductionKeyword::Truncate) => BalredMethod::Truncate,
        None | Some(ReductionKeyword::MatchDc) => BalredMethod::MatchDc,
    };
    Ok(Some(Reduction {
        order: *order.get_ref(),
        method,
    }))
}

/// `sample_time_s`, `delay_samples` and `discretisation` (any controller but `none`).
pub(super) fn digital(
    cx: &Ctx,
    c: &RawController,
    f: &dyn Fn(&str) -> String,
) -> R<Option<Digital>> {
    if *c.kind.get_ref() == ControllerKeyword::None {
        let why = "has no effect on the uncontrolled building (kind `none`)";
        cx.not_here(&c.sample_time_s, &f("sample_time_s"), why)?;
        cx.not_here(&c.delay_samples, &f("delay_samples"), why)?;
        cx.not_here(&c.discretisation, &f("discretisation"), why)?;
        return Ok(None);
    }
    let Some(t) = &c.sample_time_s else {
        let why = "needs `sample_time_s` (the controller is continuous without it)";
        cx.not_here(&c.delay_samples, &f("delay_samples"), why)?;
        cx.not_here(&c.discretisation, &f("discretisation"), why)?;
        return Ok(None);
    };
    let sample_time_s = cx.positive(t, &f("sample_time_s"))?;
    let method = match c.discretisation.as_ref().map(|d| *d.get_ref()) {
        Some(DiscretisationKeyword::Zoh) => Discretisation::Zoh,
        None | Some(DiscretisationKeyword::Tustin) => Discretisation::Tustin,
    };
    Ok(Some(Digital {
        sample_time_s,
        delay_samples: match &c.delay_samples {
            Some(d) => cx.at_most(
                d,
                &f("delay_samples"),
                cx.limits.delay_samples,
                "each delay sample is a state of the sampled loop",
            )?,
            None => 0,
        },
        method,
    }))
}

/// `[controller_fragility]`, on by default (absent table: the defaults; `buildings = 0`: off).
pub(super) fn controller_fragility(
    cx: &Ctx,
    raw: Option<&RawControllerFragility>,
    excitations: &Names,
    defaults: FragilityDefaults,
) -> R<Option<ControllerFragility>> {
    let field = |k: &str| format!("controller_fragility.{k}");
    let count = |v: Option<&Spanned<usize>>, default| v.map_or(default, |v| *v.get_ref());
    let buildings = match raw.and_then(|r| r.buildings.as_ref()) {
        Some(v) => cx.at_most(
            v,
            &field("buildings"),
            cx.limits.samples,
            "each building is a stability check of every controller",
        )?,
        None => defaults.buildings,
    };
    if buildings == 0 {
        // `buildings = 0` turns the check off: every other field would be without effect
        if let Some(r) = raw {
            let why = "has no effect with `buildings = 0` (the check is off)";
            let hint =
                "remove it, or set `buildings` to the number of perturbed buildings to check";
            cx.no_effect(&r.seed, &field("seed"), why, hint)?;
            cx.no_effect(&r.stiffness, &field("stiffness"), why, hint)?;
            cx.no_effect(&r.mass, &field("mass"), why, hint)?;
            cx.no_effect(&r.distribution, &field("distribution"), why, hint)?;
            cx.no_effect(&r.random_points, &field("random_points"), why, hint)?;
            cx.no_effect(&r.max_vertices, &field("max_vertices"), why, hint)?;
            cx.no_effect(&r.bisection_steps, &field("bisection_steps"), why, hint)?;
            cx.no_effect(&r.excitation, &field("excitation"), why, hint)?;
        }
        return Ok(None);
    }
    if excitations.names.is_empty() {
        return Ok(None);
    }
    let spread = |v: Option<&Spanned<f64>>, k: &str, default: f64| -> R<f64> {
        let Some(v) = v else { return Ok(default) };
        let x = cx.nonneg(v, &field(k))?;
        if x >= 1.0 {
            return Err(cx.err(
                span(v),
                field(k),
                K::Invalid,
                format!("a relative spread of {x} allows non-positive {k}"),
                Some("0.1 means +-10 %"),
            ));
        }
        Ok(x)
    };
    let stiffness = spread(raw.and_then(|r| r.stiffness.as_ref()), "stiffness", 0.10)?;
    let mass = spread(raw.and_then(|r| r.mass.as_ref()), "mass", 0.05)?;
    let distribution = raw
        .and_then(|r| r.distribution.as_ref())
        .map_or(Distribution::Uniform, |d| *d.get_ref());
    let dist = |s: f64| -> LibDistribution {
        if s == 0.0 {
            return LibDistribution::Fixed;
        }
        match distribution {
            Distribution::Uniform => LibDistribution::uniform(s),
            Distribution::Normal => LibDistribution::Normal {
                rel_std: 0.5 * s,
                min_factor: 1.0 - s,
            },
        }
    };
    let spec = ParameterSpec {
        mass: Perturbation::new(dist(mass), Scope::PerStory),
        stiffness: Perturbation::new(dist(stiffness), Scope::PerStory),
        damping: Perturbation::new(LibDistribution::Fixed, Scope::Global),
    };
    let seed = raw
        .and_then(|r| r.seed.as_ref())
        .map_or(1, |s| *s.get_ref());
    let sampler = ParameterSampler::new(spec, seed).map_err(|e| {
        cx.err(
            0..0,
            "controller_fragility",
            K::Invalid,
            format!("the parameter sampler rejects these spreads: {e}"),
            None,
        )
    })?;
    let steps = count(raw.and_then(|r| r.bisection_steps.as_ref()), 12);
    if steps == 0 {
        let v = raw.and_then(|r| r.bisection_steps.as_ref());
        return Err(cx.err(
            v.map_or(0..0, span),
            field("bisection_steps"),
            K::NonPositive,
            "at least one bisection step is needed",
            None,
        ));
    }
    let excitation = match raw.and_then(|r| r.excitation.as_ref()) {
        Some(e) => excitations.index(cx, e, &field("excitation"))?,
        None => 0,
    };
    Ok(Some(ControllerFragility {
        buildings,
        seed,
        stiffness,
        mass,
        distribution,
        sampler,
        random_points: count(
            raw.and_then(|r| r.random_points.as_ref()),
            defaults.random_points,
        ),
        max_vertices: count(raw.and_then(|r| r.max_vertices.as_ref()), 1024),
        bisection_steps: steps,
        excitation,
    }))
}
