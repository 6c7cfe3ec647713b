//! The evaluation criteria of the ASCE structural-control benchmark problems (Spencer, Dyke &
//! Deoskar, "Benchmark problems in structural control: Part I - Active Mass Driver system",
//! Earthquake Eng. Struct. Dyn. 27 (1998) 1127-1139; Ohtori, Christenson, Spencer & Dyke,
//! "Benchmark control problems for seismically excited nonlinear buildings", J. Eng. Mech.
//! 130(4) (2004) 366-385, criteria J1-J3, J7-J9, J11-J17), adapted to a linear shear building.
//!
//! Per run (`runs[].benchmark`), with d_j the drift of story j (height h_j), a_i the absolute
//! acceleration of floor i (mass m_i), V = sum_i m_i a_i the base shear, f_l the force of
//! actuator l and v_l the relative velocity across it (the difference of the floor
//! velocities of its story), and ||x|| = sqrt(mean of x(t)^2) over the record:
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

use serde::{Deserialize, Serialize};

use crate::config::{Design, Experiment, Quantity, Warning};
use crate::design::Designed;
use crate::run::RunHistory;
use crate::summary::{Reductions, RunSummary};
use crate::Error;

/// Standard gravity (m/s^2), for the building's weight.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// A peak response counts as raised above the uncontrolled one when their ratio exceeds this
/// (1 %: a controller that barely acts moves the peaks by far less).
pub const RAISED: f64 = 1.01;

/// The benchmark measures of one run, before normalisation (summary.json `runs[].benchmark`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunMeasures {
    /// max over stories of the peak drift / story height.
    pub peak_drift_ratio: f64,
    /// The story of `peak_drift_ratio`.
    pub peak_drift_story: usize,
    /// max over floors of the peak absolute acceleration.
    pub peak_acceleration_mps2: f64,
    /// The floor of `peak_acceleration_mps2`.
    pub peak_acceleration_floor: usize,
    #[serde(rename = "peak_base_shear_N")]
    pub peak_base_shear_n: f64,
    /// max over stories of the RMS drift / story height.
    pub rms_drift_ratio: f64,
    /// max over floors of the RMS absolute acceleration.
    pub rms_acceleration_mps2: f64,
    #[serde(rename = "rms_base_shear_N")]
    pub rms_base_shear_n: f64,
    /// Largest actuator force over the building's weight (0 uncontrolled).
    pub peak_force_over_weight: f64,
    /// The story of that force (null uncontrolled).
    pub peak_force_story: Option<usize>,
    /// Largest drift across an actuator (0 uncontrolled).
    pub peak_stroke_m: f64,
    #[serde(rename = "peak_power_W")]
    pub peak_power_w: f64,
    #[serde(rename = "rms_power_W")]
    pub rms_power_w: f64,
    /// The ratios to the uncontrolled run under the same excitation; null when the
    /// excitation has no uncontrolled run.
    pub vs_uncontrolled: Option<Ratios>,
}

/// The six ratio criteria, each a controlled response over the uncontrolled one: J1-J3 of
/// the peaks (drift ratio, absolute acceleration, base shear), J7-J9 of the RMS values (null
/// where there is nothing to compare with).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RatioCriteria {
    pub peak_drift_ratio: Option<f64>,
    pub peak_acceleration: Option<f64>,
    pub peak_base_shear: Option<f64>,
    pub normed_drift_ratio: Option<f64>,
    pub normed_acceleration: Option<f64>,
    pub normed_base_shear: Option<f64>,
}

impl RatioCriteria {
    /// Each ratio the larger of the two (a null one gives way to the other).
    pub fn max(self, o: &Self) -> Self {
        Self {
            peak_drift_ratio: max_opt(self.peak_drift_ratio, o.peak_drift_ratio),
            peak_acceleration: max_opt(self.peak_acceleration, o.peak_acceleration),
            peak_base_shear: max_opt(self.peak_base_shear, o.peak_base_shear),
            normed_drift_ratio: max_opt(self.normed_drift_ratio, o.normed_drift_ratio),
            normed_acceleration: max_opt(self.normed_acceleration, o.normed_acceleration),
            normed_base_shear: max_opt(self.normed_base_shear, o.normed_base_shear),
        }
    }
}

/// A run's measures over the uncontrolled run's under the same excitation (null where the
/// uncontrolled value is 0).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Ratios {
    /// The uncontrolled controller compared with.
    pub baseline: String,
    #[serde(flatten)]
    pub ratios: RatioCriteria,
}

