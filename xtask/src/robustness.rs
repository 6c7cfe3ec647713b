//! Designs that hold on the user's building (issue 26): feasible forces and robust stability
//! by default, each decided by plumb's library and reported.
//!
//! Per `lqg`, `hinf` and `mu` controller:
//!
//! 1. **The effort weight.** A weight given in the config (`regulated.effort_weight`) is
//!    kept. Without one, and with an actuator capacity, the weight is the smallest whose
//!    design's peak actuator force under the design excitation (the first excitation the
//!    controller runs under, on the linear building, with its noise and f, no clipping) is at
//!    most the capacity, every actuator against its own (plumb-synthesis
//!    `smallest_passing_weight`: steps of 2 from the default 1, then bisection to 5 %).
//!    Otherwise the default weight 1.
//! 2. **Robust stability** on the box of `[controller_fragility]` (story stiffness +-10 %,
//!    floor mass +-5 % by default): plumb-robust's test (`robustly_stabilises`: mu below 1
//!    on the loop plumb-structure's `uncertain_model` sees, damping matrix nominal), then for
//!    confirmation the buildings `[controller_fragility]` checks at the full box, built
//!    directly (`ShearBuilding::scaled`, the same nominal damping matrix) once for both
//!    ([`BoxBuildings`]): its sampled
//!    buildings, the box's vertices (every one, or `max_vertices` seeded ones) and its random
//!    points. Every one must be stable. An `hinf` design's level is
//!    raised for it (plumb-robust `robust_hinfsyn`, up to 4 gamma_opt). Where no level holds
//!    the box, the next lever is the effort weight: the smallest weight from the one of step
//!    1 up to 65536 times it (steps of 2, bisection to 10 %) whose design holds the box (and,
//!    for a weight chosen for the capacity, stays within it). A `mu` design that does not
//!    hold the box is designed again for the box that contains its own and this one.
//!    With `robustness = "off"` the design is the one configured; the verdict is still
//!    computed and, when it fails, stands at the top of the terminal output and report.md.
//!    A design that no lever makes robust is an error that says what to change.
//!
//! summary.json per controller: `robustly_stable` (beside `closed_loop_stable`, the nominal
//! verdict), `robustness` (the box, the verdict, the guaranteed margin, the sampled
//! buildings, the lever used), `effort_weight` and `effort` (how the weight was chosen and the
//! design's peak forces over the capacity).

use rayon::prelude::*;

use plumb_assess::confirm::{confirm, ConfirmError, Confirmation};
use plumb_robust::RobustLevelOptions;
use plumb_structure::{ParametricUncertainty, StructuralModel};
use plumb_synthesis::{smallest_passing_weight_with, WeightSearchError, WeightSearchOptions};

use crate::config::{Design, Device, Experiment, Robustness, Warning};
use crate::design;
pub use crate::designed::Target;
use crate::designed::{failed, Designed, Shaping};
use crate::excite::Signals;
use crate::perturbed::BoxBuildings;
use crate::summary::ControllerSummary;
pub use crate::summary::{EffortSummary, RobustnessSummary};
use crate::Error;

/// The default box when `[controller_fragility]` is off.
pub const DEFAULT_STIFFNESS: f64 = 0.10;
pub const DEFAULT_MASS: f64 = 0.05;

/// Largest factor the robustness step raises the effort weight by (2^16).
pub const MAX_WEIGHT_FACTOR: f64 = 65536.0;

/// The design sensor noise (over the sensors' `noise_gain`) the bandwidth lever tries, in
/// order: factors of sqrt(10) up to [`MAX_NOISE_SCALE`].
pub const NOISE_SCALES: [f64; 5] = [1.0, 3.1622776601683795, 10.0, 31.622776601683793, 100.0];
pub const MAX_NOISE_SCALE: f64 = 100.0;

