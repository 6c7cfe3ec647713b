//! Sensor noise.

use crate::error::{check, non_negative, positive, ParameterError};
use crate::rng::{domain, normal, stream};

/// Gaussian sensor noise: `n` samples for each sensor, channel c with standard deviation
/// `std[c]` (in the sensor's unit). Channel c is drawn from its own stream (seed, c): adding or
/// removing sensors does not change the other channels. Returned per channel, then per step.
pub fn sensor_noise(std: &[f64], n: usize, seed: u64) -> Result<Vec<Vec<f64>>, ParameterError> {
    for s in std {
        non_negative("sensor noise std", *s)?;
    }
    check(
        "number of samples",
        n as f64,
        n < 1_000_000_000,
        "must be below 1e9",
    )?;
    Ok(std
        .iter()
        .enumerate()
        .map(|(c, &s)| {
            let mut rng = stream(seed, domain::SENSOR, c as u64);
            (0..n).map(|_| s * normal(&mut rng)).collect()
        })
        .collect())
}

/// The sample standard deviation that represents continuous white noise of two-sided PSD `s`
/// (unit^2 s/rad) sampled at step `dt` (held over each step): sqrt(2 pi s / dt). (Unit-intensity
/// white noise, E[v(t) v(t')] = delta(t - t'), has s = 1 / (2 pi), std = 1 / sqrt(dt).)
pub fn sensor_noise_std_from_psd(s: f64, dt: f64) -> Result<f64, ParameterError> {
    non_negative("noise PSD", s)?;
    positive("dt", dt)?;
    Ok((std::f64::consts::TAU * s / dt).sqrt())
}
