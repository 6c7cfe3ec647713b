//! Incremental dynamic analysis (Vamvatsikos & Cornell 2002, "Incremental dynamic analysis",
//! *Earthquake Eng. Struct. Dyn.* 31(3), 491-514): every IDA controller under every motion of
//! a suite, scaled to rising intensities (PGA, or the 5 %-damped pseudo-spectral acceleration
//! Sa(T1) at the nominal building's first period, plumb-excitation's Nigam-Jennings spectrum),
//! the peak drift ratio (largest story drift / story height) at each; and from the exceedance
//! counts, lognormal fragility functions ([`fragility`], Baker 2015).
//!
//! A linear closed loop is simulated once per motion, from rest: its response to `s a_g(t)` is
//! `s` times its response to `a_g(t)`, so the peak drift ratio at intensity x is the unscaled
//! one times x / IM(a_g), exactly. A loop through a nonlinear device (saturation, a
//! semi-active law) or on the yielding building (`[ida] building = "yielding"`) does not
//! scale and is simulated at each intensity.
//!
//! Collapse (Vamvatsikos & Cornell 2002, sec. 6): a peak drift ratio above
//! `collapse_drift_ratio`, or a run that does not converge (it diverges or fails to
//! integrate) at that intensity. A collapsed analysis exceeds every limit state; an IDA curve
//! flat-lines at its first collapse.
//!
//! The work is split into units ([`IdaUnit`]): per building (the nominal one, then the
//! `[monte_carlo]` samples when the fragility pools them) and motion, one unit for the linear
//! loops (all intensities) and one per intensity for the nonlinear ones.

pub mod fragility;

use serde::{Deserialize, Serialize};

use plumb_assess::perturbed::{on_building, BuildingLoop, Drive, LoopOutcome};
use plumb_excitation::Record;

use crate::closed_loop::RunLoop;
use crate::config::{Device, Experiment, Filter, Ida, IntensityMeasure, Suite, Warning};
use crate::design::Designed;
pub use crate::summary::{FragilityRow, IdaCurve, IdaFractiles, IdaMotion, IdaSummary};
use crate::Error;

/// One unit of IDA work.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct IdaUnit {
    /// `None`: the nominal building; `Some(i)`: Monte Carlo sample i.
    pub building: Option<usize>,
    /// The motion (index in the suite).
    pub motion: usize,
    /// `None`: the linear loops at every intensity (by scaling); `Some(j)`: the nonlinear
    /// loops at intensity j.
    pub intensity: Option<usize>,
}

/// One analysis: a closed loop under one motion scaled to one intensity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdaPoint {
    /// The peak drift ratio; None when the run did not converge.
    pub drift_ratio: Option<f64>,
    /// Collapse: the drift ratio above `collapse_drift_ratio`, or no convergence.
    pub collapse: bool,
    /// Why the run did not converge (plumb-sim's message), if it did not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

impl IdaPoint {
    /// A converged run's point, collapsed above `limit`.
    pub fn converged(drift_ratio: f64, limit: Option<f64>) -> Self {
        Self {
            drift_ratio: Some(drift_ratio),
            collapse: limit.is_some_and(|l| drift_ratio > l),
            failure: None,
        }
    }

    /// A run that did not converge: collapse.
    pub fn failed(message: String) -> Self {
        Self {
            drift_ratio: None,
            collapse: true,
            failure: Some(message),
        }
    }

    /// Whether the analysis exceeds the drift ratio `limit` (a collapse exceeds every limit).
    pub fn exceeds(&self, limit: f64) -> bool {
        self.collapse || self.drift_ratio.is_some_and(|d| d > limit)
    }
}

/// The result of one unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdaOutcome {
    /// The motion's own (unscaled) intensity, g.
    pub intensity_g: f64,
    /// Its PGA, g.
    pub pga_g: f64,
    /// Per controller of the unit (index in the experiment): the analysis at each intensity
    /// of the unit, `None` when the closed loop is unstable on the unit's building.
    pub drift_ratios: Vec<(usize, Option<Vec<IdaPoint>>)>,
}

