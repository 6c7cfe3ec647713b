//! From the parsed file to the validated [`Experiment`], one module per TOML section. Every
//! error is located (line, column, field) and carries a hint; values that are valid but
//! implausible become [`Warning`]s.

mod buildable;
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
                format!("must be a positive finite number, found {x}"),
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
                format!("must be a finite number >= 0, found {x}"),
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

    /// A name used as a file name.
    fn name_ok(&self, v: &Spanned<String>, field: &str) -> R<String> {
        let s = v.get_ref();
        if s.is_empty()
            || !s
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
            || s.starts_with('.')
        {
            return Err(self.err(
                span(v),
                field,
                K::Invalid,
                format!("`{s}` is not a valid name"),
                Some("names are used as file names: letters, digits, '-', '_' and '.' only"),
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
        if !seen.insert(name.clone()) {
            return Err(self.err(
                span(v),
                field,
                K::Reference,
                format!("{what} `{name}` is defined twice"),
                None,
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
        match v {
            Some(v) => Err(self.err(
                span(v),
                field,
                K::Invalid,
                format!("`{}` {why}", field.rsplit('.').next().unwrap_or(field)),
                Some("remove it, or change the kind it belongs to"),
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
                    "{}defined {}s: {}",
                    did_you_mean(name, &self.names),
                    self.what,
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
pub fn validate(loc: &Locator, raw: RawConfig) -> R<Experiment> {
    let mut cx = Ctx {
        loc,
        warnings: Vec::new(),
    };
    let name = cx.name_ok(&raw.name, "name")?;
    let (structure, count) = structure::structure(&mut cx, &raw.structure)?;
    let n = structure.nfloors();
    let (actuators, actuator_stories) = structure::actuators(&cx, &raw.actuators, n)?;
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
            &refs,
            &structure,
            monte_carlo.is_some(),
            yielding.is_some(),
        )?),
        (None, Some(_)) => return Err(ida::needs_ida(&cx)),
        (None, None) => None,
    };
    let controller_fragility =
        buildable::controller_fragility(&cx, raw.controller_fragility.as_ref(), &excitation_names)?;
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
        warnings: cx.warnings,
    })
}
