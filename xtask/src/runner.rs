//! Orchestration of an experiment: validate, design, simulate, measure, write. The pieces
//! live elsewhere: [`crate::design`] (one controller), [`crate::run`] (one run),
//! [`crate::sweeps`], [`crate::output::figures`], [`crate::output::report`], [`crate::output::write`].

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;

use crate::config::{self, Experiment, Warning};
use crate::criteria;
use crate::excite::{self, Signals};
use crate::output::write::DesignOutputs;
use crate::output::{self, Staging};
use crate::output::{captions, figures, report, write};
use crate::run::{self, RunResult};
use crate::summary::*;
use crate::units::{self, Outcome, Unit};
use crate::{sweeps, Error};

/// The exit status of `plumb experiment` (and `merge`) when every experiment was written but
/// some run, design, Monte Carlo sample or trade-off point did not finish (summary.json
/// `failures`). 0: everything finished; 1: an error, nothing written for the experiment that
/// failed; 2: a command-line usage error (clap's).
pub const EXIT_FAILED_RUNS: u8 = 3;

/// Options of a run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Output folder (see [`output_dir`]).
    pub out: Option<PathBuf>,
    /// Suppress progress bars and warnings on the terminal.
    pub quiet: bool,
    /// Show progress bars (on a terminal only).
    pub progress: bool,
    /// Replace an existing output folder that plumb did not write (`--force`; see
    /// [`crate::out_dir::check`]).
    pub force: bool,
    /// `--allow-large`: plumb's limits at their ceilings ([`crate::config::LoadOptions`]).
    pub allow_large: bool,
}

impl RunOptions {
    /// The config-loading part of the options.
    pub fn load_options(&self) -> config::LoadOptions {
        config::LoadOptions {
            allow_large: self.allow_large,
        }
    }
}

/// A finished experiment.
#[derive(Debug, Clone)]
pub struct Completed {
    pub name: String,
    pub out_dir: PathBuf,
    pub summary: Summary,
    pub seconds: f64,
    /// The one-screen summary printed at the end.
    pub screen_summary: String,
}

/// The default output root: `target/experiments` of the plumb workspace when run by cargo
/// (`cargo xtask`), of the current directory otherwise (an installed `plumb`).
pub fn default_root() -> PathBuf {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).parent();
    match workspace {
        Some(w) if std::env::var_os("CARGO").is_some() && w.join("Cargo.toml").is_file() => {
            w.join("target").join("experiments")
        }
        _ => Path::new("target").join("experiments"),
    }
}

/// Where an experiment's results go: `--out DIR` itself for a single file, `DIR/<name>` for
/// several, `target/experiments/<name>` by default.
pub fn output_dir(opts: &RunOptions, name: &str, several: bool) -> PathBuf {
    match &opts.out {
        Some(d) if !several => d.clone(),
        Some(d) => d.join(name),
        None => default_root().join(name),
    }
}

/// Validates every file first (printing their warnings), then runs each experiment.
pub fn run_experiments(paths: &[PathBuf], opts: &RunOptions) -> Result<Vec<Completed>, Error> {
    let exps: Vec<Experiment> = paths
        .iter()
        .map(|p| config::load_with(p, &opts.load_options()))
        .collect::<Result<_, _>>()?;
    let several = exps.len() > 1;
    // one output folder per experiment: names equal up to case collide on macOS and Windows
    let mut names = std::collections::HashMap::new();
    for e in &exps {
        if let Some(first) = names.insert(e.name.to_lowercase(), e.name.clone()) {
            return Err(Error::Config(config::ConfigError {
                file: e.source.clone(),
                line: 1,
                column: 1,
                field: "name".into(),
                kind: config::ConfigErrorKind::Reference,
                message: if first == e.name {
                    format!("two experiment files are named `{}`", e.name)
                } else {
                    format!(
                        "experiments `{first}` and `{}` differ only in case",
                        e.name
                    )
                },
                hint: Some(
                    "each experiment needs its own output folder (names equal up to case share one on macOS and Windows)"
                        .into(),
                ),
            }));
        }
    }
    // every output folder checked before any work, and the space all the results need
    // (estimated from the configs; one file system counted for all)
    let mut needed = 0u64;
    for e in &exps {
        crate::out_dir::check(
            &output_dir(opts, &e.name, several),
            std::slice::from_ref(&e.source),
            opts.force,
        )
        .map_err(output::OutputError::from)?;
        // and the space the results need, estimated from the config
        let size = crate::out_dir::estimate(e);
        needed = needed.saturating_add(size.total());
        crate::out_dir::check_space(
            &output_dir(opts, &e.name, several),
            needed,
            &if several {
                format!(
                    "this and the experiments before it; this one: {}",
                    size.parts()
                )
            } else {
                size.parts()
            },
        )
        .map_err(output::OutputError::from)?;
    }
    // the peak memory and the compute time, estimated and bounded before any work (one
    // experiment runs at a time, so each is compared alone)
    let threads = rayon::current_num_threads();
    let available = crate::budget::memory_available();
    let costs: Vec<_> = exps
        .iter()
        .map(|e| {
            let c = crate::budget::estimate(e, threads);
            crate::budget::check(e, &c, available).map(|()| c)
        })
        .collect::<Result<_, _>>()?;
    if !opts.quiet {
        for (e, c) in exps.iter().zip(&costs) {
            for w in &e.warnings {
                eprintln!("{}", w.display(&e.source));
            }
            if c.seconds() > 60.0 {
                eprintln!(
                    "{}: estimated {} of single-core compute (mostly {}) and {} of memory at peak (order of magnitude, configs/README.md)",
                    e.source.display(),
                    crate::budget::duration(c.seconds()),
                    c.time_dominant(),
                    crate::budget::gb(c.memory_bytes)
                );
            }
        }
    }
    exps.iter()
        .map(|e| run_experiment(e, &output_dir(opts, &e.name, several), opts))
        .collect()
}

