//! Monte Carlo robustness sweeps (controllers designed on the nominal model, run on perturbed
//! buildings) and the effort-weight / alpha trade-off sweep.

use rayon::prelude::*;

use plumb_excitation::uncertainty::{
    Distribution as LibDistribution, ParameterSampler, ParameterSpec,
    Perturbation as LibPerturbation, Scope,
};
use plumb_structure::{ShearBuilding, StructuralModel};

use crate::config::{AlphaSpec, Distribution, Experiment, MonteCarloSpec, TradeoffSpec};
use crate::design::{self, Designed, Shaping};
use crate::excite::Signals;
use crate::model::Perturbation;
use crate::runner::{peaks, simulate, split_histories};
use crate::summary::*;
use crate::{closed, progress, Error};

/// Monte Carlo results: the summary and, per controller, the largest peak drift of each stable
/// sample (for the histogram).
#[derive(Debug, Clone)]
pub struct MonteCarloResult {
    pub summary: MonteCarloSummary,
    pub max_peak_drift: Vec<(String, Vec<f64>)>,
}

/// The seeded sampler of the Monte Carlo factors (plumb-excitation's
/// `uncertainty::ParameterSampler`: sample i depends only on (seed, i), so results do not
/// depend on the thread schedule). Uniform: factors on [1 - s, 1 + s]; normal: standard
/// deviation s / 2, truncated below at 1 - s (the library truncates from below only). Mass
/// and stiffness factors are per story when `per_story`, else global; the damping factor is
/// always one number for the whole building.
pub fn sampler(spec: &MonteCarloSpec) -> Result<ParameterSampler, Error> {
    let dist = |s: f64| -> LibDistribution {
        if s == 0.0 {
            return LibDistribution::Fixed;
        }
        match spec.distribution {
            Distribution::Uniform => LibDistribution::uniform(s),
            Distribution::Normal => LibDistribution::Normal {
                rel_std: 0.5 * s,
                min_factor: 1.0 - s,
            },
        }
    };
    let scope = if spec.per_story {
        Scope::PerStory
    } else {
        Scope::Global
    };
    let ps = ParameterSpec {
        mass: LibPerturbation::new(dist(spec.mass), scope),
        stiffness: LibPerturbation::new(dist(spec.stiffness), scope),
        damping: LibPerturbation::new(dist(spec.damping), Scope::Global),
    };
    ParameterSampler::new(ps, spec.seed).map_err(|e| Error::NotAvailable {
        what: format!("monte carlo sampler: {e}"),
    })
}

/// Scale factors of sample `index` of `sampler` for an `n`-story building.
pub fn perturbation(sampler: &ParameterSampler, n: usize, index: usize) -> Perturbation {
    let s = sampler.sample_at(n, index as u64);
    Perturbation {
        damping: s.damping_factor(),
        mass: s.mass_factors,
        stiffness: s.stiffness_factors,
    }
}

/// Linear-interpolation percentile of sorted data.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let pos = p / 100.0 * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

fn percentiles(mut v: Vec<f64>) -> Option<Percentiles> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(Percentiles {
        p5: percentile(&v, 5.0),
        p50: percentile(&v, 50.0),
        p95: percentile(&v, 95.0),
        max: *v.last().unwrap_or(&0.0),
    })
}

/// Outcome of one sample for one controller: None if the closed loop is unstable, else the
/// peak drift per story.
type SampleOutcome = Option<Vec<f64>>;

