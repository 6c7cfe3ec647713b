//! Excitation signals of a run: ground acceleration, the unmodelled input f(t) and sensor
//! noise, all sampled on one time grid.

use plumb_excitation::stochastic as st;
use plumb_excitation::uncertainty::{sensor_noise, UnmodelledInput};
use plumb_excitation::Record;

use crate::config::{Excitation, Experiment, Filter, Motion};
use crate::summary::ExcitationSummary;
use crate::Error;

/// The sampled inputs of one excitation.
#[derive(Debug, Clone)]
pub struct Signals {
    pub name: String,
    /// Human-readable description for the report.
    pub description: String,
    pub dt: f64,
    /// Ground acceleration, m/s^2, sample k at t = k dt.
    pub ground: Vec<f64>,
    /// f(t), when the unmodelled input acts.
    pub f: Option<Vec<f64>>,
    /// One noise signal per sensor (unit-less; the sensor's noise gain multiplies it), when
    /// sensor noise acts.
    pub noise: Option<Vec<Vec<f64>>>,
}

impl Signals {
    pub fn len(&self) -> usize {
        self.ground.len()
    }
    pub fn is_empty(&self) -> bool {
        self.ground.is_empty()
    }
}

fn perr(name: &str) -> impl Fn(plumb_excitation::ParameterError) -> Error + '_ {
    move |e| Error::Excitation {
        excitation: name.to_owned(),
        detail: e.to_string(),
    }
}

fn xerr(name: &str) -> impl Fn(plumb_excitation::RecordError) -> Error + '_ {
    move |e| Error::Excitation {
        excitation: name.to_owned(),
        detail: e.to_string(),
    }
}

/// The ground motion of an excitation and its description.
pub fn ground_motion(e: &Excitation) -> Result<(Record, String), Error> {
    match &e.motion {
        Motion::Record {
            record,
            description,
        } => Ok((record.clone(), description.clone())),
        Motion::Harmonic {
            amplitude_mps2,
            omega_rad_s,
            duration_s,
            dt_s,
        } => {
            let n = (duration_s / dt_s).round() as usize + 1;
            let a: Vec<f64> = (0..n)
                .map(|k| amplitude_mps2 * (omega_rad_s * k as f64 * dt_s).sin())
                .collect();
            let r = Record::new(e.name.clone(), *dt_s, a).map_err(xerr(&e.name))?;
            Ok((
                r,
                format!("harmonic {amplitude_mps2} m/s^2 sin({omega_rad_s} t), {duration_s} s"),
            ))
        }
        Motion::Stochastic {
            filter,
            envelope,
            envelope_kind,
            grid,
            pga_mps2,
            duration_s,
            dt_s,
            seed,
        } => {
            // Filtered white noise, then scaled to the target PGA.
            let r = filtered_noise(filter, *envelope, *grid, *seed)
                .map_err(perr(&e.name))?
                .scaled_to_pga(*pga_mps2)
                .map_err(xerr(&e.name))?;
            let (what, omega_g, zeta_g) = filter.describe();
            Ok((
                r,
                format!(
                    "{what} ground motion (wg {omega_g} rad/s, zeta_g {zeta_g}), {envelope_kind:?} envelope, PGA {pga_mps2} m/s^2, {duration_s} s at {dt_s} s, seed {seed}"
                ),
            ))
        }
    }
}

/// Filtered white noise at unit intensity (plumb-excitation: exact discrete equivalent,
/// stationary start), modulated by the envelope.
pub fn filtered_noise(
    filter: &Filter,
    envelope: st::Envelope,
    grid: st::TimeGrid,
    seed: u64,
) -> Result<Record, plumb_excitation::ParameterError> {
    let opts = st::FilteredNoiseOptions::default().with_envelope(envelope);
    match filter {
        Filter::KanaiTajimi(kt) => st::kanai_tajimi_with(kt, grid, &opts, seed),
        Filter::CloughPenzien(cp) => st::clough_penzien_with(cp, grid, &opts, seed),
    }
}

impl Filter {
    /// The model's name and its ground filter's frequency (rad/s) and damping.
    pub fn describe(&self) -> (&'static str, f64, f64) {
        match self {
            Filter::KanaiTajimi(kt) => ("Kanai-Tajimi", kt.omega_g, kt.zeta_g),
            Filter::CloughPenzien(cp) => ("Clough-Penzien", cp.omega_g, cp.zeta_g),
        }
    }
}

/// `amplitude sin(omega t)` for a sine, the input's own description otherwise.
fn describe(f: &UnmodelledInput) -> String {
    match f {
        UnmodelledInput::Sine {
            amplitude, omega, ..
        } => format!("{amplitude} sin({omega} t)"),
        other => format!("{other:?}"),
    }
}

/// All input signals of an excitation.
pub fn signals(exp: &Experiment, e: &Excitation) -> Result<Signals, Error> {
    let (r, mut description) = ground_motion(e)?;
    let n = r.len();
    let dt = r.dt;
    let f = if e.unmodelled {
        let input = &exp.unmodelled.input;
        description.push_str(&format!("; with f(t) = {}", describe(input)));
        Some(
            input
                .sample(st::TimeGrid { dt, n })
                .map_err(perr(&e.name))?,
        )
    } else {
        None
    };
    let noise = if e.sensor_noise_rms > 0.0 {
        let ny = exp.sensors.len();
        description.push_str(&format!(
            "; sensor noise rms {} (seed {})",
            e.sensor_noise_rms, e.noise_seed
        ));
        Some(sensor_noise(&vec![e.sensor_noise_rms; ny], n, e.noise_seed).map_err(perr(&e.name))?)
    } else {
        None
    };
    Ok(Signals {
        name: e.name.clone(),
        description,
        dt,
        ground: r.accel_mps2,
        f,
        noise,
    })
}

/// An excitation as summary.json gives it: name, description, step, length and the peak
/// ground acceleration simulated.
pub fn summary(sig: &Signals) -> ExcitationSummary {
    ExcitationSummary {
        name: sig.name.clone(),
        description: sig.description.clone(),
        dt_s: sig.dt,
        duration_s: sig.dt * sig.len().saturating_sub(1) as f64,
        pga_mps2: sig.ground.iter().fold(0.0, |m, a| m.max(a.abs())),
    }
}
