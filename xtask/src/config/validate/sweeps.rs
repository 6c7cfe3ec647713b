//! `[monte_carlo]` (plumb-excitation's seeded parameter sampler) and `[tradeoff]`.

use plumb_excitation::uncertainty::{
    Distribution as LibDistribution, ParameterSampler, ParameterSpec, Perturbation, Scope,
};
use plumb_sync::Alpha;
use toml::Spanned;

use super::regulated::{check_alpha, check_effort_weight};
use super::{span, Ctx, Names, R};
use crate::config::error::ConfigErrorKind as K;
use crate::config::experiment::{Controller, Design, MonteCarlo, Tradeoff};
use crate::config::raw::{Distribution, RawMonteCarlo, RawTradeoff};

/// What the sweeps refer to.
pub(super) struct Refs<'a> {
    pub controllers: &'a Names<'a>,
    pub excitations: &'a Names<'a>,
    pub designs: &'a [Controller],
}

pub(super) fn monte_carlo(cx: &Ctx, m: &RawMonteCarlo, refs: &Refs) -> R<MonteCarlo> {
    let samples = cx.at_most(
        &m.samples,
        "monte_carlo.samples",
        cx.limits.samples,
        "each sample is a building simulated under every excitation",
    )?;
    if samples == 0 {
        return Err(cx.err(
            span(&m.samples),
            "monte_carlo.samples",
            K::NonPositive,
            "at least one sample is needed",
            None,
        ));
    }
    let spread = |v: &Option<Spanned<f64>>, k: &str| -> R<f64> {
        let x = cx.opt_nonneg(v, &format!("monte_carlo.{k}"), 0.0)?;
        if x >= 1.0 {
            return Err(cx.err(
                v.as_ref().map_or(0..0, span),
                format!("monte_carlo.{k}"),
                K::Invalid,
                format!("a relative spread of {x} allows non-positive {k}"),
                Some("0.2 means +-20 %"),
            ));
        }
        Ok(x)
    };
    let (mass, stiffness, damping) = (
        spread(&m.mass, "mass")?,
        spread(&m.stiffness, "stiffness")?,
        spread(&m.damping, "damping")?,
    );
    let distribution = m
        .distribution
        .as_ref()
        .map_or(Distribution::Uniform, |d| *d.get_ref());
    let per_story = m.per_story.unwrap_or(true);
    // Uniform: factors on [1 - s, 1 + s]; normal: standard deviation s / 2, truncated below
    // at 1 - s. Mass and stiffness factors are per story or global; the damping factor is one
    // number for the whole building.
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
    let scope = if per_story {
        Scope::PerStory
    } else {
        Scope::Global
    };
    let spec = ParameterSpec {
        mass: Perturbation::new(dist(mass), scope),
        stiffness: Perturbation::new(dist(stiffness), scope),
        damping: Perturbation::new(dist(damping), Scope::Global),
    };
    let seed = m.seed.unwrap_or(1);
    let sampler = ParameterSampler::new(spec, seed).map_err(|e| {
        cx.err(
            span(&m.samples),
            "monte_carlo",
            K::Invalid,
            format!("the parameter sampler rejects these spreads: {e}"),
            None,
        )
    })?;
    Ok(MonteCarlo {
        samples,
        sampler,
        mass,
        stiffness,
        damping,
        distribution,
        per_story,
        excitation: refs
            .excitations
            .index(cx, &m.excitation, "monte_carlo.excitation")?,
        controllers: match &m.controllers {
            None => (0..refs.designs.len()).collect(),
            Some(v) => refs.controllers.indices(cx, v, "monte_carlo.controllers")?,
        },
    })
}

pub(super) fn tradeoff(cx: &Ctx, t: &RawTradeoff, refs: &Refs, n: usize, nu: usize) -> R<Tradeoff> {
    let controllers = refs
        .controllers
        .indices(cx, &t.controllers, "tradeoff.controllers")?;
    for &c in &controllers {
        if !matches!(refs.designs[c].design, Design::Hinf(_)) {
            return Err(cx.err(
                span(&t.controllers),
                "tradeoff.controllers",
                K::Invalid,
                format!(
                    "controller `{}` is not of kind `hinf`",
                    refs.designs[c].name
                ),
                Some("the trade-off sweep re-designs H-infinity controllers"),
            ));
        }
    }
    let mut effort_weights = Vec::new();
    for (i, w) in t.effort_weights.iter().enumerate() {
        effort_weights.push(check_effort_weight(
            cx,
            w,
            n,
            nu,
            &format!("tradeoff.effort_weights[{i}]"),
        )?);
    }
    let mut alphas = Vec::new();
    for (i, a) in t.alphas.iter().enumerate() {
        let x = *a.get_ref();
        check_alpha(
            cx,
            &Alpha::Scalar(x),
            n,
            span(a),
            &format!("tradeoff.alphas[{i}]"),
        )?;
        alphas.push(x);
    }
    if let Some(a) = t.alphas.first() {
        if !controllers.iter().any(|&c| refs.designs[c].sync) {
            return Err(cx.err(
                span(a),
                "tradeoff.alphas",
                K::Invalid,
                "`alphas` has no effect: none of `tradeoff.controllers` is synchronised",
                Some("alpha shapes the coupled error of `sync = true` controllers only"),
            ));
        }
    }
    if effort_weights.is_empty() && alphas.is_empty() {
        return Err(cx.err(
            span(&t.controllers),
            "tradeoff",
            K::MissingField,
            "give `effort_weights` or `alphas` to sweep",
            None,
        ));
    }
    Ok(Tradeoff {
        excitation: refs
            .excitations
            .index(cx, &t.excitation, "tradeoff.excitation")?,
        controllers,
        effort_weights,
        alphas,
        origin: crate::config::error::Origin {
            file: cx.loc.file.clone(),
            line: cx.loc.header_line("tradeoff"),
            table: "[tradeoff]".to_owned(),
        },
    })
}
