//! `[[figures]]`: what each figure draws, its runs resolved to indices of the experiment's
//! run list.

use std::collections::HashSet;

use super::sweeps::Refs;
use super::{span, Ctx, R};
use crate::config::error::ConfigErrorKind as K;
use crate::config::experiment::{Design, Figure, FigureKind, Ida, MonteCarlo, Response, RunKey};
use crate::config::raw::{FigureKeyword, LoopKeyword, Quantity, RawFigure};

/// What the figures may refer to.
pub(super) struct Context<'a> {
    pub refs: &'a Refs<'a>,
    pub runs: &'a [RunKey],
    pub nfloors: usize,
    pub actuator_stories: &'a [usize],
    pub monte_carlo: Option<&'a MonteCarlo>,
    pub tradeoff: bool,
    pub ida: Option<&'a Ida>,
    pub yielding: Option<&'a crate::config::Yielding>,
}

pub(super) fn figures(cx: &Ctx, raw: &[RawFigure], ctx: &Context) -> R<Vec<Figure>> {
    let mut out = Vec::new();
    let mut files = HashSet::new();
    for (i, fg) in raw.iter().enumerate() {
        let f = |k: &str| format!("figures[{i}].{k}");
        let file = cx.unique_name(&mut files, &fg.file, &f("file"), "figure file")?;
        let kind = *fg.kind.get_ref();
        let keyword = match kind {
            FigureKeyword::TimeHistory => "time_history",
            FigureKeyword::StoryPeaks => "story_peaks",
            FigureKeyword::Histogram => "histogram",
            FigureKeyword::Pareto => "pareto",
            FigureKeyword::Ida => "ida",
            FigureKeyword::Fragility => "fragility",
            FigureKeyword::Hysteresis => "hysteresis",
            FigureKeyword::MrDamper => "mr_damper",
            FigureKeyword::FrequencyResponse => "frequency_response",
            FigureKeyword::Criteria => "criteria",
        };
        let why = format!("does not apply to a `{keyword}` figure");
        let history = kind == FigureKeyword::TimeHistory;
        let peaks = kind == FigureKeyword::StoryPeaks;
        let loops = kind == FigureKeyword::Hysteresis;
        let frequency = kind == FigureKeyword::FrequencyResponse;
        if kind != FigureKeyword::MrDamper {
            cx.not_here(&fg.controller, &f("controller"), &why)?;
            cx.not_here(&fg.against, &f("against"), &why)?;
        }
        if !(history || peaks || loops) {
            cx.not_here(&fg.runs, &f("runs"), &why)?;
        }
        if !(history || peaks || loops || frequency) {
            cx.not_here(&fg.quantity, &f("quantity"), &why)?;
        }
        if !(history || loops) {
            cx.not_here(&fg.floor, &f("floor"), &why)?;
        }
        if !matches!(
            kind,
            FigureKeyword::Histogram
                | FigureKeyword::Ida
                | FigureKeyword::Fragility
                | FigureKeyword::FrequencyResponse
                | FigureKeyword::Criteria
        ) {
            cx.not_here(&fg.controllers, &f("controllers"), &why)?;
        }
        if kind != FigureKeyword::Fragility {
            cx.not_here(&fg.limit_drift_ratio, &f("limit_drift_ratio"), &why)?;
        }
        if !frequency {
            cx.not_here(&fg.loop_, &f("loop"), &why)?;
        }
        let kind = match kind {
            FigureKeyword::TimeHistory | FigureKeyword::StoryPeaks => {
                let quantity = *fg
                    .quantity
                    .as_ref()
                    .ok_or_else(|| {
                        cx.err(
                            span(&fg.kind),
                            f("quantity"),
                            K::MissingField,
                            "this figure needs `quantity`",
                            Some("displacement, drift, acceleration, force or coupled_error"),
                        )
                    })?
                    .get_ref();
                let runs = runs(cx, fg, ctx, &f)?;
                if peaks {
                    FigureKind::StoryPeaks { quantity, runs }
                } else {
                    let floor = fg.floor.as_ref().ok_or_else(|| {
                        cx.err(
                            span(&fg.kind),
                            f("floor"),
                            K::MissingField,
                            "a time history needs `floor` (the story, for drift and force)",
                            None,
                        )
                    })?;
                    let fl = *floor.get_ref();
                    let n = ctx.nfloors;
                    if fl == 0 || fl > n {
                        return Err(cx.err(
                            span(floor),
                            f("floor"),
                            K::FloorOutOfRange,
                            format!(
                                "{} {fl} does not exist: the building has {n} {}",
                                quantity.place(),
                                if n == 1 {
                                    quantity.place().to_string()
                                } else {
                                    super::plural(quantity.place())
                                }
                            ),
                            None,
                        ));
                    }
                    if quantity == crate::config::Quantity::Force
                        && !ctx.actuator_stories.contains(&fl)
                    {
                        return Err(cx.err(
                            span(floor),
                            f("floor"),
                            K::FloorOutOfRange,
                            format!("story {fl} has no actuator"),
                            Some("`actuators.stories` lists the stories with actuators"),
                        ));
                    }
                    FigureKind::TimeHistory {
                        quantity,
                        floor: fl,
                        runs,
                    }
                }
            }
            FigureKeyword::Histogram => {
                let Some(mc) = ctx.monte_carlo else {
                    return Err(cx.err(
                        span(&fg.kind),
                        f("kind"),
                        K::Reference,
                        "a histogram figure needs a [monte_carlo] section",
                        None,
                    ));
                };
                let controllers = match &fg.controllers {
                    None => vec![],
                    Some(v) => {
                        let c = ctx.refs.controllers.indices(cx, v, &f("controllers"))?;
                        if let Some(&x) = c.iter().find(|x| !mc.controllers.contains(x)) {
                            return Err(cx.err(
                                span(v),
                                f("controllers"),
                                K::Reference,
                                format!(
                                    "controller `{}` is not in the Monte Carlo study",
                                    ctx.refs.designs[x].name
                                ),
                                Some("`monte_carlo.controllers` lists the controllers sampled"),
                            ));
                        }
                        c
                    }
                };
                FigureKind::Histogram { controllers }
            }
            FigureKeyword::Pareto => {
                if !ctx.tradeoff {
                    return Err(cx.err(
                        span(&fg.kind),
                        f("kind"),
                        K::Reference,
                        "a pareto figure needs a [tradeoff] section",
                        None,
                    ));
                }
                FigureKind::Pareto
            }
            FigureKeyword::Ida | FigureKeyword::Fragility => ida_figure(cx, fg, ctx, &f)?,
            FigureKeyword::Hysteresis => {
                let runs = runs(cx, fg, ctx, &f)?;
                super::device_figures::hysteresis(cx, fg, ctx, runs, &f)?
            }
            FigureKeyword::MrDamper => super::device_figures::mr_damper(cx, fg, ctx, &f)?,
            FigureKeyword::FrequencyResponse => frequency_response(cx, fg, ctx, &f)?,
            FigureKeyword::Criteria => FigureKind::Criteria {
                controllers: match &fg.controllers {
                    None => (0..ctx.refs.designs.len())
                        .filter(|&c| !matches!(ctx.refs.designs[c].design, Design::None))
                        .collect(),
                    Some(v) => ctx.refs.controllers.indices(cx, v, &f("controllers"))?,
                },
            },
        };
        out.push(Figure {
            file,
            title: fg.title.clone().unwrap_or_default(),
            kind,
        });
    }
    Ok(out)
}

