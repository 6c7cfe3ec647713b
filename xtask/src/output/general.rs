//! The outputs of a general-building experiment ([`crate::general`]): summary.json (the
//! building, the designs, the runs, `criteria` with the shear-building keys plus the ASCE
//! benchmark's J1-J17 per case), the controllers' JSON, timings.json and report.md with the
//! benchmark's criteria table (Ohtori et al. 2004: one column per case, J1-J17 down), and the
//! hinge map figure of every yielding case (one panel per controller).

use std::collections::BTreeSet;
use std::fmt::Write as _;

use plumb_assess::criteria::{ControllerCriteria, RatioCriteria};
use plumb_assess::Percentiles;
use plumb_structure::hinge_map::HingeMap;
use serde::Serialize;

use super::hinge_figures::{self, Panel};
use super::staging::{write_json, Staging};
use crate::config::{FigureKind, Warning};
use crate::general::evaluate::{DeviceMeasures, Js, RunFailure, RunOutcome};
use crate::general::fragility::ControllerFragility;
use crate::general::{config, counts, design::DesignInfo, GeneralExperiment, GeneralResults};
use crate::ida::{FragilityRow, IdaSummary};
use crate::summary::DestabilisingPerturbation;
use crate::Error;

/// g of the shear-building criteria's W (configs/README.md, `peak_force_over_weight`).
const G_STANDARD: f64 = 9.80665;

#[derive(Serialize)]
struct Summary<'a> {
    experiment: Experiment<'a>,
    structure: Structure,
    controllers: Vec<ControllerSummary>,
    runs: Vec<RunSummary>,
    criteria: Vec<Criteria>,
    failures: Vec<String>,
    /// `[ida]`: the shear building's `ida` and `fragility` keys.
    #[serde(skip_serializing_if = "Option::is_none")]
    ida: Option<&'a IdaSummary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    fragility: Option<&'a [FragilityRow]>,
    /// The IDA and fragility figures (SVG files of the output folder).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    figures: Vec<String>,
    /// Plausibility warnings (validation and the IDA's).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    warnings: Vec<Warning>,
}

#[derive(Serialize)]
struct Experiment<'a> {
    name: &'a str,
    description: &'a str,
    source: String,
    building: String,
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct Structure {
    degrees_of_freedom: usize,
    floors: usize,
    natural_frequencies_rad_s: Vec<f64>,
    natural_frequencies_hz: Vec<f64>,
    yielding: bool,
    design_model: DesignModel,
    weight_N: f64,
}

#[derive(Serialize)]
struct DesignModel {
    modes: usize,
    states: usize,
    mass_ratio: f64,
    hinf_error_bound_ground_to_displacement: f64,
    hinf_error_bound_force_to_displacement: f64,
}

#[derive(Serialize)]
struct ControllerSummary {
    name: String,
    kind: &'static str,
    status: &'static str,
    message: Option<String>,
    sample_time_s: Option<f64>,
    /// `hinf`: `continuous` (designed, then ZOH) or `sampled` (designed in discrete time).
    #[serde(skip_serializing_if = "Option::is_none")]
    synthesis: Option<&'static str>,
    #[serde(flatten)]
    design: Option<DesignInfo>,
    controller_file: Option<String>,
    /// `[controller_fragility]` (null for `none`, a failed design, or with the check off).
    stability_rate: Option<f64>,
    destabilising_perturbation: Option<DestabilisingPerturbation>,
    fragility: Option<FragilitySummary>,
}

/// summary.json `controllers[].fragility` of a general building: the shear building's keys,
/// the box on the whole building's stiffness and mass, the drifts as ratios.
#[derive(Serialize)]
struct FragilitySummary {
    buildings: usize,
    stable: usize,
    stability_rate: f64,
    seed: u64,
    stiffness_spread: f64,
    mass_spread: f64,
    distribution: &'static str,
    /// `building`: one factor on K and one on M (no story partition).
    scope: &'static str,
    excitation: String,
    /// Percentiles over the stable buildings of the largest peak drift ratio of any story.
    max_peak_drift_ratio: Option<Percentiles>,
    nominal_max_peak_drift_ratio: Option<f64>,
    sampled_diverged: usize,
    vertices_checked: usize,
    random_points_checked: usize,
    destabilising_perturbation: Option<DestabilisingPerturbation>,
}

fn fragility_summary(exp: &GeneralExperiment, f: &ControllerFragility) -> Option<FragilitySummary> {
    let spec = exp.fragility.as_ref()?;
    let r = &f.result;
    Some(FragilitySummary {
        buildings: r.buildings,
        stable: r.stable,
        stability_rate: r.stability_rate,
        seed: spec.seed,
        stiffness_spread: spec.stiffness,
        mass_spread: spec.mass,
        distribution: spec.distribution.as_str(),
        scope: "building",
        excitation: exp.cases[spec.excitation].name.clone(),
        max_peak_drift_ratio: r.max_peak_drift,
        nominal_max_peak_drift_ratio: f.nominal_max_peak_drift_ratio,
        sampled_diverged: r.sampled_diverged,
        vertices_checked: r.vertices_checked,
        random_points_checked: r.random_points_checked,
        destabilising_perturbation: destabilising(f),
    })
}

