//! An experiment's work as a list of independent units, in a fixed order: the runs (controller
//! x excitation), the Monte Carlo samples, the trade-off points, the IDA units (building x
//! motion, and intensity for nonlinear loops). A unit's result depends only on the experiment
//! and the unit (its seed is fixed by the experiment: Monte Carlo sample i by the sampler's
//! seed and i, stochastic motion m by the suite's seed + m), never on which process or thread
//! runs it, so any split of the list into shards gives the same results.

use std::sync::Mutex;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use plumb_structure::StructuralModel;

use crate::closed_loop::RunLoop;
use crate::config::Experiment;
use crate::design::Designed;
use crate::error::first_error;
use crate::excite::{self, Signals};
use crate::ida::{IdaOutcome, IdaUnit};
use crate::run::{self, RunResult};
use crate::summary::{RunFailure, RunStatus, TradeoffFailure, TradeoffPoint};
use crate::sweeps::{self, Point, SampleOutcome};
use crate::{progress, Error};

/// One unit of work.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Unit {
    /// Run `Experiment::runs[index]`.
    Run {
        index: usize,
    },
    /// Monte Carlo sample `index`.
    Sample {
        index: usize,
    },
    /// Trade-off point `index` (of [`sweeps::tradeoff_jobs`]).
    Tradeoff {
        index: usize,
    },
    Ida(IdaUnit),
}

impl Unit {
    /// A short stable name: `run:3`, `sample:17`, `tradeoff:2`, `ida:nominal:m7`,
    /// `ida:b12:m7`, `ida:b12:m7:i3` (indices from 0).
    pub fn id(&self) -> String {
        match self {
            Self::Run { index } => format!("run:{index}"),
            Self::Sample { index } => format!("sample:{index}"),
            Self::Tradeoff { index } => format!("tradeoff:{index}"),
            Self::Ida(u) => {
                let b = u.building.map_or("nominal".into(), |b| format!("b{b}"));
                let i = u.intensity.map_or(String::new(), |i| format!(":i{i}"));
                format!("ida:{b}:m{}{i}", u.motion)
            }
        }
    }

    /// The seed that fixes the unit's random inputs, if it has any.
    pub fn seed(&self, exp: &Experiment) -> Option<u64> {
        match self {
            Self::Sample { .. } => exp.monte_carlo.as_ref().map(|m| m.sampler.seed()),
            Self::Ida(u) => exp.ida.as_ref().and_then(|i| i.suite.seed(u.motion)),
            _ => None,
        }
    }
}

/// Every unit of the experiment, in order.
pub fn all(exp: &Experiment) -> Vec<Unit> {
    let mut out: Vec<Unit> = (0..exp.runs.len())
        .map(|index| Unit::Run { index })
        .collect();
    if let Some(mc) = &exp.monte_carlo {
        out.extend((0..mc.samples).map(|index| Unit::Sample { index }));
    }
    if let Some(t) = &exp.tradeoff {
        let n = sweeps::tradeoff_jobs(exp, t).len();
        out.extend((0..n).map(|index| Unit::Tradeoff { index }));
    }
    out.extend(crate::ida::units(exp).into_iter().map(Unit::Ida));
    out
}

/// The indices (into [`all`]) of shard `k` of `n` (1-based): every n-th unit from the k-th,
/// so that each kind of work spreads over the shards.
pub fn shard(total: usize, k: usize, n: usize) -> Vec<usize> {
    (0..total).filter(|i| i % n == k - 1).collect()
}

/// The result of one unit. A run that does not finish is a [`RunResult`] of that status, a
/// trade-off point that does not a [`TradeoffFailure`]: one failure does not stop the study.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Run(Box<RunResult>),
    Sample(Vec<SampleOutcome>),
    Tradeoff(TradeoffPoint),
    TradeoffFailed(TradeoffFailure),
    Ida(IdaOutcome),
}

impl Outcome {
    /// Whether the unit did not finish (a run or trade-off point that failed, a Monte Carlo
    /// sample with a failed run): the exit status then says so.
    pub fn failed(&self) -> bool {
        match self {
            Self::Run(r) => !r.is_ok(),
            Self::Sample(s) => s.iter().any(|o| matches!(o, SampleOutcome::Failed(_))),
            Self::TradeoffFailed(_) => true,
            Self::Tradeoff(_) | Self::Ida(_) => false,
        }
    }
}