pub fn monte_carlo(
    exp: &Experiment,
    nominal: &ShearBuilding,
    designs: &[Designed],
    signals: &[Signals],
    spec: &MonteCarloSpec,
    show: bool,
) -> Result<MonteCarloResult, Error> {
    let n = exp.structure.nfloors();
    let sig = signals
        .iter()
        .find(|s| s.name == spec.excitation)
        .ok_or_else(|| Error::NotAvailable {
            what: format!("excitation `{}`", spec.excitation),
        })?;
    let chosen: Vec<&Designed> = spec
        .controllers
        .iter()
        .filter_map(|c| designs.iter().find(|d| &d.spec.name == c))
        .collect();
    let bf = crate::model::bf_column(exp);
    let sampler = sampler(spec)?;
    let pb = progress::bar(show, spec.samples as u64, "monte carlo");
    let outcomes: Vec<Vec<SampleOutcome>> = (0..spec.samples)
        .into_par_iter()
        .map(|i| -> Result<Vec<SampleOutcome>, Error> {
            let p = perturbation(&sampler, n, i);
            let b = crate::model::perturbed_building(exp, nominal, &p)?;
            let model: StructuralModel = crate::model::structural_model(exp, &b)?;
            let mut out = Vec::with_capacity(chosen.len());
            for d in &chosen {
                let cl = closed::physical_loop(&model, &bf, d.feedback()).map_err(|detail| {
                    Error::Simulation {
                        run: format!("{} sample {i}", d.spec.name),
                        detail,
                    }
                })?;
                if !closed::is_stable(&cl)? {
                    out.push(None);
                    continue;
                }
                let (_, h) = simulate(exp, &model, d, sig)?;
                let (_, _, drift, _) = split_histories(exp, h);
                out.push(Some(peaks(&drift, &format!("{} sample {i}", d.spec.name))?));
            }
            pb.inc(1);
            Ok(out)
        })
        .collect::<Result<_, _>>()?;
    pb.finish_and_clear();
    let mut controllers = Vec::new();
    let mut hist = Vec::new();
    for (j, d) in chosen.iter().enumerate() {
        let stable: Vec<&Vec<f64>> = outcomes.iter().filter_map(|o| o[j].as_ref()).collect();
        let maxes: Vec<f64> = stable
            .iter()
            .map(|v| v.iter().copied().fold(0.0, f64::max))
            .collect();
        let per_story = (0..n)
            .filter_map(|s| percentiles(stable.iter().map(|v| v[s]).collect()))
            .collect();
        controllers.push(MonteCarloController {
            controller: d.spec.name.clone(),
            samples: spec.samples,
            stable: stable.len(),
            fraction_stable: stable.len() as f64 / spec.samples as f64,
            max_peak_drift_m: percentiles(maxes.clone()),
            peak_drift_m_per_story: per_story,
        });
        hist.push((d.spec.name.clone(), maxes));
    }
    Ok(MonteCarloResult {
        summary: MonteCarloSummary {
            samples: spec.samples,
            seed: spec.seed,
            mass_spread: spec.mass,
            stiffness_spread: spec.stiffness,
            damping_spread: spec.damping,
            distribution: match spec.distribution {
                Distribution::Uniform => "uniform".into(),
                Distribution::Normal => "normal".into(),
            },
            per_story: spec.per_story,
            excitation: spec.excitation.clone(),
            controllers,
        },
        max_peak_drift: hist,
    })
}

pub fn tradeoff(
    exp: &Experiment,
    model: &StructuralModel,
    signals: &[Signals],
    spec: &TradeoffSpec,
    show: bool,
) -> Result<TradeoffSummary, Error> {
    let sig = signals
        .iter()
        .find(|s| s.name == spec.excitation)
        .ok_or_else(|| Error::NotAvailable {
            what: format!("excitation `{}`", spec.excitation),
        })?;
    let base = Shaping::of(exp);
    let mut jobs: Vec<(String, &'static str, f64, Shaping)> = Vec::new();
    for c in &spec.controllers {
        let Some(cs) = exp.controller(c) else {
            continue;
        };
        for &w in &spec.effort_weights {
            jobs.push((
                c.clone(),
                "effort_weight",
                w,
                Shaping {
                    effort_weight: w,
                    ..base.clone()
                },
            ));
        }
        if cs.sync {
            for &a in &spec.alphas {
                jobs.push((
                    c.clone(),
                    "alpha",
                    a,
                    Shaping {
                        alpha: AlphaSpec::Scalar(a),
                        ..base.clone()
                    },
                ));
            }
        }
    }
    let pb = progress::bar(show, jobs.len() as u64, "trade-off");
    let points: Vec<TradeoffPoint> = jobs
        .par_iter()
        .map(
            |(c, param, value, shaping)| -> Result<TradeoffPoint, Error> {
                let cs = exp.controller(c).ok_or_else(|| Error::NotAvailable {
                    what: format!("controller `{c}`"),
                })?;
                let d = design::design(exp, model, cs, shaping)?;
                let (_, h) = simulate(exp, model, &d, sig)?;
                let (_, _, drift, force) = split_histories(exp, h);
                let run = format!("{c} {param} = {value}");
                let pk = |v: &[Vec<f64>]| -> Result<f64, Error> {
                    Ok(peaks(v, &run)?.into_iter().fold(0.0_f64, f64::max))
                };
                pb.inc(1);
                Ok(TradeoffPoint {
                    controller: c.clone(),
                    parameter: (*param).to_owned(),
                    value: *value,
                    gamma: d.gamma.unwrap_or(0.0),
                    max_peak_drift_m: pk(&drift)?,
                    max_peak_force_n: pk(&force)?,
                    closed_loop_stable: d.closed_loop_stable,
                })
            },
        )
        .collect::<Result<_, _>>()?;
    pb.finish_and_clear();
    Ok(TradeoffSummary {
        excitation: spec.excitation.clone(),
        points,
    })
}
