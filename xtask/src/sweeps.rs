//! Monte Carlo robustness sweeps (controllers designed on the nominal model, run on perturbed
//! buildings) and the effort-weight / alpha trade-off sweep.

use plumb_structure::StructuralModel;
use plumb_sync::Alpha;

use plumb_assess::perturbed::{on_building, Drive, LoopOutcome};

use crate::config::{Experiment, MonteCarlo, Quantity, Tradeoff};
use crate::design::{self, Designed, Shaping};
use crate::excite::Signals;
use crate::model::Perturbation;
use crate::perturbed::OnSignals;
use crate::run::{self, max_peak, peaks};
use crate::summary::*;
use crate::Error;

/// Monte Carlo results: the summary and, per controller, the largest peak drift of each stable
/// sample (for the histogram).
#[derive(Debug, Clone)]
pub struct MonteCarloResult {
    pub summary: MonteCarloSummary,
    /// (controller index, largest peak drift of each stable sample).
    pub max_peak_drift: Vec<(usize, Vec<f64>)>,
}

/// Scale factors of sample `index` of the study for an `n`-story building.
pub fn perturbation(spec: &MonteCarlo, n: usize, index: usize) -> Perturbation {
    let s = spec.sampler.sample_at(n, index as u64);
    Perturbation {
        damping: s.damping_factor(),
        mass: s.mass_factors,
        stiffness: s.stiffness_factors,
    }
}

pub use plumb_assess::monte_carlo::{max_drift_percent, SampleOutcome};
pub use plumb_assess::{percentile, percentiles};

/// Monte Carlo sample `i`: every Monte Carlo controller on the perturbed building, its loop's
/// stability and the peak drifts of its run under every input (plumb-assess's
/// [`on_building`]; a controller whose design failed, `design_failures`, is not run).
pub fn monte_carlo_sample(
    exp: &Experiment,
    designs: &[Designed],
    design_failures: &[Option<String>],
    signals: &[Signals],
    spec: &MonteCarlo,
    i: usize,
) -> Result<Vec<SampleOutcome>, Error> {
    let n = exp.structure.nfloors();
    let sig = &signals[spec.excitation];
    let p = perturbation(spec, n, i);
    let b = crate::model::perturbed_building(exp, &p)?;
    let model: StructuralModel = crate::model::structural_model(exp, &b)?;
    let mut out = Vec::with_capacity(spec.controllers.len());
    for &c in &spec.controllers {
        if let Some(why) = &design_failures[c] {
            out.push(SampleOutcome::Failed(format!("the design failed: {why}")));
            continue;
        }
        let name = format!("{} sample {i}", exp.controllers[c].name);
        let close = |model: &StructuralModel| {
            Ok(OnSignals {
                exp,
                lp: designs[c].run_loop(exp, model, &exp.controllers[c].device)?,
                sig,
                name: name.clone(),
            })
        };
        out.push(match on_building(&model, close, Drive::AllInputs)? {
            LoopOutcome::Unstable => SampleOutcome::Unstable,
            LoopOutcome::Peaks(p) => SampleOutcome::Peaks(p),
            LoopOutcome::RunFailed(e) => SampleOutcome::Failed(format!("{name}: {e}")),
        });
    }
    Ok(out)
}

/// The Monte Carlo summary of the samples' outcomes (sample order).
pub fn monte_carlo_summary(
    exp: &Experiment,
    spec: &MonteCarlo,
    outcomes: &[Vec<SampleOutcome>],
) -> MonteCarloResult {
    let mut controllers = Vec::new();
    let mut hist = Vec::new();
    for (j, &c) in spec.controllers.iter().enumerate() {
        let mine: Vec<SampleOutcome> = outcomes.iter().map(|o| o[j].clone()).collect();
        let s = plumb_assess::monte_carlo::summarise(&mine, &exp.structure.heights_m);
        controllers.push(MonteCarloController {
            controller: exp.controllers[c].name.clone(),
            samples: spec.samples,
            stable: s.stable,
            fraction_stable: s.stable as f64 / spec.samples as f64,
            failed: s.failed,
            first_failure: s.first_failure,
            max_peak_drift_m: s.max_peak_drift_m,
            peak_drift_m_per_story: s.peak_drift_m_per_story,
            max_peak_drift_percent: s.max_peak_drift_percent,
        });
        hist.push((c, s.max_peak_drifts_m));
    }
    MonteCarloResult {
        summary: MonteCarloSummary {
            samples: spec.samples,
            seed: spec.sampler.seed(),
            mass_spread: spec.mass,
            stiffness_spread: spec.stiffness,
            damping_spread: spec.damping,
            distribution: spec.distribution.as_str().into(),
            per_story: spec.per_story,
            excitation: exp.excitations[spec.excitation].name.clone(),
            controllers,
        },
        max_peak_drift: hist,
    }
}