/// The experiment's box: `[controller_fragility]`'s (the default one when it is off); None
/// when both radii are 0.
pub fn target(exp: &Experiment) -> Option<Target> {
    let (k, m) = exp
        .controller_fragility
        .as_ref()
        .map_or((DEFAULT_STIFFNESS, DEFAULT_MASS), |f| (f.stiffness, f.mass));
    if k == 0.0 && m == 0.0 {
        return None;
    }
    Some(Target {
        uncertainty: ParametricUncertainty::uniform(exp.structure.nfloors(), k, m),
        stiffness: k,
        mass: m,
        level: RobustLevelOptions::default(),
    })
}

/// Whether the design's loop is stable on box building `i`.
fn stable_on(
    exp: &Experiment,
    buildings: &BoxBuildings,
    d: &Designed,
    i: usize,
) -> Result<bool, Error> {
    let lp = d.run_loop(exp, &buildings.models[i], &Device::Linear)?;
    Ok(lp.is_stable().unwrap_or(false))
}

/// plumb-assess's confirmation of design `d`: plumb-robust's test on the box, then (when it
/// passes) the sampled buildings.
fn check(
    exp: &Experiment,
    t: &Target,
    buildings: &BoxBuildings,
    d: &Designed,
) -> Result<Confirmation, Error> {
    let c = &exp.controllers[d.index];
    let (Some(k), Some(z)) = (&d.controller, &d.z) else {
        return Err(Error::NotAvailable {
            what: format!("controller `{}`: no design to check", c.name),
        });
    };
    let um = crate::mu::uncertain_model(exp, c, &t.uncertainty)?;
    let up = crate::mu::uncertain_plant(exp, c, &um, z)?;
    let n = buildings.models.len();
    confirm(&up.plant, up.ndelta(), up.nmeas, up.ncon, k, n, |i| {
        stable_on(exp, buildings, d, i)
    })
    .map_err(|e| match e {
        ConfirmError::Robust(e) => failed(c, "robust stability test", &e, "report this as a bug"),
        ConfirmError::Sample(e) => e,
    })
}

/// The capacity (N) of each actuator of controller `index`'s runs: its device's, else
/// `[actuators]`'s; None without one.
fn capacity(exp: &Experiment, index: usize) -> Option<Vec<f64>> {
    if let Device::Evaluation(d) = &exp.controllers[index].device {
        let caps: Option<Vec<f64>> = d
            .devices
            .iter()
            .map(|x| match x {
                plumb_sim::Device::Actuator { capacity, .. } => {
                    capacity.map(|c| c * d.unit_newtons)
                }
                _ => None,
            })
            .collect();
        if caps.is_some() {
            return caps;
        }
    }
    exp.actuators.capacity.clone()
}

/// The peak force (N) of every actuator of `d`'s linear loop under `sig`.
fn peak_forces(
    exp: &Experiment,
    model: &StructuralModel,
    d: &Designed,
    sig: &Signals,
) -> Result<Vec<f64>, Error> {
    let c = &exp.controllers[d.index];
    d.run_loop(exp, model, &Device::Linear)?
        .peak_forces(sig, &exp.actuators.names)
        .map_err(|e| Error::Simulation {
            origin: Box::new(c.origin.clone()),
            run: format!("{} under `{}` (design forces)", c.name, sig.name),
            detail: e.to_string(),
        })
}

fn over_capacity(peaks: &[f64], cap: &[f64]) -> f64 {
    peaks
        .iter()
        .zip(cap)
        .map(|(p, c)| p / c)
        .fold(0.0, f64::max)
}

fn search_error(c: &crate::config::Controller, e: WeightSearchError<Error>) -> Error {
    match e {
        WeightSearchError::Test(e) => e,
        e => failed(c, "effort weight search", &e, "report this as a bug"),
    }
}

fn shaping_at(base: &Shaping, w: f64) -> Shaping {
    let mut s = base.clone();
    s.effort_weight = w;
    s
}