/// Whether controller `c`'s IDA scales one run per motion (a linear device on the linear
/// building) rather than simulating every intensity.
fn is_linear(exp: &Experiment, c: usize) -> bool {
    exp.controllers[c].device == Device::Linear && !exp.ida.as_ref().is_some_and(|i| i.yielding)
}

/// The units of the experiment's IDA, in order: buildings, then motions, then the linear unit
/// and the nonlinear ones by intensity.
pub fn units(exp: &Experiment) -> Vec<IdaUnit> {
    let Some(ida) = &exp.ida else {
        return Vec::new();
    };
    let linear = ida.controllers.iter().any(|&c| is_linear(exp, c));
    let nonlinear = ida.controllers.iter().any(|&c| !is_linear(exp, c));
    let mut buildings = vec![None];
    if let (Some(mc), Some(true)) = (
        &exp.monte_carlo,
        ida.fragility.as_ref().map(|f| f.monte_carlo),
    ) {
        buildings.extend((0..mc.samples).map(Some));
    }
    let mut out = Vec::new();
    for building in buildings {
        for motion in 0..ida.suite.len() {
            if linear {
                out.push(IdaUnit {
                    building,
                    motion,
                    intensity: None,
                });
            }
            if nonlinear {
                out.extend((0..ida.intensities_g.len()).map(|j| IdaUnit {
                    building,
                    motion,
                    intensity: Some(j),
                }));
            }
        }
    }
    out
}

/// The name of motion `m`: the record's file stem, or `kt-001`, `cp-001`, ... for
/// stochastic motions.
pub fn motion_name(ida: &Ida, m: usize) -> String {
    match &ida.suite {
        Suite::Records(r) => r[m].name.clone(),
        Suite::Stochastic { filter, count, .. } => {
            let prefix = match filter {
                Filter::KanaiTajimi(_) => "kt",
                Filter::CloughPenzien(_) => "cp",
            };
            let width = count.to_string().len().max(3);
            format!("{prefix}-{:0width$}", m + 1)
        }
    }
}

/// Motion `m` of the suite, unscaled.
pub fn motion(ida: &Ida, m: usize) -> Result<Record, Error> {
    match &ida.suite {
        Suite::Records(r) => Ok(r[m].clone()),
        Suite::Stochastic {
            filter,
            envelope,
            grid,
            ..
        } => {
            let seed = ida.suite.seed(m).unwrap_or(0);
            let mut r =
                crate::excite::filtered_noise(filter, *envelope, *grid, seed).map_err(|e| {
                    Error::Excitation {
                        excitation: motion_name(ida, m),
                        detail: e.to_string(),
                    }
                })?;
            r.name = motion_name(ida, m);
            Ok(r)
        }
    }
}

/// The intensity of a record, g (plumb-assess's [`plumb_assess::ida::intensity_g`]).
pub fn intensity_g(measure: &IntensityMeasure, r: &Record) -> Result<f64, Error> {
    use plumb_assess::ida::IntensityMeasure as Im;
    let m = match *measure {
        IntensityMeasure::Pga => Im::Pga,
        IntensityMeasure::Sa {
            period_s,
            damping_ratio,
        } => Im::Sa {
            period_s,
            damping_ratio,
        },
    };
    plumb_assess::ida::intensity_g(&m, r).map_err(|e| Error::Excitation {
        excitation: r.name.clone(),
        detail: e.to_string(),
    })
}

/// The peak drift ratio: the largest story drift over its story height (plumb-assess's
/// [`plumb_assess::ida::peak_drift_ratio`]); a peak it cannot read (not finite) is a run that
/// did not converge.
fn drift_ratio(peaks: &[f64], heights: &[f64], limit: Option<f64>, run: &str) -> IdaPoint {
    match plumb_assess::ida::peak_drift_ratio(peaks, heights) {
        Ok(r) => IdaPoint::converged(r, limit),
        Err(e) => IdaPoint::failed(format!("{run}: {e}")),
    }
}

