//! `[structure]`, `[structure.damping]`, `[actuators]`, `[sensors]` and `[drift_check]`: the
//! building, built here with plumb-structure, and its plausibility warnings.

use faer::Mat;
use plumb_structure::metrics::DriftCheckOptions;
use plumb_structure::{Actuators, Damping, Sensor, ShearBuilding};
use toml::Spanned;

use super::{span, Count, Ctx, R};
use crate::config::error::ConfigErrorKind as K;
use crate::config::experiment::Structure;
use crate::config::raw::{
    DampingKind, NumOrList, RawActuators, RawDamping, RawDriftCheck, RawSensors, RawStructure,
};

/// Plausible ranges: outside them a value is valid but almost surely a unit slip.
const MIN_FLOOR_MASS_KG: f64 = 1e3;
/// Plausible story heights (m): outside, a warning (cm or mm given for m).
const STORY_HEIGHT_RANGE_M: (f64, f64) = (2.0, 10.0);
/// Actuator capacities and control units below this (N) are a warning (MN or kN meant).
const MIN_FORCE_N: f64 = 1e3;
const MIN_STORY_STIFFNESS_N_PER_M: f64 = 1e5;
const MAX_DAMPING_RATIO: f64 = 0.5;
const FIRST_PERIOD_RANGE_S: (f64, f64) = (0.05, 20.0);

/// A scalar-or-list expanded to one value per story, checked against the story count and
/// for positivity. `count` is None while no count is known (this list then sets it).
fn per_story(
    cx: &Ctx,
    v: &Spanned<NumOrList>,
    count: Option<&Count>,
    field: &str,
    unit: &str,
) -> R<Vec<f64>> {
    let vals = match (v.get_ref(), count) {
        (NumOrList::List(l), _) => l.clone(),
        (NumOrList::Num(x), Some(c)) => vec![*x; c.n],
        (NumOrList::Num(_), None) => {
            return Err(cx.err(
                span(v),
                field,
                K::Length,
                "a single value needs `structure.stories` to say how many stories there are",
                Some("give a list (floor 1 first) or set `stories = N`"),
            ))
        }
    };
    if vals.is_empty() {
        return Err(cx.err(span(v), field, K::Length, "empty list", None));
    }
    if let Some(c) = count {
        if vals.len() != c.n {
            return Err(cx.err(
                span(v),
                field,
                K::Length,
                format!("{} values, but {}", vals.len(), c.from),
                Some("give one value per story, floor 1 first"),
            ));
        }
    }
    for (i, x) in vals.iter().enumerate() {
        if !(x.is_finite() && *x > 0.0) {
            return Err(cx.err(
                span(v),
                format!("{field}[{i}]"),
                K::NonPositive,
                format!(
                    "story {} has {x} {unit}; every value must be positive",
                    i + 1
                ),
                None,
            ));
        }
    }
    Ok(vals)
}