/// Below this fraction of the story shear, an MR damper's peak force is too small to change
/// the response: a warning.
pub const MR_SMALL_FRACTION: f64 = 0.01;

/// The MR dampers of run `r` against its story shears: per damper story, the damper's peak
/// force over the story's peak restoring force (k_j times the peak drift on the linear
/// building, the Bouc-Wen story force on the yielding one); the largest and its story.
pub fn mr_force_over_story_shear(exp: &Experiment, r: &RunResult) -> Option<(f64, usize)> {
    if !r.is_ok() || r.summary.actuator_model != "mr_damper" {
        return None;
    }
    let restoring = r.devices.as_ref().and_then(|d| d.yielding.as_ref());
    exp.actuator_stories
        .iter()
        .filter_map(|&j| {
            let shear = match restoring {
                Some(y) => y.story_force_n[j - 1]
                    .iter()
                    .fold(0.0_f64, |m, f| m.max(f.abs())),
                None => exp.structure.stiffnesses_n_per_m[j - 1] * r.summary.peak_drift_m[j - 1],
            };
            (shear > 0.0).then(|| (r.summary.peak_force_n[j - 1] / shear, j))
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))
}

/// Warnings of the runs: actuator forces above their capacity, MR dampers too small for the
/// building.
fn run_warnings(exp: &Experiment, runs: &[RunResult]) -> Vec<Warning> {
    let mut out = Vec::new();
    for r in runs {
        if let Some((x, story)) = mr_force_over_story_shear(exp, r) {
            if x < MR_SMALL_FRACTION {
                let c = &exp.controllers[r.key.controller];
                let scale = match &c.device {
                    crate::config::Device::Evaluation(d) => {
                        d.mr_sizing.as_ref().map_or(1.0, |m| m.scale)
                    }
                    _ => 1.0,
                };
                out.push(Warning {
                    field: Some(format!("controllers[{}].mr_damper.scale", r.key.controller)),
                    line: Some(c.origin.line).filter(|l| *l > 0),
                    message: format!(
                        "run `{}`: the MR dampers' peak force is at most {:.3} % of the story shear (story {story}): they cannot change the building's response",
                        run::run_name(exp, r.key),
                        100.0 * x
                    ),
                    hint: Some(format!(
                        "size the dampers to the building: raise `mr_damper.scale` (now {scale}), or leave it out for plumb's rule (a peak force at v_max of 75 % of `capacity_n`, or 10 % of the story shear at 1 % drift)"
                    )),
                });
            }
        }
        let Some(ratios) = &r.summary.peak_force_over_capacity else {
            continue;
        };
        // A run whose commands are clipped at the capacity exceeds it only through the
        // actuator's own dynamics (the linearised hydraulic actuator's control-structure
        // interaction; the nonlinear one stops at its stall force, below the capacity).
        let clipped = r.summary.actuator_capacity_n.is_some();
        let hint = if r.summary.actuator_model == "hydraulic_linear" {
            "the linearised servo-hydraulic actuator has no supply-pressure bound: `model = \"hydraulic\"` holds its force within (p_s - p_r) A"
        } else if clipped {
            "the command is clipped at the capacity; the actuator's dynamics carry its force past it"
        } else {
            "the actuators are linear here, so the force is not limited: raise the capacity or the effort weight"
        };
        for (i, x) in ratios.iter().enumerate() {
            if let Some(x) = x.filter(|x| *x > 1.0 + 1e-9) {
                out.push(Warning {
                    field: Some("actuators.capacity_n".into()),
                    line: None,
                    message: format!(
                        "run `{}`: the actuator of story {} reaches {x:.3} times its capacity",
                        run::run_name(exp, r.key),
                        i + 1
                    ),
                    hint: Some(hint.into()),
                });
            }
        }
    }
    out
}