/// Designs controller `index` with the effort weight and robustness of the module
/// documentation.
pub fn design(
    exp: &Experiment,
    model: &StructuralModel,
    index: usize,
    signals: &[Signals],
    buildings: &BoxBuildings,
) -> Result<Designed, Error> {
    let c = &exp.controllers[index];
    let base = Shaping::of(exp);
    if !matches!(c.design, Design::Lqg | Design::Hinf(_) | Design::Mu(_)) {
        return design::design(exp, model, index, &base);
    }
    let sig = exp
        .runs
        .iter()
        .find(|r| r.controller == index)
        .map(|r| &signals[r.excitation]);
    let cap = capacity(exp, index);
    let mut tried = 0usize;
    // 1. the starting weight
    let (w0, source, first) = match (&cap, sig) {
        (Some(cap), Some(sig)) if !exp.regulated.effort_weight_given => {
            let mut kept: Option<(f64, Designed)> = None;
            let r = smallest_passing_weight_with(
                base.effort_weight,
                &WeightSearchOptions::default()
                    .with_min(1e-3 * base.effort_weight)
                    .with_max(1e6 * base.effort_weight),
                |w| -> Result<bool, Error> {
                    let d = design::design(exp, model, index, &shaping_at(&base, w))?;
                    let ok = over_capacity(&peak_forces(exp, model, &d, sig)?, cap) <= 1.0;
                    if ok && kept.as_ref().is_none_or(|(k, _)| w < *k) {
                        kept = Some((w, d));
                    }
                    Ok(ok)
                },
            )
            .map_err(|e| search_error(c, e))?;
            tried += r.tried.len();
            if !r.passed {
                return Err(failed(
                    c,
                    "effort weight for the actuators' capacity",
                    &format!("no effort weight up to {:.3e} keeps the design's peak force under `{}` within `capacity_n`", r.weight, sig.name),
                    "raise `capacity_n` or give `regulated.effort_weight`",
                ));
            }
            (r.weight, "capacity", kept.map(|(_, d)| d))
        }
        _ if exp.regulated.effort_weight_given => (base.effort_weight, "config", None),
        _ => (base.effort_weight, "default", None),
    };
    let feasible_needed = source == "capacity";
    let effort =
        |d: &Designed, w: f64, raised: bool, tried: usize| -> Result<EffortSummary, Error> {
            let peaks = sig.map(|s| peak_forces(exp, model, d, s)).transpose()?;
            Ok(EffortSummary {
                effort_weight: w,
                source: source.into(),
                raised_from: raised.then_some(w0),
                design_excitation: sig.map(|s| s.name.clone()),
                design_peak_force_over_capacity: peaks
                    .as_ref()
                    .zip(cap.as_ref())
                    .map(|(p, c)| over_capacity(p, c)),
                design_peak_force_n: peaks,
                capacity_n: cap.clone(),
                designs_tried: tried,
            })
        };
    let target = target(exp);
    let robust_on = c.robustness == Robustness::On;
    let Some(t) = target.as_ref() else {
        // no box: the design at the starting weight
        let mut d = match first {
            Some(d) => d,
            None => design::design(exp, model, index, &shaping_at(&base, w0))?,
        };
        d.effort = Some(effort(&d, w0, false, tried.max(1))?);
        return Ok(d);
    };
    if !robust_on {
        let mut d = match first {
            Some(d) => d,
            None => design::design(exp, model, index, &shaping_at(&base, w0))?,
        };
        let ch = check(exp, t, buildings, &d)?;
        d.effort = Some(effort(&d, w0, false, tried.max(1))?);
        d.robustness = Some(summary(
            t,
            &ch,
            "off",
            "robustness = \"off\": the design as configured, checked only".into(),
        ));
        return Ok(d);
    }
    // 2. robust stability: the level (inside design_with), then the better of the bandwidth
    // and the effort weight
    let mut probe_target = t.clone();
    probe_target.level.bisect = false;
    // the design at (weight, noise scale) and whether it is robust (and, for a weight chosen
    // for the capacity, feasible); `probe`: whether some level holds, not the lowest
    let attempt =
        |w: f64, noise: f64, probe: bool| -> Result<(Designed, Confirmation, bool), Error> {
            let mut sh = shaping_at(&base, w);
            sh.noise_scale = noise;
            let tg = if probe { &probe_target } else { t };
            let d = design::design_with(exp, model, index, &sh, None, Some(tg))?;
            let ch = check(exp, t, buildings, &d)?;
            let ok = ch.robust()
                && (!feasible_needed
                    || match (sig, &cap) {
                        (Some(s), Some(cap)) => {
                            over_capacity(&peak_forces(exp, model, &d, s)?, cap) <= 1.0
                        }
                        _ => true,
                    });
            Ok((d, ch, ok))
        };
    let finish = |mut d: Designed,
                  ch: &Confirmation,
                  w: f64,
                  noise: f64,
                  tried: usize,
                  other: Option<String>|
     -> Result<Designed, Error> {
        let raised = d.robust_levels.as_ref().is_some_and(|(r, _)| *r);
        let level = d
            .conditioning
            .as_ref()
            .map_or(f64::NAN, |c| c.level_over_gamma_opt);
        let levels = if matches!(c.design, Design::Hinf(_)) {
            format!(
                "no level up to {} gamma_opt held the box",
                t.level.max_level
            )
        } else {
            "the design did not hold the box".to_owned()
        };
        let at_level = if raised {
            format!(", level {level:.4} gamma_opt")
        } else {
            String::new()
        };
        let (lever, mut note) = if w > w0 {
            (
                "effort_weight",
                format!("{levels} at effort weight {w0:.4}; the effort weight raised to {w:.4}{at_level}"),
            )
        } else if noise > 1.0 {
            (
                "bandwidth",
                format!("{levels} with the sensors' noise gains; designed for {noise:.3} times their noise (a lower controller bandwidth){at_level}"),
            )
        } else if raised {
            (
                "level",
                format!("level raised to {level:.4} gamma_opt to hold the box"),
            )
        } else {
            ("none", "robustly stable as designed".into())
        };
        if let Some(o) = other {
            note.push_str(&format!(" ({o})"));
        }
        d.effort = Some(effort(&d, w, w > w0, tried)?);
        let mut r = summary(t, ch, lever, note);
        r.noise_scale = noise;
        d.robustness = Some(r);
        Ok(d)
    };
    let (d, ch, ok) = attempt(w0, 1.0, false)?;
    tried += 1;
    if ok {
        return finish(d, &ch, w0, 1.0, tried, None);
    }
    let mu_kind = matches!(c.design, Design::Mu(_));
    // (a) the bandwidth: the first design sensor noise that holds the box
    let mut by_noise = None;
    if !mu_kind {
        for &noise in &NOISE_SCALES[1..] {
            tried += 1;
            if attempt(w0, noise, true)?.2 {
                let (d, ch, ok) = attempt(w0, noise, false)?;
                tried += 1;
                if ok {
                    by_noise = Some((d, ch, noise));
                }
                break;
            }
        }
    }
    // (b) the effort weight: the smallest that holds the box (with the sensors' noise)
    let mut by_weight = None;
    if !mu_kind {
        let mut tested = 0usize;
        let r = smallest_passing_weight_with(
            2.0 * w0,
            &WeightSearchOptions::default()
                .with_min(2.0 * w0)
                .with_max(MAX_WEIGHT_FACTOR * w0)
                .with_ratio_tol(0.1),
            |w| -> Result<bool, Error> {
                tested += 1;
                Ok(attempt(w, 1.0, true)?.2)
            },
        )
        .map_err(|e| search_error(c, e))?;
        tried += tested;
        if r.passed {
            let (d, ch, ok) = attempt(r.weight, 1.0, false)?;
            tried += 1;
            if ok {
                by_weight = Some((d, ch, r.weight));
            }
        }
    }
    // the better of the two: the smaller peak drift ratio under the design excitation
    let drift = |d: &Designed| -> Result<f64, Error> {
        let Some(s) = sig else {
            return Ok(f64::INFINITY);
        };
        let lp = d.run_loop(exp, model, &Device::Linear)?;
        let p = lp
            .peak_drifts(s.dt, &s.ground)
            .map_err(|e| Error::Simulation {
                origin: Box::new(c.origin.clone()),
                run: format!("{} under `{}` (design drifts)", c.name, s.name),
                detail: e.to_string(),
            })?;
        Ok(p.iter()
            .zip(&exp.structure.heights_m)
            .map(|(d, h)| d / h)
            .fold(0.0, f64::max))
    };
    match (by_noise, by_weight) {
        (Some((dn, cn, noise)), Some((dw, cw, w))) => {
            let (xn, xw) = (drift(&dn)?, drift(&dw)?);
            let pct = |x: f64| format!("{:.3} %", 100.0 * x);
            return if xw < xn {
                let other = format!(
                    "peak drift ratio {} under `{}`; with the bandwidth lever instead {}",
                    pct(xw),
                    sig.map_or("-", |s| s.name.as_str()),
                    pct(xn)
                );
                finish(dw, &cw, w, 1.0, tried, Some(other))
            } else {
                let other = format!(
                    "peak drift ratio {} under `{}`; with the effort weight lever instead {}",
                    pct(xn),
                    sig.map_or("-", |s| s.name.as_str()),
                    pct(xw)
                );
                finish(dn, &cn, w0, noise, tried, Some(other))
            };
        }
        (Some((d, ch, noise)), None) => return finish(d, &ch, w0, noise, tried, None),
        (None, Some((d, ch, w))) => return finish(d, &ch, w, 1.0, tried, None),
        (None, None) => {}
    }
    // 3. a mu design for the box that holds its own and this one
    if let Design::Mu(mu) = &c.design {
        let mut exp2 = exp.clone();
        let mut m2 = (**mu).clone();
        let own = &mu.uncertainty;
        m2.uncertainty = ParametricUncertainty {
            stiffness: own
                .stiffness
                .iter()
                .zip(&t.uncertainty.stiffness)
                .map(|(a, b)| a.max(*b))
                .collect(),
            mass: own
                .mass
                .iter()
                .zip(&t.uncertainty.mass)
                .map(|(a, b)| a.max(*b))
                .collect(),
        };
        exp2.controllers[index].design = Design::Mu(Box::new(m2));
        let mut d = design::design(&exp2, model, index, &shaping_at(&base, w0))?;
        let ch = check(exp, t, buildings, &d)?;
        if ch.robust() {
            d.effort = Some(effort(&d, w0, false, tried + 1)?);
            d.robustness = Some(summary(
                t,
                &ch,
                "mu_box",
                "designed for the box that contains its own and the robustness box".into(),
            ));
            return Ok(d);
        }
    }
    Err(failed(
        c,
        "robust stability",
        &format!(
            "no design holds story stiffness +-{:.0} % and floor mass +-{:.0} % (levels up to {} gamma_opt, effort weights up to {:.3e})",
            100.0 * t.stiffness,
            100.0 * t.mass,
            t.level.max_level,
            MAX_WEIGHT_FACTOR * w0
        ),
        "move or add actuators and sensors, set `robustness = \"off\"` to see the fragile design, or narrow `[controller_fragility]`",
    ))
}