/// A `frequency_response` figure: from the ground acceleration to `quantity` (`loop =
/// "ground"`, the default) for every controller, or the design loops of the designed ones.
fn frequency_response(
    cx: &Ctx,
    fg: &RawFigure,
    ctx: &Context,
    f: &dyn Fn(&str) -> String,
) -> R<FigureKind> {
    let designs = ctx.refs.designs;
    let design = fg
        .loop_
        .as_ref()
        .is_some_and(|l| *l.get_ref() == LoopKeyword::Design);
    let response = if design {
        cx.not_here(
            &fg.quantity,
            &f("quantity"),
            "does not apply to the design loop (it draws w -> z)",
        )?;
        Response::Design
    } else {
        let q = fg.quantity.as_ref().ok_or_else(|| {
            cx.err(
                span(&fg.kind),
                f("quantity"),
                K::MissingField,
                "a frequency response from the ground acceleration needs `quantity`",
                Some("drift, coupled_error, displacement or acceleration; or `loop = \"design\"` for the design loops w -> z"),
            )
        })?;
        if *q.get_ref() == Quantity::Force {
            return Err(cx.err(
                span(q),
                f("quantity"),
                K::Invalid,
                "the uncontrolled building has no control force to draw on log axes",
                Some("drift, coupled_error, displacement or acceleration"),
            ));
        }
        Response::Ground(*q.get_ref())
    };
    let controllers = match &fg.controllers {
        None => (0..designs.len())
            .filter(|&c| !design || !matches!(designs[c].design, Design::None))
            .collect(),
        Some(v) => {
            let c = ctx.refs.controllers.indices(cx, v, &f("controllers"))?;
            if let Some(&x) = c
                .iter()
                .find(|&&x| design && matches!(designs[x].design, Design::None))
            {
                return Err(cx.err(
                    span(v),
                    f("controllers"),
                    K::Reference,
                    format!("controller `{}` has no design loop", designs[x].name),
                    Some("the design loop is the design plant closed with the controller; `none` has neither"),
                ));
            }
            c
        }
    };
    if controllers.is_empty() {
        return Err(cx.err(
            span(&fg.kind),
            f("controllers"),
            K::Reference,
            "no controller to draw",
            Some("the design loop needs a controller of kind lqr, lqg or hinf"),
        ));
    }
    Ok(FigureKind::FrequencyResponse {
        response,
        controllers,
    })
}

