//! The evaluation criteria of the ASCE structural-control benchmark problems (Spencer, Dyke &
//! Deoskar, "Benchmark problems in structural control: Part I - Active Mass Driver system",
//! Earthquake Eng. Struct. Dyn. 27 (1998) 1127-1139; Ohtori, Christenson, Spencer & Dyke,
//! "Benchmark control problems for seismically excited nonlinear buildings", J. Eng. Mech.
//! 130(4) (2004) 366-385, criteria J1-J3, J7-J9, J11-J17), adapted to a linear shear building.
//!
//! Per run (`runs[].benchmark`), with d_j the drift of story j (height h_j), a_i the absolute
//! acceleration of floor i (mass m_i), V = sum_i m_i a_i the base shear, f_l the force of
//! actuator l (the device's actual force) and v_l the rate of the drift across it (the
//! recorded drift rate of its story with every input acting, `RunHistory::drift_rate`), and
//! ||x|| = sqrt(mean of x(t)^2) over the record:
//!
//! ```text
//!   peak drift ratio  max_j max_t |d_j| / h_j      rms drift ratio  max_j ||d_j|| / h_j
//!   peak acceleration max_i max_t |a_i|            rms acceleration max_i ||a_i||
//!   peak base shear   max_t |V|                    rms base shear   ||V||
//!   peak force / W    max_l max_t |f_l| / W,  W = g sum_i m_i
//!   peak stroke       max_l max_t |d_(story of l)|
//!   power             P(t) = sum_l |f_l v_l|,  peak max_t P,  rms ||P||
//! ```
//!
//! The criteria of a controller (summary.json `criteria`) divide the first six by the
//! uncontrolled run's under the same excitation (J1-J3 peak, J7-J9 normed) and take the
//! largest over the excitations the controller runs under; force, stroke and power are the
//! largest over those excitations (J11-J14, in physical units); J15-J17 count devices,
//! sensors and controller states.

//!
//! The measures and criteria are plumb-assess's ([`plumb_assess::criteria`]); this module reads
//! them off an experiment's runs and adds the warnings.

pub use plumb_assess::criteria::{
    base_shear, power, ControllerCriteria, Counts, RatioCriteria, Ratios, RunMeasures, RAISED,
    STANDARD_GRAVITY,
};
use plumb_assess::criteria::{Building, Histories};

use crate::config::{Design, Experiment, Quantity, Warning};
use crate::designed::Designed;
use crate::history::RunHistory;
use crate::summary::{Reductions, RunSummary};
use crate::Error;

/// The counts of a design: the actuators and the measurements of its plant when it has a
/// controller, and the controller's states.
pub fn counts(exp: &Experiment, d: &Designed) -> Counts {
    match (&d.controller, &d.plant) {
        (Some(k), Some(p)) => Counts {
            devices: exp.actuators.nactuators(),
            sensors: p.nmeas,
            controller_order: k.nstates(),
        },
        _ => Counts::default(),
    }
}

/// The building's weight g sum_i m_i (N).
pub fn weight_n(exp: &Experiment) -> f64 {
    STANDARD_GRAVITY * exp.structure.masses_kg.iter().sum::<f64>()
}

/// The benchmark measures of a run of controller `controller` (ratios not yet attached).
pub fn measures(
    exp: &Experiment,
    controller: usize,
    h: &RunHistory,
    run: &str,
) -> Result<RunMeasures, Error> {
    let building = Building {
        masses_kg: &exp.structure.masses_kg,
        heights_m: &exp.structure.heights_m,
    };
    let histories = Histories {
        drift_m: &h.get(Quantity::Drift).values,
        abs_acceleration_mps2: &h.get(Quantity::Acceleration).values,
        force_n: &h.get(Quantity::Force).values,
        drift_rate_mps: &h.drift_rate,
    };
    let controlled = !matches!(exp.controllers[controller].design, Design::None);
    let stories: &[usize] = if controlled {
        &exp.actuator_stories
    } else {
        &[]
    };
    plumb_assess::criteria::measures(&building, &histories, stories).map_err(|e| Error::NonFinite {
        what: format!("run `{run}` benchmark measures"),
        detail: e.to_string(),
    })
}

/// The index (in `runs`, the runs of `exp.runs` in order) of the uncontrolled run under
/// excitation `e`: the first controller of kind `none` run under it.
pub fn baseline_index(exp: &Experiment, e: usize) -> Option<usize> {
    exp.runs.iter().position(|k| {
        k.excitation == e && matches!(exp.controllers[k.controller].design, Design::None)
    })
}