/// Everything that did not finish, in the experiment's order: the designs, the runs, the
/// Monte Carlo controllers with failed samples, the trade-off points.
fn failures(
    controllers: &[ControllerSummary],
    runs: &[RunSummary],
    mc: Option<&sweeps::MonteCarloResult>,
    tradeoff: Option<&TradeoffSummary>,
) -> Vec<Failure> {
    let mut out = Vec::new();
    for c in controllers.iter().filter(|c| !c.status.is_ok()) {
        out.push(Failure {
            kind: "design".into(),
            name: c.name.clone(),
            status: c.status,
            time: None,
            state: None,
            state_value: None,
            message: c.message.clone().unwrap_or_default(),
        });
    }
    for r in runs.iter().filter(|r| !r.is_ok()) {
        out.push(Failure {
            kind: "run".into(),
            name: format!("{}@{}", r.controller, r.excitation),
            status: r.status,
            time: r.time,
            state: r.state.clone(),
            state_value: r.state_value,
            message: r.message.clone().unwrap_or_default(),
        });
    }
    if let Some(m) = mc {
        for c in m.summary.controllers.iter().filter(|c| c.failed > 0) {
            out.push(Failure {
                kind: "monte_carlo".into(),
                name: c.controller.clone(),
                status: RunStatus::Failed,
                time: None,
                state: None,
                state_value: None,
                message: format!(
                    "{} of {} samples did not finish (counted as not stable); the first: {}",
                    c.failed,
                    c.samples,
                    c.first_failure.as_deref().unwrap_or("")
                ),
            });
        }
    }
    if let Some(t) = tradeoff {
        for p in &t.failed {
            out.push(Failure {
                kind: "tradeoff".into(),
                name: format!("{} {} = {}", p.controller, p.parameter, p.value),
                status: p.status,
                time: None,
                state: None,
                state_value: None,
                message: p.message.clone(),
            });
        }
    }
    out
}

/// A failure on the terminal.
fn failure_line(source: &Path, f: &Failure) -> String {
    let at = match (f.time, &f.state) {
        (Some(t), Some(s)) => format!(" at t = {t:.4} s ({s})"),
        (Some(t), None) => format!(" at t = {t:.4} s"),
        _ => String::new(),
    };
    format!(
        "{}: {} `{}` {}{at}: {}",
        source.display(),
        f.kind.replace('_', " "),
        f.name,
        f.status.keyword(),
        f.message
    )
}

/// Runs one validated experiment into `dest` (atomically): every unit of its work
/// ([`units::all`]) in this process.
pub fn run_experiment(
    exp: &Experiment,
    dest: &Path,
    opts: &RunOptions,
) -> Result<Completed, Error> {
    let start = Instant::now();
    let show = opts.progress && !opts.quiet;
    let prep = units::prepare(exp, show)?;
    let all = units::all(exp);
    let outcomes = prep.compute_all(&all, show)?;
    let designs = write::designs(
        exp,
        &prep.model,
        &prep.designs,
        &prep.assessed,
        &prep.design_failures,
        &prep.loops,
    )?;
    write_results(exp, dest, opts, &designs, &prep.signals, outcomes, start)
}

