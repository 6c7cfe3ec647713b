use crate::SimError;

/// Input channels sampled at a common step `dt` from `t0`, read as linear between samples
/// (first-order hold: how a ground-motion record is meant to be read).
#[derive(Debug, Clone, PartialEq)]
pub struct SampledInputs {
    t0: f64,
    dt: f64,
    nsamples: usize,
    channels: Vec<Vec<f64>>,
}

/// Checks that `dt` is finite and positive.
pub(crate) fn check_dt(dt: f64, what: &'static str) -> Result<(), SimError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(SimError::TimeStep { what, value: dt })
    }
}

/// Checks that all channels have the same length (at least `min_len`) and finite samples;
/// returns that length.
pub(crate) fn check_channels<U: AsRef<[f64]>>(
    channels: &[U],
    what: &'static str,
    expected_len: Option<usize>,
) -> Result<usize, SimError> {
    let len = expected_len.unwrap_or_else(|| channels.first().map_or(0, |c| c.as_ref().len()));
    for (i, c) in channels.iter().enumerate() {
        let c = c.as_ref();
        if c.len() != len {
            return Err(SimError::InputLength {
                what,
                channel: i,
                expected: len,
                found: c.len(),
            });
        }
        if let Some(k) = c.iter().position(|v| !v.is_finite()) {
            return Err(SimError::NonFinite {
                what,
                channel: i,
                sample: k,
            });
        }
    }
    Ok(len)
}

/// Resamples a channel by an integer factor, linearly between samples: sample `k` of the
/// original is sample `k * factor` of the result.
pub fn resample_linear(x: &[f64], factor: usize) -> Vec<f64> {
    if factor <= 1 || x.len() < 2 {
        return x.to_vec();
    }
    let mut out = Vec::with_capacity((x.len() - 1) * factor + 1);
    for w in x.windows(2) {
        for j in 0..factor {
            let th = j as f64 / factor as f64;
            out.push(w[0] + th * (w[1] - w[0]));
        }
    }
    out.push(x[x.len() - 1]);
    out
}

impl SampledInputs {
    /// Channels (one `Vec` per channel, all of the same length >= 1, finite) sampled at `dt`
    /// from `t0`. Zero channels is allowed (an autonomous system) with `nsamples`
    /// taken from [`SampledInputs::zeros`].
    pub fn new<U: AsRef<[f64]>>(channels: &[U], dt: f64, t0: f64) -> Result<Self, SimError> {
        check_dt(dt, "dt")?;
        if !t0.is_finite() {
            return Err(SimError::InvalidOption {
                what: "t0",
                detail: format!("start time {t0} is not finite"),
            });
        }
        if channels.is_empty() {
            return Err(SimError::ChannelCount {
                what: "sampled inputs (use SampledInputs::zeros for none)",
                expected: 1,
                found: 0,
            });
        }
        let n = check_channels(channels, "sampled inputs", None)?;
        if n == 0 {
            return Err(SimError::InputLength {
                what: "sampled inputs",
                channel: 0,
                expected: 1,
                found: 0,
            });
        }
        Ok(Self {
            t0,
            dt,
            nsamples: n,
            channels: channels.iter().map(|c| c.as_ref().to_vec()).collect(),
        })
    }

    /// `nchannels` channels of zeros, `nsamples` long.
    pub fn zeros(nchannels: usize, nsamples: usize, dt: f64, t0: f64) -> Result<Self, SimError> {
        check_dt(dt, "dt")?;
        Ok(Self {
            t0,
            dt,
            nsamples: nsamples.max(1),
            channels: vec![vec![0.0; nsamples.max(1)]; nchannels],
        })
    }

    /// Number of channels.
    pub fn nchannels(&self) -> usize {
        self.channels.len()
    }
    /// Number of samples per channel.
    pub fn nsamples(&self) -> usize {
        self.nsamples
    }
    /// Sample step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Time of the first sample (s).
    pub fn t0(&self) -> f64 {
        self.t0
    }
    /// Time of the last sample (s).
    pub fn t_end(&self) -> f64 {
        self.time(self.nsamples - 1)
    }
    /// Time of sample `k`: `t0 + k dt`.
    pub fn time(&self, k: usize) -> f64 {
        self.t0 + k as f64 * self.dt
    }
    /// The sample times.
    pub fn times(&self) -> Vec<f64> {
        (0..self.nsamples).map(|k| self.time(k)).collect()
    }
    /// The channels.
    pub fn channels(&self) -> &[Vec<f64>] {
        &self.channels
    }

    /// Inputs at time `t`, linear between samples, held constant outside the record.
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        let n = self.nsamples;
        if n == 1 {
            for (o, c) in out.iter_mut().zip(&self.channels) {
                *o = c[0];
            }
            return;
        }
        let s = ((t - self.t0) / self.dt).max(0.0);
        let k = (s.floor() as usize).min(n - 2);
        let th = (s - k as f64).clamp(0.0, 1.0);
        for (o, c) in out.iter_mut().zip(&self.channels) {
            *o = c[k] + th * (c[k + 1] - c[k]);
        }
    }

    /// Inputs at sample `k` exactly.
    pub fn sample(&self, k: usize, out: &mut [f64]) {
        for (o, c) in out.iter_mut().zip(&self.channels) {
            *o = c[k];
        }
    }

    /// The first sample time strictly after `t` (by more than 1e-9 dt), if any: the kinks of the
    /// piecewise-linear input, where an adaptive integrator should end its steps.
    pub fn next_sample_after(&self, t: f64) -> Option<f64> {
        let s = (t - self.t0) / self.dt;
        let mut j = if s < 0.0 { 0 } else { s.floor() as usize + 1 };
        if j > 0 && self.time(j - 1) > t + 1e-9 * self.dt {
            j -= 1;
        }
        if self.time(j) <= t + 1e-9 * self.dt {
            j += 1;
        }
        (j < self.nsamples).then(|| self.time(j))
    }

    /// The same inputs at step `dt / factor`, linear between the original samples.
    pub fn resampled(&self, factor: usize) -> Self {
        if factor <= 1 {
            return self.clone();
        }
        let channels: Vec<Vec<f64>> = self
            .channels
            .iter()
            .map(|c| resample_linear(c, factor))
            .collect();
        Self {
            t0: self.t0,
            dt: self.dt / factor as f64,
            nsamples: (self.nsamples - 1) * factor + 1,
            channels,
        }
    }
}
