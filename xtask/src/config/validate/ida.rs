//! `[ida]` (with its `[ida.suite]` of ground motions) and `[fragility]`.

use std::collections::HashSet;
use std::ops::Range;
use std::path::{Path, PathBuf};

use plumb_excitation::Record;
use toml::Spanned;

use super::excitations::{read_record, stochastic_parts, StochasticFields};
use super::{span, Ctx, Names, R};
use crate::config::devices::BuildingKeyword;
use crate::config::error::ConfigErrorKind as K;
use crate::config::experiment::{Fragility, Ida, IntensityMeasure, Suite};
use crate::config::raw::{
    FragilityBuildings, IntensityKeyword, RawFragility, RawIda, RawSuite, StochasticModel,
    SuiteKind,
};

/// The usual limit states: drift ratios of 0.5, 1, 1.5 and 2.5 %.
pub const DEFAULT_LIMITS: [f64; 4] = [0.005, 0.01, 0.015, 0.025];

/// Damping ratio of the spectral intensity measure.
pub const SA_DAMPING: f64 = 0.05;

/// Extensions of the record files a suite folder contributes (any case).
const RECORD_EXTENSIONS: [&str; 3] = ["at2", "csv", "txt"];

/// The collapse drift ratio of an IDA on the yielding building unless `collapse_drift_ratio`
/// says otherwise: 10 %, the drift at which IDA curves of steel moment frames are commonly
/// taken to flat-line (Vamvatsikos & Cornell 2002, sec. 6; FEMA 350 uses 10 % as the
/// collapse-prevention cap of the IDA curves).
pub const DEFAULT_COLLAPSE_DRIFT_RATIO: f64 = 0.1;

/// What `[ida]` is validated against.
pub(super) struct Scope<'a> {
    /// The experiment's controllers (`ida.controllers` names them; all by default).
    pub controllers: &'a Names<'a>,
    /// The nominal building's first period T1 (s), of `sa_t1`.
    pub first_period_s: f64,
    pub has_monte_carlo: bool,
    /// Whether the building can yield (`[yielding]`).
    pub has_yielding: bool,
    /// Whether the analyses are on the yielding building where `building` is not given.
    pub yielding_default: bool,
}

pub(super) fn ida(
    cx: &mut Ctx,
    raw: &RawIda,
    fragility: Option<&RawFragility>,
    scope: &Scope,
) -> R<Ida> {
    let measure = match raw.intensity_measure.get_ref() {
        IntensityKeyword::Pga => IntensityMeasure::Pga,
        IntensityKeyword::SaT1 => IntensityMeasure::Sa {
            period_s: scope.first_period_s,
            damping_ratio: SA_DAMPING,
        },
    };
    let v = &raw.intensities_g;
    let field = "ida.intensities_g";
    if v.get_ref().is_empty() {
        return Err(cx.err(span(v), field, K::Length, "no intensities", None));
    }
    for (i, x) in v.get_ref().iter().enumerate() {
        if !(x.is_finite() && *x > 0.0) {
            return Err(cx.err(
                span(v),
                field,
                K::NonPositive,
                format!(
                    "intensity {} is {x}: intensities must be positive (g)",
                    i + 1
                ),
                None,
            ));
        }
        if i > 0 && *x <= v.get_ref()[i - 1] {
            return Err(cx.err(
                span(v),
                field,
                K::Invalid,
                "intensities must increase",
                Some("list them from the smallest, each once"),
            ));
        }
    }
    let intensities_g = v.get_ref().clone();
    if let Some(top) = intensities_g.last().filter(|x| **x > 5.0) {
        cx.warn(
            span(v),
            field,
            format!("the largest intensity is {top} g"),
            "intensities are in g (9.80665 m/s^2): 0.5 means 0.5 g",
        );
    }
    let controllers = match &raw.controllers {
        None => (0..scope.controllers.names.len()).collect(),
        Some(v) => scope.controllers.indices(cx, v, "ida.controllers")?,
    };
    let suite = suite(cx, &raw.suite)?;
    // the step of the suite's motions: the same plausible range as a record's
    if let Some(d) = &raw.suite.get_ref().dt_s {
        let (lo, hi) = super::RECORD_DT_RANGE_S;
        let dt = *d.get_ref();
        if !(lo..=hi).contains(&dt) {
            cx.warn(
                span(d),
                "ida.suite.dt_s",
                format!(
                    "the suite's step is {} s, outside {lo}-{hi} s",
                    super::num(dt)
                ),
                "a step is in s: was it given in ms? A step this coarse or fine is not a ground motion's",
            );
        }
    }
    let fragility = fragility
        .map(|f| self::fragility(cx, f, scope.has_monte_carlo))
        .transpose()?;
    if fragility.is_some() && suite.len() < 10 {
        cx.warn(
            span(&raw.suite),
            "ida.suite",
            format!("a fragility fitted to {} motion(s) is rough", suite.len()),
            "10 or more motions are usual for a fragility function",
        );
    }
    let yielding = raw.building.as_ref().map_or(scope.yielding_default, |b| {
        *b.get_ref() == BuildingKeyword::Yielding
    });
    if let (true, false, Some(b)) = (yielding, scope.has_yielding, &raw.building) {
        return Err(cx.err(
            span(b),
            "ida.building",
            K::Reference,
            "`building = \"yielding\"` needs a [yielding] section",
            Some("add [yielding] with `yield_drift_m` or `yield_strength_n`"),
        ));
    }
    let collapse_drift_ratio = match &raw.collapse_drift_ratio {
        Some(v) => {
            let x = *v.get_ref();
            if !(x.is_finite() && x > 0.0 && x < 1.0) {
                return Err(cx.err(
                    span(v),
                    "ida.collapse_drift_ratio",
                    K::Invalid,
                    format!("{x} is not a drift ratio in (0, 1)"),
                    Some("a drift / story height, e.g. 0.1 for 10 %"),
                ));
            }
            if let Some(f) = &fragility {
                if let Some(l) = f.limit_drift_ratios.iter().find(|l| **l >= x) {
                    cx.warn(
                        span(v),
                        "ida.collapse_drift_ratio",
                        format!("the collapse drift ratio {x} is not above the limit state {l}"),
                        "collapse counts as exceedance of every limit: put it above them",
                    );
                }
            }
            Some(x)
        }
        None => yielding.then_some(DEFAULT_COLLAPSE_DRIFT_RATIO),
    };
    Ok(Ida {
        measure,
        intensities_g,
        controllers,
        suite,
        fragility,
        yielding,
        collapse_drift_ratio,
        origin: crate::config::error::Origin {
            file: cx.loc.file.clone(),
            line: cx.loc.header_line("ida"),
            table: "[ida]".to_owned(),
        },
    })
}