/// Writes the outputs of an experiment from its designs and the outcomes of all its units
/// (in the order of [`units::all`]): an unsharded run and a merge of shards both end here.
pub fn write_results(
    exp: &Experiment,
    dest: &Path,
    opts: &RunOptions,
    designs: &DesignOutputs,
    signals: &[Signals],
    outcomes: Vec<Outcome>,
    start: Instant,
) -> Result<Completed, Error> {
    let all = units::all(exp);
    if outcomes.len() != all.len() {
        return Err(Error::NotAvailable {
            what: format!("{} unit results for {} units", outcomes.len(), all.len()),
        });
    }
    let mut runs: Vec<RunResult> = Vec::new();
    let mut samples = Vec::new();
    let mut points = Vec::new();
    let mut failed_points = Vec::new();
    let mut ida_entries = Vec::new();
    for (u, o) in all.iter().zip(outcomes) {
        match (u, o) {
            (Unit::Run { .. }, Outcome::Run(r)) => runs.push(*r),
            (Unit::Sample { .. }, Outcome::Sample(s)) => samples.push(s),
            (Unit::Tradeoff { .. }, Outcome::Tradeoff(p)) => points.push(p),
            (Unit::Tradeoff { .. }, Outcome::TradeoffFailed(p)) => failed_points.push(p),
            (Unit::Ida(i), Outcome::Ida(o)) => ida_entries.push((*i, o)),
            (u, _) => {
                return Err(Error::NotAvailable {
                    what: format!("unit {}: its result is of another kind", u.id()),
                })
            }
        }
    }
    let mc = exp
        .monte_carlo
        .as_ref()
        .map(|m| sweeps::monte_carlo_summary(exp, m, &samples));
    let tradeoff = exp
        .tradeoff
        .as_ref()
        .map(|t| sweeps::tradeoff_summary(exp, t, points, failed_points));
    let ida_refs: Vec<_> = ida_entries.iter().map(|(u, o)| (*u, o)).collect();
    let ida = crate::ida::summarise(exp, &ida_refs);
    let mut warnings = exp.warnings.clone();
    // the designs' verdicts first: fragile by the user's choice, forces beyond the capacity
    let mut later = crate::robustness::warnings(exp, &designs.controllers);
    later.extend(run_warnings(exp, &runs));
    if let Some(r) = &ida {
        later.extend(r.warnings.iter().cloned());
    }
    // The benchmark criteria: each run against its uncontrolled run, then per controller.
    // The baselines are runs like the others, finished before any summary is built.
    let run_summaries = criteria::with_baselines(exp, runs.iter().map(|r| &r.summary));
    let crit = criteria::criteria(exp, &run_summaries, &designs.counts);
    let freq = &designs.frequency_responses;
    later.extend(criteria::warnings(exp, &run_summaries, &crit));
    if !opts.quiet {
        for w in &later {
            eprintln!("{}", w.display(&exp.source));
        }
    }
    warnings.extend(later);

    // Write (the folder checked again: a library caller may come here directly).
    crate::out_dir::check(dest, std::slice::from_ref(&exp.source), opts.force)
        .map_err(output::OutputError::from)?;
    let stage = Staging::new(dest)?;
    // the histories (most of the output time), one per run in parallel, beside the design
    // files and the figures
    let (histories, figure_files) = rayon::join(
        || runs.par_iter().try_for_each(|r| write::history(&stage, r)),
        || -> Result<_, Error> {
            write::write_designs(&stage, designs)?;
            let files = figures::draw_all(
                exp,
                &figures::Drawn {
                    runs: &runs,
                    mc: mc.as_ref(),
                    tradeoff: tradeoff.as_ref(),
                    ida: ida.as_ref(),
                    freq,
                    criteria: &crit,
                },
                &stage,
            )?;
            if exp.write_csv {
                for fr in freq {
                    write::frequency_response(&stage, exp, fr)?;
                }
            }
            Ok(files)
        },
    );
    histories?;
    let figure_files = figure_files?;
    let st = &exp.structure;
    let failures = failures(
        &designs.controllers,
        &run_summaries,
        mc.as_ref(),
        tradeoff.as_ref(),
    );
    if !opts.quiet {
        for f in &failures {
            eprintln!("{}", failure_line(&exp.source, f));
        }
    }
    let (ida_summary, fragility) = match ida {
        Some(r) => (Some(r.summary), r.fragility),
        None => (None, None),
    };
    let monte_carlo = mc.map(|m| m.summary);
    let structure = StructureSummary {
        nfloors: st.nfloors(),
        natural_frequencies_rad_s: st.modal.frequencies_rad_s.clone(),
        damping_ratios: st.modal.damping_ratios.clone(),
        masses_kg: st.masses_kg.clone(),
        stiffnesses_n_per_m: st.stiffnesses_n_per_m.clone(),
        heights_m: st.heights_m.clone(),
        weight_n: criteria::weight_n(exp),
    };
    let frequency_responses: Vec<_> = freq.iter().map(|f| f.summary.clone()).collect();
    let figure_captions = captions::captions(
        exp,
        &captions::Shown {
            figures: &figure_files,
            runs: &run_summaries,
            monte_carlo: monte_carlo.as_ref(),
            tradeoff: tradeoff.as_ref(),
            ida: ida_summary.as_ref(),
            fragility: fragility.as_deref(),
            criteria: &crit,
            structure: &structure,
            frequency_responses: &frequency_responses,
        },
    );
    let summary = Summary {
        experiment: exp.name.clone(),
        description: exp.description.clone(),
        config_file: exp.source.display().to_string(),
        structure,
        controllers: designs.controllers.clone(),
        runs: run_summaries,
        monte_carlo,
        tradeoff,
        ida: ida_summary,
        fragility,
        figures: figure_files.clone(),
        failures,
        warnings,
        criteria: crit,
        excitations: signals.iter().map(excite::summary).collect(),
        frequency_responses,
        figure_captions,
    };
    output::write_json(&stage.path("summary.json")?, &summary)?;
    let md = report::markdown(exp, &summary, signals, &figure_files);
    std::fs::write(stage.path("report.md")?, md).map_err(|e| {
        Error::Output(output::OutputError::Io {
            path: stage.dir().join("report.md"),
            source: e,
        })
    })?;
    // wall-clock times: their own file, so that two runs write identical summary.json and
    // report.md
    let seconds = start.elapsed().as_secs_f64();
    let timings = serde_json::json!({
        "experiment": exp.name,
        "seconds": seconds,
        "controllers": summary
            .controllers
            .iter()
            .filter_map(|c| c.mu.as_ref().map(|m| crate::mu::timings(&c.name, m)))
            .collect::<Vec<_>>(),
    });
    output::write_json(&stage.path("timings.json")?, &timings)?;
    let out_dir = stage.commit()?;
    let screen_summary = report::screen(exp, &summary, &out_dir, seconds);
    Ok(Completed {
        name: exp.name.clone(),
        out_dir,
        summary,
        seconds,
        screen_summary,
    })
}

