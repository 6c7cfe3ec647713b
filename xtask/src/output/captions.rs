//! The caption under each figure in report.md: what the figure shows and what stands out,
//! computed from summary.json's numbers (so every number of a caption is in summary.json).

use crate::config::{Design, Experiment, Figure, FigureKind, Quantity, Response};
use crate::criteria::ControllerCriteria;
use crate::output::figures::CRITERIA_BARS;
use crate::summary::{
    FragilityRow, FrequencyResponseSummary, IdaSummary, MonteCarloSummary, RunSummary,
    StructureSummary, TradeoffSummary,
};

/// What the captions read: the finished results the figures show (summary.json's numbers,
/// before summary.json is built, so that it is built once with its captions).
#[derive(Debug, Clone, Copy)]
pub struct Shown<'a> {
    /// The figures drawn, in order (summary.json `figures`).
    pub figures: &'a [String],
    pub runs: &'a [RunSummary],
    pub monte_carlo: Option<&'a MonteCarloSummary>,
    pub tradeoff: Option<&'a TradeoffSummary>,
    pub ida: Option<&'a IdaSummary>,
    pub fragility: Option<&'a [FragilityRow]>,
    pub criteria: &'a [ControllerCriteria],
    pub structure: &'a StructureSummary,
    pub frequency_responses: &'a [FrequencyResponseSummary],
}

/// A number with four significant digits: plain for moderate magnitudes, scientific
/// otherwise.
pub fn sig(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

fn unit(q: Quantity) -> &'static str {
    match q {
        Quantity::Acceleration => "m/s^2",
        Quantity::Force => "N",
        _ => "m",
    }
}

/// The reduction of `r` against its uncontrolled run in floor (story) `i` (0-based), for
/// the quantities whose reductions summary.json keeps.
fn reduction(r: &RunSummary, q: Quantity, i: usize) -> Option<f64> {
    let red = r.reduction_percent.as_ref()?;
    let v = match q {
        Quantity::Displacement => &red.displacement,
        Quantity::Drift => &red.drift,
        Quantity::Acceleration => &red.acceleration,
        _ => return None,
    };
    v.get(i).copied().flatten()
}

/// `x m (p % of the story height)` for drifts, `x unit` otherwise.
fn value(r: &RunSummary, q: Quantity, i: usize) -> String {
    let v = r.peaks_of(q)[i];
    if q == Quantity::Drift {
        format!(
            "{} m ({} % of the story height)",
            sig(v),
            sig(r.peak_drift_percent[i])
        )
    } else {
        format!("{} {}", sig(v), unit(q))
    }
}

fn run_label(r: &RunSummary) -> String {
    format!("{} ({})", r.controller, r.excitation)
}

/// The caption of every figure drawn (`s.figures`, in order).
pub fn captions(exp: &Experiment, s: &Shown) -> Vec<String> {
    s.figures
        .iter()
        .filter_map(|file| {
            let f = exp
                .figures
                .iter()
                .find(|f| format!("{}.svg", f.file) == *file)?;
            Some(caption(exp, s, f))
        })
        .collect()
}