/// What every unit needs, built once per process: the nominal model, the excitations'
/// signals, the designs and their nominal closed loops.
pub struct Prepared<'a> {
    pub exp: &'a Experiment,
    pub model: StructuralModel,
    pub signals: Vec<Signals>,
    pub designs: Vec<Designed>,
    /// Per controller, what the assessments found of its design.
    pub assessed: Vec<Assessed>,
    /// Per controller, why its design failed (None: designed). A failed design's entry in
    /// `designs` is a stand-in without a controller ([`failed_design`]); its loop is the
    /// uncontrolled building's and is never run.
    pub design_failures: Vec<Option<String>>,
    pub loops: Vec<RunLoop>,
    tradeoff_jobs: Vec<Point>,
    /// Per trade-off point, the final gamma bracket of its design once designed here (None
    /// inside for a design without a gamma iteration).
    tradeoff_brackets: Mutex<Vec<Option<Bracket>>>,
}

/// What the assessments found of one design, beside its [`Designed`] (nothing of it is
/// written back into the design).
#[derive(Debug, Clone, Default)]
pub struct Assessed {
    /// Stability of the nominal run loop: the design's verdict; a semi-active loop's
    /// (clipped-optimal through MR dampers) its own, with the building, not its primary's.
    pub closed_loop_stable: bool,
    /// `[controller_fragility]`: the closed loop on perturbed buildings.
    pub fragility: Option<crate::summary::FragilitySummary>,
    /// Robust stability against a box ([`crate::mu::analyse`]).
    pub mu: Option<crate::summary::MuSummary>,
}

/// A final gamma bracket (None: the design had no gamma iteration).
type Bracket = Option<(f64, f64)>;

/// The excitations' signals.
pub fn signals(exp: &Experiment) -> Result<Vec<Signals>, Error> {
    exp.excitations
        .iter()
        .map(|e| excite::signals(exp, e))
        .collect()
}

/// The stand-in of controller `index` whose design failed: no plant, no controller.
pub fn failed_design(exp: &Experiment, index: usize) -> Designed {
    Designed {
        index,
        z: None,
        measured: match exp.controllers[index].design {
            crate::config::Design::Lqr => crate::plant::Measured::State,
            _ => crate::plant::Measured::Sensors,
        },
        plant: None,
        controller: None,
        gamma: None,
        gamma_opt: None,
        bracket: None,
        levels: None,
        achieved_hinf_norm: None,
        closed_loop_stable: false,
        fastest_pole: None,
        controller_stable: None,
        conditioning: None,
        reduction: None,
        digital: None,
        sampled_spectral_radius: None,
        dk: None,
        effort: None,
        robustness: None,
        robust_levels: None,
    }
}

/// Whether `d` is the stand-in of a failed design ([`failed_design`]): a controller kind
/// other than `none` without a controller.
pub fn is_failed_design(exp: &Experiment, d: &Designed) -> bool {
    d.controller.is_none()
        && !matches!(exp.controllers[d.index].design, crate::config::Design::None)
}

