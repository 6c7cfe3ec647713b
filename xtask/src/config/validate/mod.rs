//! From the parsed file to the validated [`Experiment`], one module per TOML section. Every
//! error is located (line, column, field) and carries a hint; values that are valid but
//! implausible become [`Warning`]s.

mod buildable;
pub use buildable::FragilityDefaults;
mod controllers;
mod criteria;
mod device_figures;
mod devices;
mod excitations;
mod figures;
mod ida;
mod mu;
mod regulated;
mod structure;
mod sweeps;

use std::collections::HashSet;
use std::ops::Range;

use toml::Spanned;

use super::error::{ConfigError, ConfigErrorKind as K, Locator, Origin, Warning};
use super::experiment::{Experiment, RunKey};
use super::raw::RawConfig;
use super::suggest::did_you_mean;

type R<T> = Result<T, ConfigError>;

/// The hint of a name that fails [`is_file_name`].
pub const FILE_NAME_HINT: &str =
    "names are used as file names: letters, digits, '-', '_' and '.' only, at most 64 characters";

/// Whether `s` can name an output file on its own: letters, digits, '-', '_' and '.', not
/// starting with '.', at most [`limits::MAX_NAME_LEN`] characters (no path separator, no
/// `..`: a name never leads out of the output folder).
pub fn is_file_name(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= limits::MAX_NAME_LEN
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
        && !s.starts_with('.')
}

/// Bounds on every count that drives memory or time, checked before any work: plumb's
/// defaults (`MAX_*`), which `[limits]` or `--allow-large` raise, and the hard ceilings
/// (`CEILING_*`) that nothing raises, set by what one process can hold in memory.
pub mod limits {
    /// Stories of a building (a 500-story shear building has 1000 states; the synthesis is
    /// cubic in them).
    pub const MAX_STORIES: usize = 500;
    /// Monte Carlo samples, perturbed buildings of `[controller_fragility]`.
    pub const MAX_SAMPLES: usize = 1_000_000;
    /// Motions of an IDA suite.
    pub const MAX_MOTIONS: usize = 10_000;
    /// Delay of a digital controller, in samples.
    pub const MAX_DELAY_SAMPLES: usize = 100_000;
    /// Time steps of one signal or history (duration over step).
    pub const MAX_STEPS: usize = 10_000_000;
    /// Single-core hours of compute, estimated before the work (`budget.rs`), above which a
    /// study is refused unless raised (`[limits] hours`, `--allow-large`).
    pub const MAX_HOURS: f64 = 48.0;
    /// Length of a name (a file name part; file systems allow 255 bytes for a whole name).
    pub const MAX_NAME_LEN: usize = 64;

    /// Stories, at most: 2000 stories are 4000 states, and the Hamiltonian of a synthesis is
    /// a dense 8000 x 8000 matrix (512 MB), several of them held at once.
    pub const CEILING_STORIES: usize = 2_000;
    /// Samples, at most: each keeps a peak per story and controller (1e8 x 8 bytes is 800
    /// MB per number kept).
    pub const CEILING_SAMPLES: usize = 100_000_000;
    /// IDA motions, at most: each is a generated or read record held in memory.
    pub const CEILING_MOTIONS: usize = 1_000_000;
    /// Delay samples, at most: the delay line is states of the closed loop.
    pub const CEILING_DELAY_SAMPLES: usize = 10_000_000;
    /// Time steps, at most: one signal of 2e8 steps is 1.6 GB, and a run holds several
    /// (ground, per-floor responses, commands).
    pub const CEILING_STEPS: usize = 200_000_000;
}

/// The bounds in force for one config ([`limits`]): plumb's defaults, each raised (or
/// lowered) by the config's `[limits]` table or raised to its ceiling by `--allow-large`;
/// never above [`Limits::CEILING`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    pub stories: usize,
    pub samples: usize,
    pub motions: usize,
    pub delay_samples: usize,
    pub steps: usize,
}