fn caption(exp: &Experiment, s: &Shown, f: &Figure) -> String {
    match &f.kind {
        FigureKind::TimeHistory {
            quantity,
            floor,
            runs,
        } => {
            let q = *quantity;
            let i = floor - 1;
            // the runs drawn: those that finished
            let rs: Vec<&RunSummary> = runs
                .iter()
                .map(|&k| &s.runs[k])
                .filter(|r| r.is_ok())
                .collect();
            let peaks: Vec<String> = rs
                .iter()
                .map(|r| format!("{} {}", run_label(r), value(r, q, i)))
                .collect();
            let mut c = format!(
                "The {} of {} {floor} over time; peaks: {}.",
                q.label(),
                q.place(),
                peaks.join(", ")
            );
            if let Some(best) = rs
                .iter()
                .min_by(|a, b| a.peaks_of(q)[i].total_cmp(&b.peaks_of(q)[i]))
            {
                c.push_str(&format!(" {} has the smallest peak", run_label(best)));
                let base = rs.iter().find(|r| {
                    r.excitation == best.excitation
                        && Some(&r.controller)
                            == best.reduction_percent.as_ref().map(|x| &x.baseline)
                });
                match (base, reduction(best, q, i)) {
                    (Some(b), Some(red)) if b.controller != best.controller => {
                        c.push_str(&format!(
                            ", {} % below the uncontrolled {}.",
                            sig(red),
                            value(b, q, i)
                        ))
                    }
                    _ => c.push('.'),
                }
            }
            c
        }
        FigureKind::StoryPeaks { quantity, runs } => {
            let q = *quantity;
            // the runs drawn: those that finished
            let rs: Vec<&RunSummary> = runs
                .iter()
                .map(|&k| &s.runs[k])
                .filter(|r| r.is_ok())
                .collect();
            let largest = |r: &RunSummary| {
                r.peaks_of(q)
                    .iter()
                    .enumerate()
                    .fold((0, 0.0), |a, (i, &v)| if v > a.1 { (i, v) } else { a })
            };
            let parts: Vec<String> = rs
                .iter()
                .map(|r| {
                    let (i, _) = largest(r);
                    format!(
                        "{} {} in {} {}",
                        run_label(r),
                        value(r, q, i),
                        q.place(),
                        i + 1
                    )
                })
                .collect();
            let mut c = format!(
                "The peak {} of every {}; the largest of each run: {}.",
                q.label(),
                q.place(),
                parts.join(", ")
            );
            if let Some(best) = rs
                .iter()
                .min_by(|a, b| largest(a).1.total_cmp(&largest(b).1))
            {
                c.push_str(&format!(
                    " {} has the smallest largest peak.",
                    run_label(best)
                ));
            }
            c
        }
        FigureKind::Histogram { controllers } => {
            let Some(mc) = &s.monte_carlo else {
                return String::new();
            };
            let chosen = mc.controllers.iter().filter(|m| {
                controllers.is_empty()
                    || controllers
                        .iter()
                        .any(|&c| exp.controllers[c].name == m.controller)
            });
            let mut parts = Vec::new();
            let mut best: Option<(&str, f64)> = None;
            for m in chosen {
                match (&m.max_peak_drift_m, &m.max_peak_drift_percent) {
                    (Some(p), Some(pc)) => {
                        parts.push(format!(
                            "{} {}/{} stable, p95 {} m ({} % of the story height)",
                            m.controller,
                            m.stable,
                            m.samples,
                            sig(p.p95),
                            sig(pc.p95)
                        ));
                        if best.is_none_or(|b| p.p95 < b.1) {
                            best = Some((&m.controller, p.p95));
                        }
                    }
                    _ => parts.push(format!("{} 0/{} stable", m.controller, m.samples)),
                }
            }
            let mut c = format!(
                "The largest peak story drift of each stable sample of {} perturbed buildings under `{}`: {}.",
                mc.samples,
                mc.excitation,
                parts.join("; ")
            );
            if let Some((b, _)) = best {
                c.push_str(&format!(" {b} has the smallest 95th percentile."));
            }
            c
        }
        FigureKind::Pareto => {
            let Some(t) = &s.tradeoff else {
                return String::new();
            };
            let best = t
                .points
                .iter()
                .filter(|p| p.closed_loop_stable)
                .min_by(|a, b| a.max_peak_drift_m.total_cmp(&b.max_peak_drift_m));
            let mut c = format!(
                "Each point is a controller re-designed with another effort weight or alpha ({} designs under `{}`): its largest peak drift against its largest actuator force.",
                t.points.len(),
                t.excitation
            );
            if let Some(p) = best {
                c.push_str(&format!(
                    " The smallest drift is {}'s at {} = {}: {} m ({} % of the story height) with {} N.",
                    p.controller,
                    p.parameter,
                    p.value,
                    sig(p.max_peak_drift_m),
                    sig(p.max_peak_drift_percent),
                    sig(p.max_peak_force_n)
                ));
            }
            c
        }
        FigureKind::Hysteresis {
            story,
            runs,
            restoring,
        } => {
            let j = story - 1;
            let parts: Vec<String> = runs
                .iter()
                .filter(|&&k| s.runs[k].is_ok())
                .map(|&k| {
                    let r = &s.runs[k];
                    let mut p = format!(
                        "{} peak drift {} m ({} % of the story height), peak actuator force {} N",
                        run_label(r),
                        sig(r.peak_drift_m[j]),
                        sig(r.peak_drift_percent[j]),
                        sig(r.peak_force_n[j])
                    );
                    if let Some(e) = r.hysteretic_energy_j.as_ref().and_then(|e| e.get(j)) {
                        p.push_str(&format!(", hysteretic energy {} J", sig(*e)));
                    }
                    p
                })
                .collect();
            format!(
                "The {} of story {story} against its drift: {}.",
                if *restoring {
                    "restoring force"
                } else {
                    "device force"
                },
                parts.join("; ")
            )
        }
        FigureKind::MrDamper {
            controller,
            against,
        } => format!(
            "The MR damper of `{}` under the test conditions of Spencer et al. (1997): force against {}, one loop per voltage.",
            exp.controllers[*controller].name,
            match against {
                crate::config::LoopAxis::Displacement => "displacement",
                crate::config::LoopAxis::Velocity => "velocity",
            }
        ),
        FigureKind::Ida { controllers } => ida_caption(exp, s, controllers),
        FigureKind::Fragility {
            controllers,
            limit_drift_ratio,
        } => fragility_caption(exp, s, controllers, *limit_drift_ratio),
        FigureKind::FrequencyResponse { response, .. } => {
            let Some(fr) = s
                .frequency_responses
                .iter()
                .find(|x| x.file == format!("{}.svg", f.file))
            else {
                return String::new();
            };
            let parts: Vec<String> = fr
                .curves
                .iter()
                .map(|c| match (c.hinf_norm, c.peak_frequency_rad_s) {
                    (Some(n), Some(0.0)) => {
                        format!("{} {} at w = 0 (static)", c.controller, sig(n))
                    }
                    (Some(n), Some(w)) => {
                        format!("{} {} at {} rad/s", c.controller, sig(n), sig(w))
                    }
                    (Some(n), None) => format!("{} {} (at high frequency)", c.controller, sig(n)),
                    _ => format!("{} unstable", c.controller),
                })
                .collect();
            let best = fr
                .curves
                .iter()
                .filter(|c| c.hinf_norm.is_some())
                .min_by(|a, b| {
                    a.hinf_norm
                        .unwrap_or(0.0)
                        .total_cmp(&b.hinf_norm.unwrap_or(0.0))
                });
            let w1 = s
                .structure
                .natural_frequencies_rad_s
                .first()
                .copied()
                .unwrap_or(0.0);
            let mut c = match response {
                Response::Design => format!(
                    "The largest singular value of each design plant closed with its controller (w -> z), its H-infinity norm dashed: {}.",
                    parts.join(", ")
                ),
                Response::Ground(q) => format!(
                    "The largest singular value from the ground acceleration to the {} ({}), natural frequencies marked from w1 = {} rad/s; peaks: {}.",
                    q.label(),
                    fr.unit,
                    sig(w1),
                    parts.join(", ")
                ),
            };
            if let Some(b) = best {
                c.push_str(&format!(" {} has the lowest peak.", b.controller));
            }
            c
        }
        FigureKind::Criteria { controllers } => {
            let crit: Vec<&ControllerCriteria> =
                controllers.iter().map(|&c| &s.criteria[c]).collect();
            let mut c = "The evaluation criteria of each controller: its response over the uncontrolled building's under the same excitation, the largest over the excitations (the black line at 1: no better than uncontrolled).".to_owned();
            if let Some(b) = crit
                .iter()
                .filter(|x| x.ratios.peak_drift_ratio.is_some())
                .min_by(|a, b| {
                    a.ratios
                        .peak_drift_ratio
                        .unwrap_or(0.0)
                        .total_cmp(&b.ratios.peak_drift_ratio.unwrap_or(0.0))
                })
            {
                c.push_str(&format!(
                    " {} has the smallest peak drift ratio, {}.",
                    b.controller,
                    sig(b.ratios.peak_drift_ratio.unwrap_or(0.0))
                ));
            }
            let above: Vec<String> = crit
                .iter()
                .filter(|x| {
                    let i = exp.controllers.iter().position(|c| c.name == x.controller);
                    i.is_some_and(|i| !matches!(exp.controllers[i].design, Design::None))
                })
                .filter_map(|x| {
                    let worse: Vec<String> = CRITERIA_BARS
                        .iter()
                        .filter_map(|(name, get)| {
                            get(x)
                                .filter(|v| *v > 1.0)
                                .map(|v| format!("{name} {}", sig(v)))
                        })
                        .collect();
                    (!worse.is_empty()).then(|| format!("{} ({})", x.controller, worse.join(", ")))
                })
                .collect();
            if above.is_empty() {
                c.push_str(" No controller is above 1.");
            } else {
                c.push_str(&format!(" Above 1: {}.", above.join("; ")));
            }
            c
        }
    }
}

