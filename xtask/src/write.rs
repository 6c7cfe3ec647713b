//! The experiment's data files: controllers and plants as JSON, run histories as CSV.

use plumb_structure::StructuralModel;

use crate::config::Experiment;
use crate::design::Designed;
use crate::output::{self, Staging};
use crate::run::RunResult;
use crate::summary::{ControllerSummary, SystemFile};
use crate::Error;

/// A unit as a file-name-safe suffix: `m/s^2` -> `mps2`, `m/s` -> `mps`.
pub fn unit_suffix(unit: &str) -> String {
    unit.replace("/s^2", "ps2").replace("/s", "ps")
}

/// What the designs contribute to the outputs: the controllers' summaries and their
/// `controllers/<name>.json` and `plants/<name>.json` files (file name, content), in order.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct DesignOutputs {
    pub controllers: Vec<ControllerSummary>,
    pub files: Vec<(String, SystemFile)>,
}

/// Writes the design files into the output folder.
pub fn write_designs(stage: &Staging, d: &DesignOutputs) -> Result<(), Error> {
    for (file, content) in &d.files {
        output::write_json(&stage.path(file)?, content)?;
    }
    Ok(())
}

/// The controllers' summaries and the controller and plant files of every design.
pub fn designs(
    exp: &Experiment,
    model: &StructuralModel,
    designs: &[Designed],
) -> Result<DesignOutputs, Error> {
    let mut out = Vec::new();
    let mut files = Vec::new();
    for d in designs {
        let c = &exp.controllers[d.index];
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
            sync: c.sync,
            robust: c.robust,
            gamma: d.gamma,
            gamma_opt: d.gamma_opt,
            achieved_hinf_norm: d.achieved_hinf_norm,
            closed_loop_stable: Some(d.closed_loop_stable),
            controller_file: cf,
            plant_file: pf,
            controller_states: d.controller.as_ref().map(|k| k.nstates()),
            fastest_pole_rad_s: d.fastest_pole,
            controller_stable: d.controller_stable,
            conditioning: d.conditioning.clone(),
            reduction: d.reduction.clone(),
            digital: d.digital.as_ref().map(crate::buildable::digital_summary),
            stability_rate: d.fragility.as_ref().map(|f| f.stability_rate),
            destabilising_perturbation: d
                .fragility
                .as_ref()
                .and_then(|f| f.destabilising_perturbation.clone()),
            fragility: d.fragility.clone(),
            mu_peak: d.mu.as_ref().map(|m| m.mu_peak),
            stability_radius: d.mu.as_ref().map(|m| m.stability_radius),
            mu: d.mu.clone(),
        });
    }
    Ok(DesignOutputs {
        controllers: out,
        files,
    })
}

/// Writes `histories/<controller>__<excitation>.csv`: `time_s`, then every signal of every
/// quantity, named `<signal>_<unit>`.
pub fn history(stage: &Staging, r: &RunResult) -> Result<(), Error> {
    let Some(file) = &r.summary.history_file else {
        return Ok(());
    };
    let mut header = vec!["time_s".to_owned()];
    let mut cols = vec![r.history.t.clone()];
    for q in &r.history.quantities {
        let unit = unit_suffix(&q.unit);
        for (name, values) in q.names.iter().zip(&q.values) {
            header.push(format!("{name}_{unit}"));
            cols.push(values.clone());
        }
    }
    output::write_csv(&stage.path(file)?, &header, &cols)?;
    Ok(())
}