impl Limits {
    /// plumb's defaults.
    pub const DEFAULT: Limits = Limits {
        stories: limits::MAX_STORIES,
        samples: limits::MAX_SAMPLES,
        motions: limits::MAX_MOTIONS,
        delay_samples: limits::MAX_DELAY_SAMPLES,
        steps: limits::MAX_STEPS,
    };
    /// The hard ceilings, which neither `[limits]` nor `--allow-large` passes.
    pub const CEILING: Limits = Limits {
        stories: limits::CEILING_STORIES,
        samples: limits::CEILING_SAMPLES,
        motions: limits::CEILING_MOTIONS,
        delay_samples: limits::CEILING_DELAY_SAMPLES,
        steps: limits::CEILING_STEPS,
    };

    /// `(name in [limits], value)` of each bound.
    pub fn fields(&self) -> [(&'static str, usize); 5] {
        [
            ("stories", self.stories),
            ("samples", self.samples),
            ("motions", self.motions),
            ("delay_samples", self.delay_samples),
            ("steps", self.steps),
        ]
    }
}

impl Default for Limits {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The memory and time bounds of a config, checked against an estimate made before the work
/// (the application's `budget` module): `[limits] memory_gb` (else the memory available) and
/// `[limits] hours` (else [`limits::MAX_HOURS`]); `--allow-large` lifts both.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Budget {
    /// `[limits] memory_gb`: the peak memory allowed, GB (None: the memory available).
    pub memory_gb: Option<f64>,
    /// `[limits] hours`: the single-core compute allowed, hours (None: the default).
    pub hours: Option<f64>,
    /// `--allow-large`: neither estimate is checked.
    pub allow_large: bool,
    /// The line of the `[limits]` field given, for errors.
    pub line: Option<usize>,
}

/// The memory and time bounds of `[limits]` ([`Budget`]); a raise is a warning.
fn budget_of(cx: &mut Ctx, raw: &super::raw::RawLimits, opts: &LoadOptions) -> R<Budget> {
    let mut b = Budget {
        allow_large: opts.allow_large,
        ..Budget::default()
    };
    let mut warnings = Vec::new();
    for (v, name, what) in [
        (&raw.memory_gb, "memory_gb", "the memory available"),
        (&raw.hours, "hours", "48 single-core hours"),
    ] {
        let Some(v) = v else { continue };
        let field = format!("limits.{name}");
        let x = cx.positive(v, &field)?;
        let (line, _) = cx.loc.line_col(span(v).start);
        b.line.get_or_insert(line);
        if name == "memory_gb" {
            b.memory_gb = Some(x);
        } else {
            b.hours = Some(x);
        }
        if name == "memory_gb" || x > limits::MAX_HOURS {
            warnings.push(Warning {
                field: Some(field),
                line: Some(line),
                message: format!(
                    "limit set to {} (plumb's default: {what}): the study may need more memory or time than the defaults allow",
                    num(x)
                ),
                hint: Some("remove it from [limits] for plumb's default".into()),
            });
        }
    }
    cx.warnings.splice(0..0, warnings);
    Ok(b)
}

/// How a config is loaded: the command line's part of its validation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// `--allow-large`: every bound of [`Limits`] at its ceiling (a `[limits]` value still
    /// sets its own bound).
    pub allow_large: bool,
}

