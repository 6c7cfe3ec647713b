//! Orchestration of an experiment: validate, design, simulate, measure, write.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;

use plumb_sim::{lsim, Hold, Record as SimRecord};
use plumb_structure::metrics::{drift_check, DriftCheckOptions};
use plumb_structure::StructuralModel;

use crate::closed::{self, Measured};
use crate::config::{self, Experiment};
use crate::design::{self, Designed, Shaping};
use crate::excite::{self, Signals};
use crate::output::{self, Staging};
use crate::summary::*;
use crate::{figures, progress, report, sweeps, Error};

/// Signals over time: `h[i][k]` is signal i at sample k.
pub type Hist = Vec<Vec<f64>>;

/// Options of a run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Output folder (see [`output_dir`]).
    pub out: Option<PathBuf>,
    /// Suppress progress bars.
    pub quiet: bool,
    /// Show progress bars (on a terminal only).
    pub progress: bool,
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

/// The simulated histories and metrics of one controller under one excitation.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub controller: String,
    pub excitation: String,
    pub t: Vec<f64>,
    /// Per floor: displacement (m), absolute acceleration (m/s^2).
    pub displacement: Vec<Vec<f64>>,
    pub acceleration: Vec<Vec<f64>>,
    /// Per story: drift (m), actuator force (N; zeros without actuator), coupled error (m).
    pub drift: Vec<Vec<f64>>,
    pub force: Vec<Vec<f64>>,
    pub coupled_error: Vec<Vec<f64>>,
    pub summary: RunSummary,
}

/// The default output root: `<workspace>/target/experiments`.
pub fn default_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap_or(Path::new("."))
        .join("target")
        .join("experiments")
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

/// Validates every file first, then runs each experiment.
pub fn run_experiments(paths: &[PathBuf], opts: &RunOptions) -> Result<Vec<Completed>, Error> {
    let exps: Vec<Experiment> = paths
        .iter()
        .map(|p| config::load(p))
        .collect::<Result<_, _>>()?;
    let several = exps.len() > 1;
    let mut names = std::collections::HashSet::new();
    for e in &exps {
        if several && opts.out.is_none() && !names.insert(e.name.clone()) {
            return Err(Error::Config(config::ConfigError {
                file: e.source.clone(),
                line: 1,
                column: 1,
                field: "name".into(),
                kind: config::ConfigErrorKind::Reference,
                message: format!("two experiment files are named `{}`", e.name),
                hint: Some("each experiment needs its own output folder".into()),
            }));
        }
    }
    exps.iter()
        .map(|e| run_experiment(e, &output_dir(opts, &e.name, several), opts))
        .collect()
}

/// The truth/nominal model of an experiment.
pub fn nominal_model(exp: &Experiment) -> Result<StructuralModel, Error> {
    let b = crate::model::nominal_building(exp)?;
    crate::model::structural_model(exp, &b)
}

/// Simulates one designed controller on `model` under `sig`; returns the histories
/// [q (n); a_abs (n); drift (n); force (nu)] as signals over time.
pub fn simulate(
    exp: &Experiment,
    model: &StructuralModel,
    d: &Designed,
    sig: &Signals,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), Error> {
    let run = format!("{}@{}", d.spec.name, sig.name);
    let bf = crate::model::bf_column(exp);
    let cl =
        closed::physical_loop(model, &bf, d.feedback()).map_err(|detail| Error::Simulation {
            run: run.clone(),
            detail,
        })?;
    let h = lsim(
        &cl,
        &sig.channels(),
        sig.dt,
        None,
        Hold::Foh,
        &SimRecord::Outputs,
    )
    .map_err(|e| Error::Simulation {
        run: run.clone(),
        detail: e.to_string(),
    })?;
    Ok((h.t, h.signals))
}

fn metric_err(run: &str) -> impl Fn(plumb_structure::StructureError) -> Error + '_ {
    move |e| Error::NonFinite {
        what: format!("run `{run}` histories"),
        detail: e.to_string(),
    }
}

