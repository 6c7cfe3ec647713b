//! `[[excitations]]`: records (read, resampled, windowed, scaled here, so that every problem
//! with a record is located in the file), stochastic and harmonic ground motion.

use std::collections::HashSet;

use plumb_excitation::stochastic::{CloughPenzien, Envelope, KanaiTajimi, TimeGrid};
use plumb_excitation::{Record, G};
use toml::Spanned;

use super::{span, Ctx, Names, R};
use crate::config::error::{ConfigError, ConfigErrorKind as K};
use crate::config::experiment::{Excitation, Filter, Motion};
use crate::config::raw::{EnvelopeKind, ExcitationKind, RawExcitation, StochasticModel};
use crate::config::{locate_record, RecordLocation};

/// Record times within this fraction of a step count as the record's last sample.
const WINDOW_END_TOL_STEPS: f64 = 1e-9;

pub(super) fn excitations(
    cx: &Ctx,
    raw: &[RawExcitation],
    controllers: &Names,
) -> R<Vec<Excitation>> {
    let mut names = HashSet::new();
    let mut out = Vec::new();
    for (i, e) in raw.iter().enumerate() {
        let f = |k: &str| format!("excitations[{i}].{k}");
        let name = cx.unique_name(&mut names, &e.name, &f("name"), "excitation")?;
        let kind = *e.kind.get_ref();
        check_fields(cx, e, kind, &f)?;
        let motion = match kind {
            ExcitationKind::Record => record(cx, e, &f)?,
            ExcitationKind::Stochastic => stochastic(cx, e, &f)?,
            ExcitationKind::Harmonic => {
                let duration_s = need(cx, e, &e.duration_s, "duration_s", &f)?;
                let dt_s = cx.opt_pos(&e.dt_s, &f("dt_s"), 0.01)?;
                let at = e.duration_s.as_ref().map_or(0..0, span);
                cx.steps_at_most(at, &f("duration_s"), duration_s, dt_s)?;
                Motion::Harmonic {
                    amplitude_mps2: need(cx, e, &e.amplitude_mps2, "amplitude_mps2", &f)?,
                    omega_rad_s: need(cx, e, &e.omega_rad_s, "omega_rad_s", &f)?,
                    duration_s,
                    dt_s,
                }
            }
        };
        let controllers = match &e.controllers {
            None => (0..controllers.names.len()).collect(),
            Some(v) => controllers.indices(cx, v, &f("controllers"))?,
        };
        let sensor_noise_rms = cx.opt_nonneg(&e.sensor_noise_rms, &f("sensor_noise_rms"), 0.0)?;
        if sensor_noise_rms == 0.0 {
            cx.not_here(
                &e.noise_seed,
                &f("noise_seed"),
                "has no effect without sensor noise (`sensor_noise_rms` > 0)",
            )?;
        }
        let origin = cx.origin(span(&e.name), format!("[[excitations]] name = \"{name}\""));
        out.push(Excitation {
            name,
            motion,
            unmodelled: e.unmodelled.unwrap_or(false),
            sensor_noise_rms,
            noise_seed: e.noise_seed.as_ref().map_or(1, |s| *s.get_ref()),
            controllers,
            origin,
        });
    }
    if out.is_empty() {
        return Err(cx.err(
            0..0,
            "excitations",
            K::MissingField,
            "no excitations: add at least one [[excitations]] table",
            None,
        ));
    }
    Ok(out)
}

