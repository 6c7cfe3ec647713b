//! The experiment's data files: controllers and plants as JSON, run histories as CSV.

use plumb_structure::StructuralModel;

use crate::closed_loop::RunLoop;
use crate::config::Experiment;
use crate::criteria::{self, Counts};
use crate::design::Designed;
use crate::freq::{self, FrequencyResponse};
use crate::output::{self, Staging};
use crate::run::RunResult;
use crate::summary::{ControllerSummary, SystemFile};
use crate::units::Assessed;
use crate::Error;

/// A unit as a file-name-safe suffix: `m/s^2` -> `mps2`, `m/s` -> `mps`.
pub fn unit_suffix(unit: &str) -> String {
    unit.replace("/s^2", "ps2").replace("/s", "ps")
}

/// What the designs contribute to the outputs: the controllers' summaries and their
/// `controllers/<name>.json` and `plants/<name>.json` files (file name, content), in order;
/// each controller's devices, sensors and order (criteria J15-J17) and the curves of the
/// `frequency_response` figures, in figure order.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct DesignOutputs {
    pub controllers: Vec<ControllerSummary>,
    pub files: Vec<(String, SystemFile)>,
    pub counts: Vec<Counts>,
    pub frequency_responses: Vec<FrequencyResponse>,
}

/// Writes the design files into the output folder.
pub fn write_designs(stage: &Staging, d: &DesignOutputs) -> Result<(), Error> {
    for (file, content) in &d.files {
        output::write_json(&stage.path(file)?, content)?;
    }
    Ok(())
}

/// The controllers' summaries, the controller and plant files of every design, their counts
/// and the frequency responses of their nominal closed loops `loops` (one per design). A
/// design that failed (`design_failures`, one per design) has a summary of status `failed`
/// with the message, and no files.
pub fn designs(
    exp: &Experiment,
    model: &StructuralModel,
    designs: &[Designed],
    assessed: &[Assessed],
    design_failures: &[Option<String>],
    loops: &[RunLoop],
) -> Result<DesignOutputs, Error> {
    let mut out = Vec::new();
    let mut files = Vec::new();
    for (d, a) in designs.iter().zip(assessed) {
        let c = &exp.controllers[d.index];
        if let Some(why) = &design_failures[d.index] {
            out.push(failed_summary(exp, d.index, why));
            continue;
        }
        // A clipped-optimal controller's numbers are its own loop's, through the dampers:
        // the primary's gamma, optimum and norm belong to the primary's linear loop.
        let primary = match c.design {
            crate::config::Design::ClippedOptimal { primary } => {
                Some(exp.controllers[primary].name.clone())
            }
            _ => None,
        };
        let own = primary.is_none();
        let (mut cf, mut pf) = (None, None);
        if let (Some(p), Some(k)) = (&d.plant, &d.controller) {
            let pfile = format!("plants/{}.json", c.name);
            let sf = SystemFile::new(
                &c.name,
                &format!(
                    "generalised plant of controller `{}`: inputs [w; u], outputs [z; y]; x = [q (m); q' (m/s)] relative to the ground",
                    c.name
                ),
                &p.sys,
                model.names.states.clone(),
                p.input_units.clone(),
                p.output_units.clone(),
                Some(p.nmeas),
                Some(p.ncon),
            );
            files.push((pfile.clone(), sf));
            let kfile = format!("controllers/{}.json", c.name);
            let k = k
                .clone()
                .with_input_names(p.measurement_names().to_vec())
                .and_then(|k| k.with_output_names(p.control_names().to_vec()))
                .map_err(|e| Error::NotAvailable {
                    what: format!("controller `{}` names: {e}", c.name),
                })?;
            let mut kf = SystemFile::new(
                &c.name,
                &format!(
                    "controller `{}` ({}): u = K y, positive feedback, in the plant's units",
                    c.name,
                    c.design.keyword()
                ),
                &k,
                (1..=k.nstates()).map(|i| format!("xk{i}")).collect(),
                p.measurement_units().to_vec(),
                p.control_units().to_vec(),
                Some(k.ninputs()),
                Some(k.noutputs()),
            );
            kf.sign_convention = Some(
                "u = K y: positive feedback, the controls u (outputs) from the measurements y (inputs), in the plant's units".into(),
            );
            kf.discrete = d.digital.as_ref().map(crate::summary::DiscreteFile::new);
            files.push((kfile.clone(), kf));
            cf = Some(kfile);
            pf = Some(pfile);
        }
        out.push(ControllerSummary {
            name: c.name.clone(),
            kind: c.design.keyword().into(),
            status: crate::summary::RunStatus::Ok,
            message: None,
            primary,
            mr_damper: mr_sizing(c),
            sync: c.sync,
            robust: c.robust,
            gamma: d.gamma.filter(|_| own),
            gamma_opt: d.gamma_opt.filter(|_| own),
            achieved_hinf_norm: d.achieved_hinf_norm.filter(|_| own),
            closed_loop_stable: Some(a.closed_loop_stable),
            controller_file: cf,
            plant_file: pf,
            controller_states: d.controller.as_ref().map(|k| k.nstates()),
            fastest_pole_rad_s: d.fastest_pole,
            controller_stable: d.controller_stable,
            conditioning: d.conditioning.clone().filter(|_| own),
            reduction: d.reduction.clone().filter(|_| own),
            digital: d
                .digital
                .as_ref()
                .map(|dc| crate::buildable::digital_summary(dc, d.sampled_spectral_radius)),
            stability_rate: a.fragility.as_ref().map(|f| f.stability_rate),
            destabilising_perturbation: a
                .fragility
                .as_ref()
                .and_then(|f| f.destabilising_perturbation.clone()),
            fragility: a.fragility.clone(),
            mu_peak: a.mu.as_ref().map(|m| m.mu_peak),
            stability_radius: a.mu.as_ref().map(|m| m.stability_radius),
            mu: a.mu.clone(),
            // a clipped_optimal controller's are its primary's: not its own
            robustly_stable: d
                .robustness
                .as_ref()
                .filter(|_| own)
                .map(|r| r.robustly_stable),
            robustness: d.robustness.clone().filter(|_| own),
            effort_weight: d.effort.as_ref().filter(|_| own).map(|e| e.effort_weight),
            effort: d.effort.clone().filter(|_| own),
        });
    }
    Ok(DesignOutputs {
        controllers: out,
        files,
        counts: designs.iter().map(|d| criteria::counts(exp, d)).collect(),
        frequency_responses: freq::all(exp, model, designs, design_failures, loops)?,
    })
}

