//! The options every integrated closed loop shares ([`IntegrationOptions`]: plumb-sim's
//! `EvaluationOptions` and `NonlinearOptions` hold one), the integrators they choose from
//! ([`Integrator`]) and their default tolerances: the integrator's own relative tolerance
//! ([`Integrator::default_rtol`]) and [`LOOP_ATOL`].

/// The integrator of an integrated loop's run ([`crate::EvaluationLoop`]; a
/// [`crate::NonlinearClosedLoop`] runs `Auto`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Integrator {
    /// DP45 while it is cheap, the Rosenbrock method once DP45's stiffness test fires and it
    /// needs more than 60 steps per output sample (a controller or device pole too fast
    /// for an explicit method).
    #[default]
    Auto,
    /// Dormand-Prince 5(4), explicit ([`crate::dopri45`]).
    Dopri45,
    /// The Rosenbrock W-method ROS34PW2, linearly implicit ([`crate::rosenbrock`]).
    Rosenbrock,
}

/// The default absolute tolerance of the closed loops' integration ([`IntegrationOptions`]), in the loop's state units (m, m/s, control units, V, the normalised
/// energies).
pub const LOOP_ATOL: f64 = 1e-10;

impl Integrator {
    /// The integrator's own default relative tolerance: [`crate::DOPRI45_RTOL`] or
    /// [`crate::ROSENBROCK_RTOL`]; `Auto`, which may switch from the one to the other within a
    /// run, takes DP45's (the two are equal, so a switch keeps the tolerance).
    pub fn default_rtol(self) -> f64 {
        match self {
            Self::Auto | Self::Dopri45 => crate::DOPRI45_RTOL,
            Self::Rosenbrock => crate::ROSENBROCK_RTOL,
        }
    }

    /// The integrator's name in outputs: `auto`, `dopri45`, `rosenbrock`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Dopri45 => "dopri45",
            Self::Rosenbrock => "rosenbrock",
        }
    }
}

/// The options of an integrated closed-loop run that `EvaluationOptions` and
/// `NonlinearOptions` share (each holds one as `integration`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct IntegrationOptions {
    /// Relative tolerance of the integrator (default the default integrator's,
    /// [`Integrator::default_rtol`]: 1e-6).
    pub rtol: f64,
    /// Absolute tolerance of the integrator in the states' units (default [`LOOP_ATOL`] =
    /// 1e-10: m, m/s, control units, V, and the normalised energies).
    pub atol: f64,
    /// Outputs and semi-active decisions at `dt / refine` (inputs stay linear between the
    /// original samples; default 1).
    pub refine: usize,
    /// Simulate only `t0 <= t <= t1` of the excitation (default: all of it).
    pub window: Option<(f64, f64)>,
    /// Initial plant state (default zero; every other state starts at zero).
    pub x0: Option<Vec<f64>>,
    /// Step budget of the integrator (default 5,000,000).
    pub max_steps: usize,
    /// Divergence bound on the state's infinity-norm; default
    /// `1e6 (|x0| + T |[B1; Bk D21]|_inf max|w|)`.
    pub divergence_bound: Option<f64>,
    /// Also record the measurements y, `C2 x + D21 w + D22 u + Dy_r r` with the forces as
    /// applied (the devices' actual forces) and the yielding stories' force deficit, named as
    /// the plant's measurements (default false).
    pub record_measurements: bool,
}

impl Default for IntegrationOptions {
    fn default() -> Self {
        Self {
            rtol: Integrator::Auto.default_rtol(),
            atol: LOOP_ATOL,
            refine: 1,
            window: None,
            x0: None,
            max_steps: 5_000_000,
            divergence_bound: None,
            record_measurements: false,
        }
    }
}

/// Builder methods: `Self::default().with_...` sets options in one expression.
impl IntegrationOptions {
    /// Sets [`rtol`](Self::rtol).
    #[must_use]
    pub fn with_rtol(mut self, rtol: f64) -> Self {
        self.rtol = rtol;
        self
    }

    /// Sets [`atol`](Self::atol).
    #[must_use]
    pub fn with_atol(mut self, atol: f64) -> Self {
        self.atol = atol;
        self
    }

    /// Sets [`record_measurements`](Self::record_measurements).
    #[must_use]
    pub fn with_record_measurements(mut self, record: bool) -> Self {
        self.record_measurements = record;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The loops' defaults are the integrators' own (one default tolerance per integrator).
    #[test]
    fn defaults_are_the_integrators() {
        let o = IntegrationOptions::default();
        assert_eq!(o.rtol, crate::DOPRI45_RTOL);
        assert_eq!(o.atol, LOOP_ATOL);
        assert_eq!(
            Integrator::Rosenbrock.default_rtol(),
            crate::ROSENBROCK_RTOL
        );
    }
}
