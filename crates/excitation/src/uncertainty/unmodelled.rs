//! The unmodelled-dynamics input f(t).

use crate::error::{check, finite, non_negative, positive, ParameterError};
use crate::grid::TimeGrid;
use crate::rng::{domain, phase, stream, symmetric_unit};

/// f(t) = amplitude sin(omega t + phase) at `times` (the seed paper: 0.02 sin(10 t)).
pub fn unmodelled_sine(amplitude: f64, omega: f64, phase: f64, times: &[f64]) -> Vec<f64> {
    times
        .iter()
        .map(|t| amplitude * (omega * t + phase).sin())
        .collect()
}

/// Between the knots of a held random input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Piecewise constant: f(t) = v_j on [j tau, (j + 1) tau).
    #[default]
    Hold,
    /// Piecewise linear between v_j at j tau and v_{j+1} at (j + 1) tau.
    Linear,
}

/// An unmodelled-dynamics input f(t).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UnmodelledInput {
    /// f(t) = amplitude sin(omega t + phase).
    Sine {
        amplitude: f64,
        omega: f64,
        phase: f64,
    },
    /// Knot values v_j i.i.d. uniform on [-beta, beta] at t = j tau, `correlation_time` tau,
    /// held or linearly interpolated; |f| <= beta everywhere. Held: variance beta^2 / 3, and
    /// f(t), f(s) are independent when t and s fall in different intervals.
    HeldRandom {
        beta: f64,
        correlation_time: f64,
        interpolation: Interpolation,
        seed: u64,
    },
    /// A random-phase multi-sine: s(t) = sum_{k=1}^{K} cos(omega_k t + phi_k), omega_k evenly
    /// spaced on [omega_min, omega_max] (omega_min alone if K = 1), phi_k i.i.d. uniform on
    /// [0, 2 pi), then scaled so that its peak over the samples is beta. With the piecewise-linear
    /// hold of plumb's simulator, |f| <= beta holds for all t.
    MultiSine {
        beta: f64,
        omega_min: f64,
        omega_max: f64,
        components: usize,
        seed: u64,
    },
}

impl UnmodelledInput {
    /// The seed paper's f(t) = 0.02 sin(10 t).
    pub fn seed_paper() -> UnmodelledInput {
        UnmodelledInput::Sine {
            amplitude: 0.02,
            omega: 10.0,
            phase: 0.0,
        }
    }

    /// The bound on |f|: |amplitude| for a sine, beta otherwise.
    pub fn bound(&self) -> f64 {
        match *self {
            UnmodelledInput::Sine { amplitude, .. } => amplitude.abs(),
            UnmodelledInput::HeldRandom { beta, .. } | UnmodelledInput::MultiSine { beta, .. } => {
                beta
            }
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ParameterError> {
        match *self {
            UnmodelledInput::Sine {
                amplitude,
                omega,
                phase,
            } => {
                finite("amplitude", amplitude)?;
                finite("omega", omega)?;
                finite("phase", phase)
            }
            UnmodelledInput::HeldRandom {
                beta,
                correlation_time,
                ..
            } => {
                non_negative("beta", beta)?;
                positive("correlation_time", correlation_time)
            }
            UnmodelledInput::MultiSine {
                beta,
                omega_min,
                omega_max,
                components,
                ..
            } => {
                non_negative("beta", beta)?;
                non_negative("omega_min", omega_min)?;
                check(
                    "omega_max",
                    omega_max,
                    omega_max >= omega_min,
                    "must be >= omega_min and finite",
                )?;
                check(
                    "components",
                    components as f64,
                    (1..=100_000).contains(&components),
                    "must be between 1 and 100000",
                )
            }
        }
    }

    /// f at the samples of `grid`.
    pub fn sample(&self, grid: TimeGrid) -> Result<Vec<f64>, ParameterError> {
        grid.validate()?;
        self.validate()?;
        let times = grid.times();
        Ok(match *self {
            UnmodelledInput::Sine {
                amplitude,
                omega,
                phase,
            } => unmodelled_sine(amplitude, omega, phase, &times),
            UnmodelledInput::HeldRandom {
                beta,
                correlation_time,
                interpolation,
                seed,
            } => {
                let tau = correlation_time;
                let knots_needed = (grid.duration() / tau + 1e-9).floor() as usize + 2;
                check(
                    "duration / correlation_time",
                    knots_needed as f64,
                    knots_needed < 100_000_000,
                    "needs more than 1e8 knots",
                )?;
                let mut rng = stream(seed, domain::BOUNDED, 0);
                let knots: Vec<f64> = (0..knots_needed)
                    .map(|_| beta * symmetric_unit(&mut rng))
                    .collect();
                times
                    .iter()
                    .map(|&t| {
                        let s = t / tau + 1e-12;
                        let j = (s.floor() as usize).min(knots.len() - 2);
                        match interpolation {
                            Interpolation::Hold => knots[j],
                            Interpolation::Linear => {
                                let fr = (t / tau - j as f64).clamp(0.0, 1.0);
                                knots[j] + fr * (knots[j + 1] - knots[j])
                            }
                        }
                    })
                    .collect()
            }
            UnmodelledInput::MultiSine {
                beta,
                omega_min,
                omega_max,
                components,
                seed,
            } => {
                let mut rng = stream(seed, domain::MULTISINE, 0);
                let comps: Vec<(f64, f64)> = (0..components)
                    .map(|k| {
                        let w = if components == 1 {
                            omega_min
                        } else {
                            omega_min + (omega_max - omega_min) * k as f64 / (components - 1) as f64
                        };
                        (w, phase(&mut rng))
                    })
                    .collect();
                let s: Vec<f64> = times
                    .iter()
                    .map(|&t| comps.iter().map(|(w, p)| (w * t + p).cos()).sum())
                    .collect();
                let peak = s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                if peak > 0.0 {
                    s.iter().map(|v| beta * v / peak).collect()
                } else {
                    s
                }
            }
        })
    }
}