/// Peak absolute value of each signal (plumb-structure's `metrics::peaks`).
pub(crate) fn peaks(h: &[Vec<f64>], run: &str) -> Result<Vec<f64>, Error> {
    plumb_structure::metrics::peaks(h, "closed-loop history").map_err(metric_err(run))
}

/// RMS of each signal (plumb-structure's `metrics::rms`).
fn rms(h: &[Vec<f64>], run: &str) -> Result<Vec<f64>, Error> {
    plumb_structure::metrics::rms(h, "closed-loop history").map_err(metric_err(run))
}

/// Splits closed-loop output histories into per-floor / per-story quantities.
pub fn split_histories(exp: &Experiment, signals: Vec<Vec<f64>>) -> (Hist, Hist, Hist, Hist) {
    let n = exp.structure.nfloors();
    let mut it = signals.into_iter();
    let disp: Vec<Vec<f64>> = it.by_ref().take(n).collect();
    let acc: Vec<Vec<f64>> = it.by_ref().take(n).collect();
    let drift: Vec<Vec<f64>> = it.by_ref().take(n).collect();
    let forces: Vec<Vec<f64>> = it.collect();
    let len = disp.first().map_or(0, Vec::len);
    let mut force = vec![vec![0.0; len]; n];
    for (j, s) in exp.actuators.stories.iter().enumerate() {
        if let Some(f) = forces.get(j) {
            force[s - 1] = f.clone();
        }
    }
    (disp, acc, drift, force)
}

/// (I + alpha T) q at each time.
pub fn coupled_error(
    exp: &Experiment,
    disp: &[Vec<f64>],
    run: &str,
) -> Result<Vec<Vec<f64>>, Error> {
    plumb_sync::coupled_error_history(disp, &crate::design::alpha_of(&exp.regulated.alpha)).map_err(
        |e| Error::NonFinite {
            what: format!("run `{run}` coupled error"),
            detail: e.to_string(),
        },
    )
}

fn run_one(
    exp: &Experiment,
    model: &StructuralModel,
    d: &Designed,
    sig: &Signals,
) -> Result<RunResult, Error> {
    let (t, signals) = simulate(exp, model, d, sig)?;
    let (disp, acc, drift, force) = split_histories(exp, signals);
    let run = format!("{}@{}", d.spec.name, sig.name);
    let ce = coupled_error(exp, &disp, &run)?;
    let peak_drift = peaks(&drift, &run)?;
    let opts = DriftCheckOptions {
        cd: exp.drift_check.cd,
        limit_ratio: exp.drift_check.limit_ratio,
    };
    let checks = drift_check(&peak_drift, &exp.structure.heights_m, &opts).map_err(|e| {
        Error::NonFinite {
            what: format!("run `{run}` drift check"),
            detail: e.to_string(),
        }
    })?;
    let summary = RunSummary {
        controller: d.spec.name.clone(),
        excitation: sig.name.clone(),
        peak_displacement_m: peaks(&disp, &run)?,
        peak_drift_m: peak_drift,
        peak_abs_acceleration_mps2: peaks(&acc, &run)?,
        peak_force_n: peaks(&force, &run)?,
        rms_displacement_m: rms(&disp, &run)?,
        peak_coupled_error_m: peaks(&ce, &run)?,
        drift_check: checks
            .iter()
            .map(|c| DriftCheckRow {
                story: c.story,
                height_m: exp.structure.heights_m[c.story - 1],
                elastic_drift_m: c.elastic_drift,
                inelastic_drift_m: c.inelastic_drift,
                allowed_m: c.allowed,
                ratio: c.ratio,
                passes: c.passes,
            })
            .collect(),
        history_file: exp
            .write_csv
            .then(|| format!("histories/{}__{}.csv", d.spec.name, sig.name)),
    };
    Ok(RunResult {
        controller: d.spec.name.clone(),
        excitation: sig.name.clone(),
        t,
        displacement: disp,
        acceleration: acc,
        drift,
        force,
        coupled_error: ce,
        summary,
    })
}