/// One design of the trade-off sweep.
#[derive(Debug, Clone)]
pub struct Point {
    pub controller: usize,
    pub parameter: &'static str,
    pub value: f64,
    pub shaping: Shaping,
    /// The point (index into the sweep's jobs) whose final gamma bracket starts this point's
    /// gamma iteration: its neighbour in sweep order one step nearer the experiment's own
    /// value; None for the points next to that value, which start from the nominal design's.
    pub previous: Option<usize>,
    /// The experiment's own value of the parameter (the nominal design's), if it has one.
    pub nominal: Option<f64>,
    /// The chain of points linked by `previous` (for scheduling) and the steps from its head.
    pub chain: usize,
    pub step: usize,
}

/// Per value of a swept list, the position of its previous point and its steps from the head
/// of its chain: the list splits at the value nearest to `nominal` (the first one without a
/// nominal) into a chain walking down the list from there and one walking up from the next.
fn chains(values: &[f64], nominal: Option<f64>) -> Vec<(Option<usize>, usize, bool)> {
    let head = nominal.map_or(0, |v0| {
        (0..values.len())
            .min_by(|&i, &j| (values[i] - v0).abs().total_cmp(&(values[j] - v0).abs()))
            .unwrap_or(0)
    });
    (0..values.len())
        .map(|i| match i {
            _ if i < head => (Some(i + 1), head - i, false),
            _ if i == head => (None, 0, false),
            _ if i == head + 1 => (None, 0, true),
            _ => (Some(i - 1), i - head - 1, true),
        })
        .collect()
}

/// The designs of the trade-off sweep, in order: per controller its effort weights, then (if
/// synchronised) its alphas.
pub fn tradeoff_jobs(exp: &Experiment, spec: &Tradeoff) -> Vec<Point> {
    let base = Shaping::of(exp);
    let nominal_alpha = match base.alpha {
        Alpha::Scalar(a) => Some(a),
        _ => None,
    };
    let mut jobs: Vec<Point> = Vec::new();
    let mut push =
        |c: usize, parameter, values: &[f64], nominal, shaping: &dyn Fn(f64) -> Shaping| {
            let first = jobs.len();
            let chain = 2 * first;
            for (&v, (previous, step, up)) in values.iter().zip(chains(values, nominal)) {
                jobs.push(Point {
                    controller: c,
                    parameter,
                    value: v,
                    shaping: shaping(v),
                    previous: previous.map(|i| first + i),
                    nominal,
                    chain: chain + usize::from(up),
                    step,
                });
            }
        };
    for &c in &spec.controllers {
        push(
            c,
            "effort_weight",
            &spec.effort_weights,
            Some(base.effort_weight),
            &|w| Shaping {
                effort_weight: w,
                ..base.clone()
            },
        );
        if exp.controllers[c].sync {
            push(c, "alpha", &spec.alphas, nominal_alpha, &|a| Shaping {
                alpha: Alpha::Scalar(a),
                ..base.clone()
            });
        }
    }
    jobs
}

/// A final gamma bracket `(lo, gamma_opt)` of a design at parameter value `x`.
pub type Known = (f64, (f64, f64));

/// The bracket that starts the gamma iteration at parameter value `x` from the brackets of
/// its previous point `near` and of the point before that, `far`: gamma_opt predicted by the
/// line through the two (ln gamma against ln x for effort weights, against x for alphas; with
/// one point, slope 1 for effort weights, whose gamma_opt grows nearly in proportion, 0 for
/// alphas), at most a factor 10 from `near`'s, and `WIDTH` either side of it; `near`'s own
/// bracket at `near`'s value.
pub fn extrapolated(parameter: &str, far: Option<Known>, near: Known, x: f64) -> (f64, f64) {
    let (xn, (lo, hi)) = near;
    if x == xn {
        return (lo, hi);
    }
    let logs = parameter == "effort_weight";
    if logs && !(x > 0.0 && xn > 0.0) {
        return (lo, hi);
    }
    let phi = |v: f64| if logs { v.ln() } else { v };
    let slope = far
        .filter(|&(xf, _)| (!logs || xf > 0.0) && phi(xf) != phi(xn))
        .map(|(xf, (_, gf))| (hi / gf).ln() / (phi(xn) - phi(xf)))
        .filter(|s| s.is_finite())
        .unwrap_or(if logs { 1.0 } else { 0.0 });
    let g = hi
        * (slope * (phi(x) - phi(xn)))
            .clamp(-10f64.ln(), 10f64.ln())
            .exp();
    (g / (1.0 + WIDTH), g * (1.0 + WIDTH))
}

/// Half-width (relative) of an extrapolated starting bracket: a few times the error of the
/// predictions on the seed plant's sweeps (0.3-3 %), so that its ends usually hold the optimum.
const WIDTH: f64 = 0.03;