fn summary(t: &Target, ch: &Confirmation, lever: &str, note: String) -> RobustnessSummary {
    RobustnessSummary {
        setting: if lever == "off" { "off" } else { "on" }.into(),
        stiffness: t.stiffness,
        mass: t.mass,
        verdict: ch.verdict.as_str().into(),
        robustly_stable: ch.robust(),
        destabilising_size: ch.destabilising_size,
        frequency_rad_s: ch.frequency_rad_s,
        sampled_buildings: ch.sampled,
        sampled_stable: ch.stable,
        lever: lever.into(),
        noise_scale: 1.0,
        note,
    }
}

/// The earlier controller whose design controller `index` shares, if any: the first one with
/// the same design inputs (kind and options, `sync`, f in the design plant, `order`,
/// `sample_time_s`, `robustness`, the actuators' capacity and the excitation its effort
/// weight is chosen under), so that only the device between command and building differs
/// (the `*-sat` variants of their primary): one design, verified once.
pub fn shared_design(exp: &Experiment, index: usize) -> Option<usize> {
    let c = &exp.controllers[index];
    if !matches!(
        c.design,
        Design::Lqr | Design::Lqg | Design::Hinf(_) | Design::Mu(_)
    ) {
        return None;
    }
    let first_run = |i: usize| {
        exp.runs
            .iter()
            .find(|r| r.controller == i)
            .map(|r| r.excitation)
    };
    (0..index).find(|&p| {
        let q = &exp.controllers[p];
        q.design == c.design
            && q.sync == c.sync
            && q.robust == c.robust
            && q.reduction == c.reduction
            && q.digital == c.digital
            && q.robustness == c.robustness
            && capacity(exp, p) == capacity(exp, index)
            && first_run(p) == first_run(index)
    })
}