/// The evaluation criteria of one controller (summary.json `criteria`): the ratios the
/// largest over its excitations (null when none of them has an uncontrolled run), force,
/// stroke and power the largest over its excitations, and the counts.
#[derive(Debug, Clone, Serialize)]
pub struct ControllerCriteria {
    pub controller: String,
    #[serde(flatten)]
    pub ratios: RatioCriteria,
    pub peak_force_over_weight: f64,
    pub peak_stroke_m: f64,
    #[serde(rename = "peak_power_W")]
    pub peak_power_w: f64,
    #[serde(rename = "normed_power_W")]
    pub normed_power_w: f64,
    pub devices: usize,
    pub sensors: usize,
    pub controller_order: usize,
}

/// J15-J17 of a controller: its actuators, the measurements it reads and its states (all 0
/// for the uncontrolled building).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Counts {
    pub devices: usize,
    pub sensors: usize,
    pub controller_order: usize,
}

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

fn metric(run: &str) -> impl Fn(plumb_structure::StructureError) -> Error + '_ {
    move |e| Error::NonFinite {
        what: format!("run `{run}` benchmark measures"),
        detail: e.to_string(),
    }
}

/// The largest value and its (1-based) position.
fn argmax(v: &[f64]) -> (f64, usize) {
    v.iter().enumerate().fold(
        (0.0, 1),
        |(m, at), (i, &x)| if x > m { (x, i + 1) } else { (m, at) },
    )
}

/// The base shear history V(t) = sum_i m_i a_i(t) (N), from the floor masses and absolute
/// accelerations.
pub fn base_shear(masses_kg: &[f64], abs_acc: &[Vec<f64>]) -> Vec<f64> {
    let len = abs_acc.first().map_or(0, Vec::len);
    let mut v = vec![0.0; len];
    for (m, a) in masses_kg.iter().zip(abs_acc) {
        v.iter_mut().zip(a).for_each(|(s, x)| *s += m * x);
    }
    v
}

/// The power history P(t) = sum_l |f_l(t) v_l(t)| (W) of actuators in `stories` (1-based),
/// with `force_n` per story (N) and `velocity` per floor relative to the ground (m/s).
pub fn power(stories: &[usize], force_n: &[Vec<f64>], velocity: &[Vec<f64>]) -> Vec<f64> {
    let len = velocity.first().map_or(0, Vec::len);
    let mut p = vec![0.0; len];
    for &s in stories {
        let (f, v) = (&force_n[s - 1], &velocity[s - 1]);
        for k in 0..len {
            let below = if s > 1 { velocity[s - 2][k] } else { 0.0 };
            p[k] += (f[k] * (v[k] - below)).abs();
        }
    }
    p
}

/// The benchmark measures of a run of controller `controller` (ratios not yet attached).
pub fn measures(
    exp: &Experiment,
    controller: usize,
    h: &RunHistory,
    run: &str,
) -> Result<RunMeasures, Error> {
    use plumb_structure::metrics::{peaks, rms};
    let heights = &exp.structure.heights_m;
    let drift = &h.get(Quantity::Drift).values;
    let acc = &h.get(Quantity::Acceleration).values;
    let force = &h.get(Quantity::Force).values;
    let per_height =
        |v: Vec<f64>| -> Vec<f64> { v.iter().zip(heights).map(|(d, h)| d / h).collect() };
    let peak_drift = per_height(peaks(drift, "drift").map_err(metric(run))?);
    let rms_drift = per_height(rms(drift, "drift").map_err(metric(run))?);
    let (peak_drift_ratio, peak_drift_story) = argmax(&peak_drift);
    let (peak_acc, peak_acc_floor) = argmax(&peaks(acc, "acceleration").map_err(metric(run))?);
    let (rms_acc, _) = argmax(&rms(acc, "acceleration").map_err(metric(run))?);
    let shear = [base_shear(&exp.structure.masses_kg, acc)];
    let (peak_shear, _) = argmax(&peaks(&shear, "base shear").map_err(metric(run))?);
    let (rms_shear, _) = argmax(&rms(&shear, "base shear").map_err(metric(run))?);
    let controlled = !matches!(exp.controllers[controller].design, Design::None);
    let (mut over_weight, mut force_story, mut stroke, mut peak_p, mut rms_p) =
        (0.0, None, 0.0, 0.0, 0.0);
    if controlled && !exp.actuator_stories.is_empty() {
        let stories = &exp.actuator_stories;
        let peak_force = peaks(force, "force").map_err(metric(run))?;
        let (f, s) = stories
            .iter()
            .map(|&s| (peak_force[s - 1], s))
            .fold((0.0, stories[0]), |a, b| if b.0 > a.0 { b } else { a });
        over_weight = f / weight_n(exp);
        force_story = Some(s);
        let story_drift: Vec<Vec<f64>> = stories.iter().map(|&s| drift[s - 1].clone()).collect();
        stroke = argmax(&peaks(&story_drift, "stroke").map_err(metric(run))?).0;
        let p = [power(stories, force, &h.velocity)];
        peak_p = argmax(&peaks(&p, "power").map_err(metric(run))?).0;
        rms_p = argmax(&rms(&p, "power").map_err(metric(run))?).0;
    }
    Ok(RunMeasures {
        peak_drift_ratio,
        peak_drift_story,
        peak_acceleration_mps2: peak_acc,
        peak_acceleration_floor: peak_acc_floor,
        peak_base_shear_n: peak_shear,
        rms_drift_ratio: argmax(&rms_drift).0,
        rms_acceleration_mps2: rms_acc,
        rms_base_shear_n: rms_shear,
        peak_force_over_weight: over_weight,
        peak_force_story: force_story,
        peak_stroke_m: stroke,
        peak_power_w: peak_p,
        rms_power_w: rms_p,
        vs_uncontrolled: None,
    })
}