/// Designs every controller (in parallel) and builds its nominal closed loop. A design that
/// fails is recorded (`design_failures`) and stood in for ([`failed_design`]); the others go
/// on.
pub fn prepare(exp: &Experiment, show: bool) -> Result<Prepared<'_>, Error> {
    let model = crate::model::nominal_model(exp)?;
    let signals = signals(exp)?;
    crate::buildable::check_sample_times(exp, &signals)?;
    let pb = progress::bar(show, exp.controllers.len() as u64, "design");
    // the buildings of [controller_fragility]: the robust designs' confirmation and the
    // fragility check both run on them
    let buildings = crate::perturbed::BoxBuildings::new(exp)?;
    let designed = crate::robustness::design_all(exp, &model, &signals, &buildings, &pb)?;
    type Stages = (Designed, Option<crate::summary::MuSummary>, RunLoop);
    let results: Vec<Result<Stages, Error>> = designed
        .into_par_iter()
        .enumerate()
        .map(|(c, d)| {
            let device = &exp.controllers[c].device;
            // the mu analysis and the nominal loop belong to the design: a design whose
            // analysis or loop cannot be built fails
            let d = d?;
            let mu = crate::mu::analyse(exp, &d)?;
            let lp = d.nominal_loop(exp, &model, device)?;
            Ok((d, mu, lp))
        })
        .collect();
    pb.finish_and_clear();
    let mut design_failures = vec![None; exp.controllers.len()];
    let mut designs: Vec<Designed> = Vec::with_capacity(results.len());
    let mut mu = Vec::with_capacity(results.len());
    let mut loops: Vec<Option<RunLoop>> = Vec::with_capacity(results.len());
    for (c, r) in results.into_iter().enumerate() {
        match r {
            Ok((d, m, lp)) => {
                designs.push(d);
                mu.push(m);
                loops.push(Some(lp));
            }
            Err(e) => {
                design_failures[c] = Some(e.to_string());
                designs.push(failed_design(exp, c));
                mu.push(None);
                loops.push(None);
            }
        }
    }
    // A clipped-optimal controller's verdict is its own loop's through the dampers (stable
    // with the building), not its primary's linear loop (whose stability design() gave it).
    let stable: Vec<bool> = first_error(
        designs
            .iter()
            .zip(&loops)
            .map(
                |(d, lp)| match lp.as_ref().filter(|lp| lp.is_semi_active()) {
                    Some(lp) => lp.is_stable().map_err(|e| Error::NotAvailable {
                        what: format!(
                            "controller `{}`: the building's poles: {e}",
                            exp.controllers[d.index].name
                        ),
                    }),
                    None => Ok(d.closed_loop_stable),
                },
            )
            .collect(),
    )?;
    // the fragility of the designs that exist
    let ok: Vec<Designed> = designs
        .iter()
        .filter(|d| design_failures[d.index].is_none())
        .cloned()
        .collect();
    let mut fragility = vec![None; designs.len()];
    for (d, f) in ok.iter().zip(crate::perturbed::assess(
        exp, &model, &ok, &signals, &buildings,
    )?) {
        fragility[d.index] = f;
    }
    let assessed: Vec<Assessed> = stable
        .into_iter()
        .zip(mu)
        .zip(fragility)
        .map(|((closed_loop_stable, mu), fragility)| Assessed {
            closed_loop_stable,
            fragility,
            mu,
        })
        .collect();
    // a failed design's stand-in loop: the uncontrolled building (never run)
    let loops: Vec<RunLoop> = first_error(
        loops
            .into_iter()
            .zip(&designs)
            .map(|(lp, d)| match lp {
                Some(lp) => Ok(lp),
                None => d.nominal_loop(exp, &model, &crate::config::Device::Linear),
            })
            .collect(),
    )?;
    let tradeoff_jobs = exp
        .tradeoff
        .as_ref()
        .map_or_else(Vec::new, |t| sweeps::tradeoff_jobs(exp, t));
    let tradeoff_brackets = Mutex::new(vec![None; tradeoff_jobs.len()]);
    Ok(Prepared {
        exp,
        model,
        signals,
        designs,
        assessed,
        design_failures,
        loops,
        tradeoff_jobs,
        tradeoff_brackets,
    })
}