/// The building of `[structure]`, with the story count and its source.
pub(super) fn structure(cx: &mut Ctx, s: &RawStructure) -> R<(Structure, Count)> {
    let declared = match &s.stories {
        Some(n) if *n.get_ref() == 0 => {
            return Err(cx.err(
                span(n),
                "structure.stories",
                K::NonPositive,
                "a building needs at least one story",
                None,
            ))
        }
        Some(n) => Some(Count {
            n: cx.at_most(
                n,
                "structure.stories",
                cx.limits.stories,
                "the synthesis costs the cube of the number of states",
            )?,
            from: format!("`structure.stories` = {}", n.get_ref()),
        }),
        None => None,
    };
    let lists = [
        (&s.masses_kg, "structure.masses_kg"),
        (&s.stiffnesses_n_per_m, "structure.stiffnesses_n_per_m"),
        (&s.heights_m, "structure.heights_m"),
    ];
    let first_list = lists.iter().find_map(|(v, field)| match v.get_ref() {
        NumOrList::List(l) => Some(Count {
            n: l.len(),
            from: format!("`{field}` has {}", l.len()),
        }),
        NumOrList::Num(_) => None,
    });
    let count = declared.or(first_list);
    let masses = per_story(cx, &s.masses_kg, count.as_ref(), lists[0].1, "kg")?;
    let count = count.unwrap_or_else(|| Count {
        n: masses.len(),
        from: format!("`structure.masses_kg` has {}", masses.len()),
    });
    let n = count.n;
    let stiff = per_story(cx, &s.stiffnesses_n_per_m, Some(&count), lists[1].1, "N/m")?;
    let heights = per_story(cx, &s.heights_m, Some(&count), lists[2].1, "m")?;
    let damping = damping(cx, &s.damping, &count)?;

    let building_err = |e: plumb_structure::StructureError| {
        cx.err(
            span(&s.masses_kg),
            "structure",
            K::Invalid,
            format!("the building cannot be built: {e}"),
            None,
        )
    };
    let bare = ShearBuilding::from_stories(&masses, &stiff, &heights).map_err(building_err)?;
    let building = bare.with_damping(&damping).map_err(|e| {
        cx.err(
            span(&s.damping.kind),
            "structure.damping",
            K::Invalid,
            format!("the damping cannot be built: {e}"),
            None,
        )
    })?;
    let modal = building.modal().map_err(building_err)?;

    for (vals, limit, v, field, what, unit, hint) in [
        (
            &masses,
            MIN_FLOOR_MASS_KG,
            &s.masses_kg,
            "structure.masses_kg",
            ["floor", "has a mass", "have masses"],
            "kg",
            "masses are in kg: were tonnes given?",
        ),
        (
            &stiff,
            MIN_STORY_STIFFNESS_N_PER_M,
            &s.stiffnesses_n_per_m,
            "structure.stiffnesses_n_per_m",
            ["story", "has a stiffness", "have stiffnesses"],
            "N/m",
            "stiffnesses are in N/m: were kN/m or MN/m given?",
        ),
    ] {
        let low: Vec<usize> = (1..=n).filter(|&i| vals[i - 1] < limit).collect();
        if !low.is_empty() {
            let smallest = vals.iter().copied().fold(f64::INFINITY, f64::min);
            cx.warn(
                span(v),
                field,
                format!(
                    "{} below {limit:e} {unit} (smallest {} {unit})",
                    places(&low, n, what),
                    super::num(smallest)
                ),
                hint,
            );
        }
    }
    // story heights of a building are 2-10 m: 350 is centimetres, 0.035 is a slip too
    let (lo, hi) = STORY_HEIGHT_RANGE_M;
    let odd: Vec<usize> = (1..=n)
        .filter(|&i| !(lo..=hi).contains(&heights[i - 1]))
        .collect();
    if !odd.is_empty() {
        let x = heights[odd[0] - 1];
        cx.warn(
            span(&s.heights_m),
            "structure.heights_m",
            format!(
                "{} outside {lo}-{hi} m (story {} is {} m)",
                places(&odd, n, ["story", "has a height", "have heights"]),
                odd[0],
                super::num(x)
            ),
            "heights are in m: were cm or mm given?",
        );
    }
    let ratios = &modal.damping_ratios;
    let damped: Vec<usize> = (1..=ratios.len())
        .filter(|&i| ratios[i - 1] > MAX_DAMPING_RATIO)
        .collect();
    if !damped.is_empty() {
        let largest = ratios.iter().copied().fold(0.0, f64::max);
        cx.warn(
            span(&s.damping.kind),
            "structure.damping",
            format!(
                "{} above {MAX_DAMPING_RATIO} (largest {largest:.3})",
                places(
                    &damped,
                    n,
                    ["mode", "has a damping ratio", "have damping ratios"]
                )
            ),
            "damping ratios are fractions (0.05 = 5 %); a damping matrix is in N s/m",
        );
    }
    if let Some(w1) = modal.frequencies_rad_s.first() {
        let t1 = 2.0 * std::f64::consts::PI / w1;
        let (lo, hi) = FIRST_PERIOD_RANGE_S;
        if !(lo..=hi).contains(&t1) {
            cx.warn(
                span(&s.masses_kg),
                "structure",
                format!("the first natural period is {t1:.4} s, outside {lo}-{hi} s"),
                "check the units of the masses (kg) and stiffnesses (N/m)",
            );
        }
    }
    let structure = Structure {
        building,
        modal,
        damping,
        masses_kg: masses,
        stiffnesses_n_per_m: stiff,
        heights_m: heights,
    };
    Ok((structure, count))
}

/// "floor 3 has a mass", "floors 1, 2 have masses", "every floor has a mass".
fn places(which: &[usize], total: usize, [what, one, several]: [&str; 3]) -> String {
    match which {
        [i] if total > 1 => format!("{what} {i} {one}"),
        _ if which.len() == total => format!("every {what} {one}"),
        _ => {
            let mut list: Vec<String> = which.iter().take(8).map(usize::to_string).collect();
            if which.len() > 8 {
                list.push("...".into());
            }
            format!("{} {} {several}", super::plural(what), list.join(", "))
        }
    }
}