/// How the MR dampers of controller `c` were sized (None without them).
fn mr_sizing(c: &crate::config::Controller) -> Option<crate::config::MrSizing> {
    match &c.device {
        crate::config::Device::Evaluation(d) => d.mr_sizing.clone(),
        _ => None,
    }
}

/// The summary of controller `index` whose design failed: its status and why, nothing else.
fn failed_summary(exp: &Experiment, index: usize, why: &str) -> ControllerSummary {
    let c = &exp.controllers[index];
    ControllerSummary {
        name: c.name.clone(),
        kind: c.design.keyword().into(),
        status: crate::summary::RunStatus::Failed,
        message: Some(why.to_owned()),
        primary: match c.design {
            crate::config::Design::ClippedOptimal { primary } => {
                Some(exp.controllers[primary].name.clone())
            }
            _ => None,
        },
        mr_damper: mr_sizing(c),
        sync: c.sync,
        robust: c.robust,
        gamma: None,
        gamma_opt: None,
        achieved_hinf_norm: None,
        closed_loop_stable: None,
        controller_file: None,
        plant_file: None,
        controller_states: None,
        fastest_pole_rad_s: None,
        controller_stable: None,
        conditioning: None,
        reduction: None,
        digital: None,
        stability_rate: None,
        destabilising_perturbation: None,
        fragility: None,
        mu_peak: None,
        stability_radius: None,
        robustly_stable: None,
        robustness: None,
        effort_weight: None,
        effort: None,
        mu: None,
    }
}

/// The column name of a signal: `<name>_<unit suffix>` (no spaces).
fn column(name: &str, unit: &str) -> String {
    format!("{name}_{}", unit_suffix(unit).replace(' ', ""))
}

/// Writes `histories/<controller>__<excitation>.csv`: `time_s`, then every signal of every
/// quantity, named `<signal>_<unit>`; after them the floor velocities (`vel_floor<i>_mps`),
/// the ground acceleration (`ground_acceleration_mps2`), the controls
/// (`u_story<j>_<control unit>`) and the measurements (`y_<measurement>_<unit>`).
pub fn history(stage: &Staging, r: &RunResult) -> Result<(), Error> {
    let Some(file) = &r.summary.history_file else {
        return Ok(());
    };
    let h = &r.history;
    let mut header = vec!["time_s".to_owned()];
    let mut cols: Vec<&[f64]> = vec![&h.t];
    for q in &h.quantities {
        for (name, values) in q.names.iter().zip(&q.values) {
            header.push(column(name, &q.unit));
            cols.push(values);
        }
    }
    for (i, v) in h.velocity.iter().enumerate() {
        header.push(column(&format!("vel_floor{}", i + 1), "m/s"));
        cols.push(v);
    }
    if !h.ground.is_empty() {
        header.push(column(plumb_structure::GROUND_INPUT, "m/s^2"));
        cols.push(&h.ground);
    }
    for c in h.controls.iter().chain(&h.measurements) {
        header.push(column(&c.name, &c.unit));
        cols.push(&c.values);
    }
    output::write_csv(&stage.path(file)?, &header, &cols)?;
    Ok(())
}

/// Writes `frequency_responses/<figure>.csv`: `frequency_rad_s`, then one column per curve,
/// `<controller>_<unit>` (`s2` for s^2, `1` for dimensionless).
pub fn frequency_response(
    stage: &Staging,
    exp: &Experiment,
    fr: &crate::freq::FrequencyResponse,
) -> Result<(), Error> {
    let stem = fr.summary.file.trim_end_matches(".svg");
    let mut header = vec!["frequency_rad_s".to_owned()];
    let mut cols = vec![fr.w.clone()];
    let unit = match fr.summary.unit.as_str() {
        "s^2" => "s2",
        u if u.starts_with('1') => "1",
        u => u,
    };
    for (c, sigma) in &fr.curves {
        header.push(column(&exp.controllers[*c].name, unit));
        cols.push(sigma.clone());
    }
    output::write_csv(
        &stage.path(&format!("frequency_responses/{stem}.csv"))?,
        &header,
        &cols,
    )?;
    Ok(())
}