/// Designs every controller ([`design`], in parallel), one result per controller (a design
/// that fails does not stop the others); a `clipped_optimal` controller takes its primary's
/// design, and a controller that differs from an earlier one only in its device that one's
/// ([`shared_design`]); each fails with the design it takes.
pub fn design_all(
    exp: &Experiment,
    model: &StructuralModel,
    signals: &[Signals],
    buildings: &BoxBuildings,
    pb: &indicatif::ProgressBar,
) -> Result<Vec<Result<Designed, Error>>, Error> {
    let own: Vec<Option<Result<Designed, Error>>> = (0..exp.controllers.len())
        .into_par_iter()
        .map(|c| {
            let d = match exp.controllers[c].design {
                // its primary's design is copied below
                Design::ClippedOptimal { .. } => None,
                _ if shared_design(exp, c).is_some() => None,
                _ => Some(design(exp, model, c, signals, buildings)),
            };
            pb.inc(1);
            d
        })
        .collect();
    let primary_of = |i: usize, primary: usize| -> Result<Designed, Error> {
        let name = &exp.controllers[i].name;
        let mut d = match &own[shared_design(exp, primary).unwrap_or(primary)] {
            Some(Ok(d)) => d.clone(),
            Some(Err(e)) => {
                return Err(Error::NotAvailable {
                    what: format!("controller `{name}`: the design of its primary failed: {e}"),
                })
            }
            None => {
                return Err(Error::NotAvailable {
                    what: format!("controller `{name}`: its primary has no design"),
                })
            }
        };
        // The primary's design (continuous: the MR loop is integrated with error control);
        // the MR dampers are this controller's device, its verdicts its own loop's.
        d.index = i;
        d.digital = None;
        d.sampled_spectral_radius = None;
        let run = d.run_loop(exp, model, &Device::Linear)?;
        d.closed_loop_stable = run.is_stable().unwrap_or(false);
        Ok(d)
    };
    // The same design for a controller that differs only in its device: its verdicts are
    // those of the same linear loop, so the copy is the design as it would be redone.
    let shared = |i: usize, p: usize| -> Result<Designed, Error> {
        match &own[p] {
            Some(Ok(d)) => Ok(Designed {
                index: i,
                ..d.clone()
            }),
            Some(Err(e)) => Err(Error::NotAvailable {
                what: format!(
                    "controller `{}`: the design it shares with `{}` failed: {e}",
                    exp.controllers[i].name, exp.controllers[p].name
                ),
            }),
            None => Err(Error::NotAvailable {
                what: format!(
                    "controller `{}`: `{}`, whose design it shares, has no design",
                    exp.controllers[i].name, exp.controllers[p].name
                ),
            }),
        }
    };
    let copied: Vec<Option<Result<Designed, Error>>> = (0..own.len())
        .map(|i| match exp.controllers[i].design {
            Design::ClippedOptimal { primary } => Some(primary_of(i, primary)),
            _ => shared_design(exp, i).map(|p| shared(i, p)),
        })
        .collect();
    let designs = own
        .into_iter()
        .zip(copied)
        .map(|(d, c)| d.or(c).expect("every controller is designed or copied"))
        .collect();
    Ok(designs)
}