fn destabilising(f: &ControllerFragility) -> Option<DestabilisingPerturbation> {
    f.result
        .destabilising
        .as_ref()
        .map(|p| DestabilisingPerturbation {
            box_scale: p.box_scale,
            max_relative_change: p.max_relative_change,
            stiffness_factors: p.stiffness_factors.clone(),
            mass_factors: p.mass_factors.clone(),
            found_at: p.found_at.as_str().into(),
        })
}

#[derive(Serialize)]
struct RunSummary {
    controller: String,
    excitation: String,
    status: &'static str,
    message: Option<String>,
    peak_drift_ratio: Option<Vec<f64>>,
    benchmark: Option<Responses>,
    devices: Option<DeviceMeasures>,
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct Responses {
    d_max: f64,
    xdd_max_mps2: f64,
    F_max_N: f64,
    d_max_norm: f64,
    xdd_max_norm_mps2: f64,
    F_max_norm_N: f64,
    residual_drift_ratio: f64,
    /// The connections' quantities: null on a building without hinges.
    phi_max: Option<f64>,
    E_max_kN_m: Option<f64>,
    plastic_connections: Option<usize>,
    phi_max_norm: Option<f64>,
}

#[derive(Serialize)]
struct Criteria {
    #[serde(flatten)]
    shear: ControllerCriteria,
    /// J1-J17 per case, in the experiment's order.
    by_excitation: Vec<CaseJs>,
}

#[derive(Serialize)]
struct CaseJs {
    excitation: String,
    #[serde(flatten)]
    j: Option<Js>,
}

#[derive(Serialize)]
struct ControllerFile<'a> {
    name: &'a str,
    sample_time_s: f64,
    /// How `discrete` came from the design: `zoh` of a continuous controller, `tustin` of a
    /// sampled design's w-plane controller.
    discretisation: &'static str,
    discrete: Matrices,
    inputs: Vec<String>,
    input_unit: &'static str,
    outputs: Vec<String>,
    output_unit: String,
}

#[derive(Serialize)]
struct Matrices {
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    d: Vec<Vec<f64>>,
}

fn rows(m: &faer::Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

fn kind(k: &config::Kind) -> &'static str {
    match k {
        config::Kind::None => "none",
        config::Kind::BenchmarkLqg { .. } => "benchmark_lqg",
        config::Kind::Hinf { sync: true, .. } => "hinf-sync",
        config::Kind::Hinf { .. } => "hinf",
        config::Kind::Mu { sync: true, .. } => "mu-sync",
        config::Kind::Mu { .. } => "mu",
    }
}

fn synthesis(k: &config::Kind) -> Option<&'static str> {
    match k {
        config::Kind::Hinf { synthesis, .. } => Some(match synthesis {
            config::Synthesis::Continuous => "continuous",
            config::Synthesis::Sampled => "sampled",
        }),
        _ => None,
    }
}