/// A finished general-building experiment ([`crate::general`]).
#[derive(Debug, Clone)]
pub struct GeneralCompleted {
    pub name: String,
    pub out_dir: PathBuf,
    pub failed: bool,
    pub seconds: f64,
    pub screen_summary: String,
}

/// Loads, designs, runs and writes one general-building experiment (`[building]`) into
/// [`output_dir`]: the stages of [`crate::general`], then the outputs
/// ([`crate::output::general`]) written atomically.
pub fn run_general(path: &Path, opts: &RunOptions) -> Result<GeneralCompleted, Error> {
    let start = Instant::now();
    let exp = crate::general::config::load(path)?;
    let dest = output_dir(opts, &exp.name, false);
    crate::out_dir::check(&dest, std::slice::from_ref(&exp.source), opts.force)
        .map_err(output::OutputError::from)?;
    let res = crate::general::run(&exp)?;
    write_general(&exp, &res, &dest, start)
}

/// Writes a general-building experiment's outputs into `dest` (checked by the caller),
/// atomically, and the lines for the terminal (`start`: when the run began).
pub fn write_general(
    exp: &crate::general::GeneralExperiment,
    res: &crate::general::GeneralResults,
    dest: &Path,
    start: Instant,
) -> Result<GeneralCompleted, Error> {
    let stage = Staging::new(dest)?;
    output::general::write(&stage, exp, res)?;
    let out_dir = stage.commit()?;
    let seconds = start.elapsed().as_secs_f64();
    let failed = res.designs.iter().any(|d| d.failure.is_some())
        || res.runs.iter().any(|r| r.result.is_err());
    let report = output::general::report(exp, res, &output::general::failures(exp, res));
    // the verdicts (the bold lines at the top of the report, before its first section), the
    // warnings and where the results are
    let verdicts: Vec<&str> = report
        .lines()
        .take_while(|l| !l.starts_with("## "))
        .filter(|l| l.starts_with("**"))
        .collect();
    let mut screen = String::new();
    for v in &verdicts {
        screen.push_str(v);
        screen.push('\n');
    }
    for w in exp
        .warnings
        .iter()
        .chain(res.ida.iter().flat_map(|r| &r.warnings))
    {
        screen.push_str(&w.display(&exp.source));
        screen.push('\n');
    }
    screen.push_str(&format!(
        "{}: {} designs, {} runs in {seconds:.1} s; results in {}",
        exp.name,
        res.designs.iter().filter(|d| d.law.is_some()).count(),
        res.runs.len(),
        out_dir.display()
    ));
    Ok(GeneralCompleted {
        name: exp.name.clone(),
        out_dir,
        failed,
        seconds,
        screen_summary: screen,
    })
}
