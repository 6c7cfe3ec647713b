//! report.md's section on the runs through real devices and on the yielding building: the
//! device model, its capacity, the integrator, and per run the largest residual drift and
//! the hysteretic energy dissipated by the stories.

use std::fmt::Write;

use crate::config::Experiment;
use crate::summary::Summary;

/// A force in kN (given in N).
fn kn(x: f64) -> String {
    format!("{:.1}", 1e-3 * x)
}

/// A length in mm (given in m).
fn mm(x: f64) -> String {
    format!("{:.2}", 1e3 * x)
}

/// An energy in kJ (given in J).
fn kj(x: f64) -> String {
    format!("{:.2}", 1e-3 * x)
}

/// The section, empty when every run is linear.
pub fn section(exp: &Experiment, s: &Summary) -> String {
    let runs: Vec<_> = s
        .runs
        .iter()
        .filter(|r| r.is_ok() && r.integrator != "exact_foh")
        .collect();
    if runs.is_empty() {
        return String::new();
    }
    let mut m = String::new();
    let _ = writeln!(m, "## Devices and yielding stories\n");
    let _ = writeln!(
        m,
        "Runs through real devices or on the yielding building, integrated by plumb-sim's evaluation loop (rtol {:e}, atol {:e}). Capacity: the force the actuator commands are clipped to (per story, kN). Residual drift: the mean drift over the last {} of the run, after {} of rest; hysteretic energy: the energy the yielding stories dissipated (kJ, all stories).\n",
        exp.evaluation.rtol,
        exp.evaluation.atol,
        exp.yielding
            .as_ref()
            .map_or("-".into(), |y| format!("{} s", y.residual_window_s)),
        exp.yielding
            .as_ref()
            .map_or("-".into(), |y| format!("{} s", y.free_vibration_s)),
    );
    let _ = writeln!(
        m,
        "| run | building | device | capacity (kN) | integrator | max peak drift (mm) | max residual drift (mm) | hysteretic energy (kJ) |"
    );
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|");
    for r in runs {
        let cap = r
            .actuator_capacity_n
            .as_ref()
            .and_then(|c| c.iter().flatten().copied().reduce(f64::max))
            .map_or("unlimited".into(), kn);
        let peak = r.peak_drift_m.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let residual = r.residual_drift_m.as_ref().map_or("-".into(), |v| {
            mm(v.iter().fold(0.0_f64, |a, x| a.max(x.abs())))
        });
        let energy = r
            .hysteretic_energy_j
            .as_ref()
            .map_or("-".into(), |v| kj(v.iter().sum()));
        let _ = writeln!(
            m,
            "| {}@{} | {} | {} | {cap} | {} | {} | {residual} | {energy} |",
            r.controller,
            r.excitation,
            r.building,
            r.actuator_model,
            r.integrator,
            mm(peak)
        );
    }
    let _ = writeln!(m);
    for c in &s.controllers {
        let Some(z) = &c.mr_damper else { continue };
        let why = match z.rule.as_str() {
            "capacity" => format!(
                "sized by plumb's rule to 75 % of the actuator capacity, {} kN",
                kn(z.reference_force_n.unwrap_or(0.0) / 0.75)
            ),
            "story_shear" => format!(
                "sized by plumb's rule to 10 % of the smallest story shear at 1 % drift, {} kN",
                kn(z.reference_force_n.unwrap_or(0.0) / 0.1)
            ),
            "parameters" => "its force coefficients as given".into(),
            _ => "`scale` as given".into(),
        };
        let _ = writeln!(
            m,
            "MR dampers of `{}` (clipped-optimal, primary `{}`): Spencer et al. (1997) x {:.4} ({why}); peak force at v_max in the 2.5 Hz, 1.5 cm test: {} kN. Their loop is stable whenever the building is (the dampers only dissipate); gamma and the primary's norms are not theirs.\n",
            c.name,
            c.primary.as_deref().unwrap_or("-"),
            z.scale,
            kn(z.peak_force_at_v_max_n)
        );
    }
    m
}