/// The run summaries of summary.json, each built once from its run's own measures (`runs`:
/// the runs of `exp.runs` in order, as their units returned them) and its comparison with
/// the uncontrolled run under the same excitation (the baseline, itself one of `runs`): the
/// benchmark ratios and the per-floor reductions of the peaks.
pub fn with_baselines<'a>(
    exp: &Experiment,
    runs: impl IntoIterator<Item = &'a RunSummary>,
) -> Vec<RunSummary> {
    let runs: Vec<&RunSummary> = runs.into_iter().collect();
    exp.runs
        .iter()
        .zip(&runs)
        .map(|(k, &mine)| {
            let base = baseline_index(exp, k.excitation).map(|b| runs[b]);
            compared(mine, base)
        })
        .collect()
}

/// Run `mine` with its comparison with `base` (none without a baseline, or when either run
/// did not finish: such a run has no results to compare).
fn compared(mine: &RunSummary, base: Option<&RunSummary>) -> RunSummary {
    let (Some(base), Some(m), Some(theirs)) = (
        base,
        &mine.benchmark,
        base.and_then(|b| b.benchmark.as_ref()),
    ) else {
        return mine.clone();
    };
    let reductions = |a: &[f64], b: &[f64]| plumb_assess::criteria::reductions(a, b);
    let mut benchmark = m.clone();
    benchmark.vs_uncontrolled = Some(plumb_assess::criteria::ratios(m, theirs, &base.controller));
    RunSummary {
        benchmark: Some(benchmark),
        reduction_percent: Some(Reductions {
            baseline: base.controller.clone(),
            displacement: reductions(&mine.peak_displacement_m, &base.peak_displacement_m),
            drift: reductions(&mine.peak_drift_m, &base.peak_drift_m),
            acceleration: reductions(
                &mine.peak_abs_acceleration_mps2,
                &base.peak_abs_acceleration_mps2,
            ),
        }),
        ..mine.clone()
    }
}

/// The criteria of every controller from its runs (`runs` of `exp.runs`, in order, ratios
/// attached) and its counts.
pub fn criteria(
    exp: &Experiment,
    runs: &[RunSummary],
    counts: &[Counts],
) -> Vec<ControllerCriteria> {
    exp.controllers
        .iter()
        .enumerate()
        .map(|(c, ctrl)| {
            let mine = runs
                .iter()
                .zip(&exp.runs)
                .filter(|(_, k)| k.controller == c)
                .filter_map(|(r, _)| r.benchmark.as_ref());
            plumb_assess::criteria::controller_criteria(&ctrl.name, mine, counts[c])
        })
        .collect()
}

