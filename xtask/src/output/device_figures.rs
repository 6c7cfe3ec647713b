//! The device figures: hysteresis loops of runs (story force against story drift) and a
//! controller's MR damper under the test conditions of Spencer, Dyke, Sain & Carlson (1997):
//! an imposed 2.5 Hz, 1.5 cm sinusoid at constant voltages 0, 1/3, 2/3 and 1 times V_max
//! (0, 0.75, 1.5, 2.25 V for their damper), force against displacement or velocity.

use std::path::Path;

use crate::config::{Device, Experiment, FigureKind, LoopAxis, Quantity};
use crate::output::plot::{self, Labels, Series};
use crate::run::RunResult;
use crate::Error;

/// Frequency (Hz) and amplitude (m) of the published damper tests.
const TEST_HZ: f64 = 2.5;
const TEST_AMPLITUDE_M: f64 = 0.015;
/// Cycles simulated (the last one is drawn, past the start-up transient) and samples per cycle.
const CYCLES: usize = 3;
const SAMPLES_PER_CYCLE: usize = 400;

/// Draws a `hysteresis` or `mr_damper` figure into `path`.
pub fn draw(
    exp: &Experiment,
    kind: &FigureKind,
    title: &str,
    runs: &[RunResult],
    path: &Path,
) -> Result<(), Error> {
    match kind {
        FigureKind::Hysteresis {
            story,
            runs: which,
            restoring,
        } => hysteresis(exp, *story, which, *restoring, title, runs, path),
        FigureKind::MrDamper {
            controller,
            against,
        } => mr_damper(exp, *controller, *against, title, path),
        _ => Ok(()),
    }
}

fn hysteresis(
    exp: &Experiment,
    story: usize,
    which: &[usize],
    restoring: bool,
    title: &str,
    runs: &[RunResult],
    path: &Path,
) -> Result<(), Error> {
    let j = story - 1;
    let mut unit = "N".to_owned();
    let mut series = Vec::new();
    for &i in which {
        let r = &runs[i];
        // a history left out (by a shard, for a run no output needed) is an error, not a panic
        let missing = || Error::NotAvailable {
            what: format!(
                "figure `{title}`: run `{}` has no history of story {story}",
                crate::run::run_name(exp, r.key)
            ),
        };
        let drift = r
            .history
            .get(Quantity::Drift)
            .values
            .get(j)
            .ok_or_else(missing)?;
        let force: &[f64] = if restoring {
            let y = r
                .devices
                .as_ref()
                .and_then(|d| d.yielding.as_ref())
                .ok_or_else(|| Error::NotAvailable {
                    what: format!(
                        "figure `{title}`: run `{}` has no yielding stories",
                        crate::run::run_name(exp, r.key)
                    ),
                })?;
            y.story_force_n.get(j).ok_or_else(missing)?
        } else {
            let q = r.history.get(Quantity::Force);
            unit = q.unit.clone();
            q.values.get(j).ok_or_else(missing)?
        };
        series.push(Series {
            label: format!(
                "{} ({})",
                exp.controllers[r.key.controller].name, exp.excitations[r.key.excitation].name
            ),
            points: drift.iter().copied().zip(force.iter().copied()).collect(),
            style: Some(crate::output::look::style(exp, r.key.controller)),
        });
    }
    let what = if restoring {
        "restoring force"
    } else {
        "device force"
    };
    let labels = Labels {
        title: if title.is_empty() {
            format!("hysteresis of story {story}: {what} against drift")
        } else {
            title.to_owned()
        },
        x: format!("drift of story {story} (m)"),
        y: format!("{what} of story {story} ({unit})"),
    };
    plot::lines(path, &labels, &series)?;
    Ok(())
}

fn mr_damper(
    exp: &Experiment,
    controller: usize,
    against: LoopAxis,
    title: &str,
    path: &Path,
) -> Result<(), Error> {
    let c = &exp.controllers[controller];
    let damper = match &c.device {
        Device::Evaluation(d) => d.devices.iter().find_map(|d| match d {
            plumb_sim::Device::MrDamper(m) => Some(m.clone()),
            _ => None,
        }),
        _ => None,
    }
    .ok_or_else(|| Error::NotAvailable {
        what: format!("controller `{}` has no MR damper", c.name),
    })?;
    let mut series = Vec::new();
    for k in 0..4 {
        let v = damper.v_max * k as f64 / 3.0;
        let h = damper
            .sinusoid_response(TEST_HZ, TEST_AMPLITUDE_M, v, CYCLES, SAMPLES_PER_CYCLE)
            .map_err(|e| Error::Simulation {
                origin: Box::new(c.origin.clone()),
                run: format!("{} MR damper test at {v} V", c.name),
                detail: e.to_string(),
            })?;
        let sig = |name: &str| h.get(name).unwrap_or(&[]).to_vec();
        let x = match against {
            LoopAxis::Displacement => sig("displacement"),
            LoopAxis::Velocity => sig("velocity"),
        };
        let f = sig("force");
        let last = (CYCLES - 1) * SAMPLES_PER_CYCLE..h.len();
        series.push(Series {
            label: format!("{v:.2} V"),
            points: last.map(|i| (100.0 * x[i], f[i] / 1e3)).collect(),
            style: None,
        });
    }
    let (xl, what) = match against {
        LoopAxis::Displacement => ("displacement (cm)", "force-displacement"),
        LoopAxis::Velocity => ("velocity (cm/s)", "force-velocity"),
    };
    let labels = Labels {
        title: if title.is_empty() {
            format!(
                "MR damper of {}: {what} loops, {TEST_HZ} Hz, {} cm (Spencer et al. 1997 test)",
                c.name,
                100.0 * TEST_AMPLITUDE_M
            )
        } else {
            title.to_owned()
        },
        x: xl.into(),
        y: "damper force (kN)".into(),
    };
    plot::lines(path, &labels, &series)?;
    Ok(())
}
