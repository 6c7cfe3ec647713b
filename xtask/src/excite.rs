//! Excitation signals of a run: ground acceleration, the unmodelled input f(t) and sensor
//! noise, all sampled on one time grid.

use plumb_excitation::uncertainty::{sensor_noise, UnmodelledInput};
use plumb_excitation::Record;

use crate::config::{
    Envelope, ExcitationSpec, Experiment, GroundMotion, RecordScaling, StochasticModel,
};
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
    /// f(t) (zeros when the unmodelled input does not act).
    pub f: Vec<f64>,
    /// One noise signal per sensor (unit-less; the sensor's noise gain multiplies it).
    pub noise: Vec<Vec<f64>>,
}

impl Signals {
    pub fn len(&self) -> usize {
        self.ground.len()
    }
    pub fn is_empty(&self) -> bool {
        self.ground.is_empty()
    }
    /// Input channels in the closed loop's order: [a_g; v_1..v_ny; f].
    pub fn channels(&self) -> Vec<&[f64]> {
        let mut c: Vec<&[f64]> = vec![&self.ground];
        c.extend(self.noise.iter().map(Vec::as_slice));
        c.push(&self.f);
        c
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

/// Reads and transforms the ground motion of an excitation.
pub fn ground_motion(e: &ExcitationSpec) -> Result<(Record, String), Error> {
    match &e.motion {
        GroundMotion::Record {
            path,
            scaling,
            window_s,
            dt_s,
        } => {
            let mut r = Record::read(path, &Default::default()).map_err(xerr(&e.name))?;
            let mut desc = format!(
                "record {} (PGA {:.4} m/s^2 = {:.4} g, dt {} s, {:.2} s)",
                path.file_name()
                    .map(|s| s.to_string_lossy())
                    .unwrap_or_default(),
                r.pga(),
                r.pga_g(),
                r.dt,
                r.duration()
            );
            if let Some(dt) = dt_s {
                r = r.resampled(*dt).map_err(xerr(&e.name))?;
                desc.push_str(&format!(", resampled to {dt} s"));
            }
            if let Some((t0, t1)) = window_s {
                r = r.window(*t0, *t1).map_err(xerr(&e.name))?;
                desc.push_str(&format!(", window {t0}-{t1} s"));
            }
            match scaling {
                RecordScaling::Factor(f) if *f == 1.0 => desc.push_str(", unscaled"),
                RecordScaling::Factor(f) => {
                    r = r.scaled(*f).map_err(xerr(&e.name))?;
                    desc.push_str(&format!(", scaled by {f}"));
                }
                RecordScaling::PgaMps2(p) => {
                    r = r.scaled_to_pga(*p).map_err(xerr(&e.name))?;
                    desc.push_str(&format!(", scaled to PGA {p:.4} m/s^2"));
                }
            }
            Ok((r, desc))
        }
        GroundMotion::Harmonic {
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
        GroundMotion::Stochastic { .. } => stochastic(e),
    }
}

/// Filtered white noise (plumb-excitation: Kanai-Tajimi or Clough-Penzien, exact discrete
/// equivalent, stationary start), modulated by the envelope, then scaled to the target PGA.
/// Envelopes: Saragoni-Hart with Boore's (2003) eps = 0.2, eta = 0.05, tn = duration; Jennings
/// with t1 = 0.1 T, t2 = 0.4 T and decay to 5 % at T.
fn stochastic(e: &ExcitationSpec) -> Result<(Record, String), Error> {
    use plumb_excitation::stochastic as st;
    let GroundMotion::Stochastic {
        model,
        pga_mps2,
        duration_s,
        dt_s,
        seed,
        omega_g,
        zeta_g,
        omega_f,
        zeta_f,
        envelope,
    } = &e.motion
    else {
        unreachable!("called for stochastic motions only")
    };
    let perr = |x: plumb_excitation::ParameterError| Error::Excitation {
        excitation: e.name.clone(),
        detail: x.to_string(),
    };
    let t = *duration_s;
    let env = match envelope {
        Envelope::None => st::Envelope::None,
        Envelope::SaragoniHart => st::Envelope::saragoni_hart_boore(0.2, 0.05, t).map_err(perr)?,
        Envelope::Jennings => st::Envelope::Jennings {
            t1: 0.1 * t,
            t2: 0.4 * t,
            c: -(0.05f64).ln() / (0.6 * t),
        },
    };
    let grid = st::TimeGrid::new(*dt_s, t).map_err(perr)?;
    let opts = st::FilteredNoiseOptions {
        envelope: env,
        ..Default::default()
    };
    let (r, what) = match model {
        StochasticModel::KanaiTajimi => {
            let kt = st::KanaiTajimi {
                omega_g: *omega_g,
                zeta_g: *zeta_g,
                s0: 1.0,
            };
            (
                st::kanai_tajimi(&kt, grid, &opts, *seed).map_err(perr)?,
                "Kanai-Tajimi",
            )
        }
        StochasticModel::CloughPenzien => {
            let cp = st::CloughPenzien {
                omega_g: *omega_g,
                zeta_g: *zeta_g,
                omega_f: *omega_f,
                zeta_f: *zeta_f,
                s0: 1.0,
            };
            (
                st::clough_penzien(&cp, grid, &opts, *seed).map_err(perr)?,
                "Clough-Penzien",
            )
        }
    };
    let r = r.scaled_to_pga(*pga_mps2).map_err(xerr(&e.name))?;
    Ok((
        r,
        format!(
            "{what} ground motion (wg {omega_g} rad/s, zeta_g {zeta_g}), {envelope:?} envelope, PGA {pga_mps2} m/s^2, {t} s at {dt_s} s, seed {seed}"
        ),
    ))
}

/// All input signals of an excitation.
pub fn signals(exp: &Experiment, e: &ExcitationSpec) -> Result<Signals, Error> {
    let (r, mut description) = ground_motion(e)?;
    let n = r.len();
    let dt = r.dt;
    let um = &exp.unmodelled;
    let f: Vec<f64> = if e.unmodelled {
        description.push_str(&format!(
            "; with f(t) = {} sin({} t)",
            um.amplitude, um.omega_rad_s
        ));
        UnmodelledInput::Sine {
            amplitude: um.amplitude,
            omega: um.omega_rad_s,
            phase: 0.0,
        }
        .sample(plumb_excitation::stochastic::TimeGrid { dt, n })
        .map_err(perr(&e.name))?
    } else {
        vec![0.0; n]
    };
    let ny = exp.sensors.floors.len();
    let noise = if e.sensor_noise_rms > 0.0 {
        sensor_noise(&vec![e.sensor_noise_rms; ny], n, e.noise_seed).map_err(perr(&e.name))?
    } else {
        vec![vec![0.0; n]; ny]
    };
    if e.sensor_noise_rms > 0.0 {
        description.push_str(&format!(
            "; sensor noise rms {} (seed {})",
            e.sensor_noise_rms, e.noise_seed
        ));
    }
    Ok(Signals {
        name: e.name.clone(),
        description,
        dt,
        ground: r.accel_mps2,
        f,
        noise,
    })
}