/// The design of trade-off point `p`, its gamma iteration started from `bracket`.
pub fn tradeoff_design(
    exp: &Experiment,
    model: &StructuralModel,
    spec: &Tradeoff,
    p: &Point,
    bracket: Option<(f64, f64)>,
) -> Result<Designed, Error> {
    let name = &exp.controllers[p.controller].name;
    // A failure names the sweep's table and the point.
    design::design_from(exp, model, p.controller, &p.shaping, bracket).map_err(|e| match e {
        Error::Design { detail, hint, .. } => Error::Design {
            origin: Box::new(spec.origin.clone()),
            controller: name.clone(),
            detail: format!("{}: {detail}", point_name(exp, p)),
            hint,
        },
        other => other,
    })
}

fn point_name(exp: &Experiment, p: &Point) -> String {
    let name = &exp.controllers[p.controller].name;
    format!("{name} {} = {}", p.parameter, p.value)
}

/// The run of trade-off point `p` with its design `d`.
pub fn tradeoff_point(
    exp: &Experiment,
    model: &StructuralModel,
    signals: &[Signals],
    spec: &Tradeoff,
    p: &Point,
    d: &Designed,
) -> Result<TradeoffPoint, Error> {
    let sig = &signals[spec.excitation];
    let name = &exp.controllers[p.controller].name;
    let run = point_name(exp, p);
    let lp = d.run_loop(exp, model, &exp.controllers[p.controller].device)?;
    let mut h = lp.simulate(sig).map_err(|e| Error::Simulation {
        origin: Box::new(spec.origin.clone()),
        run: run.clone(),
        detail: e.to_string(),
    })?;
    let drift = run::take_quantity(exp, &mut h, Quantity::Drift, &run)?;
    let force = run::take_quantity(exp, &mut h, Quantity::Force, &run)?;
    let peak_drift = peaks(&drift, &run)?;
    Ok(TradeoffPoint {
        controller: name.clone(),
        parameter: p.parameter.to_owned(),
        value: p.value,
        gamma: d.gamma.unwrap_or(0.0),
        max_peak_drift_m: max_peak(&drift, &run)?,
        max_peak_force_n: max_peak(&force, &run)?,
        closed_loop_stable: d.closed_loop_stable,
        max_peak_drift_percent: max_drift_percent(&peak_drift, &exp.structure.heights_m),
    })
}

/// The trade-off summary of its points (job order) and of those that failed.
pub fn tradeoff_summary(
    exp: &Experiment,
    spec: &Tradeoff,
    points: Vec<TradeoffPoint>,
    failed: Vec<TradeoffFailure>,
) -> TradeoffSummary {
    TradeoffSummary {
        excitation: exp.excitations[spec.excitation].name.clone(),
        points,
        failed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrapolated_brackets_follow_the_line_through_the_two_previous_points() {
        let close = |a: (f64, f64), b: (f64, f64)| {
            assert!(
                (a.0 - b.0).abs() < 1e-12 * b.0 && (a.1 - b.1).abs() < 1e-12 * b.1,
                "{a:?} vs {b:?}"
            )
        };
        let w = 1.0 + WIDTH;
        // gamma_opt in proportion to the effort weight, and as its square
        close(
            extrapolated(
                "effort_weight",
                Some((1.0, (0.9, 1.0))),
                (2.0, (1.9, 2.0)),
                8.0,
            ),
            (8.0 / w, 8.0 * w),
        );
        close(
            extrapolated(
                "effort_weight",
                Some((1.0, (0.9, 1.0))),
                (2.0, (3.9, 4.0)),
                1.5,
            ),
            (2.25 / w, 2.25 * w),
        );
        // one point: proportional for effort weights, constant for alphas
        close(
            extrapolated("effort_weight", None, (2.0, (1.9, 2.0)), 6.0),
            (6.0 / w, 6.0 * w),
        );
        close(
            extrapolated("alpha", None, (1.0, (1.6, 1.7)), 0.0),
            (1.7 / w, 1.7 * w),
        );
        // ln gamma linear in alpha; at most a factor 10
        close(
            extrapolated("alpha", Some((0.0, (0.9, 1.0))), (1.0, (1.9, 2.0)), 2.0),
            (4.0 / w, 4.0 * w),
        );
        close(
            extrapolated("alpha", Some((0.0, (0.9, 1.0))), (1.0, (1.9, 2.0)), 9.0),
            (20.0 / w, 20.0 * w),
        );
        // at the previous point's own value, its bracket
        close(
            extrapolated("alpha", Some((0.0, (0.9, 1.0))), (1.0, (1.9, 2.0)), 1.0),
            (1.9, 2.0),
        );
    }
}