fn damping(cx: &Ctx, d: &RawDamping, count: &Count) -> R<Damping> {
    let n = count.n;
    let kind = *d.kind.get_ref();
    let missing = |field: &str, message: &str, hint: Option<&str>| {
        cx.err(
            span(&d.kind),
            format!("structure.damping.{field}"),
            K::MissingField,
            message,
            hint,
        )
    };
    let keyword = match kind {
        DampingKind::None => "none",
        DampingKind::Matrix => "matrix",
        DampingKind::Rayleigh => "rayleigh",
        DampingKind::Modal => "modal",
    };
    let why = format!("does not apply to damping kind `{keyword}`");
    if kind != DampingKind::Matrix {
        cx.not_here(
            &d.matrix_n_s_per_m,
            "structure.damping.matrix_n_s_per_m",
            &why,
        )?;
    }
    if !matches!(kind, DampingKind::Rayleigh | DampingKind::Modal) {
        cx.not_here(&d.ratios, "structure.damping.ratios", &why)?;
    }
    if kind != DampingKind::Rayleigh {
        cx.not_here(&d.modes, "structure.damping.modes", &why)?;
    }
    Ok(match kind {
        DampingKind::None => Damping::None,
        DampingKind::Matrix => {
            let field = "structure.damping.matrix_n_s_per_m";
            let m = d.matrix_n_s_per_m.as_ref().ok_or_else(|| {
                missing(
                    "matrix_n_s_per_m",
                    "damping kind `matrix` needs `matrix_n_s_per_m`",
                    Some("an n x n list of rows, N s/m"),
                )
            })?;
            let rows = m.get_ref();
            if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                let shape = rows.iter().map(Vec::len).max().unwrap_or(0);
                return Err(cx.err(
                    span(m),
                    field,
                    K::Length,
                    format!(
                        "{} rows of up to {shape} entries, but {}: must be {n} x {n}",
                        rows.len(),
                        count.from
                    ),
                    None,
                ));
            }
            for i in 0..n {
                for j in 0..n {
                    let (a, b) = (rows[i][j], rows[j][i]);
                    if !a.is_finite() || (a - b).abs() > 1e-9 * (a.abs() + b.abs()) {
                        return Err(cx.err(
                            span(m),
                            field,
                            K::Invalid,
                            format!(
                                "must be finite and symmetric; entry ({}, {}) is {a}, ({}, {}) is {b}",
                                i + 1,
                                j + 1,
                                j + 1,
                                i + 1
                            ),
                            None,
                        ));
                    }
                }
                if rows[i][i] < 0.0 {
                    return Err(cx.err(
                        span(m),
                        field,
                        K::Invalid,
                        format!("diagonal entry {} is negative", i + 1),
                        None,
                    ));
                }
            }
            Damping::Matrix(Mat::from_fn(n, n, |i, j| rows[i][j]))
        }
        DampingKind::Rayleigh => {
            let r = d.ratios.as_ref().ok_or_else(|| {
                missing(
                    "ratios",
                    "Rayleigh damping needs `ratios = [zeta_i, zeta_j]` and `modes = [i, j]`",
                    None,
                )
            })?;
            let m = d
                .modes
                .as_ref()
                .ok_or_else(|| missing("modes", "Rayleigh damping needs `modes = [i, j]`", None))?;
            let rv = r.get_ref();
            if rv.len() != 2 || rv.iter().any(|z| !(z.is_finite() && *z >= 0.0)) {
                return Err(cx.err(
                    span(r),
                    "structure.damping.ratios",
                    K::Invalid,
                    "two ratios >= 0 are needed",
                    Some("e.g. ratios = [0.05, 0.05]"),
                ));
            }
            let mv = m.get_ref();
            if mv.len() != 2 || mv[0] == mv[1] || mv.iter().any(|&k| k == 0 || k > n) {
                return Err(cx.err(
                    span(m),
                    "structure.damping.modes",
                    K::FloorOutOfRange,
                    format!("two distinct mode numbers in 1..={n} are needed"),
                    Some("e.g. modes = [1, 5]"),
                ));
            }
            Damping::Rayleigh {
                ratio_i: rv[0],
                mode_i: mv[0],
                ratio_j: rv[1],
                mode_j: mv[1],
            }
        }
        DampingKind::Modal => {
            let r = d.ratios.as_ref().ok_or_else(|| {
                missing(
                    "ratios",
                    "modal damping needs `ratios` (one per mode, or one for all)",
                    None,
                )
            })?;
            let v = r.get_ref();
            if !(v.len() == 1 || v.len() == n) {
                return Err(cx.err(
                    span(r),
                    "structure.damping.ratios",
                    K::Length,
                    format!("{} ratios, but {}: give 1 or {n}", v.len(), count.from),
                    None,
                ));
            }
            if v.iter().any(|z| !(z.is_finite() && *z >= 0.0)) {
                return Err(cx.err(
                    span(r),
                    "structure.damping.ratios",
                    K::Invalid,
                    "every ratio must be finite and >= 0",
                    None,
                ));
            }
            Damping::Modal(v.clone())
        }
    })
}