/// Fields of one excitation kind are errors on the others (they would be ignored).
fn check_fields(
    cx: &Ctx,
    e: &RawExcitation,
    kind: ExcitationKind,
    f: &dyn Fn(&str) -> String,
) -> R<()> {
    use ExcitationKind::*;
    let why = |kinds: &str| format!("applies to excitations of kind {kinds} only");
    let record = kind == Record;
    let stochastic = kind == Stochastic;
    let harmonic = kind == Harmonic;
    let only = |ok: bool, v: Option<std::ops::Range<usize>>, k: &str, kinds: &str| -> R<()> {
        match v {
            Some(s) if !ok => Err(cx.err(
                s,
                f(k),
                K::Invalid,
                format!("`{k}` {}", why(kinds)),
                Some("remove it, or change the excitation's `kind`"),
            )),
            _ => Ok(()),
        }
    };
    let sp = |v: &Option<Spanned<f64>>| v.as_ref().map(span);
    only(record, e.file.as_ref().map(span), "file", "`record`")?;
    only(record, sp(&e.scale), "scale", "`record`")?;
    only(
        record,
        e.window_s.as_ref().map(span),
        "window_s",
        "`record`",
    )?;
    only(record, e.pad.as_ref().map(span), "pad", "`record`")?;
    only(
        record || stochastic,
        sp(&e.pga_mps2),
        "pga_mps2",
        "`record` and `stochastic`",
    )?;
    only(
        record || stochastic,
        sp(&e.pga_g),
        "pga_g",
        "`record` and `stochastic`",
    )?;
    only(
        stochastic,
        e.model.as_ref().map(span),
        "model",
        "`stochastic`",
    )?;
    only(
        stochastic,
        e.seed.as_ref().map(span),
        "seed",
        "`stochastic`",
    )?;
    only(
        stochastic,
        sp(&e.omega_g_rad_s),
        "omega_g_rad_s",
        "`stochastic`",
    )?;
    only(stochastic, sp(&e.zeta_g), "zeta_g", "`stochastic`")?;
    only(
        stochastic,
        sp(&e.omega_f_rad_s),
        "omega_f_rad_s",
        "`stochastic`",
    )?;
    only(stochastic, sp(&e.zeta_f), "zeta_f", "`stochastic`")?;
    only(
        stochastic,
        e.envelope.as_ref().map(span),
        "envelope",
        "`stochastic`",
    )?;
    only(
        stochastic || harmonic,
        sp(&e.duration_s),
        "duration_s",
        "`stochastic` and `harmonic`",
    )?;
    only(
        harmonic,
        sp(&e.amplitude_mps2),
        "amplitude_mps2",
        "`harmonic`",
    )?;
    only(harmonic, sp(&e.omega_rad_s), "omega_rad_s", "`harmonic`")?;
    if stochastic && e.model.as_ref().map(|m| *m.get_ref()) != Some(StochasticModel::CloughPenzien)
    {
        let why = "applies to `model = \"clough_penzien\"` only (the Kanai-Tajimi filter has no high-pass stage)";
        cx.not_here(&e.omega_f_rad_s, &f("omega_f_rad_s"), why)?;
        cx.not_here(&e.zeta_f, &f("zeta_f"), why)?;
    }
    Ok(())
}

/// A required positive number of this excitation kind.
fn need(
    cx: &Ctx,
    e: &RawExcitation,
    v: &Option<Spanned<f64>>,
    k: &str,
    f: &dyn Fn(&str) -> String,
) -> R<f64> {
    match v {
        Some(v) => cx.positive(v, &f(k)),
        None => Err(cx.err(
            span(&e.kind),
            f(k),
            K::MissingField,
            format!("this excitation kind needs `{k}`"),
            None,
        )),
    }
}

