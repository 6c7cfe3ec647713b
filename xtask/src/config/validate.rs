//! Checks every value of a parsed experiment file and resolves defaults and paths.

use std::collections::HashSet;
use std::ops::Range;

use toml::Spanned;

use super::error::{ConfigError, ConfigErrorKind as K, Locator};
use super::raw::*;
use super::*;

type R<T> = Result<T, ConfigError>;

fn span<T>(s: &Spanned<T>) -> Range<usize> {
    s.span()
}

fn positive(loc: &Locator, v: &Spanned<f64>, field: &str) -> R<f64> {
    let x = *v.get_ref();
    if !(x.is_finite() && x > 0.0) {
        return Err(loc.error(
            span(v),
            field,
            K::NonPositive,
            format!("must be a positive finite number, found {x}"),
            None,
        ));
    }
    Ok(x)
}

fn nonneg(loc: &Locator, v: &Spanned<f64>, field: &str) -> R<f64> {
    let x = *v.get_ref();
    if !(x.is_finite() && x >= 0.0) {
        return Err(loc.error(
            span(v),
            field,
            K::Invalid,
            format!("must be a finite number >= 0, found {x}"),
            None,
        ));
    }
    Ok(x)
}

fn opt_pos(loc: &Locator, v: &Option<Spanned<f64>>, field: &str, default: f64) -> R<f64> {
    v.as_ref().map_or(Ok(default), |v| positive(loc, v, field))
}

fn opt_nonneg(loc: &Locator, v: &Option<Spanned<f64>>, field: &str, default: f64) -> R<f64> {
    v.as_ref().map_or(Ok(default), |v| nonneg(loc, v, field))
}

/// Expands a scalar-or-list to `n` values, checking length and positivity.
fn per_story(
    loc: &Locator,
    v: &Spanned<NumOrList>,
    n: Option<usize>,
    field: &str,
    unit: &str,
) -> R<Vec<f64>> {
    let vals = match (v.get_ref(), n) {
        (NumOrList::List(l), _) => l.clone(),
        (NumOrList::Num(x), Some(n)) => vec![*x; n],
        (NumOrList::Num(_), None) => {
            return Err(loc.error(
                span(v),
                field,
                K::Length,
                "a single value needs `structure.stories` to say how many stories there are",
                Some("give a list (floor 1 first) or set `stories = N`"),
            ))
        }
    };
    if vals.is_empty() {
        return Err(loc.error(span(v), field, K::Length, "empty list", None));
    }
    if let Some(n) = n {
        if vals.len() != n {
            return Err(loc.error(
                span(v),
                field,
                K::Length,
                format!("{} values for {n} stories", vals.len()),
                Some("give one value per story, floor 1 first"),
            ));
        }
    }
    for (i, x) in vals.iter().enumerate() {
        if !(x.is_finite() && *x > 0.0) {
            return Err(loc.error(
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

fn floors_in_range(
    loc: &Locator,
    v: &Spanned<Vec<usize>>,
    n: usize,
    field: &str,
    what: &str,
) -> R<Vec<usize>> {
    let vals = v.get_ref().clone();
    if vals.is_empty() {
        return Err(loc.error(span(v), field, K::Length, "empty list", None));
    }
    let mut seen = HashSet::new();
    for &f in &vals {
        if f == 0 || f > n {
            return Err(loc.error(
                span(v),
                field,
                K::FloorOutOfRange,
                format!(
                    "{what} {f} does not exist: the building has {n} {what}s, numbered 1 to {n}"
                ),
                Some("floors and stories are numbered from 1 (floor 1 / story 1 is the lowest)"),
            ));
        }
        if !seen.insert(f) {
            return Err(loc.error(
                span(v),
                field,
                K::Invalid,
                format!("{what} {f} is listed twice"),
                None,
            ));
        }
    }
    Ok(vals)
}

fn name_ok(loc: &Locator, v: &Spanned<String>, field: &str) -> R<String> {
    let s = v.get_ref();
    if s.is_empty()
        || !s
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
        || s.starts_with('.')
    {
        return Err(loc.error(
            span(v),
            field,
            K::Invalid,
            format!("`{s}` is not a valid name"),
            Some("names are used as file names: letters, digits, '-', '_' and '.' only"),
        ));
    }
    Ok(s.clone())
}

fn keyword<'a, T: Clone>(
    loc: &Locator,
    v: &Spanned<String>,
    field: &str,
    table: &'a [(&'a str, T)],
) -> R<T> {
    table
        .iter()
        .find(|(k, _)| *k == v.get_ref())
        .map(|(_, t)| t.clone())
        .ok_or_else(|| {
            let allowed: Vec<&str> = table.iter().map(|(k, _)| *k).collect();
            loc.error(
                span(v),
                field,
                K::UnknownKeyword,
                format!("unknown value `{}`", v.get_ref()),
                Some(&format!("one of: {}", allowed.join(", "))),
            )
        })
}

fn det(m: &[Vec<f64>]) -> f64 {
    let n = m.len();
    let mut a: Vec<Vec<f64>> = m.to_vec();
    let mut d = 1.0;
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))
            .unwrap_or(k);
        if a[p][k] == 0.0 {
            return 0.0;
        }
        if p != k {
            a.swap(p, k);
            d = -d;
        }
        d *= a[k][k];
        for i in k + 1..n {
            let f = a[i][k] / a[k][k];
            for j in k..n {
                a[i][j] -= f * a[k][j];
            }
        }
    }
    d
}