/// The closed loop of design `d` on `model` with the `[yielding]` stories of `building`.
fn yielding_loop(
    exp: &Experiment,
    d: &Designed,
    model: &plumb_structure::StructuralModel,
    building: &plumb_structure::ShearBuilding,
) -> Result<RunLoop, Error> {
    let c = &exp.controllers[d.index];
    let p = d.run_plant(exp, model)?;
    let unit = crate::plant::control_unit(exp);
    let k = d.controller.as_ref();
    RunLoop::new(model, &p, k, &c.device, &unit)
        .and_then(|lp| {
            let ev = crate::evaluation::Evaluation::new(
                exp,
                model,
                &p,
                k,
                d.digital.as_ref(),
                &c.device,
                &unit,
                Some(building),
            )?;
            Ok(lp.with_evaluation(ev))
        })
        .map_err(|e| Error::Simulation {
            origin: Box::new(c.origin.clone()),
            run: c.name.clone(),
            detail: format!("closed loop on the yielding building: {e}"),
        })
}

/// A loop under one motion at one intensity, for plumb-assess's [`on_building`] (the one rule of
/// "stable, then run, then its peak drifts" that the Monte Carlo and the fragility check use):
/// the ground motion alone, through the yielding building's loop where `yielding`.
struct OnMotion<'a> {
    lp: &'a RunLoop,
    dt: f64,
    ground: std::borrow::Cow<'a, [f64]>,
    yielding: bool,
    name: String,
}

impl BuildingLoop for OnMotion<'_> {
    type Error = Error;
    type RunError = plumb_sim::SimError;

    fn is_stable(&self) -> Result<bool, Error> {
        self.lp.stable_named(&self.name)
    }

    fn peak_drifts(&self, _: Drive) -> Result<Result<Vec<f64>, Self::RunError>, Error> {
        Ok(if self.yielding {
            self.lp
                .yielding_peak_drifts(self.dt, &self.ground, &self.name)
        } else {
            self.lp.peak_drifts(self.dt, &self.ground)
        })
    }
}