/// `[fragility]` without `[ida]`.
pub(super) fn needs_ida(cx: &Ctx) -> crate::config::ConfigError {
    let line = cx.loc.header_line("fragility");
    let at = cx
        .loc
        .text
        .lines()
        .take(line.saturating_sub(1))
        .map(|l| l.len() + 1)
        .sum::<usize>();
    cx.err(
        at..at,
        "fragility",
        K::MissingField,
        "[fragility] needs an [ida] section: the fragility functions are fitted to its exceedance counts",
        Some("add [ida] with `intensity_measure`, `intensities_g` and an [ida.suite] of ground motions"),
    )
}

/// `[ida]` and `[fragility]` of a general building (`[building]`), by the shear building's
/// rules with the general path's differences: the analyses run on the building as given (a
/// frame with `hinges` yields, so `building` is `yielding` there and `linear` elsewhere, and
/// the other value is an error), there is no `[monte_carlo]` to pool, and every motion runs
/// at the record step `dt` (records are interpolated at it, as `excitations.file` is; a
/// `dt_s` of another step is an error).
pub(super) fn general(
    cx: &mut Ctx,
    raw: Option<&RawIda>,
    fragility: Option<&RawFragility>,
    scope: &Scope,
    dt: f64,
) -> R<Option<Ida>> {
    let raw = match (raw, fragility) {
        (Some(r), _) => r,
        (None, Some(_)) => return Err(needs_ida(cx)),
        (None, None) => return Ok(None),
    };
    let hinges = scope.has_yielding;
    match raw.building.as_ref().map(|b| (b, *b.get_ref())) {
        Some((b, BuildingKeyword::Yielding)) if !hinges => {
            return Err(cx.err(
                span(b),
                "ida.building",
                K::Reference,
                "`building = \"yielding\"` needs a frame with plastic hinges (`building.hinges`)",
                Some("give the frame's `hinges`, or remove `building`: the analyses run on the building as given"),
            ))
        }
        Some((b, BuildingKeyword::Linear)) if hinges => {
            return Err(cx.err(
                span(b),
                "ida.building",
                K::Invalid,
                "the frame has plastic hinges (`building.hinges`): every analysis runs on it, simulated at every intensity; `building = \"linear\"` does not apply",
                Some("remove `building`, or remove `building.hinges` for the elastic frame"),
            ))
        }
        _ => {}
    }
    if let Some(b) = fragility.and_then(|f| f.buildings.as_ref()) {
        if *b.get_ref() == FragilityBuildings::MonteCarlo {
            return Err(cx.err(
                span(b),
                "fragility.buildings",
                K::Invalid,
                "a general building has no [monte_carlo] buildings to pool: its fragility is over the motions on the nominal building",
                Some("remove `buildings`, or give `nominal`"),
            ));
        }
    }
    if let Some(d) = &raw.suite.get_ref().dt_s {
        let x = *d.get_ref();
        if (x - dt).abs() > 1e-9 * dt {
            return Err(cx.err(
                span(d),
                "ida.suite.dt_s",
                K::Invalid,
                format!(
                    "{} s: a general building's runs step at the record step {dt} s (records are interpolated at it)",
                    super::num(x)
                ),
                Some("remove `dt_s`, or give 0.01"),
            ));
        }
    }
    let mut ida = ida(cx, raw, fragility, scope)?;
    if let Suite::Records(records) = &mut ida.suite {
        for r in records.iter_mut() {
            if (r.dt - dt).abs() > 1e-9 * dt {
                *r = r.resampled(dt).map_err(|e| {
                    cx.err(
                        span(&raw.suite),
                        "ida.suite",
                        K::Invalid,
                        format!("record `{}`: {e}", r.name),
                        None,
                    )
                })?;
            }
        }
    }
    Ok(Some(ida))
}