fn max_opt(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.max(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

/// The shear-building keys of `criteria` (the largest over the cases) from J1-J6 and the
/// device measures.
fn shear_criteria(exp: &GeneralExperiment, res: &GeneralResults, i: usize) -> ControllerCriteria {
    let mut ratios = RatioCriteria::default();
    let (mut force, mut stroke, mut power, mut normed) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for j in res.criteria[i].iter().flatten() {
        ratios = ratios.max(&RatioCriteria {
            peak_drift_ratio: j.J1,
            peak_acceleration: j.J2,
            peak_base_shear: j.J3,
            normed_drift_ratio: j.J4,
            normed_acceleration: j.J5,
            normed_base_shear: j.J6,
        });
    }
    for r in res.runs.iter().filter(|r| r.controller == i) {
        if let Ok(m) = &r.result {
            force = force.max(m.devices.f_max);
            stroke = stroke.max(m.devices.stroke_max);
            power = power.max(m.devices.power_max);
            normed = normed.max(m.devices.power_rms);
        }
    }
    let c = counts(exp, i, &res.designs[i]);
    let mass: f64 = exp.building.base_shear_masses().iter().sum();
    ControllerCriteria {
        controller: exp.controllers[i].name.clone(),
        ratios,
        peak_force_over_weight: force / (G_STANDARD * mass),
        peak_stroke_m: stroke,
        peak_power_w: power,
        normed_power_w: normed,
        devices: c.devices,
        sensors: c.sensors,
        controller_order: c.states,
    }
}

/// What did not finish: failed designs and runs.
pub fn failures(exp: &GeneralExperiment, res: &GeneralResults) -> Vec<String> {
    let mut out = Vec::new();
    for (i, c) in exp.controllers.iter().enumerate() {
        if let Some(f) = &res.designs[i].failure {
            out.push(format!("design `{}`: {f}", c.name));
        }
    }
    for r in &res.runs {
        if let Err(f) = &r.result {
            out.push(run_failure(exp, r, f));
        }
    }
    out
}

/// A failed run's line in `failures`.
fn run_failure(exp: &GeneralExperiment, r: &RunOutcome, f: &RunFailure) -> String {
    format!(
        "run `{}__{}`: {}",
        exp.controllers[r.controller].name, exp.cases[r.case].name, f.message
    )
}

/// Writes the outputs into `stage`.
pub fn write(stage: &Staging, exp: &GeneralExperiment, res: &GeneralResults) -> Result<(), Error> {
    let failures = failures(exp, res);
    let mut controllers = Vec::new();
    for (i, c) in exp.controllers.iter().enumerate() {
        let d = &res.designs[i];
        let file = match &d.law {
            Some(l) => {
                let rel = format!("controllers/{}.json", c.name);
                let f = ControllerFile {
                    name: &c.name,
                    sample_time_s: l.sample_time_s,
                    discretisation: l.method.name(),
                    discrete: Matrices {
                        a: rows(&l.a),
                        b: rows(&l.b),
                        c: rows(&l.c),
                        d: rows(&l.d),
                    },
                    inputs: exp
                        .sensor_floors
                        .iter()
                        .map(|f| format!("acc_abs_floor{f}"))
                        .collect(),
                    input_unit: "m/s^2",
                    outputs: (1..=exp.devices_per_story.len())
                        .map(|s| format!("device_force_story{s}"))
                        .collect(),
                    output_unit: format!("{} N (one device of the story)", l.unit_n),
                };
                write_json(&stage.path(&rel)?, &f)?;
                Some(rel)
            }
            None => None,
        };
        controllers.push(ControllerSummary {
            name: c.name.clone(),
            kind: kind(&c.kind),
            status: if d.failure.is_some() { "failed" } else { "ok" },
            message: d.failure.clone(),
            sample_time_s: d.law.as_ref().map(|l| l.sample_time_s),
            synthesis: synthesis(&c.kind),
            design: d.info.clone(),
            controller_file: file,
            stability_rate: res.fragility[i].as_ref().map(|f| f.result.stability_rate),
            destabilising_perturbation: res.fragility[i].as_ref().and_then(destabilising),
            fragility: res.fragility[i]
                .as_ref()
                .and_then(|f| fragility_summary(exp, f)),
        });
    }
    let mut runs = Vec::new();
    for r in &res.runs {
        let (c, e) = (&exp.controllers[r.controller], &exp.cases[r.case]);
        match &r.result {
            Ok(m) => {
                let x = &m.responses;
                let hinged = m.hinge_map.is_some();
                runs.push(RunSummary {
                    controller: c.name.clone(),
                    excitation: e.name.clone(),
                    status: "ok",
                    message: None,
                    peak_drift_ratio: Some(m.peak_drift_ratio.clone()),
                    benchmark: Some(Responses {
                        d_max: x.d_max,
                        xdd_max_mps2: x.xdd_max,
                        F_max_N: x.f_max,
                        d_max_norm: x.d_max_norm,
                        xdd_max_norm_mps2: x.xdd_max_norm,
                        F_max_norm_N: x.f_max_norm,
                        residual_drift_ratio: x.residual_drift,
                        phi_max: hinged.then_some(x.phi_max),
                        E_max_kN_m: hinged.then_some(x.e_max),
                        plastic_connections: hinged.then_some(x.n_plastic),
                        phi_max_norm: hinged.then_some(x.phi_max_norm),
                    }),
                    devices: Some(m.devices),
                });
            }
            Err(f) => {
                runs.push(RunSummary {
                    controller: c.name.clone(),
                    excitation: e.name.clone(),
                    status: if f.diverged { "diverged" } else { "failed" },
                    message: Some(f.message.clone()),
                    peak_drift_ratio: None,
                    benchmark: None,
                    devices: None,
                });
            }
        }
    }
    let criteria = (0..exp.controllers.len())
        .map(|i| Criteria {
            shear: shear_criteria(exp, res, i),
            by_excitation: exp
                .cases
                .iter()
                .enumerate()
                .map(|(j, e)| CaseJs {
                    excitation: e.name.clone(),
                    j: res.criteria[i][j].clone(),
                })
                .collect(),
        })
        .collect();
    let hz = &res.natural_frequencies_hz;
    let summary = Summary {
        experiment: Experiment {
            name: &exp.name,
            description: &exp.description,
            source: exp.source.display().to_string(),
            building: match &exp.origin {
                config::Source::Frame(p) => format!("frame {}", p.display()),
                config::Source::Matrices(f) => {
                    format!("matrices M {} K {}", f.m.display(), f.k.display())
                }
            },
        },
        structure: Structure {
            degrees_of_freedom: exp.building.ndof(),
            floors: exp.building.nfloors(),
            natural_frequencies_rad_s: hz
                .iter()
                .take(20)
                .map(|f| f * 2.0 * std::f64::consts::PI)
                .collect(),
            natural_frequencies_hz: hz.iter().take(20).copied().collect(),
            yielding: exp.plastic.is_some(),
            design_model: DesignModel {
                modes: exp.design_modes,
                states: 2 * exp.design_modes,
                mass_ratio: res.design_mass_ratio,
                hinf_error_bound_ground_to_displacement: res.design_bounds.0,
                hinf_error_bound_force_to_displacement: res.design_bounds.1,
            },
            weight_N: res.weight_n,
        },
        controllers,
        runs,
        criteria,
        failures,
        ida: res.ida.as_ref().map(|r| &r.summary),
        fragility: res.ida.as_ref().and_then(|r| r.fragility.as_deref()),
        figures: ida_figures(exp, res).into_iter().map(|f| f.file).collect(),
        warnings: warnings(exp, res),
    };
    write_json(&stage.path("summary.json")?, &summary)?;
    let timings = serde_json::json!({
        "design_s": res.seconds_design,
        "fragility_s": res.seconds_fragility,
        "runs_s": res.seconds_runs,
        "ida_s": res.seconds_ida,
        "runs": res.runs.iter().map(|r| serde_json::json!({
            "controller": exp.controllers[r.controller].name,
            "excitation": exp.cases[r.case].name,
            "seconds": r.seconds,
        })).collect::<Vec<_>>(),
    });
    let mut timings = timings;
    let mu_timings: Vec<serde_json::Value> = exp
        .controllers
        .iter()
        .zip(&res.designs)
        .filter_map(|(c, d)| {
            let m = d.info.as_ref()?.mu.as_ref()?;
            Some(crate::mu::timings(&c.name, m))
        })
        .collect();
    if !mu_timings.is_empty() {
        timings["controllers"] = serde_json::Value::Array(mu_timings);
    }
    write_json(&stage.path("timings.json")?, &timings)?;
    draw_hinge_maps(stage, exp, res)?;
    draw_ida_figures(stage, exp, res)?;
    std::fs::write(
        stage.path("report.md")?,
        report(exp, res, &summary.failures),
    )
    .map_err(|source| crate::output::OutputError::Io {
        path: stage.dir().join("report.md"),
        source,
    })?;
    Ok(())
}

/// The verdict of a `mu` design not guaranteed, or seen unstable, on its box.
pub fn mu_verdict(name: &str, m: &crate::summary::MuSummary) -> Option<String> {
    (m.mu_peak >= 1.0 || m.box_stable < m.box_samples).then(|| {
        format!(
            "**NOT ROBUSTLY STABLE**: `{name}`: mu peak {:.4} on its stiffness box (stability radius {:.4}); {} of {} sampled design models stable",
            m.mu_peak, m.stability_radius, m.box_stable, m.box_samples
        )
    })
}

/// report.md's section of the `mu` designs: the box, robust stability (guaranteed and
/// sampled), robust performance and the D-K history.
fn mu_section(s: &mut String, exp: &GeneralExperiment, res: &GeneralResults) {
    let mut first = true;
    for (c, d) in exp.controllers.iter().zip(&res.designs) {
        let Some(m) = d.info.as_ref().and_then(|i| i.mu.as_ref()) else {
            continue;
        };
        if first {
            let _ = writeln!(
                s,
                "\n## Robustness to the stiffness (mu)\n\nEach design mode's stiffness w_i^2 (1 + r delta_i), |delta_i| <= 1, the deltas independent real parameters (the whole building's stiffness scaled by 1 + r delta is the diagonal delta_i = delta, so the box contains it), the mass and damping nominal. mu_peak < 1 guarantees the design loop stable on the whole box (stability radius 1 / mu_peak, in multiples of it); the sampled design models are built directly and their continuous loops' poles computed. Robust performance: the w -> z norm below 1.25 times the nominal one on every model of the box when its mu is below 1.\n"
            );
            let _ = writeln!(s, "| controller | radius | mu peak (upper, lower) | at (rad/s) | stability radius | sampled models stable | robust performance mu at 1.25 x nominal norm | nominal w -> z norm | D-K K-steps (best, stop) |");
            let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
            first = false;
        }
        let verdict = if m.mu_peak < 1.0 {
            ""
        } else {
            " **not guaranteed**"
        };
        let (perf, nominal, steps) =
            m.dk.as_ref()
                .map_or(("-".to_string(), "-".to_string(), "-".to_string()), |dk| {
                    (
                        format!(
                            "{:.4}{}",
                            dk.performance_mu,
                            if dk.robust_performance {
                                ""
                            } else {
                                " (fails)"
                            }
                        ),
                        format!("{:.4}", dk.nominal_norm),
                        format!("{} ({}, {})", dk.iterations.len(), dk.best + 1, dk.stop),
                    )
                });
        let _ = writeln!(
            s,
            "| {} | {:.3} | {:.4}, {:.4}{} | {:.4} | {:.4} | {} of {} | {} | {} | {} |",
            c.name,
            m.stiffness_radius.first().copied().unwrap_or(0.0),
            m.mu_peak,
            m.mu_lower_peak,
            verdict,
            m.critical_frequency_rad_s,
            m.stability_radius,
            m.box_stable,
            m.box_samples,
            perf,
            nominal,
            steps
        );
    }
    for (c, d) in exp.controllers.iter().zip(&res.designs) {
        let Some(dk) = d
            .info
            .as_ref()
            .and_then(|i| i.mu.as_ref())
            .and_then(|m| m.dk.as_ref())
        else {
            continue;
        };
        let _ = writeln!(
            s,
            "\nD-K iteration of `{}` (gamma of the D-scaled plants; robust-performance mu at level 1):\n\n| K-step | gamma | gamma_opt | mu peak | complex mu peak | controller states |\n|---|---|---|---|---|---|",
            c.name
        );
        for (k, it) in dk.iterations.iter().enumerate() {
            let _ = writeln!(
                s,
                "| {}{} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
                k + 1,
                if k == dk.best { " (returned)" } else { "" },
                it.gamma,
                it.gamma_opt,
                it.mu_peak,
                it.complex_mu_peak,
                it.controller_states
            );
        }
    }
}

fn cell(x: Option<f64>) -> String {
    match x {
        Some(v) if v == v.trunc() && v.abs() < 1e6 && v != 0.0 => format!("{v:.0}"),
        Some(v) => format!("{v:.4}"),
        None => "-".into(),
    }
}

/// report.md: the verdicts first, then the benchmark's table per controller (J1-J17 down,
/// the cases across, as Ohtori et al. 2004 print it).
pub fn report(exp: &GeneralExperiment, res: &GeneralResults, failures: &[String]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {}\n", exp.name);
    if !exp.description.is_empty() {
        let _ = writeln!(s, "{}\n", exp.description);
    }
    // a diverged run (a displacement non-finite or beyond the building's height) is its own
    // verdict: its peaks, had the record been shorter, would have been finite and meaningless
    let diverged: Vec<String> = res
        .runs
        .iter()
        .filter_map(|r| match &r.result {
            Err(f) if f.diverged => Some(run_failure(exp, r, f)),
            _ => None,
        })
        .collect();
    for f in failures {
        let tag = if diverged.contains(f) {
            "DIVERGED"
        } else {
            "FAILED"
        };
        let _ = writeln!(s, "**{tag}**: {f}\n");
    }
    for (i, c) in exp.controllers.iter().enumerate() {
        if let Some(info) = &res.designs[i].info {
            if !info.design_loop_stable {
                let _ = writeln!(
                    s,
                    "**UNSTABLE**: `{}`'s loop on the design model is unstable\n",
                    c.name
                );
            }
            if !info.full_loop_stable {
                let _ = writeln!(
                    s,
                    "**UNSTABLE**: `{}`'s sampled loop on the full building (linear, unclipped) is unstable: spectral radius {:.6}\n",
                    c.name, info.full_loop_spectral_radius
                );
            } else if !info.integrator_loop_stable {
                let _ = writeln!(
                    s,
                    "**UNSTABLE IN THE RUNS**: `{}`'s loop as the runs integrate it (Newmark average acceleration, {} step{} per {} s record step{}) is unstable: spectral radius {:.6}, though its exact (zero-order hold) sampled loop is stable ({:.6}): the runs' Newmark step destabilises the loop; raise `building.substeps`\n",
                    c.name,
                    exp.substeps,
                    if exp.substeps == 1 { "" } else { "s" },
                    config::DT,
                    if exp.plastic.is_some() { ", on the elastic frame" } else { "" },
                    info.integrator_loop_spectral_radius,
                    info.full_loop_spectral_radius
                );
            }
            if let Some(line) = info.mu.as_ref().and_then(|m| mu_verdict(&c.name, m)) {
                let _ = writeln!(s, "{line}\n");
            }
        }
        if let (Some(f), Some(spec)) = (&res.fragility[i], &exp.fragility) {
            if let Some(line) = fragility_verdict(&c.name, f, spec) {
                let _ = writeln!(s, "{line}\n");
            }
        }
        for r in res.runs.iter().filter(|r| r.controller == i) {
            if let Ok(m) = &r.result {
                if m.devices.clipped_samples > 0 {
                    let _ = writeln!(
                        s,
                        "**FORCE BEYOND CAPACITY**: `{}` under `{}` asks up to {} times the device capacity ({} N); clipped at {} of its samples\n",
                        c.name,
                        exp.cases[r.case].name,
                        capacity_ratio(m.devices.command_over_capacity),
                        exp.capacity_n,
                        m.devices.clipped_samples
                    );
                }
            }
        }
    }
    let warnings = warnings(exp, res);
    if !warnings.is_empty() {
        let _ = writeln!(s, "## Warnings\n");
        for w in &warnings {
            let _ = writeln!(s, "- {}", super::report::warning_line(w));
        }
        let _ = writeln!(s);
    }
    let hz = &res.natural_frequencies_hz;
    let _ = writeln!(
        s,
        "Building: {} degrees of freedom, {} floors{}; first natural frequencies {} Hz. Design model: the first {} modes ({} states, {:.1} % of the seismic mass; H-infinity error bounds {:.3e} m per m/s^2 and {:.3e} m/N).\n",
        exp.building.ndof(),
        exp.building.nfloors(),
        if exp.plastic.is_some() { ", plastic hinges at the member ends" } else { "" },
        hz.iter().take(3).map(|f| format!("{f:.4}")).collect::<Vec<_>>().join(", "),
        exp.design_modes,
        2 * exp.design_modes,
        100.0 * res.design_mass_ratio,
        res.design_bounds.0,
        res.design_bounds.1
    );
    let _ = writeln!(s, "## Controllers\n");
    let _ = writeln!(s, "| controller | kind | sample time (s) | states | gamma | gamma_opt | achieved norm | design loop stable | discrete spectral radius | sampled loop on the full building: spectral radius |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for (i, c) in exp.controllers.iter().enumerate() {
        let d = &res.designs[i];
        match (&d.info, &d.law) {
            (Some(info), Some(l)) => {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {:.6} | {:.6}{} |",
                    c.name,
                    kind(&c.kind),
                    l.sample_time_s,
                    info.controller_states,
                    cell(info.gamma),
                    cell(info.gamma_opt),
                    cell(info.achieved_hinf_norm),
                    if info.design_loop_stable {
                        "yes"
                    } else {
                        "**no**"
                    },
                    info.discrete_controller_spectral_radius,
                    info.full_loop_spectral_radius,
                    if info.full_loop_stable {
                        ""
                    } else {
                        " **unstable**"
                    }
                );
            }
            _ => {
                let _ = writeln!(
                    s,
                    "| {} | {} | - | 0 | - | - | - | - | - | - |",
                    c.name,
                    kind(&c.kind)
                );
            }
        }
    }
    mu_section(&mut s, exp, res);
    if let Some(spec) = &exp.fragility {
        let _ = writeln!(
            s,
            "\n## Controller fragility\n\nEach controller, designed on the nominal building, closed with {} seeded buildings whose stiffness matrix is scaled by a factor in [{:.2}, {:.2}] and mass matrix by one in [{:.2}, {:.2}] ({}; the damping matrix kept), stability judged on the sampled loop with the full building; the peak drift ratios are the linear runs of `{}` with the digital controller, forces clipped at the capacity. The search for the smallest destabilising change tries the box's 4 vertices, {} random points and the unstable samples, bisected {} times.\n",
            spec.buildings,
            1.0 - spec.stiffness,
            1.0 + spec.stiffness,
            1.0 - spec.mass,
            1.0 + spec.mass,
            spec.distribution.as_str(),
            exp.cases[spec.excitation].name,
            spec.random_points,
            spec.bisection_steps
        );
        let drift = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.5}"));
        let _ = writeln!(s, "| controller | stable buildings | largest peak drift ratio: nominal | p50 | p95 | max | smallest destabilising change |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|");
        for (i, c) in exp.controllers.iter().enumerate() {
            let Some(f) = &res.fragility[i] else { continue };
            let r = &f.result;
            let p = r.max_peak_drift;
            let _ = writeln!(
                s,
                "| {} | {} of {} | {} | {} | {} | {} | {} |",
                c.name,
                r.stable,
                r.buildings,
                drift(f.nominal_max_peak_drift_ratio),
                drift(p.map(|p| p.p50)),
                drift(p.map(|p| p.p95)),
                drift(p.map(|p| p.max)),
                r.destabilising
                    .as_ref()
                    .map_or("none in the box".to_string(), |d| format!(
                        "{:.2} % (stiffness x {:.5}, mass x {:.5}; {})",
                        100.0 * d.max_relative_change,
                        d.stiffness_factors[0],
                        d.mass_factors[0],
                        d.found_at.as_str()
                    ))
            );
        }
    }
    let _ = writeln!(
        s,
        "\n## Evaluation criteria (Ohtori et al. 2004, J1-J17)\n\nNormalised by plumb's own uncontrolled run of each case (controller `{}`); J8 and J9 are `-` where the uncontrolled frame does not yield (the benchmark writes 999999).\n",
        exp.controllers[res.baseline].name
    );
    if exp.plastic.is_none() {
        let _ = writeln!(
            s,
            "The building has no hinges (a linear run): J7-J10, the connections' ductility, energy and count, are not defined and are `-`.\n"
        );
    }
    for (i, c) in exp.controllers.iter().enumerate() {
        if res.designs[i].failure.is_some() {
            continue;
        }
        let _ = writeln!(s, "### {}\n", c.name);
        let _ = write!(s, "| |");
        for e in &exp.cases {
            let _ = write!(s, " {} |", e.name);
        }
        let _ = writeln!(s, " max |");
        let _ = write!(s, "|---|");
        for _ in 0..=exp.cases.len() {
            let _ = write!(s, "---|");
        }
        let _ = writeln!(s);
        for k in 0..17 {
            let _ = write!(s, "| J{} |", k + 1);
            let mut m: Option<f64> = None;
            for j in 0..exp.cases.len() {
                let v = res.criteria[i][j].as_ref().and_then(|js| js.values()[k]);
                m = max_opt(m, v);
                let _ = write!(s, " {} |", cell(v));
            }
            let _ = writeln!(s, " {} |", cell(m));
        }
        let _ = writeln!(s);
    }
    ida_section(&mut s, exp, res);
    let figures = hinge_map_figures(exp, res);
    if !figures.is_empty() {
        let _ = writeln!(s, "## Where the damage is: hinge maps\n");
        for f in &figures {
            let _ = writeln!(
                s,
                "### {}\n\n![{}]({})\n\n*{}*\n",
                f.title, f.title, f.file, f.caption
            );
        }
    }
    let _ = writeln!(
        s,
        "Runs: {} (wall-clock times in timings.json).",
        res.runs.len()
    );
    s
}