/// `[actuators]`: plumb-structure's inter-story actuators (with their capacity) and their
/// stories.
pub(super) fn actuators(cx: &mut Ctx, a: &RawActuators, n: usize) -> R<(Actuators, Vec<usize>)> {
    let stories = match &a.stories {
        Some(v) => cx.floors_in_range(v, n, "actuators.stories", "story")?,
        None => (1..=n).collect(),
    };
    let unit_n = cx.opt_pos(&a.unit_n, "actuators.unit_n", 1e6)?;
    if let Some(u) = a.unit_n.as_ref().filter(|_| unit_n < MIN_FORCE_N) {
        cx.warn(
            span(u),
            "actuators.unit_n",
            format!(
                "the control unit is {} N, below {MIN_FORCE_N} N",
                super::num(unit_n)
            ),
            "unit_n is in N (1 MN = 1e6 N, the default): was MN given?",
        );
    }
    let act = Actuators::inter_story(n, &stories, unit_n).map_err(|e| {
        cx.err(
            a.stories.as_ref().map_or(0..0, span),
            "actuators",
            K::Invalid,
            format!("the actuators cannot be placed: {e}"),
            None,
        )
    })?;
    let Some(c) = &a.capacity_n else {
        return Ok((act, stories));
    };
    let field = "actuators.capacity_n";
    let cap = c.get_ref().expand(stories.len());
    if cap.len() != stories.len() {
        let from = if a.stories.is_some() {
            "`actuators.stories` lists"
        } else {
            "the building (an actuator in every story) has"
        };
        return Err(cx.err(
            span(c),
            field,
            K::Length,
            format!(
                "{} capacities, but {from} {} actuators",
                cap.len(),
                stories.len()
            ),
            Some("give one capacity (N) for all, or one per actuator"),
        ));
    }
    if let Some(i) = cap.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
        return Err(cx.err(
            span(c),
            format!("{field}[{i}]"),
            K::NonPositive,
            format!(
                "the actuator of story {} has capacity {} N; every capacity must be positive",
                stories[i], cap[i]
            ),
            None,
        ));
    }
    if let Some(i) = cap.iter().position(|x| *x < MIN_FORCE_N) {
        cx.warn(
            span(c),
            field,
            format!(
                "the actuator of story {} has capacity {} N, below {MIN_FORCE_N} N",
                stories[i],
                super::num(cap[i])
            ),
            "capacities are in N: was kN or MN given?",
        );
    }
    let act = act
        .with_capacity(&cap)
        .map_err(|e| cx.err(span(c), field, K::Invalid, e.to_string(), None))?;
    Ok((act, stories))
}

/// `[sensors]`: plumb-structure's sensors, one per listed floor (story, for drift).
pub(super) fn sensors(cx: &Ctx, s: &RawSensors, n: usize) -> R<Vec<Sensor>> {
    let kind = s.kind.get_ref().kind();
    let what = if kind == plumb_structure::SensorKind::Drift {
        "story"
    } else {
        "floor"
    };
    let floors = cx.floors_in_range(&s.floors, n, "sensors.floors", what)?;
    let gain = cx.opt_pos(&s.noise_gain, "sensors.noise_gain", 0.01)?;
    Ok(floors
        .into_iter()
        .map(|f| Sensor::new(kind, f, gain))
        .collect())
}

/// `[drift_check]` (ASCE 7-16; the seed's eq. 16-17 with `r = 1`) and its procedure (None:
/// by each run's building).
pub(super) fn drift_check(
    cx: &Ctx,
    d: &RawDriftCheck,
) -> R<(
    DriftCheckOptions,
    Option<plumb_structure::metrics::DriftProcedure>,
)> {
    use crate::config::raw::DriftProcedureKeyword as P;
    use plumb_structure::metrics::DriftProcedure;
    let mut opts = DriftCheckOptions::default();
    opts.cd = cx.opt_pos(&d.cd, "drift_check.cd", opts.cd)?;
    opts.r = cx.opt_pos(&d.r, "drift_check.r", opts.r)?;
    opts.ie = cx.opt_pos(&d.ie, "drift_check.ie", opts.ie)?;
    opts.limit_ratio = cx.opt_pos(&d.limit_ratio, "drift_check.limit_ratio", opts.limit_ratio)?;
    let procedure = match d.procedure.as_ref().map(|p| *p.get_ref()) {
        None | Some(P::Auto) => None,
        Some(P::LinearResponseHistory) => Some(DriftProcedure::LinearResponseHistory),
        Some(P::NonlinearResponseHistory) => Some(DriftProcedure::NonlinearResponseHistory),
    };
    Ok((opts, procedure))
}