fn control_unit(exp: &Experiment) -> String {
    let u = exp.actuators.unit_n;
    if u == 1e6 {
        "MN".into()
    } else if u == 1e3 {
        "kN".into()
    } else if u == 1.0 {
        "N".into()
    } else {
        format!("{u} N")
    }
}

fn write_systems(
    exp: &Experiment,
    model: &StructuralModel,
    designs: &[Designed],
    stage: &Staging,
) -> Result<Vec<ControllerSummary>, Error> {
    let cu = control_unit(exp);
    let su = exp.sensors.kind.unit();
    let unit = |n: &String| unit_of(n, su, &cu);
    let mut out = Vec::new();
    for d in designs {
        let (mut cf, mut pf) = (None, None);
        if let (Some(p), Some(k)) = (&d.plant, &d.controller) {
            let pfile = format!("plants/{}.json", d.spec.name);
            let sf = SystemFile::new(
                &d.spec.name,
                &format!(
                    "generalised plant of controller `{}`: inputs [w; u], outputs [z; y]; x = [q (m); q' (m/s)] relative to the ground",
                    d.spec.name
                ),
                p,
                model.names.states.clone(),
                p.input_names.iter().map(unit).collect(),
                p.output_names.iter().map(unit).collect(),
                Some(d.nmeas),
                Some(d.ncon),
            );
            output::write_json(&stage.path(&pfile)?, &sf)?;
            let kfile = format!("controllers/{}.json", d.spec.name);
            let meas: Vec<String> = p.output_names[p.noutputs() - d.nmeas..].to_vec();
            let ctrl: Vec<String> = p.input_names[p.ninputs() - d.ncon..].to_vec();
            let k = k
                .clone()
                .with_input_names(meas.clone())
                .and_then(|k| k.with_output_names(ctrl.clone()))
                .map_err(|e| Error::Design {
                    controller: d.spec.name.clone(),
                    detail: e.to_string(),
                })?;
            let kf = SystemFile::new(
                &d.spec.name,
                &format!(
                    "controller `{}` ({}): u = K y, positive feedback, in the plant's units",
                    d.spec.name,
                    d.spec.kind.as_str()
                ),
                &k,
                (1..=k.nstates()).map(|i| format!("xk{i}")).collect(),
                meas.iter().map(unit).collect(),
                ctrl.iter().map(unit).collect(),
                None,
                None,
            );
            output::write_json(&stage.path(&kfile)?, &kf)?;
            cf = Some(kfile);
            pf = Some(pfile);
        }
        out.push(ControllerSummary {
            name: d.spec.name.clone(),
            kind: d.spec.kind.as_str().into(),
            sync: d.spec.sync,
            robust: d.spec.robust,
            gamma: d.gamma,
            gamma_opt: d.gamma_opt,
            achieved_hinf_norm: d.achieved_hinf_norm,
            closed_loop_stable: Some(d.closed_loop_stable),
            controller_file: cf,
            plant_file: pf,
            controller_states: d.controller.as_ref().map(|k| k.nstates()),
        });
    }
    Ok(out)
}

fn write_history(stage: &Staging, r: &RunResult) -> Result<(), Error> {
    let Some(file) = &r.summary.history_file else {
        return Ok(());
    };
    let n = r.displacement.len();
    let mut header = vec!["time_s".to_owned()];
    let mut cols = vec![r.t.clone()];
    for (prefix, unit, data) in [
        ("disp_floor", "m", &r.displacement),
        ("drift_story", "m", &r.drift),
        ("acc_abs_floor", "mps2", &r.acceleration),
        ("force_story", "N", &r.force),
        ("coupled_error_story", "m", &r.coupled_error),
    ] {
        for i in 0..n {
            header.push(format!("{prefix}{}_{unit}", i + 1));
            cols.push(data[i].clone());
        }
    }
    output::write_csv(&stage.path(file)?, &header, &cols)?;
    Ok(())
}