fn fragility(cx: &mut Ctx, raw: &RawFragility, has_monte_carlo: bool) -> R<Fragility> {
    let field = "fragility.limit_drift_ratios";
    let limit_drift_ratios = match &raw.limit_drift_ratios {
        None => DEFAULT_LIMITS.to_vec(),
        Some(v) => {
            if v.get_ref().is_empty() {
                return Err(cx.err(span(v), field, K::Length, "no limit states", None));
            }
            let mut seen = Vec::new();
            for x in v.get_ref() {
                if !(x.is_finite() && *x > 0.0 && *x < 1.0) {
                    return Err(cx.err(
                        span(v),
                        field,
                        K::Invalid,
                        format!("drift-ratio limit {x} is not between 0 and 1"),
                        Some("a drift ratio is drift / story height: 0.01 = 1 %"),
                    ));
                }
                if seen.contains(x) {
                    return Err(cx.err(
                        span(v),
                        field,
                        K::Invalid,
                        format!("limit {x} is listed twice"),
                        None,
                    ));
                }
                seen.push(*x);
            }
            if let Some(x) = seen.iter().find(|x| **x > 0.1) {
                cx.warn(
                    span(v),
                    field,
                    format!("a drift-ratio limit of {x} is {} %", 100.0 * x),
                    "limits are fractions of the story height: 0.01 = 1 %",
                );
            }
            seen
        }
    };
    let monte_carlo = match &raw.buildings {
        None => has_monte_carlo,
        Some(b) => match b.get_ref() {
            FragilityBuildings::Nominal => false,
            FragilityBuildings::MonteCarlo if has_monte_carlo => true,
            FragilityBuildings::MonteCarlo => {
                return Err(cx.err(
                    span(b),
                    "fragility.buildings",
                    K::Reference,
                    "`buildings = \"monte_carlo\"` needs a [monte_carlo] section",
                    Some("add [monte_carlo] for the sampled buildings, or use `nominal`"),
                ))
            }
        },
    };
    Ok(Fragility {
        limit_drift_ratios,
        monte_carlo,
    })
}