/// Finds (see [`locate_record`]) and reads the record `file` named at `at` by `field`: the
/// file found, or the shipped record of that name (its path: the file name).
pub(super) fn read_record(
    cx: &Ctx,
    file: &str,
    at: std::ops::Range<usize>,
    field: &str,
) -> R<(std::path::PathBuf, Record)> {
    let found = locate_record(&cx.loc.file, file).map_err(|tried| {
        let tried: Vec<String> = tried.iter().map(|p| format!("`{}`", p.display())).collect();
        cx.err(
            at.clone(),
            field,
            K::MissingRecord,
            format!("record file `{file}` not found; tried {}", tried.join(", ")),
            Some("relative paths are looked up beside the config file, in its parent folder, in the current directory, in $PLUMB_RECORDS_DIR, then among the records shipped with plumb by file name (records/README.md lists them)"),
        )
    })?;
    let (path, r) = match found {
        RecordLocation::File(path) => {
            let at2 = path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("at2"));
            let r = match cx.points_step {
                Some(dt) if !at2 => Record::read_points_at(&path, None, dt),
                _ => Record::read(&path),
            };
            (path, r)
        }
        RecordLocation::Shipped(name) => {
            let r = crate::shipped::record(name).unwrap_or_else(|| {
                Err(plumb_excitation::RecordError::Unreadable {
                    path: name.into(),
                    source: std::io::Error::new(std::io::ErrorKind::NotFound, "not shipped"),
                })
            });
            (std::path::PathBuf::from(name), r)
        }
    };
    let r = r.map_err(|err| {
        cx.err(
            at,
            field,
            K::MissingRecord,
            format!("record file `{}` cannot be read: {err}", path.display()),
            None,
        )
    })?;
    Ok((path, r))
}

fn record(cx: &Ctx, e: &RawExcitation, f: &dyn Fn(&str) -> String) -> R<Motion> {
    let file = e.file.as_ref().ok_or_else(|| {
        cx.err(
            span(&e.kind),
            f("file"),
            K::MissingField,
            "a record excitation needs `file`",
            Some("e.g. file = \"records/RSN6_IMPVALL_ELC180.AT2\""),
        )
    })?;
    let (path, mut r) = read_record(cx, file.get_ref(), span(file), &f("file"))?;
    let rec_err = |at: std::ops::Range<usize>, field: &str| {
        let field = f(field);
        move |e: plumb_excitation::RecordError| -> ConfigError {
            cx.err(at.clone(), field.clone(), K::Invalid, e.to_string(), None)
        }
    };
    let mut description = format!(
        "record {} (PGA {:.4} m/s^2 = {:.4} g, dt {} s, {:.2} s)",
        path.file_name()
            .map(|s| s.to_string_lossy())
            .unwrap_or_default(),
        r.pga(),
        r.pga_g(),
        r.dt,
        r.duration()
    );
    if let Some(d) = &e.dt_s {
        let dt = cx.positive(d, &f("dt_s"))?;
        r = r.resampled(dt).map_err(rec_err(span(d), "dt_s"))?;
        description.push_str(&format!(", resampled to {dt} s"));
    }
    let pad = e.pad.as_ref().is_some_and(|p| *p.get_ref());
    if let Some(p) = &e.pad {
        if e.window_s.is_none() {
            return Err(cx.err(
                span(p),
                f("pad"),
                K::Invalid,
                "`pad` has no effect without `window_s`",
                Some("pad = true lets a window run past the record's end (zeros after it)"),
            ));
        }
    }
    if let Some(w) = &e.window_s {
        let v = w.get_ref();
        if v.len() != 2 || !(v[0] >= 0.0 && v[1] > v[0] && v[1].is_finite()) {
            return Err(cx.err(
                span(w),
                f("window_s"),
                K::Invalid,
                "window must be [t0, t1] with 0 <= t0 < t1 (seconds)",
                None,
            ));
        }
        let (t0, t1) = (v[0], v[1]);
        let end = r.duration();
        if t1 > end + WINDOW_END_TOL_STEPS * r.dt {
            if !pad {
                return Err(cx.err(
                    span(w),
                    f("window_s"),
                    K::Invalid,
                    format!("the window ends at {t1} s, after the record's end at {end} s"),
                    Some("shorten the window, or set `pad = true` to continue with zero ground acceleration"),
                ));
            }
            r = r.padded_to(t1).map_err(rec_err(span(w), "window_s"))?;
            description.push_str(&format!(", padded with zeros to {t1} s"));
        }
        r = r.window(t0, t1).map_err(rec_err(span(w), "window_s"))?;
        description.push_str(&format!(", window {t0}-{t1} s"));
    }
    let scalings = [&e.scale, &e.pga_mps2, &e.pga_g];
    if scalings.iter().filter(|s| s.is_some()).count() > 1 {
        return Err(cx.err(
            span(&e.kind),
            f("scale"),
            K::Invalid,
            "give at most one of `scale`, `pga_mps2`, `pga_g`",
            None,
        ));
    }
    if let Some(s) = &e.scale {
        let factor = cx.positive(s, &f("scale"))?;
        if factor == 1.0 {
            description.push_str(", unscaled");
        } else {
            r = r.scaled(factor).map_err(rec_err(span(s), "scale"))?;
            description.push_str(&format!(", scaled by {factor}"));
        }
    } else if let Some((p, pga)) = pga(cx, e, f)? {
        r = r.scaled_to_pga(pga).map_err(rec_err(p, "pga_mps2"))?;
        description.push_str(&format!(", scaled to PGA {pga:.4} m/s^2"));
    } else {
        description.push_str(", unscaled");
    }
    Ok(Motion::Record {
        record: r,
        description,
    })
}