/// Runs one validated experiment into `dest` (atomically).
pub fn run_experiment(
    exp: &Experiment,
    dest: &Path,
    opts: &RunOptions,
) -> Result<Completed, Error> {
    let start = Instant::now();
    let show = opts.progress && !opts.quiet;
    // Everything that can fail on input comes first: model, records.
    let building = crate::model::nominal_building(exp)?;
    let modal = building.modal().map_err(|e| Error::Structure {
        context: "modal analysis".into(),
        source: e,
    })?;
    let model = crate::model::structural_model(exp, &building)?;
    let signals: Vec<Signals> = exp
        .excitations
        .iter()
        .map(|e| excite::signals(exp, e))
        .collect::<Result<_, _>>()?;

    // Designs (in parallel).
    let shaping = Shaping::of(exp);
    let pb = progress::bar(show, exp.controllers.len() as u64, "design");
    let designs: Vec<Designed> = exp
        .controllers
        .par_iter()
        .map(|c| {
            let d = design::design(exp, &model, c, &shaping);
            pb.inc(1);
            d
        })
        .collect::<Result<_, _>>()?;
    pb.finish_and_clear();

    // Runs.
    let pairs: Vec<(usize, &Signals)> = exp
        .excitations
        .iter()
        .zip(&signals)
        .flat_map(|(e, s)| {
            e.controllers
                .iter()
                .filter_map(|c| designs.iter().position(|d| &d.spec.name == c))
                .map(move |i| (i, s))
        })
        .collect();
    let pb = progress::bar(show, pairs.len() as u64, "runs");
    let runs: Vec<RunResult> = pairs
        .par_iter()
        .map(|(i, s)| {
            let r = run_one(exp, &model, &designs[*i], s);
            pb.inc(1);
            r
        })
        .collect::<Result<_, _>>()?;
    pb.finish_and_clear();

    let mc = match &exp.monte_carlo {
        Some(m) => Some(sweeps::monte_carlo(
            exp, &building, &designs, &signals, m, show,
        )?),
        None => None,
    };
    let tradeoff = match &exp.tradeoff {
        Some(t) => Some(sweeps::tradeoff(exp, &model, &signals, t, show)?),
        None => None,
    };

    // Write.
    let stage = Staging::new(dest)?;
    let controllers = write_systems(exp, &model, &designs, &stage)?;
    for r in &runs {
        write_history(&stage, r)?;
    }
    let figure_files = figures::draw_all(exp, &runs, mc.as_ref(), tradeoff.as_ref(), &stage)?;
    let summary = Summary {
        experiment: exp.name.clone(),
        description: exp.description.clone(),
        config_file: exp.source.display().to_string(),
        structure: StructureSummary {
            nfloors: exp.structure.nfloors(),
            natural_frequencies_rad_s: modal.frequencies_rad_s.clone(),
            damping_ratios: modal.damping_ratios.clone(),
            masses_kg: exp.structure.masses_kg.clone(),
            stiffnesses_n_per_m: exp.structure.stiffnesses_n_per_m.clone(),
            heights_m: exp.structure.heights_m.clone(),
        },
        controllers,
        runs: runs.iter().map(|r| r.summary.clone()).collect(),
        monte_carlo: mc.map(|m| m.summary),
        tradeoff,
        figures: figure_files.clone(),
    };
    output::write_json(&stage.path("summary.json")?, &summary)?;
    let md = report::markdown(exp, &summary, &signals, &figure_files);
    std::fs::write(stage.path("report.md")?, md).map_err(|e| {
        Error::Output(output::OutputError::Io {
            path: stage.dir().join("report.md"),
            source: e,
        })
    })?;
    let out_dir = stage.commit()?;
    let seconds = start.elapsed().as_secs_f64();
    let screen_summary = report::screen(exp, &summary, &out_dir, seconds);
    Ok(Completed {
        name: exp.name.clone(),
        out_dir,
        summary,
        seconds,
        screen_summary,
    })
}

/// Whether a controller reads the full state (for sweeps re-using designs).
pub fn measured_of(d: &Designed) -> Measured {
    d.measured
}