fn suite(cx: &Ctx, raw: &Spanned<RawSuite>) -> R<Suite> {
    let s = raw.get_ref();
    let f = |k: &str| format!("ida.suite.{k}");
    let kind = *s.kind.get_ref();
    check_fields(cx, s, kind, &f)?;
    let resample = |rs: Vec<Record>| -> R<Vec<Record>> {
        let Some(d) = &s.dt_s else { return Ok(rs) };
        let dt = cx.positive(d, &f("dt_s"))?;
        rs.into_iter()
            .map(|r| {
                r.resampled(dt)
                    .map_err(|e| cx.err(span(d), f("dt_s"), K::Invalid, e.to_string(), None))
            })
            .collect()
    };
    match kind {
        SuiteKind::Records => {
            let files = s.files.as_ref().ok_or_else(|| {
                cx.err(
                    span(&s.kind),
                    f("files"),
                    K::MissingField,
                    "a `records` suite needs `files = [...]`",
                    Some("e.g. files = [\"records/RSN6_IMPVALL_ELC180.AT2\", \"records/RSN77_SFERN_PUL164.AT2\"]"),
                )
            })?;
            if files.get_ref().is_empty() {
                return Err(cx.err(span(files), f("files"), K::Length, "no records", None));
            }
            let mut out = Vec::new();
            for file in files.get_ref() {
                out.push(read_record(cx, file, span(files), &f("files"))?.1);
            }
            unique_names(cx, &out, span(files), &f("files"))?;
            Ok(Suite::Records(resample(out)?))
        }
        SuiteKind::Folder => {
            let folder = s.folder.as_ref().ok_or_else(|| {
                cx.err(
                    span(&s.kind),
                    f("folder"),
                    K::MissingField,
                    "a `folder` suite needs `folder = \"...\"`",
                    None,
                )
            })?;
            let out = read_folder(cx, folder, &f("folder"))?;
            Ok(Suite::Records(resample(out)?))
        }
        SuiteKind::Stochastic => {
            let count = s.count.as_ref().ok_or_else(|| {
                cx.err(
                    span(&s.kind),
                    f("count"),
                    K::MissingField,
                    "a `stochastic` suite needs `count` (the number of motions)",
                    None,
                )
            })?;
            let n = cx.at_most(
                count,
                &f("count"),
                cx.limits.motions,
                "each motion is generated, kept and run at every intensity",
            )?;
            if n == 0 {
                return Err(cx.err(
                    span(count),
                    f("count"),
                    K::NonPositive,
                    "at least one motion is needed",
                    None,
                ));
            }
            // motion m has seed + m, written to summary.json as a TOML/JSON integer (i64)
            if let Some(seed) = &s.seed {
                if *seed.get_ref() > i64::MAX as u64 - n as u64 {
                    return Err(cx.err(
                        span(seed),
                        f("seed"),
                        K::Invalid,
                        format!(
                            "seed + count - 1 must stay at most {} (motion m has seed + m)",
                            i64::MAX
                        ),
                        Some("use a smaller seed"),
                    ));
                }
            }
            let p = stochastic_parts(
                cx,
                &StochasticFields {
                    kind: span(&s.kind),
                    model: &s.model,
                    duration_s: &s.duration_s,
                    dt_s: &s.dt_s,
                    omega_g_rad_s: &s.omega_g_rad_s,
                    zeta_g: &s.zeta_g,
                    omega_f_rad_s: &s.omega_f_rad_s,
                    zeta_f: &s.zeta_f,
                    envelope: &s.envelope,
                },
                &f,
            )?;
            Ok(Suite::Stochastic {
                filter: p.filter,
                envelope: p.envelope,
                envelope_kind: p.envelope_kind,
                grid: p.grid,
                count: *count.get_ref(),
                seed: s.seed.as_ref().map_or(1, |v| *v.get_ref()),
            })
        }
    }
}

/// Fields of another suite kind are errors (they would be ignored).
fn check_fields(cx: &Ctx, s: &RawSuite, kind: SuiteKind, f: &dyn Fn(&str) -> String) -> R<()> {
    let stochastic = kind == SuiteKind::Stochastic;
    let only = |ok: bool, at: Option<Range<usize>>, k: &str, kinds: &str| -> R<()> {
        match at {
            Some(a) if !ok => Err(cx.err(
                a,
                f(k),
                K::Invalid,
                format!("`{k}` applies to suites of kind {kinds} only"),
                Some("remove it, or change the suite's `kind`"),
            )),
            _ => Ok(()),
        }
    };
    let sp = |v: &Option<Spanned<f64>>| v.as_ref().map(span);
    only(
        kind == SuiteKind::Records,
        s.files.as_ref().map(span),
        "files",
        "`records`",
    )?;
    only(
        kind == SuiteKind::Folder,
        s.folder.as_ref().map(span),
        "folder",
        "`folder`",
    )?;
    only(
        stochastic,
        s.count.as_ref().map(span),
        "count",
        "`stochastic`",
    )?;
    only(
        stochastic,
        s.model.as_ref().map(span),
        "model",
        "`stochastic`",
    )?;
    only(stochastic, sp(&s.duration_s), "duration_s", "`stochastic`")?;
    only(
        stochastic,
        s.seed.as_ref().map(span),
        "seed",
        "`stochastic`",
    )?;
    for (v, k) in [
        (&s.omega_g_rad_s, "omega_g_rad_s"),
        (&s.zeta_g, "zeta_g"),
        (&s.omega_f_rad_s, "omega_f_rad_s"),
        (&s.zeta_f, "zeta_f"),
    ] {
        only(stochastic, sp(v), k, "`stochastic`")?;
    }
    only(
        stochastic,
        s.envelope.as_ref().map(span),
        "envelope",
        "`stochastic`",
    )?;
    if stochastic && s.model.as_ref().map(|m| *m.get_ref()) != Some(StochasticModel::CloughPenzien)
    {
        let why = "applies to `model = \"clough_penzien\"` only (the Kanai-Tajimi filter has no high-pass stage)";
        cx.not_here(&s.omega_f_rad_s, &f("omega_f_rad_s"), why)?;
        cx.not_here(&s.zeta_f, &f("zeta_f"), why)?;
    }
    Ok(())
}