/// A hinge map figure of one case.
pub struct HingeMapFigure {
    /// Its case (index into `exp.cases`).
    pub case: usize,
    /// The file, relative to the output folder.
    pub file: String,
    pub title: String,
    pub caption: String,
}

/// The finished run of controller `i` under case `j`, if any.
fn measured(
    res: &GeneralResults,
    i: usize,
    j: usize,
) -> Option<&crate::general::evaluate::Measured> {
    res.runs
        .iter()
        .find(|r| r.controller == i && r.case == j)
        .and_then(|r| r.result.as_ref().ok())
}

/// The plastic connections of a run's hinge map, as (element, end).
fn plastic_set(map: &HingeMap) -> BTreeSet<(usize, usize)> {
    map.plastic()
        .map(|k| (k.connection.element, k.connection.end))
        .collect()
}

/// The hinge map figures: one per case in which some finished run has a plastic connection
/// (an elastic case has nothing to mark), with its caption.
pub fn hinge_map_figures(exp: &GeneralExperiment, res: &GeneralResults) -> Vec<HingeMapFigure> {
    let mut out = Vec::new();
    for (j, case) in exp.cases.iter().enumerate() {
        let yielding = (0..exp.controllers.len())
            .filter_map(|i| measured(res, i, j))
            .any(|m| {
                m.hinge_map
                    .as_ref()
                    .is_some_and(|h| h.plastic_connections() > 0)
            });
        if !yielding {
            continue;
        }
        let base = measured(res, res.baseline, j)
            .and_then(|m| m.hinge_map.as_ref())
            .map(plastic_set);
        let mut parts = Vec::new();
        for (i, c) in exp.controllers.iter().enumerate() {
            let Some(map) = measured(res, i, j).and_then(|m| m.hinge_map.as_ref()) else {
                parts.push(format!("`{}` did not finish (members only)", c.name));
                continue;
            };
            let mut part = format!(
                "`{}` {} plastic connections (peak ductility {:.2})",
                c.name,
                map.plastic_connections(),
                map.peak_ductility()
            );
            if let (Some(base), true) = (&base, i != res.baseline) {
                let here = plastic_set(map);
                let _ = write!(
                    part,
                    ", {} of the uncontrolled frame's spared and {} new",
                    base.difference(&here).count(),
                    here.difference(base).count()
                );
            }
            parts.push(part);
        }
        out.push(HingeMapFigure {
            case: j,
            // case names are file names (the config's rule)
            file: format!("hinge_map_{}.svg", case.name),
            title: format!("Hinge map: {}", case.name),
            caption: format!(
                "The frame's elevation under `{}`, one panel per controller, the members in grey; each connection past first yield (ductility |phi| / d1 above 1, the benchmark's plastic connection) is a dot {:.0} % of its member in from the member's end, its colour and size its peak ductility (the scale below the panels; {} and above alike). {}.",
                case.name,
                100.0 * plumb_structure::hinge_map::MARK_INSET,
                hinge_figures::DUCTILITY_CAP,
                parts.join("; ")
            ),
        });
    }
    out
}