/// The target PGA of `pga_mps2` or `pga_g` (m/s^2), with the span it came from.
fn pga(
    cx: &Ctx,
    e: &RawExcitation,
    f: &dyn Fn(&str) -> String,
) -> R<Option<(std::ops::Range<usize>, f64)>> {
    if let Some(p) = &e.pga_mps2 {
        return Ok(Some((span(p), cx.positive(p, &f("pga_mps2"))?)));
    }
    if let Some(p) = &e.pga_g {
        return Ok(Some((span(p), cx.positive(p, &f("pga_g"))? * G)));
    }
    Ok(None)
}

/// The fields of a filtered-white-noise motion, wherever they are written (an excitation, an
/// IDA suite); `kind` is the span missing fields are blamed on.
pub(super) struct StochasticFields<'a> {
    pub kind: std::ops::Range<usize>,
    pub model: &'a Option<Spanned<StochasticModel>>,
    pub duration_s: &'a Option<Spanned<f64>>,
    pub dt_s: &'a Option<Spanned<f64>>,
    pub omega_g_rad_s: &'a Option<Spanned<f64>>,
    pub zeta_g: &'a Option<Spanned<f64>>,
    pub omega_f_rad_s: &'a Option<Spanned<f64>>,
    pub zeta_f: &'a Option<Spanned<f64>>,
    pub envelope: &'a Option<Spanned<EnvelopeKind>>,
}

/// A checked filtered-white-noise motion without its scaling and seed.
pub(super) struct StochasticParts {
    pub filter: Filter,
    pub envelope: Envelope,
    pub envelope_kind: EnvelopeKind,
    pub grid: TimeGrid,
    pub duration_s: f64,
    pub dt_s: f64,
}