/// `I + alpha T` for the drift operator T (ones on the diagonal, -1 below), row-major.
pub fn coupling(n: usize, alpha: &AlphaSpec) -> Vec<Vec<f64>> {
    let t = |i: usize, j: usize| {
        if i == j {
            1.0
        } else if i == j + 1 {
            -1.0
        } else {
            0.0
        }
    };
    let mut out = vec![vec![0.0; n]; n];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            let at: f64 = match alpha {
                AlphaSpec::Scalar(a) => a * t(i, j),
                AlphaSpec::PerStory(a) => a[i] * t(i, j),
                AlphaSpec::Matrix(m) => (0..n).map(|k| m[i][k] * t(k, j)).sum(),
            };
            *x = if i == j { 1.0 } else { 0.0 } + at;
        }
    }
    out
}

pub fn validate(loc: &Locator, raw: RawConfig) -> R<Experiment> {
    let name = name_ok(loc, &raw.name, "name")?;

    // ---- structure
    let s = &raw.structure;
    let n_declared = match &s.stories {
        Some(n) if *n.get_ref() == 0 => {
            return Err(loc.error(
                span(n),
                "structure.stories",
                K::NonPositive,
                "a building needs at least one story",
                None,
            ))
        }
        Some(n) => Some(*n.get_ref()),
        None => None,
    };
    let n_from_lists = [&s.masses_kg, &s.stiffnesses_n_per_m, &s.heights_m]
        .iter()
        .find_map(|v| match v.get_ref() {
            NumOrList::List(l) => Some(l.len()),
            NumOrList::Num(_) => None,
        });
    let n_hint = n_declared.or(n_from_lists);
    let masses = per_story(loc, &s.masses_kg, n_hint, "structure.masses_kg", "kg")?;
    let n = masses.len();
    let stiff = per_story(
        loc,
        &s.stiffnesses_n_per_m,
        Some(n),
        "structure.stiffnesses_n_per_m",
        "N/m",
    )?;
    let heights = per_story(loc, &s.heights_m, Some(n), "structure.heights_m", "m")?;
    let d = &s.damping;
    let dkind = keyword(
        loc,
        &d.kind,
        "structure.damping.kind",
        &[("none", 0), ("matrix", 1), ("rayleigh", 2), ("modal", 3)],
    )?;
    let damping = match dkind {
        0 => DampingSpec::None,
        1 => {
            let m = d.matrix_n_s_per_m.as_ref().ok_or_else(|| {
                loc.error(
                    span(&d.kind),
                    "structure.damping.matrix_n_s_per_m",
                    K::MissingField,
                    "damping kind `matrix` needs `matrix_n_s_per_m`",
                    Some("an n x n list of rows, N s/m"),
                )
            })?;
            let rows = m.get_ref();
            if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                return Err(loc.error(
                    span(m),
                    "structure.damping.matrix_n_s_per_m",
                    K::Length,
                    format!("must be {n} x {n}"),
                    None,
                ));
            }
            for i in 0..n {
                for j in 0..n {
                    let (a, b) = (rows[i][j], rows[j][i]);
                    if !a.is_finite() || (a - b).abs() > 1e-9 * (a.abs() + b.abs()) {
                        return Err(loc.error(
                            span(m),
                            "structure.damping.matrix_n_s_per_m",
                            K::Invalid,
                            format!("must be finite and symmetric; entry ({}, {}) is {a}, ({}, {}) is {b}", i + 1, j + 1, j + 1, i + 1),
                            None,
                        ));
                    }
                }
                if rows[i][i] < 0.0 {
                    return Err(loc.error(
                        span(m),
                        "structure.damping.matrix_n_s_per_m",
                        K::Invalid,
                        format!("diagonal entry {} is negative", i + 1),
                        None,
                    ));
                }
            }
            DampingSpec::Matrix(rows.clone())
        }
        2 => {
            let field = "structure.damping.ratios";
            let r = d.ratios.as_ref().ok_or_else(|| {
                loc.error(
                    span(&d.kind),
                    field,
                    K::MissingField,
                    "Rayleigh damping needs `ratios = [zeta_i, zeta_j]` and `modes = [i, j]`",
                    None,
                )
            })?;
            let m = d.modes.as_ref().ok_or_else(|| {
                loc.error(
                    span(&d.kind),
                    "structure.damping.modes",
                    K::MissingField,
                    "Rayleigh damping needs `modes = [i, j]`",
                    None,
                )
            })?;
            if r.get_ref().len() != 2 || r.get_ref().iter().any(|z| !(z.is_finite() && *z >= 0.0)) {
                return Err(loc.error(
                    span(r),
                    field,
                    K::Invalid,
                    "two ratios >= 0 are needed",
                    Some("e.g. ratios = [0.05, 0.05]"),
                ));
            }
            let mv = m.get_ref();
            if mv.len() != 2 || mv[0] == mv[1] || mv.iter().any(|&k| k == 0 || k > n) {
                return Err(loc.error(
                    span(m),
                    "structure.damping.modes",
                    K::FloorOutOfRange,
                    format!("two distinct mode numbers in 1..={n} are needed"),
                    Some("e.g. modes = [1, 5]"),
                ));
            }
            DampingSpec::Rayleigh {
                ratio_i: r.get_ref()[0],
                mode_i: mv[0],
                ratio_j: r.get_ref()[1],
                mode_j: mv[1],
            }
        }
        _ => {
            let r = d.ratios.as_ref().ok_or_else(|| {
                loc.error(
                    span(&d.kind),
                    "structure.damping.ratios",
                    K::MissingField,
                    "modal damping needs `ratios` (one per mode, or one for all)",
                    None,
                )
            })?;
            let v = r.get_ref();
            if !(v.len() == 1 || v.len() == n) || v.iter().any(|z| !(z.is_finite() && *z >= 0.0)) {
                return Err(loc.error(
                    span(r),
                    "structure.damping.ratios",
                    K::Invalid,
                    format!("give 1 or {n} ratios, each >= 0"),
                    None,
                ));
            }
            DampingSpec::Modal(v.clone())
        }
    };
    let structure = StructureSpec {
        masses_kg: masses,
        stiffnesses_n_per_m: stiff,
        heights_m: heights,
        damping,
    };

    // ---- actuators
    let a = &raw.actuators;
    let stories = match &a.stories {
        Some(v) => floors_in_range(loc, v, n, "actuators.stories", "story")?,
        None => (1..=n).collect(),
    };
    let unit_n = opt_pos(loc, &a.unit_n, "actuators.unit_n", 1e6)?;
    let capacity_n = match &a.capacity_n {
        None => None,
        Some(c) => {
            let v = match c.get_ref() {
                NumOrList::Num(x) => vec![*x; stories.len()],
                NumOrList::List(l) => l.clone(),
            };
            if v.len() != stories.len() || v.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(loc.error(
                    span(c),
                    "actuators.capacity_n",
                    K::Invalid,
                    format!(
                        "give one positive capacity (N) or {} of them, one per actuator",
                        stories.len()
                    ),
                    None,
                ));
            }
            Some(v)
        }
    };
    let actuators = ActuatorSpec {
        stories,
        unit_n,
        capacity_n,
    };

    // ---- sensors
    let se = &raw.sensors;
    let kind = keyword(
        loc,
        &se.kind,
        "sensors.kind",
        &[
            (
                "absolute_acceleration",
                SensorKindSpec::AbsoluteAcceleration,
            ),
            ("displacement", SensorKindSpec::RelativeDisplacement),
            ("velocity", SensorKindSpec::RelativeVelocity),
            ("drift", SensorKindSpec::Drift),
        ],
    )?;
    let what = if kind == SensorKindSpec::Drift {
        "story"
    } else {
        "floor"
    };
    let sensors = SensorSpec {
        kind,
        floors: floors_in_range(loc, &se.floors, n, "sensors.floors", what)?,
        noise_gain: opt_pos(loc, &se.noise_gain, "sensors.noise_gain", 0.01)?,
    };

    // ---- regulated outputs
    let rg = &raw.regulated;
    let alpha = match &rg.alpha {
        None => AlphaSpec::Scalar(1.0),
        Some(sp) => {
            let al = match sp.get_ref() {
                AlphaRaw::Scalar(x) => AlphaSpec::Scalar(*x),
                AlphaRaw::PerStory(v) => {
                    if v.len() != n {
                        return Err(loc.error(
                            span(sp),
                            "regulated.alpha",
                            K::Length,
                            format!("{} values for {n} stories", v.len()),
                            Some("a scalar, one value per story, or an n x n matrix"),
                        ));
                    }
                    AlphaSpec::PerStory(v.clone())
                }
                AlphaRaw::Matrix(m) => {
                    if m.len() != n || m.iter().any(|r| r.len() != n) {
                        return Err(loc.error(
                            span(sp),
                            "regulated.alpha",
                            K::Length,
                            format!("an alpha matrix must be {n} x {n}"),
                            None,
                        ));
                    }
                    AlphaSpec::Matrix(m.clone())
                }
            };
            let c = coupling(n, &al);
            let finite = c.iter().flatten().all(|x| x.is_finite());
            if !finite || det(&c).abs() < 1e-12 {
                return Err(loc.error(
                    span(sp),
                    "regulated.alpha",
                    K::RankDeficientWeights,
                    "I + alpha T is singular: the coupled error would not determine the displacements",
                    Some("avoid alpha = -1 (per story: 1 + alpha_i = 0)"),
                ));
            }
            al
        }
    };
    let effort_weight = match &rg.effort_weight {
        None => 1.0,
        Some(w) => {
            let x = *w.get_ref();
            if !(x.is_finite() && x > 0.0) {
                return Err(loc.error(
                    span(w),
                    "regulated.effort_weight",
                    K::RankDeficientWeights,
                    format!("effort weight {x} leaves D12 (the control-to-regulated-output map) without full column rank"),
                    Some("H-infinity, H2 and LQR designs need a positive effort weight (e.g. 1.0 per MN)"),
                ));
            }
            x
        }
    };
    let regulated = RegulatedSpec {
        displacement_weight: opt_nonneg(
            loc,
            &rg.displacement_weight,
            "regulated.displacement_weight",
            100.0,
        )?,
        drift_weight: opt_nonneg(loc, &rg.drift_weight, "regulated.drift_weight", 0.0)?,
        alpha,
        effort_weight,
    };
    if regulated.displacement_weight == 0.0 && regulated.drift_weight == 0.0 {
        let sp = rg.displacement_weight.as_ref().map_or(0..0, span);
        return Err(loc.error(
            sp,
            "regulated.displacement_weight",
            K::Invalid,
            "both the displacement and drift weights are 0: nothing of the structure is regulated",
            None,
        ));
    }

    // ---- unmodelled input
    let um = &raw.unmodelled;
    let bf = match &um.bf {
        None => (0..2 * n)
            .map(|i| if i + 1 < n { 1.0 } else { 0.0 })
            .collect(),
        Some(b) => {
            let v = b.get_ref();
            if v.len() != 2 * n || v.iter().any(|x| !x.is_finite()) {
                return Err(loc.error(
                    span(b),
                    "unmodelled.bf",
                    K::Length,
                    format!(
                        "Bf needs {} finite entries (the state is [q; q'] of {n} floors), found {}",
                        2 * n,
                        v.len()
                    ),
                    None,
                ));
            }
            v.clone()
        }
    };
    let unmodelled = UnmodelledSpec {
        bf,
        amplitude: opt_nonneg(loc, &um.amplitude, "unmodelled.amplitude", 0.02)?,
        omega_rad_s: opt_nonneg(loc, &um.omega_rad_s, "unmodelled.omega_rad_s", 10.0)?,
    };

    // ---- controllers
    let mut names = HashSet::new();
    let mut controllers = Vec::new();
    for (i, c) in raw.controllers.iter().enumerate() {
        let f = |k: &str| format!("controllers[{i}].{k}");
        let name = name_ok(loc, &c.name, &f("name"))?;
        if !names.insert(name.clone()) {
            return Err(loc.error(
                span(&c.name),
                f("name"),
                K::Reference,
                format!("controller `{name}` is defined twice"),
                None,
            ));
        }
        let kind = keyword(
            loc,
            &c.kind,
            &f("kind"),
            &[
                ("none", ControllerKind::None),
                ("lqr", ControllerKind::Lqr),
                ("lqg", ControllerKind::Lqg),
                ("hinf", ControllerKind::Hinf),
            ],
        )?;
        let gamma = c
            .gamma
            .as_ref()
            .map(|g| positive(loc, g, &f("gamma")))
            .transpose()?;
        if kind != ControllerKind::Hinf {
            for (opt, k) in [
                (&c.gamma, "gamma"),
                (&c.gamma_tol, "gamma_tol"),
                (&c.gamma_max, "gamma_max"),
                (&c.backoff, "backoff"),
            ] {
                if let Some(v) = opt {
                    return Err(loc.error(
                        span(v),
                        f(k),
                        K::Invalid,
                        format!("`{k}` applies to kind `hinf` only"),
                        None,
                    ));
                }
            }
        }
        let backoff = opt_pos(loc, &c.backoff, &f("backoff"), 1.0)?;
        if backoff < 1.0 {
            let sp = c.backoff.as_ref().map_or(0..0, span);
            return Err(loc.error(
                sp,
                f("backoff"),
                K::Invalid,
                format!("back-off factor {backoff} < 1 would ask for a level below the optimum"),
                Some("1.0 = no back-off; 1.05 = 5 % above gamma_opt"),
            ));
        }
        controllers.push(ControllerSpec {
            name,
            kind,
            sync: c.sync.unwrap_or(false),
            robust: c.robust.unwrap_or(false),
            gamma,
            gamma_tol: opt_pos(loc, &c.gamma_tol, &f("gamma_tol"), 1e-6)?,
            gamma_max: c
                .gamma_max
                .as_ref()
                .map(|g| positive(loc, g, &f("gamma_max")))
                .transpose()?,
            backoff,
        });
    }
    if controllers.is_empty() {
        return Err(loc.error(
            0..0,
            "controllers",
            K::MissingField,
            "no controllers: add at least one [[controllers]] table",
            Some("kind = \"none\" gives the uncontrolled building"),
        ));
    }
    let controller_names: Vec<String> = controllers.iter().map(|c| c.name.clone()).collect();
    let check_refs = |v: &Spanned<Vec<String>>, field: &str| -> R<Vec<String>> {
        for c in v.get_ref() {
            if !controller_names.contains(c) {
                return Err(loc.error(
                    span(v),
                    field,
                    K::Reference,
                    format!("no controller named `{c}`"),
                    Some(&format!(
                        "defined controllers: {}",
                        controller_names.join(", ")
                    )),
                ));
            }
        }
        Ok(v.get_ref().clone())
    };

    // ---- excitations
    let mut enames = HashSet::new();
    let mut excitations = Vec::new();
    for (i, e) in raw.excitations.iter().enumerate() {
        let f = |k: &str| format!("excitations[{i}].{k}");
        let name = name_ok(loc, &e.name, &f("name"))?;
        if !enames.insert(name.clone()) {
            return Err(loc.error(
                span(&e.name),
                f("name"),
                K::Reference,
                format!("excitation `{name}` is defined twice"),
                None,
            ));
        }
        let kind = keyword(
            loc,
            &e.kind,
            &f("kind"),
            &[("record", 0), ("stochastic", 1), ("harmonic", 2)],
        )?;
        let need = |v: &Option<Spanned<f64>>, k: &str| -> R<f64> {
            match v {
                Some(v) => positive(loc, v, &f(k)),
                None => Err(loc.error(
                    span(&e.kind),
                    f(k),
                    K::MissingField,
                    format!("excitation kind `{}` needs `{k}`", e.kind.get_ref()),
                    None,
                )),
            }
        };
        let motion = match kind {
            0 => {
                let file = e.file.as_ref().ok_or_else(|| {
                    loc.error(
                        span(&e.kind),
                        f("file"),
                        K::MissingField,
                        "a record excitation needs `file`",
                        Some("e.g. file = \"records/RSN6_IMPVALL_ELC180.AT2\""),
                    )
                })?;
                let path = resolve_path(&loc.file, file.get_ref()).ok_or_else(|| {
                    loc.error(span(file), f("file"), K::MissingRecord, format!("record file `{}` not found", file.get_ref()), Some("relative paths are looked up beside the config file, in its parent folder, then in the current directory; records/README.md lists the shipped records"))
                })?;
                let given = [e.scale.is_some(), e.pga_mps2.is_some(), e.pga_g.is_some()]
                    .iter()
                    .filter(|b| **b)
                    .count();
                if given > 1 {
                    return Err(loc.error(
                        span(&e.kind),
                        f("scale"),
                        K::Invalid,
                        "give at most one of `scale`, `pga_mps2`, `pga_g`",
                        None,
                    ));
                }
                let scaling = if let Some(s) = &e.scale {
                    RecordScaling::Factor(positive(loc, s, &f("scale"))?)
                } else if let Some(p) = &e.pga_mps2 {
                    RecordScaling::PgaMps2(positive(loc, p, &f("pga_mps2"))?)
                } else if let Some(p) = &e.pga_g {
                    RecordScaling::PgaMps2(positive(loc, p, &f("pga_g"))? * 9.80665)
                } else {
                    RecordScaling::Factor(1.0)
                };
                let window_s = match &e.window_s {
                    None => None,
                    Some(w) => {
                        let v = w.get_ref();
                        if v.len() != 2 || !(v[0] >= 0.0 && v[1] > v[0] && v[1].is_finite()) {
                            return Err(loc.error(
                                span(w),
                                f("window_s"),
                                K::Invalid,
                                "window must be [t0, t1] with 0 <= t0 < t1 (seconds)",
                                None,
                            ));
                        }
                        Some((v[0], v[1]))
                    }
                };
                let dt_s = e
                    .dt_s
                    .as_ref()
                    .map(|d| positive(loc, d, &f("dt_s")))
                    .transpose()?;
                GroundMotion::Record {
                    path,
                    scaling,
                    window_s,
                    dt_s,
                }
            }
            1 => {
                let model = match &e.model {
                    None => StochasticModel::KanaiTajimi,
                    Some(m) => keyword(
                        loc,
                        m,
                        &f("model"),
                        &[
                            ("kanai_tajimi", StochasticModel::KanaiTajimi),
                            ("clough_penzien", StochasticModel::CloughPenzien),
                        ],
                    )?,
                };
                let envelope = match &e.envelope {
                    None => Envelope::SaragoniHart,
                    Some(m) => keyword(
                        loc,
                        m,
                        &f("envelope"),
                        &[
                            ("none", Envelope::None),
                            ("jennings", Envelope::Jennings),
                            ("saragoni_hart", Envelope::SaragoniHart),
                        ],
                    )?,
                };
                GroundMotion::Stochastic {
                    model,
                    pga_mps2: match &e.pga_g {
                        Some(g) => positive(loc, g, &f("pga_g"))? * 9.80665,
                        None => need(&e.pga_mps2, "pga_mps2")?,
                    },
                    duration_s: need(&e.duration_s, "duration_s")?,
                    dt_s: opt_pos(loc, &e.dt_s, &f("dt_s"), 0.01)?,
                    seed: e.seed.unwrap_or(1),
                    omega_g: opt_pos(loc, &e.omega_g_rad_s, &f("omega_g_rad_s"), 15.6)?,
                    zeta_g: opt_pos(loc, &e.zeta_g, &f("zeta_g"), 0.6)?,
                    omega_f: opt_pos(loc, &e.omega_f_rad_s, &f("omega_f_rad_s"), 1.5)?,
                    zeta_f: opt_pos(loc, &e.zeta_f, &f("zeta_f"), 0.6)?,
                    envelope,
                }
            }
            _ => GroundMotion::Harmonic {
                amplitude_mps2: need(&e.amplitude_mps2, "amplitude_mps2")?,
                omega_rad_s: need(&e.omega_rad_s, "omega_rad_s")?,
                duration_s: need(&e.duration_s, "duration_s")?,
                dt_s: opt_pos(loc, &e.dt_s, &f("dt_s"), 0.01)?,
            },
        };
        let controllers = match &e.controllers {
            None => controller_names.clone(),
            Some(v) => check_refs(v, &f("controllers"))?,
        };
        excitations.push(ExcitationSpec {
            name,
            motion,
            unmodelled: e.unmodelled.unwrap_or(false),
            sensor_noise_rms: opt_nonneg(loc, &e.sensor_noise_rms, &f("sensor_noise_rms"), 0.0)?,
            noise_seed: e.noise_seed.unwrap_or(1),
            controllers,
        });
    }
    if excitations.is_empty() {
        return Err(loc.error(
            0..0,
            "excitations",
            K::MissingField,
            "no excitations: add at least one [[excitations]] table",
            None,
        ));
    }
    let exc_names: Vec<String> = excitations.iter().map(|e| e.name.clone()).collect();
    let check_exc = |v: &Spanned<String>, field: &str| -> R<String> {
        if exc_names.contains(v.get_ref()) {
            Ok(v.get_ref().clone())
        } else {
            Err(loc.error(
                span(v),
                field,
                K::Reference,
                format!("no excitation named `{}`", v.get_ref()),
                Some(&format!("defined excitations: {}", exc_names.join(", "))),
            ))
        }
    };

    // ---- drift check
    let dc = &raw.drift_check;
    let drift_check = DriftCheckSpec {
        cd: opt_pos(loc, &dc.cd, "drift_check.cd", 5.5)?,
        limit_ratio: opt_pos(loc, &dc.limit_ratio, "drift_check.limit_ratio", 0.015)?,
    };

    // ---- Monte Carlo
    let monte_carlo = match &raw.monte_carlo {
        None => None,
        Some(m) => {
            let samples = *m.samples.get_ref();
            if samples == 0 {
                return Err(loc.error(
                    span(&m.samples),
                    "monte_carlo.samples",
                    K::NonPositive,
                    "at least one sample is needed",
                    None,
                ));
            }
            let spread = |v: &Option<Spanned<f64>>, k: &str, d: f64| -> R<f64> {
                let x = opt_nonneg(loc, v, &format!("monte_carlo.{k}"), d)?;
                if x >= 1.0 {
                    return Err(loc.error(
                        v.as_ref().map_or(0..0, span),
                        format!("monte_carlo.{k}"),
                        K::Invalid,
                        format!("a relative spread of {x} allows non-positive {k}"),
                        Some("0.2 means +-20 %"),
                    ));
                }
                Ok(x)
            };
            let distribution = match &m.distribution {
                None => Distribution::Uniform,
                Some(d) => keyword(
                    loc,
                    d,
                    "monte_carlo.distribution",
                    &[
                        ("uniform", Distribution::Uniform),
                        ("normal", Distribution::Normal),
                    ],
                )?,
            };
            Some(MonteCarloSpec {
                samples,
                seed: m.seed.unwrap_or(1),
                mass: spread(&m.mass, "mass", 0.0)?,
                stiffness: spread(&m.stiffness, "stiffness", 0.0)?,
                damping: spread(&m.damping, "damping", 0.0)?,
                distribution,
                per_story: m.per_story.unwrap_or(true),
                excitation: check_exc(&m.excitation, "monte_carlo.excitation")?,
                controllers: match &m.controllers {
                    None => controller_names.clone(),
                    Some(v) => check_refs(v, "monte_carlo.controllers")?,
                },
            })
        }
    };

    // ---- trade-off sweep
    let tradeoff = match &raw.tradeoff {
        None => None,
        Some(t) => {
            let controllers = check_refs(&t.controllers, "tradeoff.controllers")?;
            for c in &controllers {
                let k = raw_kind(&raw, c);
                if k != Some("hinf") {
                    return Err(loc.error(
                        span(&t.controllers),
                        "tradeoff.controllers",
                        K::Invalid,
                        format!("controller `{c}` is not of kind `hinf`"),
                        Some("the trade-off sweep re-designs H-infinity controllers"),
                    ));
                }
            }
            let mut ew = Vec::new();
            for (i, w) in t.effort_weights.iter().enumerate() {
                let x = *w.get_ref();
                if !(x.is_finite() && x > 0.0) {
                    return Err(loc.error(
                        span(w),
                        format!("tradeoff.effort_weights[{i}]"),
                        K::RankDeficientWeights,
                        format!("effort weight {x} leaves D12 without full column rank"),
                        Some("every effort weight must be positive"),
                    ));
                }
                ew.push(x);
            }
            let mut al = Vec::new();
            for (i, a) in t.alphas.iter().enumerate() {
                let x = *a.get_ref();
                if !x.is_finite() || (1.0 + x).abs() < 1e-12 {
                    return Err(loc.error(
                        span(a),
                        format!("tradeoff.alphas[{i}]"),
                        K::RankDeficientWeights,
                        format!("alpha {x} makes I + alpha T singular"),
                        None,
                    ));
                }
                al.push(x);
            }
            if ew.is_empty() && al.is_empty() {
                return Err(loc.error(
                    span(&t.controllers),
                    "tradeoff",
                    K::MissingField,
                    "give `effort_weights` or `alphas` to sweep",
                    None,
                ));
            }
            Some(TradeoffSpec {
                excitation: check_exc(&t.excitation, "tradeoff.excitation")?,
                controllers,
                effort_weights: ew,
                alphas: al,
            })
        }
    };

    // ---- figures
    let mut figures = Vec::new();
    let mut files = HashSet::new();
    for (i, fg) in raw.figures.iter().enumerate() {
        let f = |k: &str| format!("figures[{i}].{k}");
        let file = name_ok(loc, &fg.file, &f("file"))?;
        if !files.insert(file.clone()) {
            return Err(loc.error(
                span(&fg.file),
                f("file"),
                K::Reference,
                format!("figure file `{file}` is used twice"),
                None,
            ));
        }
        let fk = keyword(
            loc,
            &fg.kind,
            &f("kind"),
            &[
                ("time_history", 0),
                ("story_peaks", 1),
                ("histogram", 2),
                ("pareto", 3),
            ],
        )?;
        let quantity = |required: bool| -> R<Option<Quantity>> {
            match &fg.quantity {
                None if required => Err(loc.error(
                    span(&fg.kind),
                    f("quantity"),
                    K::MissingField,
                    "this figure needs `quantity`",
                    Some("displacement, drift, acceleration, force or coupled_error"),
                )),
                None => Ok(None),
                Some(q) => keyword(
                    loc,
                    q,
                    &f("quantity"),
                    &[
                        ("displacement", Quantity::Displacement),
                        ("drift", Quantity::Drift),
                        ("acceleration", Quantity::Acceleration),
                        ("force", Quantity::Force),
                        ("coupled_error", Quantity::CoupledError),
                    ],
                )
                .map(Some),
            }
        };
        let mut runs = Vec::new();
        for (j, r) in fg.runs.iter().enumerate() {
            let c = r.controller.get_ref();
            if !controller_names.contains(c) {
                return Err(loc.error(
                    span(&r.controller),
                    format!("figures[{i}].runs[{j}].controller"),
                    K::Reference,
                    format!("no controller named `{c}`"),
                    None,
                ));
            }
            let ex = check_exc(&r.excitation, &format!("figures[{i}].runs[{j}].excitation"))?;
            if !excitations
                .iter()
                .any(|e| e.name == ex && e.controllers.contains(c))
            {
                return Err(loc.error(
                    span(&r.controller),
                    format!("figures[{i}].runs[{j}]"),
                    K::Reference,
                    format!("controller `{c}` is not run under excitation `{ex}`"),
                    Some("add it to that excitation's `controllers` list"),
                ));
            }
            runs.push(RunRef {
                controller: c.clone(),
                excitation: ex,
            });
        }
        let kind = match fk {
            0 | 1 => {
                let q = quantity(true)?.unwrap_or(Quantity::Displacement);
                if runs.is_empty() {
                    return Err(loc.error(
                        span(&fg.kind),
                        f("runs"),
                        K::MissingField,
                        "this figure needs `runs = [{ controller = ..., excitation = ... }, ...]`",
                        None,
                    ));
                }
                if fk == 0 {
                    let floor = fg.floor.as_ref().ok_or_else(|| {
                        loc.error(
                            span(&fg.kind),
                            f("floor"),
                            K::MissingField,
                            "a time history needs `floor` (the story, for drift and force)",
                            None,
                        )
                    })?;
                    let fl = *floor.get_ref();
                    if fl == 0 || fl > n {
                        return Err(loc.error(
                            span(floor),
                            f("floor"),
                            K::FloorOutOfRange,
                            format!("floor {fl} does not exist: the building has {n} floors"),
                            None,
                        ));
                    }
                    if q == Quantity::Force && !actuators.stories.contains(&fl) {
                        return Err(loc.error(
                            span(floor),
                            f("floor"),
                            K::FloorOutOfRange,
                            format!("story {fl} has no actuator"),
                            None,
                        ));
                    }
                    FigureKind::TimeHistory {
                        quantity: q,
                        floor: fl,
                    }
                } else {
                    FigureKind::StoryPeaks { quantity: q }
                }
            }
            2 => {
                if monte_carlo.is_none() {
                    return Err(loc.error(
                        span(&fg.kind),
                        f("kind"),
                        K::Reference,
                        "a histogram figure needs a [monte_carlo] section",
                        None,
                    ));
                }
                FigureKind::Histogram
            }
            _ => {
                if tradeoff.is_none() {
                    return Err(loc.error(
                        span(&fg.kind),
                        f("kind"),
                        K::Reference,
                        "a pareto figure needs a [tradeoff] section",
                        None,
                    ));
                }
                FigureKind::Pareto
            }
        };
        let controllers = match &fg.controllers {
            None => vec![],
            Some(v) => check_refs(v, &f("controllers"))?,
        };
        figures.push(FigureSpec {
            file,
            title: fg.title.clone().unwrap_or_default(),
            kind,
            runs,
            controllers,
        });
    }

    Ok(Experiment {
        name,
        description: raw.description.clone(),
        source: loc.file.clone(),
        structure,
        actuators,
        sensors,
        regulated,
        unmodelled,
        controllers,
        excitations,
        drift_check,
        monte_carlo,
        tradeoff,
        figures,
        write_csv: raw.output.csv.unwrap_or(true),
    })
}

fn raw_kind<'a>(raw: &'a RawConfig, name: &str) -> Option<&'a str> {
    raw.controllers
        .iter()
        .find(|c| c.name.get_ref() == name)
        .map(|c| c.kind.get_ref().as_str())
}