/// Runs one unit. `loops` are the nominal closed loops (one per controller); a controller
/// whose design failed (`design_failures`) is left out. A run that diverges or fails to
/// integrate is a collapse at its intensity, not an error.
pub fn compute(
    exp: &Experiment,
    designs: &[Designed],
    design_failures: &[Option<String>],
    loops: &[RunLoop],
    u: &IdaUnit,
) -> Result<IdaOutcome, Error> {
    let ida = exp.ida.as_ref().ok_or_else(|| Error::NotAvailable {
        what: "an IDA unit in an experiment without [ida]".into(),
    })?;
    let rec = motion(ida, u.motion)?;
    let im = intensity_g(&ida.measure, &rec)?;
    let controllers: Vec<usize> = ida
        .controllers
        .iter()
        .copied()
        .filter(|&c| is_linear(exp, c) == u.intensity.is_none() && design_failures[c].is_none())
        .collect();
    let sample_loops: Vec<RunLoop> = match u.building {
        None => Vec::new(),
        Some(i) => {
            let spec = exp
                .monte_carlo
                .as_ref()
                .ok_or_else(|| Error::NotAvailable {
                    what: "a Monte Carlo building without [monte_carlo]".into(),
                })?;
            let p = crate::sweeps::perturbation(spec, exp.structure.nfloors(), i);
            let b = crate::model::perturbed_building(exp, &p)?;
            let model = crate::model::structural_model(exp, &b)?;
            controllers
                .iter()
                .map(|&c| {
                    if ida.yielding {
                        yielding_loop(exp, &designs[c], &model, &b)
                    } else {
                        designs[c].run_loop(exp, &model, &exp.controllers[c].device)
                    }
                })
                .collect::<Result<_, _>>()?
        }
    };
    let heights = &exp.structure.heights_m;
    let limit = ida.collapse_drift_ratio;
    let mut drift_ratios = Vec::with_capacity(controllers.len());
    for (k, &c) in controllers.iter().enumerate() {
        let lp = if u.building.is_some() {
            &sample_loops[k]
        } else {
            &loops[c]
        };
        let b = u
            .building
            .map_or("nominal building".into(), |i| format!("sample {i}"));
        let name = format!("{} under `{}` ({b})", exp.controllers[c].name, rec.name);
        // the linear unit runs the motion as recorded (its drifts scale exactly), the
        // nonlinear ones at their intensity
        let ground = match u.intensity {
            None => std::borrow::Cow::Borrowed(&rec.accel_mps2[..]),
            Some(j) => {
                let s = ida.intensities_g[j] / im;
                std::borrow::Cow::Owned(rec.accel_mps2.iter().map(|a| a * s).collect())
            }
        };
        let run = OnMotion {
            lp,
            dt: rec.dt,
            ground,
            yielding: ida.yielding && u.intensity.is_some(),
            name: name.clone(),
        };
        // (the loop is closed already: the nominal one, or the sample's above)
        let outcome = on_building(&(), |_| Ok(run), Drive::GroundOnly)?;
        let failed = |e: &plumb_sim::SimError| IdaPoint::failed(format!("{name}: {e}"));
        let points = ida.intensities_g.len();
        let values = match (outcome, u.intensity) {
            (LoopOutcome::Unstable, _) => {
                drift_ratios.push((c, None));
                continue;
            }
            (LoopOutcome::Peaks(p), None) => match drift_ratio(&p, heights, limit, &name) {
                IdaPoint {
                    drift_ratio: Some(r0),
                    failure: None,
                    ..
                } => plumb_assess::ida::scaled_drift_ratios(r0, im, &ida.intensities_g)
                    .into_iter()
                    .map(|r| IdaPoint::converged(r, limit))
                    .collect(),
                failed => vec![failed; points],
            },
            (LoopOutcome::Peaks(p), Some(_)) => vec![drift_ratio(&p, heights, limit, &name)],
            // a linear loop that fails once fails at every intensity
            (LoopOutcome::RunFailed(e), None) => vec![failed(&e); points],
            (LoopOutcome::RunFailed(e), Some(_)) => vec![failed(&e)],
        };
        drift_ratios.push((c, Some(values)));
    }
    Ok(IdaOutcome {
        intensity_g: im,
        pga_g: rec.pga_g(),
        drift_ratios,
    })
}

/// The IDA and fragility results of an experiment.
#[derive(Debug, Clone)]
pub struct IdaResults {
    pub summary: IdaSummary,
    pub fragility: Option<Vec<FragilityRow>>,
    pub warnings: Vec<Warning>,
}

/// The fragility row of a controller and limit.
pub fn fragility_of<'a>(
    rows: Option<&'a [FragilityRow]>,
    controller: &str,
    limit: f64,
) -> Option<&'a FragilityRow> {
    rows?
        .iter()
        .find(|r| r.controller == controller && r.limit_drift_ratio == limit)
}

/// The analyses of each (controller, building, motion) at every intensity, from the units'
/// outcomes (None: unstable).
type Table = std::collections::BTreeMap<(usize, Option<usize>, usize), Option<Vec<IdaPoint>>>;

/// The `p` percentile over motions of the drift ratios `x` (collapse: infinite); None when
/// it falls among the collapsed (plumb-assess's [`plumb_assess::stats::fractile_with_collapse`]).
fn fractile(x: &[&IdaPoint], p: f64) -> Option<f64> {
    let v: Vec<Option<f64>> = x
        .iter()
        .map(|a| match (a.collapse, a.drift_ratio) {
            (false, Some(d)) => Some(d),
            _ => None,
        })
        .collect();
    plumb_assess::stats::fractile_with_collapse(&v, p)
}