/// The runs a figure draws, as indices of the experiment's run list.
fn runs(cx: &Ctx, fg: &RawFigure, ctx: &Context, f: &dyn Fn(&str) -> String) -> R<Vec<usize>> {
    let given = fg
        .runs
        .as_ref()
        .filter(|r| !r.get_ref().is_empty())
        .ok_or_else(|| {
            cx.err(
                span(&fg.kind),
                f("runs"),
                K::MissingField,
                "this figure needs `runs = [{ controller = ..., excitation = ... }, ...]`",
                None,
            )
        })?;
    let mut out = Vec::new();
    for (j, r) in given.get_ref().iter().enumerate() {
        let c = ctx.refs.controllers.index(
            cx,
            &r.controller,
            &format!("{}[{j}].controller", f("runs")),
        )?;
        let e = ctx.refs.excitations.index(
            cx,
            &r.excitation,
            &format!("{}[{j}].excitation", f("runs")),
        )?;
        let run = ctx
            .runs
            .iter()
            .position(|k| k.controller == c && k.excitation == e)
            .ok_or_else(|| {
                cx.err(
                    span(&r.controller),
                    format!("{}[{j}]", f("runs")),
                    K::Reference,
                    format!(
                        "controller `{}` is not run under excitation `{}`",
                        r.controller.get_ref(),
                        r.excitation.get_ref()
                    ),
                    Some("add it to that excitation's `controllers` list"),
                )
            })?;
        out.push(run);
    }
    Ok(out)
}

/// An `ida` or `fragility` figure: its controllers (of the IDA) and limit state.
fn ida_figure(
    cx: &Ctx,
    fg: &RawFigure,
    ctx: &Context,
    f: &dyn Fn(&str) -> String,
) -> R<FigureKind> {
    let fragility = *fg.kind.get_ref() == FigureKeyword::Fragility;
    let section = if fragility { "[fragility]" } else { "[ida]" };
    let Some(ida) = ctx.ida.filter(|i| !fragility || i.fragility.is_some()) else {
        return Err(cx.err(
            span(&fg.kind),
            f("kind"),
            K::Reference,
            format!("this figure needs a {section} section"),
            None,
        ));
    };
    let controllers = match &fg.controllers {
        None => vec![],
        Some(v) => {
            let c = ctx.refs.controllers.indices(cx, v, &f("controllers"))?;
            if let Some(&x) = c.iter().find(|x| !ida.controllers.contains(x)) {
                return Err(cx.err(
                    span(v),
                    f("controllers"),
                    K::Reference,
                    format!(
                        "controller `{}` is not in the IDA",
                        ctx.refs.designs[x].name
                    ),
                    Some("`ida.controllers` lists the controllers analysed"),
                ));
            }
            c
        }
    };
    if !fragility {
        return Ok(FigureKind::Ida { controllers });
    }
    let limits = ida
        .fragility
        .as_ref()
        .map(|fr| fr.limit_drift_ratios.clone())
        .unwrap_or_default();
    let given = fg.limit_drift_ratio.as_ref().ok_or_else(|| {
        cx.err(
            span(&fg.kind),
            f("limit_drift_ratio"),
            K::MissingField,
            "a fragility figure needs `limit_drift_ratio` (one of `fragility.limit_drift_ratios`)",
            None,
        )
    })?;
    let x = *given.get_ref();
    if !limits.contains(&x) {
        let list: Vec<String> = limits.iter().map(|l| l.to_string()).collect();
        return Err(cx.err(
            span(given),
            f("limit_drift_ratio"),
            K::Reference,
            format!("{x} is not one of the fragility's limit states"),
            Some(&format!(
                "`fragility.limit_drift_ratios`: {}",
                list.join(", ")
            )),
        ));
    }
    Ok(FigureKind::Fragility {
        controllers,
        limit_drift_ratio: x,
    })
}