/// Motion names (file stems) appear in summary.json: each once.
fn unique_names(cx: &Ctx, records: &[Record], at: Range<usize>, field: &str) -> R<()> {
    let mut seen = HashSet::new();
    for r in records {
        if !seen.insert(r.name.as_str()) {
            return Err(cx.err(
                at,
                field,
                K::Reference,
                format!("record `{}` is in the suite twice", r.name),
                Some("motions are named by their file stem: each once"),
            ));
        }
    }
    Ok(())
}

/// The folder `dir` of a suite, looked up like a record path (beside the config file, in its
/// parent folder, in the current directory; `records` also as `$PLUMB_RECORDS_DIR`, and when
/// none exists, [`read_folder`] takes the records shipped with plumb).
fn resolve_dir(config: &Path, dir: &str) -> Result<PathBuf, Vec<PathBuf>> {
    let p = Path::new(dir);
    let mut candidates = Vec::new();
    if p.is_absolute() {
        candidates.push(p.to_owned());
    } else {
        let base = config
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        candidates.push(base.join(p));
        if let Some(parent) = base.parent().filter(|d| !d.as_os_str().is_empty()) {
            candidates.push(parent.join(p));
        } else {
            candidates.push(Path::new("..").join(p));
        }
        candidates.push(p.to_owned());
        if dir.trim_end_matches('/') == "records" {
            if let Some(env) = std::env::var_os("PLUMB_RECORDS_DIR").filter(|e| !e.is_empty()) {
                candidates.push(PathBuf::from(env));
            }
        }
    }
    match candidates.iter().find(|c| c.is_dir()) {
        Some(c) => Ok(c.clone()),
        None => Err(candidates),
    }
}

/// Every record file of a folder (by extension), sorted by file name.
fn read_folder(cx: &Ctx, folder: &Spanned<String>, field: &str) -> R<Vec<Record>> {
    let found = resolve_dir(&cx.loc.file, folder.get_ref());
    if found.is_err() && folder.get_ref().trim_end_matches('/') == "records" {
        // no folder of that name on disk: the records shipped with plumb (compiled in)
        return crate::shipped::all()
            .map_err(|e| cx.err(span(folder), field, K::MissingRecord, e.to_string(), None));
    }
    let dir = found.map_err(|tried| {
        let tried: Vec<String> = tried.iter().map(|p| format!("`{}`", p.display())).collect();
        cx.err(
            span(folder),
            field,
            K::MissingRecord,
            format!(
                "folder `{}` not found; tried {}",
                folder.get_ref(),
                tried.join(", ")
            ),
            None,
        )
    })?;
    let dir = dir.canonicalize().unwrap_or(dir);
    let entries = std::fs::read_dir(&dir).map_err(|e| {
        cx.err(
            span(folder),
            field,
            K::MissingRecord,
            format!("cannot list `{}`: {e}", dir.display()),
            None,
        )
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_file()
                && p.extension()
                    .and_then(|e| e.to_str())
                    .is_some_and(|e| RECORD_EXTENSIONS.iter().any(|x| e.eq_ignore_ascii_case(x)))
        })
        .collect();
    files.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
    if files.is_empty() {
        return Err(cx.err(
            span(folder),
            field,
            K::MissingRecord,
            format!(
                "folder `{}` holds no record files (.AT2, .csv, .txt)",
                dir.display()
            ),
            None,
        ));
    }
    let mut out = Vec::new();
    for p in &files {
        out.push(read_record(cx, &p.to_string_lossy(), span(folder), field)?.1);
    }
    unique_names(cx, &out, span(folder), field)?;
    Ok(out)
}
