//! `[criteria]`: when the benchmark evaluation criteria warn; and the warning that an
//! excitation without an uncontrolled run leaves the criteria's ratios without a baseline.

use super::{span, Ctx, R};
use crate::config::experiment::{Controller, CriteriaOptions, Design, Excitation};
use crate::config::raw::RawCriteria;
use crate::config::Warning;

pub(super) fn criteria(
    cx: &mut Ctx,
    raw: &RawCriteria,
    controllers: &[Controller],
    excitations: &[Excitation],
) -> R<CriteriaOptions> {
    let mut out = CriteriaOptions::default();
    if let Some(v) = &raw.max_force_over_weight {
        let field = "criteria.max_force_over_weight";
        out.max_force_over_weight = cx.positive(v, field)?;
        if out.max_force_over_weight > 1.0 {
            cx.warn(
                span(v),
                field,
                format!(
                    "{} is {:.0} % of the building's weight",
                    out.max_force_over_weight,
                    100.0 * out.max_force_over_weight
                ),
                "the field is a fraction: 0.1 warns above 10 % of the weight",
            );
        }
    }
    let none: Vec<usize> = (0..controllers.len())
        .filter(|&c| matches!(controllers[c].design, Design::None))
        .collect();
    if none.is_empty() {
        cx.warnings.push(Warning {
            field: Some("controllers".into()),
            line: None,
            message: "no controller of kind `none`: the evaluation criteria compare each controller with the uncontrolled building, so their ratios stay empty (null)".into(),
            hint: Some("add `[[controllers]] name = \"uncontrolled\"`, `kind = \"none\"`".into()),
        });
        return Ok(out);
    }
    for (i, e) in excitations.iter().enumerate() {
        if !e.controllers.iter().any(|c| none.contains(c)) {
            cx.warnings.push(Warning {
                field: Some(format!("excitations[{i}].controllers")),
                line: Some(e.origin.line).filter(|l| *l > 0),
                message: format!(
                    "excitation `{}` runs no uncontrolled building: the evaluation criteria leave it out of their ratios",
                    e.name
                ),
                hint: Some(format!(
                    "add `{}` to its `controllers` list",
                    controllers[none[0]].name
                )),
            });
        }
    }
    Ok(out)
}