/// `1, 2, 3` of a list of numbers.
fn list(v: &[usize]) -> String {
    v.iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// What to change when a design asks too much of the building or of its actuators: the
/// weights (with their values) and the actuator layout (with the story that drifts most
/// uncontrolled, when known).
fn remedy(exp: &Experiment, runs: &[RunSummary]) -> String {
    let reg = &exp.regulated;
    let mut s = format!(
        "raise `regulated.effort_weight` (now {}) or lower `regulated.displacement_weight` (now {}) so that the design asks for less force",
        reg.effort_weight, reg.displacement_weight
    );
    let n = exp.structure.nfloors();
    if exp.actuator_stories.len() < n {
        let worst = exp
            .excitations
            .iter()
            .enumerate()
            .filter_map(|(e, ex)| {
                baseline_index(exp, e)
                    .and_then(|b| runs[b].benchmark.as_ref())
                    .map(|m| (m.peak_drift_story, &ex.name))
            })
            .find(|(story, _)| !exp.actuator_stories.contains(story));
        s.push_str(&format!(
            ", or put actuators where the building drifts (`actuators.stories` = [{}]",
            list(&exp.actuator_stories)
        ));
        if let Some((story, ex)) = worst {
            s.push_str(&format!(
                "; uncontrolled, story {story} drifts most under `{ex}`"
            ));
        }
        s.push(')');
    }
    s
}

/// The warnings of the criteria (after the runs): a controller that raises a peak response
/// above the uncontrolled building's by more than 1 % ([`RAISED`]) under some excitation, an actuator force above
/// `criteria.max_force_over_weight` of the building's weight, and an H-infinity design whose
/// peak drift is larger than that of an LQG design of the same plant family under some
/// excitation. `runs` are those of `exp.runs`, in order, with ratios attached.
pub fn warnings(
    exp: &Experiment,
    runs: &[RunSummary],
    crit: &[ControllerCriteria],
) -> Vec<Warning> {
    let mut out = Vec::new();
    let pct = |x: f64| format!("{:.3} %", 100.0 * x);
    let field = |c: usize| Warning {
        field: Some(format!("controllers[{c}]")),
        line: Some(exp.controllers[c].origin.line).filter(|l| *l > 0),
        message: String::new(),
        hint: None,
    };
    let mut heavy = Vec::new();
    let runs_of = |c: usize| {
        runs.iter()
            .zip(&exp.runs)
            .filter(move |(_, k)| k.controller == c)
            .map(|(r, _)| r)
    };
    for (c, ctrl) in exp.controllers.iter().enumerate() {
        if matches!(ctrl.design, Design::None) {
            continue;
        }
        // Peak responses raised above the uncontrolled building's.
        let mut raised = Vec::new();
        let mut total = 0;
        for r in runs_of(c) {
            let Some(q) = r
                .benchmark
                .as_ref()
                .and_then(|m| m.vs_uncontrolled.as_ref())
            else {
                continue;
            };
            total += 1;
            let mut what = Vec::new();
            for (name, x) in [
                ("peak drift ratio", q.ratios.peak_drift_ratio),
                ("peak acceleration", q.ratios.peak_acceleration),
                ("peak base shear", q.ratios.peak_base_shear),
            ] {
                if let Some(x) = x.filter(|x| *x > RAISED) {
                    what.push(format!("{name} {x:.3} times"));
                }
            }
            if !what.is_empty() {
                raised.push(format!("`{}`: {}", r.excitation, what.join(", ")));
            }
        }
        if !raised.is_empty() {
            let mut w = field(c);
            w.message = format!(
                "controller `{}` raises the building's peak response above the uncontrolled building's under {} of {total} excitations ({})",
                ctrl.name,
                raised.len(),
                raised.join("; ")
            );
            w.hint = Some(format!("do not trust this design: {}", remedy(exp, runs)));
            out.push(w);
        }
        // Actuator force against the building's weight.
        if crit[c].peak_force_over_weight > exp.criteria.max_force_over_weight {
            let worst = runs_of(c)
                .filter_map(|r| r.benchmark.as_ref().map(|m| (r, m)))
                .max_by(|(_, a), (_, b)| {
                    a.peak_force_over_weight
                        .total_cmp(&b.peak_force_over_weight)
                });
            if let Some((r, m)) = worst {
                let story = m.peak_force_story.unwrap_or(0);
                heavy.push(format!(
                    "`{}` {:.4e} N ({}, story {story} under `{}`)",
                    ctrl.name,
                    r.peak_force_n
                        .get(story.wrapping_sub(1))
                        .copied()
                        .unwrap_or(0.0),
                    pct(m.peak_force_over_weight),
                    r.excitation
                ));
            }
        }
    }
    if !heavy.is_empty() {
        out.push(Warning {
            field: None,
            line: None,
            message: format!(
                "{} ask an actuator for more than {} of the building's weight {:.4e} N (`criteria.max_force_over_weight`): {}",
                if heavy.len() == 1 { "a controller" } else { "controllers" },
                pct(exp.criteria.max_force_over_weight),
                weight_n(exp),
                heavy.join("; ")
            )
            .replacen("a controller ask", "a controller asks", 1),
            hint: Some(format!(
                "actuators that strong are rarely built: {}",
                remedy(exp, runs)
            )),
        });
    }
    // H-infinity designs with a larger peak drift than an LQG design of the same plant family
    // (robust or not) under the same excitation.
    for (c, ctrl) in exp.controllers.iter().enumerate() {
        if !matches!(ctrl.design, Design::Hinf(_)) {
            continue;
        }
        for (l, lqg) in exp.controllers.iter().enumerate() {
            if !matches!(lqg.design, Design::Lqg) || lqg.robust != ctrl.robust {
                continue;
            }
            let mut worse = Vec::new();
            for (e, ex) in exp.excitations.iter().enumerate() {
                let (Some(a), Some(b)) = (exp.run_index(c, e), exp.run_index(l, e)) else {
                    continue;
                };
                let (Some(ma), Some(mb)) = (&runs[a].benchmark, &runs[b].benchmark) else {
                    continue;
                };
                if ma.peak_drift_ratio > mb.peak_drift_ratio {
                    worse.push(format!(
                        "`{}`: {} against {} of story height",
                        ex.name,
                        pct(ma.peak_drift_ratio),
                        pct(mb.peak_drift_ratio)
                    ));
                }
            }
            if !worse.is_empty() {
                let mut w = field(c);
                w.message = format!(
                    "the weights leave H-infinity design `{}` with a larger peak drift than LQG design `{}` ({})",
                    ctrl.name,
                    lqg.name,
                    worse.join("; ")
                );
                w.hint = Some(format!(
                    "the H-infinity design bounds the worst case of w -> z, which these weights make a poor guide to the drift: {}",
                    remedy(exp, runs)
                ));
                out.push(w);
            }
        }
    }
    out
}