/// Where a shear-building analysis that does not converge can be tuned.
const CONVERGENCE_HINT: &str = "a run that diverges or fails to integrate at an intensity is a collapse there (Vamvatsikos & Cornell 2002); `[evaluation]` sets the integrator's tolerances and step budget";

/// Collects the units' outcomes into the summary, the fractiles and the fragility fits.
pub fn summarise(exp: &Experiment, entries: &[(IdaUnit, &IdaOutcome)]) -> Option<IdaResults> {
    let ida = exp.ida.as_ref()?;
    let names: Vec<&str> = exp.controllers.iter().map(|c| c.name.as_str()).collect();
    Some(summarise_with(ida, &names, entries, CONVERGENCE_HINT))
}

/// [`summarise`] for any experiment schema: `names` the controllers' names (indexed as
/// `ida.controllers`), `convergence_hint` the hint of the warning on analyses that did not
/// converge (where the integrator is set).
pub fn summarise_with(
    ida: &Ida,
    names: &[&str],
    entries: &[(IdaUnit, &IdaOutcome)],
    convergence_hint: &str,
) -> IdaResults {
    let ni = ida.intensities_g.len();
    let mut table: Table = Table::new();
    let mut motions: Vec<Option<IdaMotion>> = vec![None; ida.suite.len()];
    for (u, o) in entries {
        if u.building.is_none() && motions[u.motion].is_none() {
            motions[u.motion] = Some(IdaMotion {
                name: motion_name(ida, u.motion),
                intensity: o.intensity_g,
                pga_g: o.pga_g,
                seed: ida.suite.seed(u.motion),
            });
        }
        for (c, v) in &o.drift_ratios {
            let slot = table.entry((*c, u.building, u.motion)).or_insert_with(|| {
                Some(vec![
                    IdaPoint {
                        drift_ratio: Some(0.0),
                        collapse: false,
                        failure: None,
                    };
                    ni
                ])
            });
            match (u.intensity, v, slot.as_mut()) {
                (_, None, _) => *slot = None,
                (None, Some(v), Some(s)) => s.clone_from_slice(v),
                (Some(j), Some(v), Some(s)) => s[j] = v[0].clone(),
                (_, Some(_), None) => {}
            }
        }
    }
    let mut warnings = Vec::new();
    let mut curves = Vec::new();
    let mut fractiles = Vec::new();
    for &c in &ida.controllers {
        let name = names[c];
        if !table.keys().any(|(cc, _, _)| *cc == c) {
            // its design failed: no analyses (the failure stands at the top of the report)
            continue;
        }
        let failures: Vec<&str> = table
            .iter()
            .filter(|((cc, _, _), _)| *cc == c)
            .filter_map(|(_, v)| v.as_ref())
            .flatten()
            .filter_map(|p| p.failure.as_deref())
            .collect();
        if let Some(first) = failures.first() {
            warnings.push(Warning {
                field: Some("ida".into()),
                line: None,
                message: format!(
                    "controller `{name}`: {} IDA analyses did not converge (counted as collapse); the first: {first}",
                    failures.len()
                ),
                hint: Some(convergence_hint.into()),
            });
        }
        let rows: Vec<(usize, &Vec<IdaPoint>)> = (0..ida.suite.len())
            .filter_map(|m| {
                table
                    .get(&(c, None, m))
                    .and_then(|v| v.as_ref())
                    .map(|v| (m, v))
            })
            .collect();
        if rows.len() < ida.suite.len() {
            warnings.push(Warning {
                field: Some("ida.controllers".into()),
                line: None,
                message: format!(
                    "controller `{name}`: the closed loop is unstable on the nominal building; it has no IDA curves"
                ),
                hint: Some("in the fragility it exceeds every limit".into()),
            });
        }
        for (m, v) in &rows {
            curves.push(IdaCurve {
                controller: name.to_owned(),
                motion: motion_name(ida, *m),
                peak_drift_ratio: v.iter().map(|p| p.drift_ratio).collect(),
                collapse: v.iter().map(|p| p.collapse).collect(),
            });
        }
        if !rows.is_empty() {
            let at = |p: f64| -> Vec<Option<f64>> {
                (0..ni)
                    .map(|j| {
                        let x: Vec<&IdaPoint> = rows.iter().map(|(_, v)| &v[j]).collect();
                        fractile(&x, p)
                    })
                    .collect()
            };
            fractiles.push(IdaFractiles {
                controller: name.to_owned(),
                p16: at(16.0),
                p50: at(50.0),
                p84: at(84.0),
            });
        }
    }
    let fragility = ida.fragility.as_ref().map(|fr| {
        let pooled = |b: Option<usize>| b.is_some() == fr.monte_carlo;
        let mut out = Vec::new();
        for &c in &ida.controllers {
            for &limit in &fr.limit_drift_ratios {
                let cells: Vec<&Option<Vec<IdaPoint>>> = table
                    .iter()
                    .filter(|((cc, b, _), _)| *cc == c && pooled(*b))
                    .map(|(_, v)| v)
                    .collect();
                if cells.is_empty() {
                    continue;
                }
                let stable: Vec<&Vec<IdaPoint>> =
                    cells.iter().filter_map(|v| v.as_ref()).collect();
                let unstable_fraction =
                    (cells.len() - stable.len()) as f64 / cells.len().max(1) as f64;
                let stripes: Vec<fragility::Stripe> = (0..ni)
                    .map(|j| fragility::Stripe {
                        intensity: ida.intensities_g[j],
                        analyses: stable.len(),
                        exceedances: stable.iter().filter(|v| v[j].exceeds(limit)).count(),
                    })
                    .collect();
                let top = ida.intensities_g[ni - 1];
                let (median, beta, note) = if stable.is_empty() {
                    (
                        None,
                        None,
                        Some("the closed loop is unstable on every building".to_owned()),
                    )
                } else {
                    match fragility::fit(&stripes, "g") {
                        fragility::Fit::Lognormal { median, beta, .. } => {
                            let note = (median > top).then(|| {
                                format!(
                                    "extrapolated: the median lies above the largest intensity analysed ({top} g)"
                                )
                            });
                            (Some(median), Some(beta), note)
                        }
                        fragility::Fit::None(why) => (None, None, Some(why)),
                    }
                };
                out.push(FragilityRow {
                    controller: names[c].to_owned(),
                    limit_drift_ratio: limit,
                    median,
                    beta,
                    buildings: if fr.monte_carlo { "monte_carlo" } else { "nominal" }.into(),
                    analyses: stripes.iter().map(|s| s.analyses).collect(),
                    exceedances: stripes.iter().map(|s| s.exceedances).collect(),
                    collapses: (0..ni)
                        .map(|j| stable.iter().filter(|v| v[j].collapse).count())
                        .collect(),
                    unstable_fraction,
                    note,
                });
            }
        }
        out
    });
    let (period_s, damping_ratio) = match ida.measure {
        IntensityMeasure::Pga => (None, None),
        IntensityMeasure::Sa {
            period_s,
            damping_ratio,
        } => (Some(period_s), Some(damping_ratio)),
    };
    IdaResults {
        summary: IdaSummary {
            intensity_measure: ida.measure.keyword().into(),
            intensity_unit: "g".into(),
            period_s,
            damping_ratio,
            intensities: ida.intensities_g.clone(),
            building: if ida.yielding { "yielding" } else { "linear" }.into(),
            collapse_drift_ratio: ida.collapse_drift_ratio,
            motions: motions.into_iter().flatten().collect(),
            curves,
            fractiles,
        },
        fragility,
        warnings,
    }
}