/// A verdict a user must know about one design, for the top of the terminal output and
/// report.md ([`warnings`] and the output layer's report word their subject; the facts are
/// worded here once).
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict<'a> {
    /// Shipped without robust stability (`robustness = "off"`): `facts` names the box and
    /// the sampled buildings.
    NotRobust {
        index: usize,
        controller: &'a str,
        facts: String,
        setting: &'a str,
    },
    /// Forces beyond the actuators' capacity with the user's own effort weight: `times` the
    /// capacity, `facts` the excitation, the weight and the clipping.
    OverCapacity {
        index: usize,
        controller: &'a str,
        times: f64,
        facts: String,
    },
}

/// The verdicts of the designs, in the experiment's order of controllers.
pub fn verdicts(cs: &[ControllerSummary]) -> Vec<Verdict<'_>> {
    let mut out = Vec::new();
    for (index, c) in cs.iter().enumerate() {
        if let Some(r) = c.robustness.as_ref().filter(|r| !r.robustly_stable) {
            out.push(Verdict::NotRobust {
                index,
                controller: &c.name,
                facts: format!(
                    "story stiffness +-{:.0} % and floor mass +-{:.0} % ({}; {} of {} sampled buildings stable)",
                    100.0 * r.stiffness,
                    100.0 * r.mass,
                    r.verdict.replace('_', " "),
                    r.sampled_stable,
                    r.sampled_buildings,
                ),
                setting: &r.setting,
            });
        }
        if let Some(e) = &c.effort {
            if let Some(times) = e
                .design_peak_force_over_capacity
                .filter(|x| *x > 1.0 + 1e-9)
            {
                out.push(Verdict::OverCapacity {
                    index,
                    controller: &c.name,
                    times,
                    facts: format!(
                        "under `{}` with the effort weight {:.4} ({}); its runs clip the commands at the capacity",
                        e.design_excitation.as_deref().unwrap_or("-"),
                        e.effort_weight,
                        e.source
                    ),
                });
            }
        }
    }
    out
}

/// The [`verdicts`] as warnings, located at their controller's table.
pub fn warnings(exp: &Experiment, cs: &[ControllerSummary]) -> Vec<Warning> {
    let line = |i: usize| exp.controllers.get(i).map(|x| x.origin.line);
    verdicts(cs)
        .into_iter()
        .map(|v| match v {
            Verdict::NotRobust {
                index,
                controller,
                facts,
                setting,
            } => Warning {
                field: Some(format!("controllers[{index}].robustness")),
                line: line(index),
                message: format!(
                    "controller `{controller}` is NOT robustly stable on {facts}: shipped because `robustness = \"{setting}\"`"
                ),
                hint: Some("remove `robustness = \"off\"` to let plumb raise the level or the effort weight until it is".into()),
            },
            Verdict::OverCapacity {
                index,
                controller,
                times,
                facts,
            } => Warning {
                field: Some("regulated.effort_weight".into()),
                line: line(index),
                message: format!(
                    "controller `{controller}` asks its actuators for {times:.3} times their capacity {facts}"
                ),
                hint: Some("remove `regulated.effort_weight` to let plumb choose the weight for the capacity, or raise it".into()),
            },
        })
        .collect()
}