impl Prepared<'_> {
    /// Runs one unit.
    pub fn compute(&self, unit: &Unit) -> Result<Outcome, Error> {
        let exp = self.exp;
        let missing = |what: &str| Error::NotAvailable {
            what: format!("unit {}: the experiment has no {what}", unit.id()),
        };
        Ok(match *unit {
            Unit::Run { index } => {
                let key = *exp.runs.get(index).ok_or_else(|| missing("such run"))?;
                let c = &exp.controllers[key.controller];
                let r = match &self.design_failures[key.controller] {
                    Some(why) => RunResult::failed(
                        exp,
                        key,
                        &RunFailure::message(format!(
                            "not run: the design of controller `{}` failed: {why}",
                            c.name
                        )),
                    ),
                    None => run::run(
                        exp,
                        &self.loops[key.controller],
                        key,
                        &self.signals[key.excitation],
                    )
                    .unwrap_or_else(|e| {
                        RunResult::failed(exp, key, &RunFailure::message(e.to_string()))
                    }),
                };
                Outcome::Run(Box::new(r))
            }
            Unit::Sample { index } => {
                let mc = exp
                    .monte_carlo
                    .as_ref()
                    .ok_or_else(|| missing("[monte_carlo]"))?;
                Outcome::Sample(sweeps::monte_carlo_sample(
                    exp,
                    &self.designs,
                    &self.design_failures,
                    &self.signals,
                    mc,
                    index,
                )?)
            }
            Unit::Tradeoff { index } => {
                let t = exp.tradeoff.as_ref().ok_or_else(|| missing("[tradeoff]"))?;
                let p = self
                    .tradeoff_jobs
                    .get(index)
                    .ok_or_else(|| missing("such trade-off point"))?;
                let point = self.tradeoff_design(index).and_then(|d| {
                    sweeps::tradeoff_point(exp, &self.model, &self.signals, t, p, &d)
                });
                match point {
                    Ok(x) => Outcome::Tradeoff(x),
                    Err(e) => Outcome::TradeoffFailed(TradeoffFailure {
                        controller: exp.controllers[p.controller].name.clone(),
                        parameter: p.parameter.to_owned(),
                        value: p.value,
                        status: match &e {
                            Error::Simulation { detail, .. } if detail.contains("diverged") => {
                                RunStatus::Diverged
                            }
                            _ => RunStatus::Failed,
                        },
                        message: e.to_string(),
                    }),
                }
            }
            Unit::Ida(u) => Outcome::Ida(crate::ida::compute(
                exp,
                &self.designs,
                &self.design_failures,
                &self.loops,
                &u,
            )?),
        })
    }

    /// The design of trade-off point `index` (of [`sweeps::tradeoff_jobs`]), its gamma
    /// iteration started from the brackets of the points before it in its chain (designed
    /// first if no unit of this process has designed them yet) or, at the head of a chain,
    /// of the nominal design: the same design whichever process, thread or shard runs it.
    pub fn tradeoff_design(&self, index: usize) -> Result<Designed, Error> {
        let exp = self.exp;
        let (Some(t), Some(p)) = (&exp.tradeoff, self.tradeoff_jobs.get(index)) else {
            return Err(Error::NotAvailable {
                what: format!("trade-off point {index}: the experiment has no such point"),
            });
        };
        let d = sweeps::tradeoff_design(exp, &self.model, t, p, self.tradeoff_start(p)?)?;
        self.brackets()[index] = Some(d.bracket);
        Ok(d)
    }

    /// The bracket that starts the gamma iteration of trade-off point `p`, extrapolated
    /// ([`sweeps::extrapolated`]) from its previous point and the one before that, or at
    /// the head of a chain from the nominal design alone.
    fn tradeoff_start(&self, p: &Point) -> Result<Bracket, Error> {
        let nominal = self.designs[p.controller].bracket;
        let Some(j) = p.previous else {
            // a chain's head: from the nominal design, at the experiment's own value
            return Ok(match (nominal, p.nominal) {
                (Some(b), Some(x0)) => {
                    Some(sweeps::extrapolated(p.parameter, None, (x0, b), p.value))
                }
                _ => nominal,
            });
        };
        let pj = &self.tradeoff_jobs[j];
        let Some(near) = self.tradeoff_bracket(j)? else {
            return Ok(None);
        };
        let far = match pj.previous {
            Some(i) => self
                .tradeoff_bracket(i)?
                .map(|b| (self.tradeoff_jobs[i].value, b)),
            None => nominal.zip(pj.nominal).map(|(b, x)| (x, b)),
        };
        Ok(Some(sweeps::extrapolated(
            p.parameter,
            far,
            (pj.value, near),
            p.value,
        )))
    }

    /// The final gamma bracket of trade-off point `index`, designing it when needed.
    fn tradeoff_bracket(&self, index: usize) -> Result<Bracket, Error> {
        if let Some(b) = self.brackets()[index] {
            return Ok(b);
        }
        Ok(self.tradeoff_design(index)?.bracket)
    }

    fn brackets(&self) -> std::sync::MutexGuard<'_, Vec<Option<Bracket>>> {
        // a panic elsewhere cannot leave a bracket half-written: take the data as it is
        self.tradeoff_brackets
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Runs `units` on rayon's threads, with a progress line; the results in the units'
    /// order (or the error of the first unit that failed, in that order). The trade-off
    /// points of one chain run on one thread in chain order, so that each finds its previous
    /// point's bracket; the chains first, as they are the longest tasks.
    pub fn compute_all(&self, units: &[Unit], show: bool) -> Result<Vec<Outcome>, Error> {
        let pb = progress::study(show, units.len() as u64, "units");
        let mut chains: Vec<(usize, Vec<usize>)> = Vec::new();
        let mut singles: Vec<Vec<usize>> = Vec::new();
        for (i, u) in units.iter().enumerate() {
            match u {
                Unit::Tradeoff { index } if *index < self.tradeoff_jobs.len() => {
                    let chain = self.tradeoff_jobs[*index].chain;
                    match chains.iter_mut().find(|(c, _)| *c == chain) {
                        Some((_, g)) => g.push(i),
                        None => chains.push((chain, vec![i])),
                    }
                }
                _ => singles.push(vec![i]),
            }
        }
        let step = |i: usize| match units[i] {
            Unit::Tradeoff { index } => self.tradeoff_jobs[index].step,
            _ => 0,
        };
        let mut groups: Vec<Vec<usize>> = chains.into_iter().map(|(_, g)| g).collect();
        for g in &mut groups {
            g.sort_by_key(|&i| step(i));
        }
        groups.extend(singles);
        let done: Vec<Vec<(usize, Result<Outcome, Error>)>> = groups
            .par_iter()
            .map(|g| {
                g.iter()
                    .map(|&i| {
                        let r = self.compute(&units[i]);
                        pb.inc();
                        (i, r)
                    })
                    .collect()
            })
            .collect();
        let mut out: Vec<Option<Result<Outcome, Error>>> = (0..units.len()).map(|_| None).collect();
        for (i, r) in done.into_iter().flatten() {
            out[i] = Some(r);
        }
        pb.finish();
        first_error(out.into_iter().flatten().collect())
    }
}