/// The bounds of a config: `[limits]` over the defaults (or the ceilings with
/// `--allow-large`), each at most its ceiling; every raise is a warning, first in the list.
fn limits_of(cx: &mut Ctx, raw: &super::raw::RawLimits, opts: &LoadOptions) -> R<Limits> {
    let base = if opts.allow_large {
        Limits::CEILING
    } else {
        Limits::DEFAULT
    };
    let mut out = base;
    let given = [
        (&raw.stories, &mut out.stories),
        (&raw.samples, &mut out.samples),
        (&raw.motions, &mut out.motions),
        (&raw.delay_samples, &mut out.delay_samples),
        (&raw.steps, &mut out.steps),
    ];
    let names = Limits::DEFAULT.fields();
    let ceilings = Limits::CEILING.fields();
    let mut raises = Vec::new();
    for (((v, slot), (name, default)), (_, ceiling)) in given.into_iter().zip(names).zip(ceilings) {
        let Some(v) = v else { continue };
        let n = *v.get_ref();
        let field = format!("limits.{name}");
        if n == 0 {
            return Err(cx.err(
                span(v),
                field,
                K::NonPositive,
                "a limit of 0 allows nothing",
                Some("leave the field out for plumb's default"),
            ));
        }
        if n > ceiling {
            return Err(cx.err(
                span(v),
                field,
                K::Invalid,
                format!("{n} is above the ceiling of {ceiling}, which no setting raises: one process cannot hold more in memory"),
                Some("split the study (several configs, or shards of a smaller one)"),
            ));
        }
        *slot = n;
        if n > default {
            raises.push((span(v), field, n, default));
        }
    }
    let mut warnings = Vec::new();
    if opts.allow_large {
        warnings.push(Warning {
            field: None,
            line: None,
            message: format!(
                "--allow-large: plumb's limits are raised to their ceilings ({}): the study may need far more memory, time and disk than plumb's defaults allow",
                Limits::CEILING
                    .fields()
                    .iter()
                    .map(|(k, v)| format!("{k} {}", num(*v as f64)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            hint: Some("without --allow-large the defaults apply (configs/README.md, `[limits]`)".into()),
        });
    }
    for (at, field, n, default) in raises {
        let (line, _) = cx.loc.line_col(at.start);
        warnings.push(Warning {
            field: Some(field),
            line: Some(line),
            message: format!(
                "limit raised to {} (plumb's default {}): the study may need more memory, time and disk than the defaults allow",
                num(n as f64),
                num(default as f64)
            ),
            hint: Some("remove it from [limits] for plumb's default".into()),
        });
    }
    cx.warnings.splice(0..0, warnings);
    Ok(out)
}

/// The plural of a noun of the messages: `story` -> `stories`, `floor` -> `floors`.
fn plural(what: &str) -> String {
    match what.strip_suffix('y') {
        Some(stem) if !stem.ends_with(['a', 'e', 'o', 'u']) => format!("{stem}ies"),
        _ => format!("{what}s"),
    }
}

/// A number for a message: as written for ordinary magnitudes, in exponent form beyond
/// (`1e300`, not three hundred digits).
pub fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e7).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn span<T>(s: &Spanned<T>) -> Range<usize> {
    s.span()
}

/// The number of stories and where it comes from, so that a list of the wrong length can say
/// what it disagrees with.
#[derive(Debug, Clone)]
struct Count {
    n: usize,
    /// `` `structure.stories` = 5 `` or `` `structure.masses_kg` has 5 ``.
    from: String,
}

/// Validation state: the file, and the warnings found so far.
struct Ctx<'a> {
    loc: &'a Locator,
    warnings: Vec<Warning>,
    /// The bounds in force ([`Limits`]).
    limits: Limits,
    /// Text records read as points and sampled at this step (plumb-excitation
    /// `Record::read_points_at`), as a general building's cases read theirs; None: as
    /// uniformly sampled records.
    points_step: Option<f64>,
}

impl<'a> Ctx<'a> {
    fn err(
        &self,
        span: Range<usize>,
        field: impl Into<String>,
        kind: K,
        message: impl Into<String>,
        hint: Option<&str>,
    ) -> ConfigError {
        self.loc.error(span, field, kind, message, hint)
    }

    fn warn(&mut self, span: Range<usize>, field: &str, message: String, hint: &str) {
        let (line, _) = self.loc.line_col(span.start);
        self.warnings.push(Warning {
            field: Some(field.to_owned()),
            line: Some(line),
            message,
            hint: Some(hint.to_owned()),
        });
    }

    /// Where a table starts, for errors raised while running: the line of `at`.
    fn origin(&self, at: Range<usize>, table: String) -> Origin {
        Origin {
            file: self.loc.file.clone(),
            line: self.loc.line_col(at.start).0,
            table,
        }
    }

    fn positive(&self, v: &Spanned<f64>, field: &str) -> R<f64> {
        let x = *v.get_ref();
        if !(x.is_finite() && x > 0.0) {
            return Err(self.err(
                span(v),
                field,
                K::NonPositive,
                format!("must be a positive finite number, found {}", num(x)),
                None,
            ));
        }
        Ok(x)
    }

    fn nonneg(&self, v: &Spanned<f64>, field: &str) -> R<f64> {
        let x = *v.get_ref();
        if !(x.is_finite() && x >= 0.0) {
            return Err(self.err(
                span(v),
                field,
                K::Invalid,
                format!("must be a finite number >= 0, found {}", num(x)),
                None,
            ));
        }
        Ok(x)
    }

    fn opt_pos(&self, v: &Option<Spanned<f64>>, field: &str, default: f64) -> R<f64> {
        v.as_ref().map_or(Ok(default), |v| self.positive(v, field))
    }

    fn opt_nonneg(&self, v: &Option<Spanned<f64>>, field: &str, default: f64) -> R<f64> {
        v.as_ref().map_or(Ok(default), |v| self.nonneg(v, field))
    }

    /// A count that drives memory or time, at most `max` ([`limits`]); `what` says what it
    /// costs.
    fn at_most(&self, v: &Spanned<usize>, field: &str, max: usize, what: &str) -> R<usize> {
        let n = *v.get_ref();
        if n > max {
            return Err(self.err(
                span(v),
                field,
                K::Invalid,
                format!("{n} is beyond plumb's limit of {max} ({what})"),
                Some("a smaller value gives the same kind of result; to go beyond, raise the limit in a `[limits]` table or pass --allow-large (configs/README.md)"),
            ));
        }
        Ok(n)
    }

    /// A duration that sets a number of time steps: `seconds / dt` at most
    /// `limits.steps` ([`Limits`]).
    fn steps_at_most(&self, at: Range<usize>, field: &str, seconds: f64, dt: f64) -> R<()> {
        let steps = seconds / dt;
        let max = self.limits.steps;
        if steps.is_nan() || steps > max as f64 {
            return Err(self.err(
                at,
                field,
                K::Invalid,
                format!(
                    "{} s at a step of {} s is {steps:.3e} time steps, beyond plumb's limit of {:e}",
                    num(seconds),
                    num(dt),
                    max as f64
                ),
                Some("shorten the duration or lengthen the step (a history of 1e7 steps is already gigabytes of CSV), or raise `limits.steps` / pass --allow-large"),
            ));
        }
        Ok(())
    }

    /// A name used as a file name.
    fn name_ok(&self, v: &Spanned<String>, field: &str) -> R<String> {
        let s = v.get_ref();
        if !is_file_name(s) {
            return Err(self.err(
                span(v),
                field,
                K::Invalid,
                format!("`{s}` is not a valid name"),
                Some(FILE_NAME_HINT),
            ));
        }
        Ok(s.clone())
    }

    /// A valid name (see [`Ctx::name_ok`]) not in `seen` yet; `what` says what it names
    /// (`controller`, `figure file`, ...).
    fn unique_name(
        &self,
        seen: &mut HashSet<String>,
        v: &Spanned<String>,
        field: &str,
        what: &str,
    ) -> R<String> {
        let name = self.name_ok(v, field)?;
        // history files are `<controller>__<excitation>.csv`: with no `__` inside a name and
        // no `_` at its ends, the first `__` of a file name splits it, so no two runs share one
        if matches!(what, "controller" | "excitation")
            && (name.contains("__") || name.starts_with('_') || name.ends_with('_'))
        {
            return Err(self.err(
                span(v),
                field,
                K::Invalid,
                format!("{what} name `{name}` has `__` or starts or ends with `_`"),
                Some("history files are named <controller>__<excitation>.csv: such a name could give two runs one file; use `-` or a single `_`"),
            ));
        }
        // names equal up to case share one file on macOS and Windows
        if !seen.insert(name.to_lowercase()) {
            return Err(self.err(
                span(v),
                field,
                K::Reference,
                format!("{what} `{name}` is defined twice (names equal up to case count as one)"),
                Some("names are file names, and macOS and Windows do not tell `A` from `a`"),
            ));
        }
        Ok(name)
    }

    /// Floors (or stories) numbered 1..=n, each once.
    fn floors_in_range(
        &self,
        v: &Spanned<Vec<usize>>,
        n: usize,
        field: &str,
        what: &str,
    ) -> R<Vec<usize>> {
        let vals = v.get_ref().clone();
        if vals.is_empty() {
            return Err(self.err(span(v), field, K::Length, "empty list", None));
        }
        let mut seen = HashSet::new();
        for &f in &vals {
            if f == 0 || f > n {
                return Err(self.err(
                    span(v),
                    field,
                    K::FloorOutOfRange,
                    format!(
                        "{what} {f} does not exist: the building has {n} {what}s, numbered 1 to {n}"
                    ),
                    Some(
                        "floors and stories are numbered from 1 (floor 1 / story 1 is the lowest)",
                    ),
                ));
            }
            if !seen.insert(f) {
                return Err(self.err(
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

    /// A field that does not apply here (to this kind) is an error, not silently ignored.
    fn not_here<T>(&self, v: &Option<Spanned<T>>, field: &str, why: &str) -> R<()> {
        self.no_effect(v, field, why, "remove it, or change the kind it belongs to")
    }

    /// A field given where it has no effect: an error saying why, with `hint`.
    fn no_effect<T>(&self, v: &Option<Spanned<T>>, field: &str, why: &str, hint: &str) -> R<()> {
        match v {
            Some(v) => Err(self.err(
                span(v),
                field,
                K::Invalid,
                format!("`{}` {why}", field.rsplit('.').next().unwrap_or(field)),
                Some(hint),
            )),
            None => Ok(()),
        }
    }
}

/// Defined names (controllers or excitations) and the lookup of references to them.
struct Names<'a> {
    what: &'static str,
    names: Vec<&'a str>,
}

impl<'a> Names<'a> {
    fn index(&self, cx: &Ctx, v: &Spanned<String>, field: &str) -> R<usize> {
        self.find(cx, v.get_ref(), span(v), field)
    }

    fn find(&self, cx: &Ctx, name: &str, at: Range<usize>, field: &str) -> R<usize> {
        self.names.iter().position(|n| *n == name).ok_or_else(|| {
            cx.err(
                at,
                field,
                K::Reference,
                format!("no {} named `{name}`", self.what),
                Some(&format!(
                    "{}defined {}: {}",
                    did_you_mean(name, &self.names),
                    plural(self.what),
                    self.names.join(", ")
                )),
            )
        })
    }

    /// A list of references, each once.
    fn indices(&self, cx: &Ctx, v: &Spanned<Vec<String>>, field: &str) -> R<Vec<usize>> {
        let mut out = Vec::new();
        for name in v.get_ref() {
            let i = self.find(cx, name, span(v), field)?;
            if out.contains(&i) {
                return Err(cx.err(
                    span(v),
                    field,
                    K::Reference,
                    format!("{} `{name}` is listed twice", self.what),
                    None,
                ));
            }
            out.push(i);
        }
        Ok(out)
    }
}

/// Checks every section of a parsed experiment file and builds the [`Experiment`].
/// `[controller_fragility]` of another experiment schema (a general building's), by the same
/// rules as the shear building's: `excitations` its excitation names, `defaults` the counts
/// where the table does not give them.
pub fn controller_fragility(
    loc: &Locator,
    raw: Option<&super::raw::RawControllerFragility>,
    excitations: &[&str],
    defaults: FragilityDefaults,
) -> R<Option<super::experiment::ControllerFragility>> {
    let cx = Ctx {
        loc,
        warnings: Vec::new(),
        limits: Limits::DEFAULT,
        points_step: None,
    };
    let names = Names {
        what: "excitation",
        names: excitations.to_vec(),
    };
    buildable::controller_fragility(&cx, raw, &names, defaults)
}

/// `[ida]` and `[fragility]` of another experiment schema (a general building's), by the shear
/// building's rules (the general path's differences: `ida::general`): `controllers` its
/// controller names, `first_period_s` the nominal building's T1, `hinges` whether it yields,
/// `dt` the step its runs take (a text record of the suite is read as a case's is: its points
/// sampled at `dt`). The IDA (None without `[ida]`) and the plausibility warnings.
pub fn general_ida(
    loc: &Locator,
    raw: Option<&super::raw::RawIda>,
    fragility: Option<&super::raw::RawFragility>,
    controllers: &[&str],
    first_period_s: f64,
    hinges: bool,
    dt: f64,
) -> R<(Option<super::experiment::Ida>, Vec<Warning>)> {
    let mut cx = Ctx {
        loc,
        warnings: Vec::new(),
        limits: Limits::DEFAULT,
        points_step: Some(dt),
    };
    let names = Names {
        what: "controller",
        names: controllers.to_vec(),
    };
    let scope = ida::Scope {
        controllers: &names,
        first_period_s,
        has_monte_carlo: false,
        has_yielding: hinges,
        yielding_default: hinges,
    };
    let ida = ida::general(&mut cx, raw, fragility, &scope, dt)?;
    Ok((ida, cx.warnings))
}

pub fn validate(loc: &Locator, raw: RawConfig, opts: &LoadOptions) -> R<Experiment> {
    let mut cx = Ctx {
        loc,
        warnings: Vec::new(),
        limits: Limits::DEFAULT,
        points_step: None,
    };
    cx.limits = limits_of(&mut cx, &raw.limits, opts)?;
    let budget = budget_of(&mut cx, &raw.limits, opts)?;
    let name = cx.name_ok(&raw.name, "name")?;
    let (structure, count) = structure::structure(&mut cx, &raw.structure)?;
    let n = structure.nfloors();
    let (actuators, actuator_stories) = structure::actuators(&mut cx, &raw.actuators, n)?;
    let sensors = structure::sensors(&cx, &raw.sensors, n)?;
    let (drift_check, drift_procedure) = structure::drift_check(&cx, &raw.drift_check)?;
    let regulated = regulated::regulated(&cx, &raw.regulated, &count, actuators.nactuators())?;
    let unmodelled = regulated::unmodelled(&cx, &raw.unmodelled, &count)?;
    let mut controllers = controllers::controllers(&mut cx, &raw.controllers, &count)?;
    devices::devices(
        &cx,
        &raw.actuators,
        actuators.capacity.as_deref(),
        &raw.controllers,
        &mut controllers,
        &actuator_stories,
        actuators.unit_newtons,
        &structure,
    )?;
    let controller_names = Names {
        what: "controller",
        names: controllers.iter().map(|c| c.name.as_str()).collect(),
    };
    let excitations = excitations::excitations(&cx, &raw.excitations, &controller_names)?;
    let um = &raw.unmodelled;
    if (um.bf.is_some() || um.amplitude.is_some() || um.omega_rad_s.is_some())
        && !controllers.iter().any(|c| c.robust)
        && !excitations.iter().any(|e| e.unmodelled)
    {
        cx.warnings.push(Warning {
            field: Some("unmodelled".into()),
            line: Some(loc.header_line("unmodelled")).filter(|l| *l > 0),
            message: "[unmodelled] has no effect: no controller is `robust` and no excitation has `unmodelled = true`".into(),
            hint: Some("f enters robust designs and acts in the runs of excitations with `unmodelled = true`".into()),
        });
    } else if !excitations.iter().any(|e| e.unmodelled) {
        for (v, field) in [
            (&um.amplitude, "unmodelled.amplitude"),
            (&um.omega_rad_s, "unmodelled.omega_rad_s"),
        ] {
            if let Some(v) = v {
                cx.warn(
                    span(v),
                    field,
                    "f(t) acts in no run: no excitation has `unmodelled = true`".into(),
                    "the robust designs use Bf only; set `unmodelled = true` on an excitation to simulate f(t)",
                );
            }
        }
    }
    let yielding = devices::yielding(
        &mut cx,
        raw.yielding.as_ref(),
        &raw.excitations,
        &structure,
        &count,
    )?;
    let evaluation = devices::evaluation(&cx, &raw.evaluation)?;
    // the evaluation loop integrates only runs through real devices or on the yielding
    // building: without either, `[evaluation]` would set nothing
    if yielding.is_none()
        && !controllers
            .iter()
            .any(|c| matches!(c.device, crate::config::Device::Evaluation(_)))
    {
        let e = &raw.evaluation;
        let why = "has no effect: no run goes through the evaluation loop (no controller has real devices such as `capacity_n`, an actuator model or an MR damper, and there is no [yielding] building)";
        let hint = "remove the [evaluation] table, or add the devices or the [yielding] building it is for";
        cx.no_effect(&e.integrator, "evaluation.integrator", why, hint)?;
        cx.no_effect(&e.rtol, "evaluation.rtol", why, hint)?;
        cx.no_effect(&e.atol, "evaluation.atol", why, hint)?;
        cx.no_effect(&e.max_steps, "evaluation.max_steps", why, hint)?;
    }
    let excitation_names = Names {
        what: "excitation",
        names: excitations.iter().map(|e| e.name.as_str()).collect(),
    };
    let runs: Vec<RunKey> = excitations
        .iter()
        .enumerate()
        .flat_map(|(e, ex)| {
            ex.controllers.iter().map(move |&c| RunKey {
                controller: c,
                excitation: e,
            })
        })
        .collect();
    let refs = sweeps::Refs {
        controllers: &controller_names,
        excitations: &excitation_names,
        designs: &controllers,
    };
    let monte_carlo = raw
        .monte_carlo
        .as_ref()
        .map(|m| sweeps::monte_carlo(&cx, m, &refs))
        .transpose()?;
    let tradeoff = raw
        .tradeoff
        .as_ref()
        .map(|t| sweeps::tradeoff(&cx, t, &refs, n, actuators.nactuators()))
        .transpose()?;
    let ida = match (&raw.ida, &raw.fragility) {
        (Some(i), f) => Some(ida::ida(
            &mut cx,
            i,
            f.as_ref(),
            &ida::Scope {
                controllers: &controller_names,
                first_period_s: std::f64::consts::TAU / structure.modal.frequencies_rad_s[0],
                has_monte_carlo: monte_carlo.is_some(),
                has_yielding: yielding.is_some(),
                yielding_default: false,
            },
        )?),
        (None, Some(_)) => return Err(ida::needs_ida(&cx)),
        (None, None) => None,
    };
    let controller_fragility = buildable::controller_fragility(
        &cx,
        raw.controller_fragility.as_ref(),
        &excitation_names,
        buildable::DEFAULT_FRAGILITY,
    )?;
    signal_checks(&mut cx, &raw, &controllers, &excitations)?;
    let criteria = criteria::criteria(&mut cx, &raw.criteria, &controllers, &excitations)?;
    let figures = figures::figures(
        &cx,
        &raw.figures,
        &figures::Context {
            refs: &refs,
            runs: &runs,
            nfloors: n,
            actuator_stories: &actuator_stories,
            monte_carlo: monte_carlo.as_ref(),
            tradeoff: tradeoff.is_some(),
            ida: ida.as_ref(),
            yielding: yielding.as_ref(),
        },
    )?;
    Ok(Experiment {
        name,
        description: raw.description.clone(),
        source: loc.file.clone(),
        structure,
        actuators,
        actuator_stories,
        sensors,
        regulated,
        unmodelled,
        controllers,
        excitations,
        runs,
        drift_check,
        drift_procedure,
        monte_carlo,
        tradeoff,
        ida,
        controller_fragility,
        yielding,
        evaluation,
        figures,
        write_csv: raw.output.csv.unwrap_or(true),
        criteria,
        limits: cx.limits,
        budget,
        warnings: cx.warnings,
    })
}

/// A record's step outside this range (s) is a warning: 10 is a step in ms or an AT2 header
/// read wrong.
pub const RECORD_DT_RANGE_S: (f64, f64) = (1e-4, 0.1);
/// `pga_g` above this is a warning (9.81 is m/s^2 given as g).
pub const MAX_PLAUSIBLE_PGA_G: f64 = 3.0;

/// Plausibility of the excitations and of the digital controllers on them: a record's step,
/// an all-zero record, a `pga_g` in m/s^2 (warnings), a sample time or delay not shorter than
/// a record the controller runs on (a warning: it never acts), and the size of the histories
/// a sample time gives (an error beyond `limits.steps` rows, [`Limits`]).
fn signal_checks(
    cx: &mut Ctx,
    raw: &RawConfig,
    controllers: &[crate::config::Controller],
    excitations: &[crate::config::Excitation],
) -> R<()> {
    use crate::config::Motion;
    for (i, (e, re)) in excitations.iter().zip(&raw.excitations).enumerate() {
        let f = |k: &str| format!("excitations[{i}].{k}");
        let at = re.file.as_ref().map_or(span(&re.name), span);
        let (duration, dt) = match &e.motion {
            Motion::Record { record: r, .. } => {
                let (lo, hi) = RECORD_DT_RANGE_S;
                if !(lo..=hi).contains(&r.dt) {
                    cx.warn(
                        at.clone(),
                        &f("file"),
                        format!(
                            "excitation `{}`: the record's step is {} s, outside {lo}-{hi} s",
                            e.name,
                            num(r.dt)
                        ),
                        "a step is in s: was it given in ms, or is the header's DT wrong?",
                    );
                }
                if r.accel_mps2.iter().all(|a| *a == 0.0) {
                    cx.warn(
                        at.clone(),
                        &f("file"),
                        format!(
                            "excitation `{}`: every sample of the record is zero",
                            e.name
                        ),
                        "the runs are at rest: check the file and its window",
                    );
                }
                (r.duration(), r.dt)
            }
            Motion::Stochastic {
                duration_s, dt_s, ..
            }
            | Motion::Harmonic {
                duration_s, dt_s, ..
            } => (*duration_s, *dt_s),
        };
        if let Some(p) = &re.pga_g {
            if *p.get_ref() > MAX_PLAUSIBLE_PGA_G {
                cx.warn(
                    span(p),
                    &f("pga_g"),
                    format!(
                        "excitation `{}`: pga_g = {} g is above {MAX_PLAUSIBLE_PGA_G} g",
                        e.name,
                        num(*p.get_ref())
                    ),
                    "pga_g is in g (9.81 m/s^2 is 1 g): was m/s^2 given?",
                );
            }
        }
        for &c in &e.controllers {
            let (Some(d), Some(rc)) = (&controllers[c].digital, raw.controllers.get(c)) else {
                continue;
            };
            let field = format!("controllers[{c}].sample_time_s");
            let at = rc.sample_time_s.as_ref().map_or(0..0, span);
            // A controller that never acts would be reported stable and is refused
            // (plumb-lti's rule).
            if let Err(plumb_lti::LtiError::InvalidArgument { what, value, .. }) =
                plumb_lti::check_record_duration(d.sample_time_s, d.delay_samples, duration)
            {
                let (at, field, what) = match what {
                    // an empty record is refused where it is read
                    "record duration" => continue,
                    "delay_samples" => (
                        rc.delay_samples.as_ref().map_or(at.clone(), span),
                        format!("controllers[{c}].delay_samples"),
                        format!(
                            "the delay ({} samples of {} s = {} s)",
                            d.delay_samples,
                            num(d.sample_time_s),
                            num(value)
                        ),
                    ),
                    _ => (
                        at.clone(),
                        field.clone(),
                        format!("the sample time {} s", num(d.sample_time_s)),
                    ),
                };
                return Err(cx.err(
                    at,
                    field,
                    K::Invalid,
                    format!(
                        "controller `{}`: {what} is not shorter than excitation `{}` ({} s): the controller would never act on it",
                        controllers[c].name,
                        e.name,
                        num(duration)
                    ),
                    Some("shorten the sample time or the delay, or run the controller continuous (no `sample_time_s`)"),
                ));
            }
            let acts_after = d.sample_time_s * (1 + d.delay_samples) as f64;
            if acts_after >= duration {
                cx.warn(
                    at.clone(),
                    &field,
                    format!(
                        "controller `{}` first acts after {} s (sample time times 1 + delay samples), not before excitation `{}` ends ({} s): it never acts on it",
                        controllers[c].name,
                        num(acts_after),
                        e.name,
                        num(duration)
                    ),
                    "the run is that of the building without control: shorten the sample time or the delay",
                );
            }
            cx.steps_at_most(at, &field, duration, d.sample_time_s.min(dt))?;
        }
    }
    Ok(())
}