/// Filtered white noise: plumb-excitation's filter, envelope and time grid, checked here.
/// Envelopes: Saragoni-Hart with Boore's (2003) eps = 0.2, eta = 0.05, tn = duration;
/// Jennings with t1 = 0.1 T, t2 = 0.4 T and decay to 5 % at T.
pub(super) fn stochastic_parts(
    cx: &Ctx,
    e: &StochasticFields,
    f: &dyn Fn(&str) -> String,
) -> R<StochasticParts> {
    let duration_s = match e.duration_s {
        Some(v) => cx.positive(v, &f("duration_s"))?,
        None => {
            return Err(cx.err(
                e.kind.clone(),
                f("duration_s"),
                K::MissingField,
                "a stochastic motion needs `duration_s`",
                None,
            ))
        }
    };
    let dt_s = cx.opt_pos(e.dt_s, &f("dt_s"), 0.01)?;
    let perr = |at: std::ops::Range<usize>, field: &str| {
        let field = f(field);
        move |err: plumb_excitation::ParameterError| {
            cx.err(at.clone(), field.clone(), K::Invalid, err.to_string(), None)
        }
    };
    let dur_span = e.duration_s.as_ref().map_or(0..0, span);
    cx.steps_at_most(dur_span.clone(), &f("duration_s"), duration_s, dt_s)?;
    let grid = TimeGrid::new(dt_s, duration_s).map_err(perr(dur_span.clone(), "duration_s"))?;
    let omega_g = cx.opt_pos(e.omega_g_rad_s, &f("omega_g_rad_s"), 15.6)?;
    let zeta_g = cx.opt_pos(e.zeta_g, &f("zeta_g"), 0.6)?;
    let model = e
        .model
        .as_ref()
        .map_or(StochasticModel::KanaiTajimi, |m| *m.get_ref());
    let filter = match model {
        StochasticModel::KanaiTajimi => {
            let kt = KanaiTajimi {
                omega_g,
                zeta_g,
                s0: 1.0,
            };
            kt.validate()
                .map_err(perr(e.kind.clone(), "omega_g_rad_s"))?;
            Filter::KanaiTajimi(kt)
        }
        StochasticModel::CloughPenzien => {
            let cp = CloughPenzien {
                omega_g,
                zeta_g,
                omega_f: cx.opt_pos(e.omega_f_rad_s, &f("omega_f_rad_s"), 1.5)?,
                zeta_f: cx.opt_pos(e.zeta_f, &f("zeta_f"), 0.6)?,
                s0: 1.0,
            };
            cp.validate()
                .map_err(perr(e.kind.clone(), "omega_f_rad_s"))?;
            Filter::CloughPenzien(cp)
        }
    };
    let envelope_kind = e
        .envelope
        .as_ref()
        .map_or(EnvelopeKind::SaragoniHart, |v| *v.get_ref());
    let t = duration_s;
    let envelope = match envelope_kind {
        EnvelopeKind::None => Envelope::None,
        EnvelopeKind::SaragoniHart => {
            Envelope::saragoni_hart_boore(0.2, 0.05, t).map_err(perr(dur_span, "duration_s"))?
        }
        EnvelopeKind::Jennings => Envelope::Jennings {
            t1: 0.1 * t,
            t2: 0.4 * t,
            c: -(0.05f64).ln() / (0.6 * t),
        },
    };
    Ok(StochasticParts {
        filter,
        envelope,
        envelope_kind,
        grid,
        duration_s,
        dt_s,
    })
}

/// A stochastic excitation: the motion's parts, scaled to its target PGA.
fn stochastic(cx: &Ctx, e: &RawExcitation, f: &dyn Fn(&str) -> String) -> R<Motion> {
    if e.pga_mps2.is_some() && e.pga_g.is_some() {
        return Err(cx.err(
            span(&e.kind),
            f("pga_mps2"),
            K::Invalid,
            "give one of `pga_mps2`, `pga_g`",
            None,
        ));
    }
    let (_, pga_mps2) = pga(cx, e, f)?.ok_or_else(|| {
        cx.err(
            span(&e.kind),
            f("pga_mps2"),
            K::MissingField,
            "a stochastic excitation needs `pga_mps2` or `pga_g` (its target peak ground acceleration)",
            None,
        )
    })?;
    let p = stochastic_parts(
        cx,
        &StochasticFields {
            kind: span(&e.kind),
            model: &e.model,
            duration_s: &e.duration_s,
            dt_s: &e.dt_s,
            omega_g_rad_s: &e.omega_g_rad_s,
            zeta_g: &e.zeta_g,
            omega_f_rad_s: &e.omega_f_rad_s,
            zeta_f: &e.zeta_f,
            envelope: &e.envelope,
        },
        f,
    )?;
    Ok(Motion::Stochastic {
        filter: p.filter,
        envelope: p.envelope,
        envelope_kind: p.envelope_kind,
        grid: p.grid,
        pga_mps2,
        duration_s: p.duration_s,
        dt_s: p.dt_s,
        seed: e.seed.as_ref().map_or(1, |s| *s.get_ref()),
    })
}