/// Draws the hinge map figures into `stage`.
fn draw_hinge_maps(
    stage: &Staging,
    exp: &GeneralExperiment,
    res: &GeneralResults,
) -> Result<(), Error> {
    let Some(frame) = &exp.plastic else {
        return Ok(());
    };
    let frame = HingeMap::of(frame);
    for f in hinge_map_figures(exp, res) {
        let panels: Vec<Panel<'_>> = exp
            .controllers
            .iter()
            .enumerate()
            .map(
                |(i, c)| match measured(res, i, f.case).and_then(|m| m.hinge_map.as_ref()) {
                    Some(map) => Panel {
                        title: format!(
                            "{}: {} plastic, peak {:.2}",
                            c.name,
                            map.plastic_connections(),
                            map.peak_ductility()
                        ),
                        map: Some(map),
                    },
                    None => Panel {
                        title: format!("{}: did not finish", c.name),
                        map: None,
                    },
                },
            )
            .collect();
        hinge_figures::draw(&stage.path(&f.file)?, &f.file, &frame, &panels)?;
    }
    Ok(())
}

/// The verdict of a fragile design (stable on fewer than 99 % of the buildings, or
/// destabilised inside the box), as the shear building's report words it; None otherwise.
fn fragility_verdict(
    name: &str,
    f: &ControllerFragility,
    spec: &crate::config::ControllerFragility,
) -> Option<String> {
    let r = &f.result;
    if r.stability_rate >= 0.99 && r.destabilising.is_none() {
        return None;
    }
    let mut line = format!(
        "**FRAGILE**: `{name}`'s sampled loop is stable on {:.1} % of {} buildings with the stiffness +-{:.0} % and the mass +-{:.0} % (whole building)",
        100.0 * r.stability_rate,
        r.buildings,
        100.0 * spec.stiffness,
        100.0 * spec.mass
    );
    if let Some(d) = &r.destabilising {
        let _ = write!(
            line,
            "; a change of {:.2} % destabilises it (stiffness x {:.5}, mass x {:.5})",
            100.0 * d.max_relative_change,
            d.stiffness_factors[0],
            d.mass_factors[0]
        );
    }
    Some(line)
}

