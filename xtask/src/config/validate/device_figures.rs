//! The device figures of `[[figures]]`: `hysteresis` (story force against story drift of
//! runs) and `mr_damper` (a clipped-optimal controller's damper at the published test
//! conditions).

use super::figures::Context;
use super::{span, Ctx, R};
use crate::config::error::ConfigErrorKind as K;
use crate::config::experiment::{Design, FigureKind};
use crate::config::raw::{LoopAxis, Quantity, RawFigure};

/// A `hysteresis` figure of `runs`: `floor` is the story; without `quantity` it draws the
/// yielding story's restoring force (every run on the yielding building), with `quantity =
/// "force"` the device force (the story needs an actuator).
pub(super) fn hysteresis(
    cx: &Ctx,
    fg: &RawFigure,
    ctx: &Context,
    runs: Vec<usize>,
    f: &dyn Fn(&str) -> String,
) -> R<FigureKind> {
    let story = fg.floor.as_ref().ok_or_else(|| {
        cx.err(
            span(&fg.kind),
            f("floor"),
            K::MissingField,
            "a hysteresis figure needs `floor` (the story)",
            None,
        )
    })?;
    let s = *story.get_ref();
    if s == 0 || s > ctx.nfloors {
        return Err(cx.err(
            span(story),
            f("floor"),
            K::FloorOutOfRange,
            format!(
                "story {s} does not exist: the building has {} stories",
                ctx.nfloors
            ),
            None,
        ));
    }
    let restoring = match &fg.quantity {
        None => true,
        Some(q) if *q.get_ref() == Quantity::Force => false,
        Some(q) => {
            return Err(cx.err(
                span(q),
                f("quantity"),
                K::Invalid,
                "a hysteresis figure draws the story's restoring force (no `quantity`) or the device force (`quantity = \"force\"`)",
                None,
            ))
        }
    };
    if restoring {
        for &r in &runs {
            let e = ctx.runs[r].excitation;
            if !ctx.yielding.is_some_and(|y| y.excitations[e]) {
                return Err(cx.err(
                    fg.runs.as_ref().map_or(span(&fg.kind), span),
                    f("runs"),
                    K::Reference,
                    format!(
                        "excitation `{}` does not run on the yielding building: its stories have no hysteresis",
                        ctx.refs.excitations.names[e]
                    ),
                    Some("set `building = \"yielding\"` on the excitation, or draw the device force (`quantity = \"force\"`)"),
                ));
            }
        }
    } else if !ctx.actuator_stories.contains(&s) {
        return Err(cx.err(
            span(story),
            f("floor"),
            K::FloorOutOfRange,
            format!("story {s} has no actuator"),
            Some("`actuators.stories` lists the stories with actuators"),
        ));
    }
    Ok(FigureKind::Hysteresis {
        story: s,
        runs,
        restoring,
    })
}

/// An `mr_damper` figure: `controller` names a `clipped_optimal` controller.
pub(super) fn mr_damper(
    cx: &Ctx,
    fg: &RawFigure,
    ctx: &Context,
    f: &dyn Fn(&str) -> String,
) -> R<FigureKind> {
    let c = fg.controller.as_ref().ok_or_else(|| {
        cx.err(
            span(&fg.kind),
            f("controller"),
            K::MissingField,
            "an mr_damper figure needs `controller` (a `clipped_optimal` controller)",
            None,
        )
    })?;
    let i = ctx.refs.controllers.index(cx, c, &f("controller"))?;
    if !matches!(ctx.refs.designs[i].design, Design::ClippedOptimal { .. }) {
        return Err(cx.err(
            span(c),
            f("controller"),
            K::Reference,
            format!(
                "controller `{}` has no MR dampers (it is not `clipped_optimal`)",
                c.get_ref()
            ),
            None,
        ));
    }
    Ok(FigureKind::MrDamper {
        controller: i,
        against: fg
            .against
            .as_ref()
            .map_or(LoopAxis::Displacement, |a| *a.get_ref()),
    })
}
