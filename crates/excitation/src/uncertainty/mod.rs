//! Uncertainty inputs of a robust-control study.
//!
//! - [`UnmodelledInput`]: the unmodelled-dynamics ("random dynamic") input f(t) of the seed
//!   paper, f(t) = 0.02 sin(10 t) ([`UnmodelledInput::seed_paper`]), generalised to a sine of
//!   any amplitude, frequency and phase, and bounded random alternatives with |f| <= beta:
//!   uniform random values held or linearly interpolated at a correlation time, and a
//!   random-phase multi-sine.
//! - [`sensor_noise`]: Gaussian measurement noise, one independent seeded channel per sensor.
//! - [`ParameterSampler`]: seeded mass, stiffness and damping factors (uniform or truncated
//!   normal, per story or global); sample i depends only on (seed, i), so a parallel sweep
//!   gives the same samples as a serial one.

mod noise;
mod parameters;
mod unmodelled;

pub use noise::{sensor_noise, sensor_noise_std_from_psd};
pub use parameters::{
    Distribution, ParameterSample, ParameterSampler, ParameterSpec, Perturbation, Samples, Scope,
};
pub use unmodelled::{unmodelled_sine, Interpolation, UnmodelledInput};