/// The names of the IDA controllers a figure draws (its own list, or all of the IDA's).
fn ida_names<'a>(exp: &'a Experiment, given: &[usize]) -> Vec<&'a str> {
    let all = exp.ida.as_ref().map_or(&[][..], |i| &i.controllers[..]);
    let which = if given.is_empty() { all } else { given };
    which
        .iter()
        .map(|&c| exp.controllers[c].name.as_str())
        .collect()
}

fn ida_caption(exp: &Experiment, s: &Shown, controllers: &[usize]) -> String {
    let Some(ida) = &s.ida else {
        return String::new();
    };
    let names = ida_names(exp, controllers);
    let (Some(&top), Some(last)) = (ida.intensities.last(), ida.intensities.len().checked_sub(1))
    else {
        return String::new();
    };
    let at_top: Vec<(&str, f64, f64, f64)> = ida
        .fractiles
        .iter()
        .filter(|f| names.contains(&f.controller.as_str()))
        .filter_map(|f| {
            // a fractile reached by collapsed motions has no value: left out
            Some((
                f.controller.as_str(),
                (*f.p16.get(last)?)?,
                (*f.p50.get(last)?)?,
                (*f.p84.get(last)?)?,
            ))
        })
        .collect();
    let parts: Vec<String> = at_top
        .iter()
        .map(|(n, p16, p50, p84)| {
            format!(
                "{n} {} % (16-84 %: {} to {} %)",
                sig(100.0 * p50),
                sig(100.0 * p16),
                sig(100.0 * p84)
            )
        })
        .collect();
    let mut c = format!(
        "Peak story drift ratio of the nominal building against the intensity, {} motions; at the largest intensity, {} {}, the median drift ratio: {}.",
        ida.motions.len(),
        sig(top),
        ida.intensity_unit,
        parts.join(", ")
    );
    if at_top.len() > 1 {
        if let Some(b) = at_top.iter().min_by(|a, b| a.2.total_cmp(&b.2)) {
            c.push_str(&format!(" {} has the smallest median there.", b.0));
        }
    }
    c
}