fn ratio(x: f64, base: f64) -> Option<f64> {
    (base > 0.0).then(|| x / base)
}

/// The ratios of `m` to the uncontrolled run's measures `base`.
pub fn ratios(m: &RunMeasures, base: &RunMeasures, baseline: &str) -> Ratios {
    Ratios {
        baseline: baseline.to_owned(),
        ratios: RatioCriteria {
            peak_drift_ratio: ratio(m.peak_drift_ratio, base.peak_drift_ratio),
            peak_acceleration: ratio(m.peak_acceleration_mps2, base.peak_acceleration_mps2),
            peak_base_shear: ratio(m.peak_base_shear_n, base.peak_base_shear_n),
            normed_drift_ratio: ratio(m.rms_drift_ratio, base.rms_drift_ratio),
            normed_acceleration: ratio(m.rms_acceleration_mps2, base.rms_acceleration_mps2),
            normed_base_shear: ratio(m.rms_base_shear_n, base.rms_base_shear_n),
        },
    }
}

/// The index (in `runs`, the runs of `exp.runs` in order) of the uncontrolled run under
/// excitation `e`: the first controller of kind `none` run under it.
pub fn baseline_index(exp: &Experiment, e: usize) -> Option<usize> {
    exp.runs.iter().position(|k| {
        k.excitation == e && matches!(exp.controllers[k.controller].design, Design::None)
    })
}

/// Per floor (story), 100 (1 - x / base), null where base is 0.
fn reductions(x: &[f64], base: &[f64]) -> Vec<Option<f64>> {
    x.iter()
        .zip(base)
        .map(|(x, b)| (*b > 0.0).then(|| 100.0 * (1.0 - x / b)))
        .collect()
}

/// Attaches to every run its comparison with the uncontrolled run under the same excitation:
/// the benchmark ratios and the per-floor reductions of the peaks.
pub fn attach_baselines(exp: &Experiment, runs: &mut [RunSummary]) {
    for (i, k) in exp.runs.iter().enumerate() {
        let Some(b) = baseline_index(exp, k.excitation) else {
            continue;
        };
        let base = &runs[b];
        // a run that did not finish has no results, and none to compare with
        let (Some(mine), Some(theirs)) = (&runs[i].benchmark, &base.benchmark) else {
            continue;
        };
        let q = ratios(mine, theirs, &base.controller);
        let red = Reductions {
            baseline: base.controller.clone(),
            displacement: reductions(&runs[i].peak_displacement_m, &base.peak_displacement_m),
            drift: reductions(&runs[i].peak_drift_m, &base.peak_drift_m),
            acceleration: reductions(
                &runs[i].peak_abs_acceleration_mps2,
                &base.peak_abs_acceleration_mps2,
            ),
        };
        if let Some(m) = runs[i].benchmark.as_mut() {
            m.vs_uncontrolled = Some(q);
        }
        runs[i].reduction_percent = Some(red);
    }
}

fn max_opt(acc: Option<f64>, x: Option<f64>) -> Option<f64> {
    match (acc, x) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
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
                .filter(|(_, k)| k.controller == c);
            let mut out = ControllerCriteria {
                controller: ctrl.name.clone(),
                ratios: RatioCriteria::default(),
                peak_force_over_weight: 0.0,
                peak_stroke_m: 0.0,
                peak_power_w: 0.0,
                normed_power_w: 0.0,
                devices: counts[c].devices,
                sensors: counts[c].sensors,
                controller_order: counts[c].controller_order,
            };
            for (r, _) in mine {
                let Some(m) = &r.benchmark else { continue };
                if let Some(q) = &m.vs_uncontrolled {
                    out.ratios = out.ratios.max(&q.ratios);
                }
                out.peak_force_over_weight =
                    out.peak_force_over_weight.max(m.peak_force_over_weight);
                out.peak_stroke_m = out.peak_stroke_m.max(m.peak_stroke_m);
                out.peak_power_w = out.peak_power_w.max(m.peak_power_w);
                out.normed_power_w = out.normed_power_w.max(m.rms_power_w);
            }
            out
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