/// The warnings of summary.json and report.md: the config's, then the IDA's.
fn warnings(exp: &GeneralExperiment, res: &GeneralResults) -> Vec<Warning> {
    let mut out = exp.warnings.clone();
    if let Some(r) = &res.ida {
        out.extend(r.warnings.iter().cloned());
    }
    out
}

/// An IDA or fragility figure of a general building.
pub struct IdaFigure {
    /// The file, relative to the output folder.
    pub file: String,
    pub kind: FigureKind,
    /// The controllers drawn (indices into `exp.controllers`).
    pub controllers: Vec<usize>,
    pub caption: String,
}

/// A limit state as a file name part: `0.5` for 0.005, `1` for 0.01.
fn percent(limit: f64) -> String {
    let p = format!("{:.3}", 100.0 * limit);
    p.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// The IDA figures (`[ida]`): each analysed controller's curves with its fractiles
/// (`ida_<controller>.svg`), the fractiles of all of them (`ida_medians.svg`, with two or
/// more), and with `[fragility]` the fitted curves at each limit state
/// (`fragility_<limit>pct.svg`); a figure with nothing to draw is left out.
pub fn ida_figures(exp: &GeneralExperiment, res: &GeneralResults) -> Vec<IdaFigure> {
    let (Some(ida), Some(r)) = (&exp.ida, &res.ida) else {
        return Vec::new();
    };
    let s = &r.summary;
    let with_curves: Vec<usize> = ida
        .controllers
        .iter()
        .copied()
        .filter(|&c| {
            s.fractiles
                .iter()
                .any(|f| f.controller == exp.controllers[c].name)
        })
        .collect();
    let mut out = Vec::new();
    for &c in &with_curves {
        let name = &exp.controllers[c].name;
        out.push(IdaFigure {
            file: format!("ida_{name}.svg"),
            kind: FigureKind::Ida {
                controllers: vec![c],
            },
            controllers: vec![c],
            caption: format!(
                "IDA curves of `{name}`: the peak story drift ratio under each of the {} motions (grey) at every intensity, and the median and 16 / 84 % fractiles over the motions.",
                s.motions.len()
            ),
        });
    }
    if with_curves.len() > 1 {
        out.push(IdaFigure {
            file: "ida_medians.svg".into(),
            kind: FigureKind::Ida {
                controllers: with_curves.clone(),
            },
            controllers: with_curves.clone(),
            caption: "Median IDA curves of every controller analysed (dashed: the 16 and 84 % fractiles).".into(),
        });
    }
    let rows = r.fragility.as_deref().unwrap_or_default();
    for &limit in ida.fragility.iter().flat_map(|f| &f.limit_drift_ratios) {
        let drawn = rows
            .iter()
            .any(|row| row.limit_drift_ratio == limit && row.analyses.iter().any(|a| *a > 0));
        if !drawn {
            continue;
        }
        out.push(IdaFigure {
            file: format!("fragility_{}pct.svg", percent(limit)),
            kind: FigureKind::Fragility {
                controllers: ida.controllers.clone(),
                limit_drift_ratio: limit,
            },
            controllers: ida.controllers.clone(),
            caption: format!(
                "Fragility at a peak drift ratio of {} %: the fraction of the motions exceeding it at each intensity (points) and the fitted lognormal (line) of each controller.",
                percent(limit)
            ),
        });
    }
    out
}

/// Draws the IDA figures into `stage` (the shear path's writers, each controller in the
/// colour it has there).
fn draw_ida_figures(
    stage: &Staging,
    exp: &GeneralExperiment,
    res: &GeneralResults,
) -> Result<(), Error> {
    let Some(r) = &res.ida else {
        return Ok(());
    };
    let uncontrolled: Vec<bool> = exp
        .controllers
        .iter()
        .map(|c| c.kind == config::Kind::None)
        .collect();
    for f in ida_figures(exp, res) {
        let names: Vec<&str> = f
            .controllers
            .iter()
            .map(|&c| exp.controllers[c].name.as_str())
            .collect();
        let colors: Vec<_> = f
            .controllers
            .iter()
            .map(|&c| super::look::style_of(&uncontrolled, c).color)
            .collect();
        super::ida_figures::draw_with(&f.kind, "", r, &names, &colors, &stage.path(&f.file)?)?;
    }
    Ok(())
}

/// report.md's IDA and fragility sections (the shear path's) with the figures.
fn ida_section(s: &mut String, exp: &GeneralExperiment, res: &GeneralResults) {
    let (Some(ida), Some(r)) = (&exp.ida, &res.ida) else {
        return;
    };
    let method = if exp.plastic.is_some() {
        "Every analysis is on the frame with its plastic hinges, with the controllers' digital loops and devices clipped at their capacity, simulated at every intensity.".to_owned()
    } else {
        "The building has no hinges: a loop is simulated once per motion at the lowest intensity and scaled, exactly (the response from rest to s a_g(t) is s times the response to a_g(t)), to every intensity at which its device commands stay below the capacity; an intensity at which they would reach it (the clipping is nonlinear) is simulated.".to_owned()
    };
    let cx = super::ida_report::Context {
        ida,
        names: exp.controllers.iter().map(|c| c.name.as_str()).collect(),
        method: vec![method],
        samples: 0,
    };
    let _ = writeln!(s);
    s.push_str(&super::ida_report::markdown_with(
        &cx,
        &r.summary,
        r.fragility.as_deref(),
    ));
    for f in ida_figures(exp, res) {
        let _ = writeln!(s, "![{}]({})\n\n*{}*\n", f.file, f.file, f.caption);
    }
}

/// A command's ratio to the capacity: two decimals, or scientific where a loop that grows
/// without bound asked for more than 10^4 times the capacity.
fn capacity_ratio(x: f64) -> String {
    if x < 1e4 {
        format!("{x:.2}")
    } else {
        format!("{x:.2e}")
    }
}