fn fragility_caption(exp: &Experiment, s: &Shown, controllers: &[usize], limit: f64) -> String {
    let Some(rows) = &s.fragility else {
        return String::new();
    };
    let names = ida_names(exp, controllers);
    let unit = s.ida.as_ref().map_or("g", |i| i.intensity_unit.as_str());
    let mine: Vec<_> = rows
        .iter()
        .filter(|r| r.limit_drift_ratio == limit && names.contains(&r.controller.as_str()))
        .collect();
    let parts: Vec<String> = mine
        .iter()
        .map(|r| match (r.median, r.beta) {
            (Some(m), Some(b)) => {
                format!("{} median {} {unit}, beta {}", r.controller, sig(m), sig(b))
            }
            _ => format!("{} no fit", r.controller),
        })
        .collect();
    let mut c = format!(
        "Probability that the peak story drift ratio exceeds {} % against the intensity (fitted lognormal curves, the observed fractions as points): {}.",
        sig(100.0 * limit),
        parts.join("; ")
    );
    if let Some(b) = mine
        .iter()
        .filter_map(|r| r.median.map(|m| (r.controller.as_str(), m)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
    {
        c.push_str(&format!(
            " {} needs the strongest shaking to exceed it (largest median).",
            b.0
        ));
    }
    c
}

#[cfg(test)]
mod tests {
    use super::sig;

    #[test]
    fn four_significant_digits() {
        assert_eq!(sig(0.036889), "0.03689");
        assert_eq!(sig(1.6219), "1.622");
        assert_eq!(sig(2.4552e6), "2.455e6");
        assert_eq!(sig(4.5e-4), "4.500e-4");
        assert_eq!(sig(-12.5), "-12.50");
    }
}
